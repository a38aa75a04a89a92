//! A fixed team of threads for the parallel phases of a step.
//!
//! A step of the 1637-grain slope takes 40–80 µs and has three parallel
//! phases. A general work-stealing pool puts its idle workers to sleep
//! between phases and pays tens of microseconds to wake them, which ate the
//! whole gain of the second thread. Here the caller is member 0 and the other
//! members spin on an epoch counter between phases (then yield, then park
//! after a millisecond idle, so a paused run does not burn a core), so that a
//! phase starts on every core within a microsecond.
//!
//! A phase is `Team::run(&|member| ...)`: every member runs the closure once
//! with its own index, and `run` returns when all have finished. Members
//! split the work by index ([`Team::part`]); [`Split`] hands each member its
//! own piece of a mutable slice without unsafe code at the call site.

use std::cell::UnsafeCell;
use std::sync::atomic::{AtomicBool, AtomicU64, AtomicUsize, Ordering};
use std::sync::{Arc, Condvar, Mutex};
use std::time::{Duration, Instant};

/// How long an idle member spins, then yields, before it parks.
const SPIN: Duration = Duration::from_micros(100);
const YIELD: Duration = Duration::from_millis(1);

type Job = *const (dyn Fn(usize) + Sync);

struct Shared {
    size: usize,
    /// Incremented once per phase; a member runs the job when it changes.
    epoch: AtomicU64,
    /// The current phase's closure: written by the caller before the epoch
    /// is published, read by members after they see it.
    job: UnsafeCell<Option<Job>>,
    /// Members (other than the caller) still running the current phase.
    pending: AtomicUsize,
    panicked: AtomicBool,
    shutdown: AtomicBool,
    sleepers: AtomicUsize,
    park: Mutex<()>,
    wake: Condvar,
}

// SAFETY: `job` is written only by the caller of `run` (serialised by
// `Team::busy`) while no member reads it: members read it only between
// seeing a new epoch (Acquire, after the caller's Release) and decrementing
// `pending`, and the caller writes again only after `pending` is zero.
unsafe impl Sync for Shared {}
unsafe impl Send for Shared {}

/// A team of `size` threads: the caller and `size - 1` workers.
pub struct Team {
    shared: Arc<Shared>,
    workers: Vec<std::thread::JoinHandle<()>>,
    busy: Mutex<()>,
}

impl std::fmt::Debug for Team {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Team").field("size", &self.size()).finish()
    }
}

impl Team {
    /// Start `size - 1` worker threads (none for size 1).
    pub fn new(size: usize) -> std::io::Result<Team> {
        let size = size.max(1);
        let shared = Arc::new(Shared {
            size,
            epoch: AtomicU64::new(0),
            job: UnsafeCell::new(None),
            pending: AtomicUsize::new(0),
            panicked: AtomicBool::new(false),
            shutdown: AtomicBool::new(false),
            sleepers: AtomicUsize::new(0),
            park: Mutex::new(()),
            wake: Condvar::new(),
        });
        let mut workers = Vec::with_capacity(size - 1);
        for member in 1..size {
            let s = Arc::clone(&shared);
            workers.push(
                std::thread::Builder::new()
                    .name(format!("slope-team-{member}"))
                    .spawn(move || worker(&s, member))?,
            );
        }
        Ok(Team {
            shared,
            workers,
            busy: Mutex::new(()),
        })
    }

    /// Members, the caller included.
    pub fn size(&self) -> usize {
        self.shared.size
    }

    /// The contiguous part of `0..n` of `member`: parts differ by at most one.
    pub fn part(&self, n: usize, member: usize) -> std::ops::Range<usize> {
        part(n, self.size(), member)
    }

    /// Run `job(member)` once for every member, the caller as member 0, and
    /// return when all have finished. A panic in any member is re-raised
    /// here. Called again while a phase is running (from inside a job, or
    /// from another thread) it runs every member's share on the caller, in
    /// member order, with the same result.
    pub fn run(&self, job: &(dyn Fn(usize) + Sync)) {
        let s = &*self.shared;
        let guard = match self.busy.try_lock() {
            Ok(g) if s.size > 1 => g,
            _ => {
                (0..s.size).for_each(job);
                return;
            }
        };
        // SAFETY: the lifetime is erased for the members; `run` does not
        // return (nor unwind, see `WaitOnDrop`) before every member is done.
        let erased: Job = unsafe { std::mem::transmute::<&(dyn Fn(usize) + Sync), Job>(job) };
        unsafe { *s.job.get() = Some(erased) };
        s.pending.store(s.size - 1, Ordering::Relaxed);
        s.epoch.fetch_add(1, Ordering::SeqCst);
        if s.sleepers.load(Ordering::SeqCst) > 0 {
            let _g = s.park.lock().unwrap_or_else(|e| e.into_inner());
            s.wake.notify_all();
        }
        {
            let _wait = WaitOnDrop(s);
            job(0);
        }
        drop(guard);
        if s.panicked.swap(false, Ordering::AcqRel) {
            panic!("a member of the force team panicked (its message is above)");
        }
    }
}

/// Waits for the other members when dropped, so the caller's job outlives
/// their use of it even when member 0 panics.
struct WaitOnDrop<'a>(&'a Shared);

impl Drop for WaitOnDrop<'_> {
    fn drop(&mut self) {
        let s = self.0;
        let start = Instant::now();
        let mut spins = 0u32;
        while s.pending.load(Ordering::Acquire) != 0 {
            spins = spins.wrapping_add(1);
            if spins.is_multiple_of(64) && start.elapsed() > SPIN {
                std::thread::yield_now();
            } else {
                std::hint::spin_loop();
            }
        }
    }
}

impl Drop for Team {
    fn drop(&mut self) {
        let s = &*self.shared;
        s.shutdown.store(true, Ordering::SeqCst);
        {
            let _g = s.park.lock().unwrap_or_else(|e| e.into_inner());
            s.wake.notify_all();
        }
        for w in self.workers.drain(..) {
            let _ = w.join();
        }
    }
}

fn worker(s: &Shared, member: usize) {
    let mut seen = 0u64;
    loop {
        // Wait for the next phase: spin, then yield, then park.
        let start = Instant::now();
        let mut spins = 0u32;
        loop {
            let e = s.epoch.load(Ordering::Acquire);
            if e != seen {
                seen = e;
                break;
            }
            if s.shutdown.load(Ordering::Acquire) {
                return;
            }
            spins = spins.wrapping_add(1);
            if !spins.is_multiple_of(64) {
                std::hint::spin_loop();
                continue;
            }
            let idle = start.elapsed();
            if idle < SPIN {
                std::hint::spin_loop();
            } else if idle < YIELD {
                std::thread::yield_now();
            } else {
                let g = s.park.lock().unwrap_or_else(|e| e.into_inner());
                s.sleepers.fetch_add(1, Ordering::SeqCst);
                let mut g = g;
                while s.epoch.load(Ordering::SeqCst) == seen && !s.shutdown.load(Ordering::SeqCst) {
                    g = s.wake.wait(g).unwrap_or_else(|e| e.into_inner());
                }
                s.sleepers.fetch_sub(1, Ordering::SeqCst);
                drop(g);
            }
        }
        // SAFETY: see `Shared`: the job is set before the epoch is published
        // and stays alive until `pending` reaches zero.
        let job = unsafe { (*s.job.get()).expect("a phase without a job") };
        let r =
            std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| unsafe { (*job)(member) }));
        if r.is_err() {
            s.panicked.store(true, Ordering::Release);
        }
        s.pending.fetch_sub(1, Ordering::AcqRel);
    }
}

/// The contiguous part of `0..n` of `member` out of `size`.
pub fn part(n: usize, size: usize, member: usize) -> std::ops::Range<usize> {
    let (q, r) = (n / size, n % size);
    let start = member * q + member.min(r);
    start..start + q + usize::from(member < r)
}

/// A mutable slice cut into one piece per member, each taken once by its
/// member: the safe way to give a phase disjoint writes. A step cuts a
/// dozen of these, so up to [`INLINE`] pieces live inline (no allocation).
pub struct Split<'a, T> {
    inline: [Piece<'a, T>; INLINE],
    more: Vec<Piece<'a, T>>,
}

/// Pieces a [`Split`] holds without allocating.
pub const INLINE: usize = 4;

/// One member's piece (offset, items) until it takes it.
type Piece<'a, T> = Mutex<Option<(usize, &'a mut [T])>>;

impl<'a, T: Send> Split<'a, T> {
    /// Cut `s` into the consecutive `ranges` (from 0, covering `s`), one per member.
    pub fn new(s: &'a mut [T], ranges: impl IntoIterator<Item = std::ops::Range<usize>>) -> Self {
        let mut split = Split {
            inline: std::array::from_fn(|_| Mutex::new(None)),
            more: Vec::new(),
        };
        let mut rest = s;
        let mut next = 0;
        for (m, r) in ranges.into_iter().enumerate() {
            assert_eq!(r.start, next, "split ranges must be consecutive");
            let (head, tail) = std::mem::take(&mut rest).split_at_mut(r.len());
            let piece = Some((r.start, head));
            match split.inline.get_mut(m) {
                Some(slot) => *slot.get_mut().unwrap_or_else(|e| e.into_inner()) = piece,
                None => split.more.push(Mutex::new(piece)),
            }
            rest = tail;
            next = r.end;
        }
        assert!(rest.is_empty(), "split ranges must cover the slice");
        split
    }

    /// Member `m`'s piece and its offset in the whole slice (once).
    pub fn take(&self, m: usize) -> (usize, &'a mut [T]) {
        let slot = match self.inline.get(m) {
            Some(slot) => slot,
            None => &self.more[m - INLINE],
        };
        slot.lock()
            .unwrap_or_else(|e| e.into_inner())
            .take()
            .expect("each member takes its piece once")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parts_cover_the_range_in_order() {
        for n in [0, 1, 5, 64, 1637] {
            for size in 1..5 {
                let mut next = 0;
                for m in 0..size {
                    let r = part(n, size, m);
                    assert_eq!(r.start, next);
                    assert!(r.len() <= n / size + 1);
                    next = r.end;
                }
                assert_eq!(next, n);
            }
        }
    }

    #[test]
    fn every_member_writes_its_own_piece() {
        let team = Team::new(3).unwrap();
        let mut v = vec![0usize; 1000];
        for round in 1..200 {
            let split = Split::new(&mut v, (0..3).map(|m| part(1000, 3, m)));
            team.run(&|m| {
                let (off, piece) = split.take(m);
                for (q, x) in piece.iter_mut().enumerate() {
                    *x = (off + q) * round + m;
                }
            });
            for (k, &x) in v.iter().enumerate() {
                let m = (0..3).find(|&m| part(1000, 3, m).contains(&k)).unwrap();
                assert_eq!(x, k * round + m);
            }
        }
    }

    #[test]
    fn a_split_into_more_pieces_than_inline_hands_each_out_once() {
        let mut v: Vec<usize> = (0..20).collect();
        let size = INLINE + 3;
        let split = Split::new(&mut v, (0..size).map(|m| part(20, size, m)));
        for m in (0..size).rev() {
            let (off, piece) = split.take(m);
            assert_eq!(off, part(20, size, m).start);
            assert_eq!(piece.first().copied(), Some(off));
        }
        let r = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| split.take(INLINE + 1)));
        assert!(r.is_err(), "a piece is handed out once");
    }

    #[test]
    fn a_parked_team_wakes_up() {
        let team = Team::new(2).unwrap();
        let hits = AtomicUsize::new(0);
        team.run(&|_| {
            hits.fetch_add(1, Ordering::Relaxed);
        });
        std::thread::sleep(Duration::from_millis(20)); // past SPIN and YIELD: parked
        team.run(&|_| {
            hits.fetch_add(1, Ordering::Relaxed);
        });
        assert_eq!(hits.load(Ordering::Relaxed), 4);
    }

    #[test]
    fn nested_runs_fall_back_to_the_caller() {
        let team = Team::new(2).unwrap();
        let hits = AtomicUsize::new(0);
        team.run(&|_| {
            team.run(&|_| {
                hits.fetch_add(1, Ordering::Relaxed);
            });
        });
        assert_eq!(hits.load(Ordering::Relaxed), 4);
    }

    #[test]
    fn a_member_panic_reaches_the_caller() {
        let team = Team::new(2).unwrap();
        let r = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
            team.run(&|m| assert_ne!(m, 1, "member 1 fails"));
        }));
        assert!(r.is_err());
        // The team still works afterwards.
        let hits = AtomicUsize::new(0);
        team.run(&|_| {
            hits.fetch_add(1, Ordering::Relaxed);
        });
        assert_eq!(hits.load(Ordering::Relaxed), 2);
    }
}
