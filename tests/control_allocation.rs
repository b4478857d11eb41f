//! `step` of the runtime controllers allocates nothing: `allocation_counter` (a counting
//! global allocator) watches a run of steps after the first one.
//!
//! Only the stepping thread's allocations are counted: the test harness's own thread
//! allocates now and then (seen under load: 4 allocations, none of them the controllers'),
//! which made a process-wide count fail spuriously.

use gpc_core::ArxModel;
use gpc_core::control::{
    BilinearGpc, BilinearSettings, GpcController, GpcGains, GpcSettings, Variant, WarmUp,
};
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
    // The counter counts (else the assertion below could not fail).
    let one = allocation_counter::measure(|| drop(std::hint::black_box(vec![1_u8])));
    assert_eq!(one.count_total, 1);
    let counted = allocation_counter::measure(|| {
        for k in 0..200 {
            let s = (k as f64 * 0.1).sin();
            let yk = [y[0] * s, y[1] * s, y[2] * s];
            std::hint::black_box(gpc.step(&yk, &d, &preview).unwrap());
            std::hint::black_box(bgpc.step(&yk).unwrap());
        }
    });
    assert_eq!(
        counted.count_total, 0,
        "{} allocations in 200 steps",
        counted.count_total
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
    let counted = allocation_counter::measure(|| {
        for k in 1..200 {
            std::hint::black_box(law.step(&y(k), &d, &preview).unwrap());
        }
    });
    assert_eq!(
        counted.count_total, 0,
        "{} allocations in 199 steps",
        counted.count_total
    );
}
