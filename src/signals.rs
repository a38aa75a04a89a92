//! Termination signals at the CLI edge. SIGINT (Ctrl-C), SIGTERM (`kill`,
//! `timeout`, batch schedulers) and SIGHUP (a closed terminal) all raise one
//! stop flag that the recording loop polls, so the log is finished with every
//! frame up to the signal, a final checkpoint and status `interrupted`. The
//! process then exits with 128 + the signal number (130, 143, 129); a second
//! signal ends it at once with that code.
//!
//! Also: SIGPIPE gets its default action back, so `slope-topo info | head`
//! ends quietly like any Unix tool instead of panicking on the write.

use signal_hook::consts::{SIGHUP, SIGINT, SIGTERM};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::{Arc, OnceLock};

/// The signals that stop a run.
pub const STOP_SIGNALS: [i32; 3] = [SIGINT, SIGTERM, SIGHUP];

/// The process-wide stop flag and the signal that raised it.
#[derive(Debug)]
pub struct Interrupt {
    stop: Arc<AtomicBool>,
    signal: Arc<AtomicUsize>,
}

impl Interrupt {
    /// The flag the recording loop polls.
    pub fn flag(&self) -> &AtomicBool {
        &self.stop
    }

    /// The signal that stopped the run, if one did.
    pub fn signal(&self) -> Option<i32> {
        match self.signal.load(Ordering::SeqCst) {
            0 => None,
            s => Some(s as i32),
        }
    }

    /// The conventional exit status of a process stopped by the signal, 128 + its number.
    pub fn exit_code(&self) -> Option<u8> {
        self.signal().and_then(|s| u8::try_from(128 + s).ok())
    }
}

/// Installs the handlers once per process and returns the flag.
pub fn install() -> &'static Interrupt {
    static INTERRUPT: OnceLock<Interrupt> = OnceLock::new();
    INTERRUPT.get_or_init(|| {
        let i = Interrupt {
            stop: Arc::new(AtomicBool::new(false)),
            signal: Arc::new(AtomicUsize::new(0)),
        };
        for s in STOP_SIGNALS {
            // Registered first, so it sees the flag as it was before this signal.
            let code = 128 + s;
            let _ = signal_hook::flag::register_conditional_shutdown(s, code, i.stop.clone());
            let _ = signal_hook::flag::register_usize(s, i.signal.clone(), s as usize);
            let _ = signal_hook::flag::register(s, i.stop.clone());
        }
        i
    })
}

/// Restores the default action of SIGPIPE (Rust ignores it, so a write to
/// a closed pipe fails and `println!` panics): the process then ends
/// quietly with the conventional status when its reader goes away.
pub fn default_sigpipe() {
    // SAFETY: setting a signal's disposition to SIG_DFL at the start of
    // `main`, before any thread exists, has no preconditions.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
}
