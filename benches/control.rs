//! Control benchmarks at the report's size (m = 3, r_c = 4, r_d = 4, p = h_p = h_c = h_d = 8):
//! gain construction, the unconstrained `step`, the bGPC step (Gauss–Newton, at most 5
//! iterations) and the constrained step when no constraint binds and when the QP must be
//! solved. The model is a seeded random stable ARX model of the report's dimensions with
//! force-like command scaling (β ~ 1e-4 per N), so R = 1e-7 is in its intended range.

use criterion::{Criterion, criterion_group, criterion_main};
use gpc_core::ArxModel;
use gpc_core::control::{
    BilinearGpc, BilinearSettings, BilinearStatus, CoefficientStatus, ConstrainedGpc,
    ConstrainedStatus, ConstraintSettings, GpcController, GpcGains, GpcSettings, OutputConstraint,
    Variant, WarmUp,
};
use ridectl_workspace::{gaussian, rng};
use std::hint::black_box;

fn report_model(bilinear: bool) -> ArxModel {
    ridectl_workspace::report_size_model(bilinear)
}

/// A seeded sequence of measured outputs and disturbances to drive the controllers.
struct Signals {
    y: Vec<[f64; 3]>,
    d: Vec<[f64; 4]>,
}

fn signals() -> Signals {
    let mut r = rng(2);
    let g = gaussian(&mut r, 1024, 7);
    Signals {
        y: (0..1024)
            .map(|k| [g[(k, 0)], g[(k, 1)] * 0.5, g[(k, 2)] * 0.2])
            .collect(),
        d: (0..1024)
            .map(|k| {
                [
                    g[(k, 3)] * 0.01,
                    g[(k, 4)] * 0.01,
                    g[(k, 5)] * 0.01,
                    g[(k, 6)] * 0.01,
                ]
            })
            .collect(),
    }
}

/// Linear GPC: the gains at the report's size and one step.
fn bench_linear(c: &mut Criterion) {
    let model = report_model(false);
    let settings = GpcSettings::default();
    c.bench_function("control/gains_report_size", |b| {
        b.iter(|| black_box(GpcGains::new(black_box(&model), black_box(&settings)).unwrap()));
    });
    let gains = GpcGains::new(&model, &settings).unwrap();
    let sig = signals();
    let preview = vec![0.003; 32];
    let mut ctrl = GpcController::new(gains.clone());
    let mut k = 0;
    c.bench_function("control/step_unconstrained", |b| {
        b.iter(|| {
            k = (k + 1) % 1024;
            black_box(ctrl.step(&sig.y[k], &sig.d[k], &preview).unwrap()[0])
        });
    });
}

/// Constrained GPC: inactive and active force limits.
fn bench_constrained(c: &mut Criterion) {
    let model = report_model(false);
    let gains = GpcGains::new(&model, &GpcSettings::default()).unwrap();
    let sig = signals();
    let preview = vec![0.003; 32];
    let mut k = 0;
    // Constrained, no constraint binds: limits far above the commands.
    let mut loose =
        ConstrainedGpc::new(gains.clone(), ConstraintSettings::symmetric(4, 1e12)).unwrap();
    c.bench_function("control/step_constrained_inactive", |b| {
        b.iter(|| {
            k = (k + 1) % 1024;
            let u = loose.step(&sig.y[k], &sig.d[k], &preview, &[]).unwrap()[0];
            debug_assert_eq!(loose.status(), ConstrainedStatus::Unconstrained);
            black_box(u)
        });
    });
    // Constrained, the QP must be solved: a limit well inside the unconstrained commands.
    let mut probe = GpcController::new(gains.clone());
    let typical = (0..200)
        .map(|k| {
            probe
                .step(&sig.y[k], &sig.d[k], &preview)
                .unwrap()
                .iter()
                .fold(0.0f64, |a, v| a.max(v.abs()))
        })
        .skip(20)
        .fold(0.0f64, f64::max);
    let mut tight =
        ConstrainedGpc::new(gains, ConstraintSettings::symmetric(4, 0.2 * typical)).unwrap();
    let mut solved = 0usize;
    c.bench_function("control/step_constrained_qp", |b| {
        b.iter(|| {
            k = (k + 1) % 1024;
            let u = tight.step(&sig.y[k], &sig.d[k], &preview, &[]).unwrap()[0];
            if matches!(tight.status(), ConstrainedStatus::Solved { .. }) {
                solved += 1;
            }
            black_box(u)
        });
    });
    eprintln!(
        "constrained QP bench: {solved} steps solved the QP (limit {:.3e})",
        0.2 * typical
    );
}

/// Constrained GPC with output bounds: loose (the unconstrained path) and tight (the QP
/// with its slacks).
fn bench_output_bounds(c: &mut Criterion) {
    let model = report_model(false);
    let sig = signals();
    let preview = vec![0.003; 32];
    let mut k = 0;
    // Output bounds (as the ride preset bounds the travels): every output of the report
    // size model bounded over the horizon, softened; loose bounds take the unconstrained
    // path, tight ones need the QP with its slacks.
    let bounded = |max_abs: f64, penalty: f64, limit: f64| {
        let s = GpcSettings::default().output_constraints(
            (0..3)
                .map(|output| OutputConstraint { output, max_abs })
                .collect(),
        );
        let mut cs = ConstraintSettings::symmetric(4, limit);
        // A negative "penalty" here asks for the default penalty with that stride.
        if penalty > 0.0 {
            cs.soft.penalty = penalty;
        } else {
            cs.soft.stride = (-penalty) as usize;
        }
        ConstrainedGpc::new(GpcGains::new(&model, &s).unwrap(), cs).unwrap()
    };
    let mut out_loose = bounded(1e9, 1e4, 1.5e5);
    c.bench_function("control/step_output_bounds_inactive", |b| {
        b.iter(|| {
            k = (k + 1) % 1024;
            let u = out_loose.step(&sig.y[k], &sig.d[k], &preview, &[]).unwrap()[0];
            debug_assert_eq!(out_loose.status(), ConstrainedStatus::Unconstrained);
            black_box(u)
        });
    });
    // |y| ≤ 1 (about the outputs' RMS), broken by the unconstrained law in most steps.
    // Within the report's 1.5e5 N this random model cannot meet it (the slack is used:
    // Clarabel every time); with a limit that lets it be met, as a travel bound is meant
    // to be, the previous step's active set settles the QP. |y| ≤ 0.2 cannot be met at all.
    for (name, max_abs, penalty, limit) in [
        ("control/step_output_bounds_active", 1.0, 1e4, 1e7),
        (
            "control/step_output_bounds_active_force_limited",
            1.0,
            1e4,
            1.5e5,
        ),
        (
            "control/step_output_bounds_active_force_limited_stride_2",
            1.0,
            -2.0,
            1.5e5,
        ),
        ("control/step_output_bounds_infeasible", 0.2, 1e4, 1.5e5),
    ] {
        let mut ctl = bounded(max_abs, penalty, limit);
        let (mut solved_out, mut slack_steps, mut iters, mut warm, mut dual_iters) =
            (0usize, 0usize, 0u64, 0usize, 0u64);
        c.bench_function(name, |b| {
            b.iter(|| {
                k = (k + 1) % 1024;
                let u = ctl.step(&sig.y[k], &sig.d[k], &preview, &[]).unwrap()[0];
                match ctl.status() {
                    ConstrainedStatus::Solved { iterations } => {
                        solved_out += 1;
                        iters += u64::from(iterations);
                        if ctl.output_slack().iter().any(|&e| e > 1e-9) {
                            slack_steps += 1;
                        }
                    }
                    ConstrainedStatus::ActiveSet { iterations, .. } => {
                        warm += 1;
                        dual_iters += u64::from(iterations);
                    }
                    _ => {}
                }
                black_box(u)
            });
        });
        // Per-step latency over one pass of the signals (criterion reports batch means, and
        // the target is the median step): a fresh controller, each step timed.
        let mut fresh = bounded(max_abs, penalty, limit);
        let mut times: Vec<f64> = (0..1024)
            .map(|j| {
                let t0 = std::time::Instant::now();
                black_box(fresh.step(&sig.y[j], &sig.d[j], &preview, &[]).unwrap()[0]);
                let dt = t0.elapsed().as_secs_f64() * 1e6;
                let bound_active = !matches!(
                    fresh.status(),
                    ConstrainedStatus::Unconstrained | ConstrainedStatus::WarmUp
                );
                if bound_active { dt } else { f64::NAN }
            })
            .filter(|t| !t.is_nan())
            .collect();
        times.sort_by(f64::total_cmp);
        if !times.is_empty() {
            eprintln!(
                "{name}: {} steps with an active bound, latency median {:.1} us, p90 {:.1} us",
                times.len(),
                times[times.len() / 2],
                times[times.len() * 9 / 10]
            );
        }
        if solved_out + warm > 0 {
            eprintln!(
                "{name}: {warm} steps by the dual active-set method ({:.1} add/drop steps each), {solved_out} by Clarabel ({slack_steps} with slack, {:.1} iterations each)",
                dual_iters as f64 / warm.max(1) as f64,
                iters as f64 / solved_out.max(1) as f64
            );
        }
    }
}

/// bGPC in coil currents: one Gauss–Newton step in closed loop.
fn bench_bilinear(c: &mut Criterion) {
    let bmodel = report_model(true);
    let bsettings = BilinearSettings {
        gpc: GpcSettings::default()
            .variant(Variant::Implicit)
            .warm_up(WarmUp::ZeroHistory),
        ..Default::default()
    };
    let mut bgpc = BilinearGpc::new(&bmodel, bsettings).unwrap();
    let mut iters = [0usize; 7];
    // Closed loop with the model itself as the plant plus a smooth 1–3 Hz output
    // disturbance (body motion from the road): consecutive problems are close, as they are
    // on a vehicle, so the warm start (previous solution shifted) is representative.
    let plant = ArxPlant::new(&bmodel);
    let mut plant = plant;
    let mut y_prev = [0.0; 3];
    let mut t = 0usize;
    c.bench_function("control/step_bilinear_gauss_newton", |b| {
        b.iter(|| {
            let u: Vec<f64> = bgpc.step(&y_prev).unwrap().to_vec();
            match bgpc.status() {
                BilinearStatus::Converged { iterations } => iters[iterations.min(5)] += 1,
                BilinearStatus::FellBack => iters[6] += 1,
                _ => {}
            }
            t += 1;
            let time = t as f64 * 0.01;
            let s = |f: f64, ph: f64| (2.0 * std::f64::consts::PI * f * time + ph).sin();
            let dist = [
                s(1.1, 0.0) + 0.3 * s(2.9, 1.0),
                0.5 * s(1.4, 2.0),
                0.2 * s(2.2, 0.5),
            ];
            y_prev = plant.step(&u, &dist);
            black_box(u[0])
        });
    });
    eprintln!("bGPC iterations histogram [0..5, fell back]: {iters:?}");
}

/// bGPC in damping coefficients, at the report's size and the shipped one.
fn bench_coefficient(c: &mut Criterion) {
    let sig = signals();
    // bGPC in damping coefficients: at the report's size (3 body outputs and the 4 stroke
    // velocities, h_p = h_d = 8, one move per sample) and at the size ridectl ships
    // (the ride model's 11 outputs, h_p = h_d = 100, 10 blocked moves).
    for (name, m, hp, blocks) in [
        (
            "control/step_bgpc_coefficient_report_size",
            7,
            8,
            vec![1; 8],
        ),
        (
            "control/step_bgpc_coefficient_shipped_size",
            11,
            100,
            vec![1, 1, 2, 2, 4, 6, 10, 14, 25, 35],
        ),
    ] {
        let mut law = ridectl_workspace::coefficient_law(m, hp, blocks, 3);
        let n_prev = hp * 4;
        let preview = vec![0.003; n_prev];
        let mut t = 0usize;
        let mut solved = 0usize;
        c.bench_function(name, |b| {
            b.iter(|| {
                t += 1;
                let time = t as f64 * 0.01;
                // Body motion and stroke velocities of 1–3 Hz that change sign, as on a road.
                let y: Vec<f64> = (0..m)
                    .map(|o| {
                        0.3 * (2.0 * std::f64::consts::PI * (1.1 + 0.2 * o as f64) * time
                            + o as f64)
                            .sin()
                    })
                    .collect();
                let u = law.step(&y, &sig.d[t % 1024], &preview).unwrap()[0];
                if matches!(law.status(), CoefficientStatus::Solved { .. }) {
                    solved += 1;
                }
                black_box(u)
            });
        });
        eprintln!("{name}: {solved} steps solved their QP");
    }
}

/// A bilinear ARX model run as a plant: `y(t)` from its own past plus an additive
/// disturbance.
struct ArxPlant {
    model: ArxModel,
    y: Vec<[f64; 3]>,
    u: Vec<[f64; 4]>,
}

impl ArxPlant {
    fn new(model: &ArxModel) -> Self {
        let p = model.order();
        Self {
            model: model.clone(),
            y: vec![[0.0; 3]; p],
            u: vec![[0.0; 4]; p + 1],
        }
    }

    fn step(&mut self, u: &[f64], dist: &[f64; 3]) -> [f64; 3] {
        let p = self.model.order();
        self.u.remove(0);
        self.u.push([u[0], u[1], u[2], u[3]]);
        let mut y = *dist;
        for (a, ya) in y.iter_mut().enumerate() {
            for i in 1..=p {
                let (yi, ui) = (self.y[p - i], self.u[p - i]);
                for b in 0..3 {
                    *ya += self.model.alpha(i)[(a, b)] * yi[b];
                }
                let eta = self.model.eta(i).unwrap();
                for j in 0..4 {
                    for (q, &o) in self.model.coupling().iter().enumerate() {
                        *ya += eta[(a, j * 3 + q)] * ui[j] * yi[o];
                    }
                }
            }
            for i in 0..=p {
                for j in 0..4 {
                    *ya += self.model.beta(i)[(a, j)] * self.u[p - i][j];
                }
            }
        }
        self.y.remove(0);
        self.y.push(y);
        y
    }
}

criterion_group!(
    benches,
    bench_linear,
    bench_constrained,
    bench_output_bounds,
    bench_bilinear,
    bench_coefficient
);
criterion_main!(benches);
