//! Force-evaluation benchmarks of mr-damper.
//!
//! - one force evaluation of each memoryless model (target ≤ 20 ns);
//! - one RK4 substep of the Spencer Bouc–Wen state (four derivative evaluations) and the
//!   substepping of one 10 ms control period at the step its stiffness needs: 1e-4 s, the
//!   largest RK4 step found accurate (1e-3) at Spencer's 2.5 Hz / 1.5 cm / 2.25 V test
//!   (`tests/spencer.rs::bouc_wen_step_size`), and the documented safe step
//!   `rk4_step_limit_s(0.25 m/s)` ≈ 4.2e-5 s.

use criterion::{Criterion, criterion_group, criterion_main};
use mr_damper::{BoucWenState, DamperModel, Hysteresis, presets, rk4_step};
use std::hint::black_box;

fn force(c: &mut Criterion) {
    let pm = presets::hmmwv_bidirectional();
    let s = pm.initial_state();
    c.bench_function("pm_force", |b| {
        b.iter(|| {
            pm.force(
                black_box(&s),
                black_box(0.01),
                black_box(0.3),
                black_box(0.7),
            )
        })
    });
    let dahl = pm
        .with_hysteresis(Hysteresis::Dahl {
            pre_yield_stroke_m: 1e-3,
        })
        .unwrap();
    c.bench_function("pm_dahl_force", |b| {
        b.iter(|| {
            dahl.force(
                black_box(&s),
                black_box(0.01),
                black_box(0.3),
                black_box(0.7),
            )
        })
    });
    let th = presets::rd_8040_1_tanh();
    c.bench_function("tanh_force", |b| {
        b.iter(|| {
            th.force(
                black_box(&()),
                black_box(0.01),
                black_box(0.3),
                black_box(0.7),
            )
        })
    });
    let sp = presets::spencer_1997();
    let st = BoucWenState {
        z_m: 3e-3,
        y_m: 0.001,
    };
    c.bench_function("spencer_force", |b| {
        b.iter(|| {
            sp.force(
                black_box(&st),
                black_box(0.01),
                black_box(0.3),
                black_box(1.5),
            )
        })
    });
}

fn bouc_wen_substepping(c: &mut Criterion) {
    let sp = presets::spencer_1997();
    let h = 1e-4;
    c.bench_function("spencer_rk4_substep", |b| {
        b.iter(|| {
            rk4_step(
                &sp,
                black_box(&BoucWenState {
                    z_m: 3e-3,
                    y_m: 0.001,
                }),
                h,
                [(0.0, 0.2), (h * 0.1, 0.2), (h * 0.2, 0.2)],
                1.5,
            )
        })
    });
    let h_safe = sp.rk4_step_limit_s(0.25);
    for (name, step) in [
        ("spencer_10ms_period_h1e-4", h),
        ("spencer_10ms_period_hsafe", h_safe),
    ] {
        let n = (0.01 / step).ceil() as usize;
        let dt = 0.01 / n as f64;
        c.bench_function(name, |b| {
            b.iter(|| {
                let mut s = BoucWenState::default();
                let w = 2.0 * core::f64::consts::PI * 2.5;
                for k in 0..n {
                    let t = k as f64 * dt;
                    let m = |t: f64| (0.015 * (w * t).sin(), 0.015 * w * (w * t).cos());
                    s = rk4_step(
                        &sp,
                        &s,
                        dt,
                        [m(t), m(t + 0.5 * dt), m(t + dt)],
                        black_box(1.5),
                    );
                }
                s
            })
        });
    }
}

criterion_group!(benches, force, bouc_wen_substepping);
criterion_main!(benches);
