//! `step` of the runtime controllers allocates nothing: a counting global allocator
//! watches a run of steps after the first one.
//!
//! Only the stepping thread's allocations are counted: the test harness's own thread
//! allocates now and then (seen under load: 4 allocations, none of them the controllers'),
//! which made a process-wide count fail spuriously.

use gpc_core::ArxModel;
use gpc_core::control::{
    BilinearGpc, BilinearSettings, GpcController, GpcGains, GpcSettings, Variant, WarmUp,
};
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::sync::atomic::{AtomicUsize, Ordering};

struct Counting;
static ALLOCATIONS: AtomicUsize = AtomicUsize::new(0);

thread_local! {
    /// Whether this thread's allocations are counted (constant-initialised, so reading it
    /// inside the allocator allocates nothing).
    static WATCHED: Cell<bool> = const { Cell::new(false) };
}

fn count() {
    if WATCHED.with(Cell::get) {
        ALLOCATIONS.fetch_add(1, Ordering::SeqCst);
    }
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        count();
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        count();
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

/// The report's sizes: m = 3, r_c = 4, r_d = 4, p = 8.
fn report_model(bilinear: bool) -> ArxModel {
    ridectl_workspace::report_size_model(bilinear)
}

#[test]
fn runtime_steps_allocate_nothing() {
    let mut gpc = GpcController::new(
        GpcGains::new(
            &report_model(false),
            &GpcSettings::default().variant(Variant::Preview),
        )
        .unwrap(),
    );
    let mut bgpc = BilinearGpc::new(
        &report_model(true),
        BilinearSettings {
            gpc: GpcSettings::default()
                .variant(Variant::Implicit)
                .warm_up(WarmUp::ZeroHistory),
            ..Default::default()
        },
    )
    .unwrap();
    let y = [0.1, -0.2, 0.05];
    let d = [0.01, 0.0, -0.01, 0.02];
    let preview = [0.003; 32];
    // First steps may size lazily-initialised internals (none expected, but not asserted).
    gpc.step(&y, &d, &preview).unwrap();
    bgpc.step(&y).unwrap();
    WATCHED.with(|w| w.set(true));
    let before = ALLOCATIONS.load(Ordering::SeqCst);
    for k in 0..200 {
        let s = (k as f64 * 0.1).sin();
        let yk = [y[0] * s, y[1] * s, y[2] * s];
        std::hint::black_box(gpc.step(&yk, &d, &preview).unwrap());
        std::hint::black_box(bgpc.step(&yk).unwrap());
    }
    let after = ALLOCATIONS.load(Ordering::SeqCst);
    WATCHED.with(|w| w.set(false));
    assert_eq!(
        after - before,
        0,
        "{} allocations in 200 steps",
        after - before
    );
}

#[test]
fn the_coefficient_bgpc_step_allocates_nothing() {
    // 3 body outputs and 4 stroke velocities, preview, blocked moves, the damper's bounds.
    let mut law = ridectl_workspace::coefficient_law(7, 20, vec![1, 1, 2, 4, 12], 5);
    let d = [0.01, 0.0, -0.01, 0.02];
    let preview = [0.003; 80];
    let y = |k: usize| -> [f64; 7] {
        let s = |f: f64| (k as f64 * f).sin();
        [
            0.3 * s(0.1),
            0.1 * s(0.13),
            0.05 * s(0.17),
            0.2 * s(0.11),
            -0.2 * s(0.09),
            0.1 * s(0.15),
            -0.1 * s(0.12),
        ]
    };
    law.step(&y(0), &d, &preview).unwrap();
    WATCHED.with(|w| w.set(true));
    let before = ALLOCATIONS.load(Ordering::SeqCst);
    for k in 1..200 {
        std::hint::black_box(law.step(&y(k), &d, &preview).unwrap());
    }
    let after = ALLOCATIONS.load(Ordering::SeqCst);
    WATCHED.with(|w| w.set(false));
    assert_eq!(
        after - before,
        0,
        "{} allocations in 199 steps",
        after - before
    );
}
