//! The kernel switch: `RIDECTL_PORTABLE_KERNELS` (or the cargo feature `portable`) forces
//! the portable versions; otherwise the AVX-512 kernels run exactly where the processor
//! has AVX-512F. `scripts/test` runs the gpc-core tests once each way.

use gpc_core::kernels::{KernelSet, PORTABLE_ENV, kernel_set, portable_forced};

#[test]
fn the_switch_decides_the_kernel_set() {
    let env_forced = std::env::var_os(PORTABLE_ENV).is_some_and(|v| !v.is_empty() && v != "0");
    assert_eq!(portable_forced(), env_forced || cfg!(feature = "portable"));
    #[cfg(target_arch = "x86_64")]
    let has = std::arch::is_x86_feature_detected!("avx512f");
    #[cfg(not(target_arch = "x86_64"))]
    let has = false;
    let expected = if has && !portable_forced() {
        KernelSet::Avx512
    } else {
        KernelSet::Portable
    };
    assert_eq!(kernel_set(), expected);
    println!("kernels: {}", kernel_set().name());
}
