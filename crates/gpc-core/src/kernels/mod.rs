//! The hand-written SIMD kernels of gpc-core, each family in its own file beside its
//! portable version, and the one place that chooses between them.
//!
//! | file | family | used by |
//! | --- | --- | --- |
//! | `avx512_blocks.rs` | AVX-512 building blocks (lane masks, broadcasts, transposes) | the kernels below |
//! | `spd.rs` | Cholesky factor and triangular solves of small SPD systems | the Gram path |
//! | `gram.rs` | the Gram matrix of the block-Hankel regressor | the Gram path |
//! | `residual.rs` | residual and gradient on the block-Hankel regressor | the refinement |
//! | `data.rs` | moments and the interleave of the data preparation | `ident::data` |
//! | `sums.rs` | per-channel sums of interleaved data | the Gram path, the refinement |
//! | `ice.rs` | incremental condition estimation of a triangular factor | `linalg` |
//!
//! Every `unsafe` block of the crate is in this folder. The portable versions are what a
//! machine without AVX-512 runs; the identification reaches its speed with the AVX-512
//! ones (faer's own AVX-512 level cannot be switched on: pulp's `x86-v4` makes faer
//! allocate in the controllers' `step`).
//!
//! **The switch.** [`avx512`] is decided once per process: false when the crate is built
//! with the cargo feature `portable`, when the environment variable
//! [`PORTABLE_ENV`] (`RIDECTL_PORTABLE_KERNELS`) is set to anything but `0` or the empty
//! string, or when the processor lacks AVX-512F. `scripts/test` runs the gpc-core tests
//! both ways, so the portable twins are tested on a machine with AVX-512 and the kernels
//! are compared with them where it has it.

#![deny(clippy::undocumented_unsafe_blocks)]

use std::sync::OnceLock;

#[cfg(target_arch = "x86_64")]
mod avx512_blocks;
pub(crate) mod data;
pub(crate) mod gram;
pub(crate) mod ice;
pub(crate) mod residual;
pub(crate) mod spd;
pub(crate) mod sums;

/// The environment variable that forces the portable path when set to anything but `0` or
/// the empty string. It is read once, at the first kernel call.
pub const PORTABLE_ENV: &str = "RIDECTL_PORTABLE_KERNELS";

/// The kernel set this process runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum KernelSet {
    /// The hand-written AVX-512 kernels.
    Avx512,
    /// The portable versions (plain loops, pulp, faer).
    Portable,
}

impl KernelSet {
    /// The name printed in diagnostics and bench reports: `avx512` or `portable`.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Self::Avx512 => "avx512",
            Self::Portable => "portable",
        }
    }
}

/// Whether the portable path is forced: by the cargo feature `portable`, or by
/// [`PORTABLE_ENV`].
#[must_use]
pub fn portable_forced() -> bool {
    cfg!(feature = "portable")
        || std::env::var_os(PORTABLE_ENV).is_some_and(|v| !v.is_empty() && v != "0")
}

/// The kernel set chosen for this process (decided at the first call, then fixed).
#[must_use]
pub fn kernel_set() -> KernelSet {
    static CHOSEN: OnceLock<KernelSet> = OnceLock::new();
    *CHOSEN.get_or_init(|| {
        if !portable_forced() && processor_has_avx512() {
            KernelSet::Avx512
        } else {
            KernelSet::Portable
        }
    })
}

/// Whether the AVX-512 kernels run: the one dispatch test of every kernel family.
#[inline]
pub(crate) fn avx512() -> bool {
    kernel_set() == KernelSet::Avx512
}

fn processor_has_avx512() -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        std::arch::is_x86_feature_detected!("avx512f")
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        false
    }
}

/// A plain-Rust body that is worth compiling a second time for AVX-512: its loops then
/// vectorise 8 wide without a hand-written kernel. `run` must be `#[inline(always)]`, so
/// that it is compiled inside [`run_avx512`]'s target features.
pub(crate) trait Multiversioned {
    /// What the body returns.
    type Output;
    /// The body.
    fn run(self) -> Self::Output;
}

/// Runs `body` compiled for AVX-512 when [`avx512`] holds, as built otherwise.
#[inline]
pub(crate) fn multiversioned<B: Multiversioned>(body: B) -> B::Output {
    #[cfg(target_arch = "x86_64")]
    if avx512() {
        // SAFETY: `avx512()` holds only when the processor has AVX-512F.
        return unsafe { run_avx512(body) };
    }
    body.run()
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
fn run_avx512<B: Multiversioned>(body: B) -> B::Output {
    body.run()
}

/// Deterministic values in [−0.5, 0.5) without a random number generator, for tests.
#[cfg(test)]
pub(crate) fn test_values(len: usize, salt: usize) -> Vec<f64> {
    (0..len)
        .map(|i| (((i + 1) * 7919 + salt * 104_729) % 1000) as f64 / 1000.0 - 0.5)
        .collect()
}
