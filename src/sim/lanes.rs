//! Batches laid out by lane, and the choice of vector unit they run on.
//!
//! The force laws run on batches of [`LANES`] contacts or bonds stored as
//! one array per quantity. Gathering a batch from the particle columns and
//! scattering its forces back stay scalar (they go through indices); the law
//! in between is straight-line element-wise loops, which the compiler turns
//! into vector code. Those loops are compiled twice, for the baseline target
//! and with AVX2 enabled, and [`wide`] picks the AVX2 copy once per process
//! when the CPU has it.
//!
//! Both copies give the same bits. Add, multiply, divide and square root
//! are exactly rounded per lane in IEEE arithmetic, and Rust never fuses a
//! multiply with an add or reorders a sum unless it is told to. So a log
//! does not depend on the CPU it was recorded on, and the thread-count
//! determinism tests cover both copies (`SLOPE_SIMD=base` forces the
//! baseline copy, to compare them).

/// Contacts or bonds per batch.
pub const LANES: usize = 32;

/// One f64 per lane.
pub type Lane = [f64; LANES];

/// Whether the AVX2 copies of the lane kernels run (decided once).
#[inline]
pub fn wide() -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        use std::sync::OnceLock;
        static WIDE: OnceLock<bool> = OnceLock::new();
        *WIDE.get_or_init(|| {
            std::env::var("SLOPE_SIMD").map_or(true, |v| v != "base")
                && std::is_x86_feature_detected!("avx2")
        })
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        false
    }
}

/// Name of the vector unit the lane kernels use (printed by `slope-sim bench`).
pub fn unit() -> &'static str {
    if wide() {
        "avx2"
    } else {
        "baseline"
    }
}

/// Define `$name` calling the `#[inline(always)]` function `$body` with the
/// same arguments, through its AVX2 copy when [`wide`] says so.
macro_rules! dispatch {
    ($(#[$m:meta])* $vis:vis fn $name:ident => $body:ident ($($arg:ident : $ty:ty),* $(,)?) $(-> $ret:ty)?) => {
        $(#[$m])*
        #[inline]
        $vis fn $name($($arg: $ty),*) $(-> $ret)? {
            #[cfg(target_arch = "x86_64")]
            {
                #[target_feature(enable = "avx2")]
                fn avx2($($arg: $ty),*) $(-> $ret)? {
                    $body($($arg),*)
                }
                if $crate::sim::lanes::wide() {
                    // SAFETY: `wide` checked that the CPU has AVX2.
                    return unsafe { avx2($($arg),*) };
                }
            }
            $body($($arg),*)
        }
    };
}
pub(crate) use dispatch;
