//! bGPC in the coefficient form (`CoefficientGpc`): the command is a coefficient `c`, the
//! model's input `−c·y_c(t−1)`. Checked against a brute-force minimisation over the
//! model simulated sample by sample (no prediction matrices), against linear GPC with one
//! move block, and for its bounds and errors.

use faer::linalg::solvers::Solve;
use faer::mat;
use gpc_core::ControlError;
use gpc_core::control::{
    CoefficientGpc, CoefficientSettings, CoefficientStatus, GpcController, GpcGains, GpcSettings,
    Passivity, PassivityMode, Variant, WarmUp, Weight,
};
use gpc_core::{ArxCoefficients, ArxModel};

const ALPHA: [f64; 2] = [1.5, -0.7];
const BETA: [f64; 3] = [0.5, 1.0, 0.25];
const GAMMA: [f64; 3] = [0.2, 0.1, 0.05];
const HP: usize = 6;
const Q: f64 = 1.0;
const R: f64 = 0.1;

fn model() -> ArxModel {
    ArxModel::from_coefficients(ArxCoefficients {
        alpha: ALPHA.iter().map(|&a| mat![[a]]).collect(),
        beta: BETA.iter().map(|&b| mat![[b]]).collect(),
        gamma: GAMMA.iter().map(|&g| mat![[g]]).collect(),
        eta: vec![],
        coupling: vec![],
        offset: vec![0.0],
    })
    .unwrap()
}

fn gains(blocks: Vec<usize>) -> GpcGains {
    let s = GpcSettings::default()
        .variant(Variant::Preview)
        .horizons(HP, if blocks.is_empty() { HP } else { blocks.len() }, HP)
        .q1(Weight::Scalar(Q))
        .r1_scalar(R)
        .warm_up(WarmUp::ZeroCommand)
        .move_blocks(blocks);
    GpcGains::new(&model(), &s).unwrap()
}

fn bounds(c_off: f64, f_controllable: f64) -> Passivity {
    Passivity {
        c_off,
        f_controllable,
        v_epsilon: 1e-3,
        mode: PassivityMode::FirstMove,
    }
}

fn law(blocks: Vec<usize>, b: Passivity) -> CoefficientGpc {
    CoefficientGpc::new(
        gains(Vec::new()),
        CoefficientSettings {
            coupling: vec![0],
            move_blocks: blocks,
            bounds: b,
            ..CoefficientSettings::default()
        },
    )
    .unwrap()
}

/// The past the controller has seen at its first active step, oldest first: `u(t−2)` is
/// the warm-up's zero history, `u(t−1)` the applied input after the warm-up step.
struct Past {
    y: [f64; 2],
    u: [f64; 2],
    d: [f64; 2],
    preview: [f64; HP],
}

const PAST: Past = Past {
    y: [0.2, 1.0],
    u: [0.0, 0.4],
    d: [0.05, 0.1],
    preview: [0.12, 0.15, 0.1, 0.0, -0.1, -0.05],
};

/// Drives a controller through the warm-up to its first active step with [`PAST`]; `step`
/// records its `Some` applied input, then steps.
/// One controller step: the applied input to record first (if any), `y(t−1)`, `d(t−1)`,
/// the preview; returns the model input.
type Step<'a> = dyn FnMut(Option<f64>, &[f64], &[f64], &[f64]) -> f64 + 'a;

fn first_active(step: &mut Step<'_>) -> f64 {
    step(None, &[PAST.y[0]], &[PAST.d[0]], &[0.0; HP]);
    step(Some(PAST.u[1]), &[PAST.y[1]], &[PAST.d[1]], &PAST.preview)
}

/// The model simulated over the horizon from [`PAST`] with inputs `u(t … t+h_p−1)`:
/// `y(k) = Σ αᵢ y(k−i) + Σ βᵢ u(k−i) + Σ γᵢ d(k−i)`, and the GPC cost of it, from the
/// pasts `y_p`, `u_p`, `d_p` (oldest first) and the heights ahead `d_f`.
fn simulated_cost(u_f: &[f64], y_p: [f64; 2], u_p: [f64; 2], d_p: [f64; 2], d_f: &[f64]) -> f64 {
    let mut y: Vec<f64> = y_p.to_vec();
    let mut u: Vec<f64> = u_p.to_vec();
    let mut d: Vec<f64> = d_p.to_vec();
    u.extend_from_slice(u_f);
    d.extend_from_slice(d_f);
    for k in 2..2 + HP {
        let mut v = 0.0;
        for (i, a) in ALPHA.iter().enumerate() {
            v += a * y[k - 1 - i];
        }
        for (i, b) in BETA.iter().enumerate() {
            v += b * u[k - i];
        }
        for (i, g) in GAMMA.iter().enumerate() {
            v += g * d[k - i];
        }
        y.push(v);
    }
    Q * y[2..].iter().map(|v| v * v).sum::<f64>() + R * u_f.iter().map(|v| v * v).sum::<f64>()
}

/// The inputs of the coefficients `c` (one per move of `blocks`, the last held) with the
/// coupling output frozen at `v` (`v[j]` multiplies sample `j`).
fn inputs(c: &[f64], blocks: &[usize], v: &[f64]) -> Vec<f64> {
    let mut out = Vec::with_capacity(HP);
    for j in 0..HP {
        let mut b = 0;
        let mut start = 0;
        for (k, &l) in blocks.iter().enumerate() {
            if j >= start {
                b = k;
            }
            start += l;
        }
        out.push(-c[b] * v[j]);
    }
    out
}

/// The minimiser of a quadratic `f` in `n` variables over `x ≥ lower`: the quadratic from
/// finite differences (exact for a quadratic up to rounding), then every set of variables
/// held at the bound tried (a second method, not the law's matrices or QP solver).
fn box_minimiser(n: usize, lower: f64, f: &dyn Fn(&[f64]) -> f64) -> Vec<f64> {
    let h = 1.0;
    let x0 = vec![0.0; n];
    let f0 = f(&x0);
    let at = |i: usize, a: f64, j: usize, b: f64| {
        let mut x = x0.clone();
        x[i] += a;
        x[j] += b;
        f(&x)
    };
    let mut hess = faer::Mat::<f64>::zeros(n, n);
    let mut grad = vec![0.0; n];
    for i in 0..n {
        grad[i] = (at(i, h, i, 0.0) - at(i, -h, i, 0.0)) / (2.0 * h);
        for j in 0..n {
            hess[(i, j)] = (at(i, h, j, h) - at(i, h, j, 0.0) - at(i, 0.0, j, h) + f0) / (h * h);
        }
    }
    let quad = |x: &[f64]| {
        let mut v = f0;
        for i in 0..n {
            v += grad[i] * x[i];
            for j in 0..n {
                v += 0.5 * x[i] * hess[(i, j)] * x[j];
            }
        }
        v
    };
    let mut best: Option<(f64, Vec<f64>)> = None;
    for held in 0..1usize << n {
        let free: Vec<usize> = (0..n).filter(|k| held & (1 << k) == 0).collect();
        let mut x = vec![lower; n];
        if !free.is_empty() {
            let k = free.len();
            let a = faer::Mat::from_fn(k, k, |r, c| hess[(free[r], free[c])]);
            let b = faer::Mat::from_fn(k, 1, |r, _| {
                -grad[free[r]]
                    - (0..n)
                        .filter(|j| held & (1 << j) != 0)
                        .map(|j| hess[(free[r], j)] * lower)
                        .sum::<f64>()
            });
            let sol = a.partial_piv_lu().solve(&b);
            for (r, &v) in free.iter().enumerate() {
                x[v] = sol[(r, 0)];
            }
        }
        if x.iter().all(|&v| v >= lower - 1e-12) {
            let j = quad(&x);
            if best.as_ref().is_none_or(|b| j < b.0) {
                best = Some((j, x));
            }
        }
    }
    best.expect("the all-held point is feasible").1
}

fn run_law(c: &mut CoefficientGpc) -> f64 {
    let u = first_active(&mut |a, y, d, p| {
        if let Some(a) = a {
            c.set_applied(&[a]).unwrap();
        }
        c.step(y, d, p).unwrap()[0]
    });
    // The model input it returns is −c·y(t−1).
    let coefficient = c.coefficient()[0];
    assert!((u + coefficient * PAST.y[1]).abs() <= 1e-12 * u.abs().max(1e-300));
    coefficient
}

#[test]
fn one_move_is_linear_gpc_with_one_block_divided_by_the_velocity() {
    // One coefficient over the whole horizon with y_c frozen at y(t−1) is a force held
    // over the horizon, F = −c·y(t−1): linear GPC with one move block of h_p samples.
    let mut c = law(vec![1], bounds(1e-9, 1e9));
    let coefficient = run_law(&mut c);
    let mut g = GpcController::new(gains(vec![HP]));
    let f = first_active(&mut |a, y, d, p| {
        if let Some(a) = a {
            g.set_applied(&[a]).unwrap();
        }
        g.step(y, d, p).unwrap()[0]
    });
    let expected = -f / PAST.y[1];
    assert!(
        (coefficient - expected).abs() <= 1e-9 * expected.abs(),
        "c = {coefficient}, linear GPC gives {expected}"
    );
    assert!(matches!(
        c.status(),
        CoefficientStatus::Solved { active: 0 }
    ));
}

#[test]
fn blocked_coefficients_minimise_the_simulated_cost() {
    let blocks = vec![1, 2, 3];
    let mut c = law(blocks.clone(), bounds(1e-9, 1e9));
    run_law(&mut c);
    // At the first active step the coupling output is y(t−1) held over the horizon.
    let v = [PAST.y[1]; HP];
    let cost = |x: &[f64]| {
        simulated_cost(
            &inputs(x, &blocks, &v),
            PAST.y,
            PAST.u,
            PAST.d,
            &PAST.preview,
        )
    };
    let best = box_minimiser(3, 1e-9, &cost);
    assert!(
        best[0] > 0.05 && best.iter().any(|&b| b <= 1e-9),
        "{best:?}"
    );
    assert!(
        (c.coefficient()[0] - best[0]).abs() <= 1e-6 * best[0].abs().max(1.0),
        "c(t) = {}, brute force {:?}",
        c.coefficient()[0],
        best
    );
}

#[test]
fn the_second_step_freezes_the_coupling_at_the_shifted_plan() {
    let blocks = vec![1, 2, 3];
    let mut c = law(blocks.clone(), bounds(1e-9, 1e9));
    run_law(&mut c);
    let plan: Vec<f64> = c.predicted_coupling().to_vec();
    let c0 = c.coefficient()[0];
    let u0 = -c0 * PAST.y[1];
    c.set_applied(&[u0]).unwrap();
    let y_now = -0.7;
    let d_now = 0.12;
    let preview = [0.15, 0.1, 0.0, -0.1, -0.05, 0.02];
    c.step(&[y_now], &[d_now], &preview).unwrap();
    // Step two's frozen coupling: y(t−1) measured, then the first plan's y(t), y(t+1) …
    let mut v = vec![y_now];
    v.extend_from_slice(&plan[1..HP]);
    let cost = |x: &[f64]| {
        simulated_cost(
            &inputs(x, &blocks, &v),
            [PAST.y[1], y_now],
            [PAST.u[1], u0],
            [PAST.d[1], d_now],
            &preview,
        )
    };
    let best = box_minimiser(3, 1e-9, &cost);
    assert!(
        best[0] > 0.05,
        "the example needs c(t) off its bound: {best:?}"
    );
    assert!(
        (c.coefficient()[0] - best[0]).abs() <= 1e-6 * best[0].abs().max(1.0),
        "c(t) = {}, brute force {:?} (first plan's coupling {:?})",
        c.coefficient()[0],
        best,
        plan
    );
}

#[test]
fn the_coefficient_stays_in_the_damper_range() {
    // Unbounded optimum of the one-move problem, then bounds on either side of it.
    let mut free = law(vec![1], bounds(1e-9, 1e9));
    let c_free = run_law(&mut free);
    assert!(
        c_free > 0.0,
        "the example needs a positive optimum, got {c_free}"
    );
    // c_off above the optimum: the law sits on it.
    let mut low = law(vec![1], bounds(2.0 * c_free, 1e9));
    assert!((run_law(&mut low) - 2.0 * c_free).abs() <= 1e-12 * c_free);
    assert!(matches!(
        low.status(),
        CoefficientStatus::Solved { active: 1 }
    ));
    // Little controllable force: c ≤ c_off + f/|y_c|.
    let c_off = 0.1 * c_free;
    let f = 0.2 * c_free * PAST.y[1].abs();
    let mut high = law(vec![1], bounds(c_off, f));
    let got = run_law(&mut high);
    let cap = c_off + f / PAST.y[1].abs();
    assert!(
        cap < c_free && (got - cap).abs() <= 1e-9 * cap,
        "c = {got}, cap {cap}"
    );
}

#[test]
fn bad_settings_and_signals_are_refused() {
    let settings = |coupling: Vec<usize>, blocks: Vec<usize>, b: Passivity| CoefficientSettings {
        coupling,
        move_blocks: blocks,
        bounds: b,
        ..CoefficientSettings::default()
    };
    let field = |r: Result<CoefficientGpc, ControlError>| match r {
        Err(ControlError::InvalidSettings { field, .. }) => field,
        other => panic!("expected InvalidSettings, got {other:?}"),
    };
    let ok = bounds(1.0, 1.0);
    assert_eq!(
        field(CoefficientGpc::new(
            gains(vec![2, 4]),
            settings(vec![0], vec![], ok.clone())
        )),
        "gains"
    );
    assert_eq!(
        field(CoefficientGpc::new(
            gains(vec![]),
            settings(vec![], vec![], ok.clone())
        )),
        "coupling"
    );
    assert_eq!(
        field(CoefficientGpc::new(
            gains(vec![]),
            settings(vec![1], vec![], ok.clone())
        )),
        "coupling"
    );
    assert_eq!(
        field(CoefficientGpc::new(
            gains(vec![]),
            settings(vec![0], vec![2, 1], ok.clone())
        )),
        "move_blocks"
    );
    assert_eq!(
        field(CoefficientGpc::new(
            gains(vec![]),
            settings(vec![0], vec![1, 9], ok.clone())
        )),
        "move_blocks"
    );
    assert_eq!(
        field(CoefficientGpc::new(
            gains(vec![]),
            settings(vec![0], vec![], bounds(0.0, 1.0))
        )),
        "bounds"
    );
    assert_eq!(
        field(CoefficientGpc::new(
            gains(vec![]),
            settings(vec![0], vec![], bounds(1.0, f64::NAN))
        )),
        "bounds"
    );
    let mut c = law(vec![], ok);
    assert!(matches!(
        c.step(&[1.0, 2.0], &[0.0], &[0.0; HP]),
        Err(ControlError::DimensionMismatch {
            signal: "y_prev",
            ..
        })
    ));
    assert!(matches!(
        c.step(&[f64::NAN], &[0.0], &[0.0; HP]),
        Err(ControlError::NonFinite {
            signal: "y_prev",
            ..
        })
    ));
    assert!(matches!(
        c.step(&[1.0], &[0.0], &[0.0; 2]),
        Err(ControlError::DimensionMismatch {
            signal: "d_preview",
            ..
        })
    ));
}

/// The explicit variant with the last road height held over the horizon (and the zero
/// convention): one move is linear GPC of the same variant with one block, divided by the
/// velocity, so the held disturbance's free response enters the coefficient law alike.
#[test]
fn one_move_explicit_is_linear_explicit_gpc_with_one_block() {
    use gpc_core::control::FutureDisturbance;
    for future in [FutureDisturbance::Hold, FutureDisturbance::Zero] {
        let settings = |blocks: Vec<usize>| {
            let mut s = GpcSettings::default()
                .variant(Variant::Explicit)
                .horizons(HP, if blocks.is_empty() { HP } else { blocks.len() }, 0)
                .q1(Weight::Scalar(Q))
                .r1_scalar(R)
                .warm_up(WarmUp::ZeroCommand)
                .move_blocks(blocks);
            s.future_disturbance = future;
            s
        };
        let mut c = CoefficientGpc::new(
            GpcGains::new(&model(), &settings(Vec::new())).unwrap(),
            CoefficientSettings {
                coupling: vec![0],
                move_blocks: vec![1],
                bounds: bounds(1e-9, 1e9),
                ..CoefficientSettings::default()
            },
        )
        .unwrap();
        let mut g = GpcController::new(GpcGains::new(&model(), &settings(vec![HP])).unwrap());
        let mut step = |a: Option<f64>, y: &[f64], d: &[f64]| -> (f64, f64) {
            if let Some(a) = a {
                c.set_applied(&[a]).unwrap();
                g.set_applied(&[a]).unwrap();
            }
            c.step(y, d, &[]).unwrap();
            (c.coefficient()[0], g.step(y, d, &[]).unwrap()[0])
        };
        step(None, &[PAST.y[0]], &[PAST.d[0]]);
        let (coefficient, f) = step(Some(PAST.u[1]), &[PAST.y[1]], &[PAST.d[1]]);
        let expected = -f / PAST.y[1];
        assert!(
            (coefficient - expected).abs() <= 1e-9 * expected.abs(),
            "{future:?}: c = {coefficient}, linear explicit GPC gives {expected}"
        );
    }
}
