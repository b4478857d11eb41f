//! The one hand-vectorised path of vehicle-dyn and its switch: the full car's passive step
//! compiled a second time with AVX, where the four corners' force laws and state updates
//! run four lanes wide instead of SSE2's two. Rust never contracts `a * b + c` into a
//! fused multiply-add, so both builds round every operation alike and give the same bits.
//!
//! Every `unsafe` block of the crate is here. The switch is gpc-core's: the cargo feature
//! `portable` or the environment variable [`PORTABLE_ENV`] (`RIDECTL_PORTABLE_KERNELS`,
//! set to anything but `0` or the empty string) forces the plain build; it is read once.

#![deny(clippy::undocumented_unsafe_blocks)]

use std::sync::OnceLock;

/// The environment variable that forces the portable path (the same as gpc-core's).
pub const PORTABLE_ENV: &str = "RIDECTL_PORTABLE_KERNELS";

/// Whether the AVX build of the multiversioned bodies runs (decided at the first call).
#[must_use]
pub fn avx() -> bool {
    static CHOSEN: OnceLock<bool> = OnceLock::new();
    *CHOSEN.get_or_init(|| {
        let forced = cfg!(feature = "portable")
            || std::env::var_os(PORTABLE_ENV).is_some_and(|v| !v.is_empty() && v != "0");
        #[cfg(target_arch = "x86_64")]
        let has = std::arch::is_x86_feature_detected!("avx");
        #[cfg(not(target_arch = "x86_64"))]
        let has = false;
        has && !forced
    })
}

/// A plain-Rust body worth compiling a second time with AVX. `run` must be
/// `#[inline(always)]`, so that it is compiled inside [`run_avx`]'s target features.
pub(crate) trait Multiversioned {
    /// What the body returns.
    type Output;
    /// The body.
    fn run(self) -> Self::Output;
}

/// Runs `body` compiled with AVX when [`avx`] holds, as built otherwise.
#[inline]
pub(crate) fn multiversioned<B: Multiversioned>(body: B) -> B::Output {
    #[cfg(target_arch = "x86_64")]
    if avx() {
        // SAFETY: `avx()` holds only when the processor has AVX.
        return unsafe { run_avx(body) };
    }
    body.run()
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx")]
fn run_avx<B: Multiversioned>(body: B) -> B::Output {
    body.run()
}
