//! Constrained GPC: the QP oracle of docs/design.md §15.4, loose bounds, fallbacks and 10 000
//! random property cases with zero limit violations.

use faer::linalg::solvers::Solve;
use faer::{Mat, mat};
use gpc_core::control::{
    ConstrainedGpc, ConstrainedStatus, ConstraintHandling, ConstraintSettings, GpcController,
    GpcGains, GpcSettings, OutputConstraint, Passivity, PassivityMode, QpSolver, Variant, WarmUp,
    Weight,
};
use gpc_core::{ArxCoefficients, ArxModel};
use proptest::prelude::*;
use ridectl_workspace::{gaussian, rng};

fn oracle_model() -> ArxModel {
    ArxModel::from_coefficients(ArxCoefficients {
        alpha: vec![mat![[1.5]], mat![[-0.7]]],
        beta: vec![mat![[0.5]], mat![[1.0]], mat![[0.25]]],
        gamma: vec![],
        eta: vec![],
        coupling: vec![],
        offset: vec![0.0],
    })
    .unwrap()
}

fn oracle_gains() -> GpcGains {
    let s = GpcSettings::default()
        .variant(Variant::Implicit)
        .horizons(3, 3, 0)
        .q1(Weight::Scalar(1.0))
        .r1_scalar(0.1)
        .warm_up(WarmUp::ZeroHistory);
    GpcGains::new(&oracle_model(), &s).unwrap()
}

/// The QP was solved, by either solver.
fn qp_solved(s: ConstrainedStatus) -> bool {
    matches!(
        s,
        ConstrainedStatus::Solved { .. } | ConstrainedStatus::ActiveSet { .. }
    )
}

fn at_history(c: &mut ConstrainedGpc) -> f64 {
    c.step(&[0.2], &[], &[], &[]).unwrap();
    c.set_applied(&[1.0]).unwrap();
    c.step(&[1.0], &[], &[], &[]).unwrap()[0]
}

#[test]
fn qp_oracle_of_gpc_md_6() {
    let mut c = ConstrainedGpc::new(oracle_gains(), ConstraintSettings::symmetric(1, 1.0)).unwrap();
    let u = at_history(&mut c);
    assert!(qp_solved(c.status()), "{:?}", c.status());
    let want = [-1.0, -0.687619, 1.0];
    for (g, w) in c.future_commands().iter().zip(want) {
        assert!((g - w).abs() < 1e-6, "u_f = {:?}", c.future_commands());
    }
    assert!((u + 1.0).abs() < 1e-8, "{u}");
    // J from the prediction: y_f = T u_f + f, f = [2.36, 3.09, 2.983].
    let g = oracle_gains();
    let uf = Mat::from_fn(3, 1, |i, _| c.future_commands()[i]);
    let yf = &g.prediction.t * &uf + mat![[2.36], [3.09], [2.983]];
    let j = yf.squared_norm_l2() + 0.1 * uf.squared_norm_l2();
    assert!((j - 4.759466).abs() < 1e-6, "J = {j}");
}

#[test]
fn loose_bounds_return_the_unconstrained_law_without_the_solver() {
    let mut c =
        ConstrainedGpc::new(oracle_gains(), ConstraintSettings::symmetric(1, 10.0)).unwrap();
    let u = at_history(&mut c);
    assert_eq!(c.status(), ConstrainedStatus::Unconstrained);
    assert!((u + 2.287401).abs() < 1e-6);
}

#[test]
fn clipping_mode_clips_the_first_move() {
    let mut s = ConstraintSettings::symmetric(1, 1.0);
    s.handling = ConstraintHandling::Clip;
    let mut c = ConstrainedGpc::new(oracle_gains(), s).unwrap();
    assert_eq!(at_history(&mut c), -1.0);
    assert_eq!(c.status(), ConstrainedStatus::Clipped);
}

#[test]
fn contradictory_passivity_falls_back_to_the_clipped_command() {
    let mut s = ConstraintSettings::symmetric(1, 1.0);
    // The field-off force at |v| = 1 is 5 > u_max = 1: no admissible first move.
    s.passivity = Some(Passivity {
        c_off: 5.0,
        f_controllable: 1.0,
        v_epsilon: 1e-3,
        mode: PassivityMode::FirstMove,
    });
    let mut c = ConstrainedGpc::new(oracle_gains(), s).unwrap();
    c.step(&[0.2], &[], &[], &[1.0]).unwrap();
    c.set_applied(&[1.0]).unwrap();
    let u = c.step(&[1.0], &[], &[], &[1.0]).unwrap()[0];
    assert!(
        matches!(c.status(), ConstrainedStatus::Fallback { .. }),
        "{:?}",
        c.status()
    );
    assert!((-1.0..=1.0).contains(&u), "{u}");
}

#[test]
fn invalid_settings_are_rejected() {
    let bad = ConstraintSettings {
        u_min: vec![1.0],
        u_max: vec![-1.0],
        ..ConstraintSettings::symmetric(1, 1.0)
    };
    assert!(ConstrainedGpc::new(oracle_gains(), bad).is_err());
    let wrong_len = ConstraintSettings::symmetric(2, 1.0);
    assert!(ConstrainedGpc::new(oracle_gains(), wrong_len).is_err());
    let mut c = ConstrainedGpc::new(oracle_gains(), ConstraintSettings::symmetric(1, 1.0)).unwrap();
    assert!(c.step(&[f64::NAN], &[], &[], &[]).is_err());
    assert!(c.step(&[1.0, 2.0], &[], &[], &[]).is_err());
}

/// A random stable MIMO ARX model (m = 2, rc = 2, rd = 1, p = 2).
fn random_model(seed: u64) -> ArxModel {
    let mut r = rng(seed);
    let mut alpha = vec![
        gaussian(&mut r, 2, 2) * faer::Scale(0.3),
        gaussian(&mut r, 2, 2) * faer::Scale(0.2),
    ];
    alpha[1] *= faer::Scale(0.5);
    ArxModel::from_coefficients(ArxCoefficients {
        alpha,
        beta: (0..3).map(|_| gaussian(&mut r, 2, 2)).collect(),
        gamma: (0..3).map(|_| gaussian(&mut r, 2, 1)).collect(),
        eta: vec![],
        coupling: vec![],
        offset: vec![0.0, 0.0],
    })
    .unwrap()
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(10_000))]

    #[test]
    fn applied_commands_never_violate_limits(
        seed in 0u64..200, ys in prop::collection::vec(-3.0f64..3.0, 8), ds in prop::collection::vec(-2.0f64..2.0, 4),
        limit in 0.05f64..2.0, rate in prop::option::of(0.05f64..1.0), passive in any::<bool>(), v in -1.0f64..1.0,
    ) {
        let model = random_model(seed);
        let gains = GpcGains::new(&model, &GpcSettings::default().horizons(4, 3, 3).q1(Weight::Scalar(1.0)).r1_scalar(0.05).warm_up(WarmUp::ZeroHistory)).unwrap();
        let mut s = ConstraintSettings::symmetric(2, limit);
        s.rate_max = rate.map(|r| vec![r, r]);
        if passive {
            s.passivity = Some(Passivity { c_off: 0.1, f_controllable: limit, v_epsilon: 1e-3, mode: PassivityMode::FirstMove });
        }
        let mut c = ConstrainedGpc::new(gains.clone(), s.clone()).unwrap();
        let mut last = [0.0, 0.0];
        for k in 0..4 {
            let vel = [v, -v];
            let u = c.step(&ys[2 * k..2 * k + 2], &ds[k..k + 1], &[ds[k], 0.5 * ds[k], 0.0], &vel).unwrap().to_vec();
            for i in 0..2 {
                prop_assert!(u[i].abs() <= limit, "u = {:?}, limit {}", u, limit);
                if let Some(r) = rate {
                    let contradictory = passive && matches!(c.status(), ConstrainedStatus::Fallback { .. });
                    if !contradictory {
                        prop_assert!((u[i] - last[i]).abs() <= r * (1.0 + 1e-12) + 1e-15, "rate: {:?} after {:?} ({:?})", u, last, c.status());
                    }
                }
                if passive && !matches!(c.status(), ConstrainedStatus::Fallback { .. }) {
                    let (lo, hi) = s.passivity.as_ref().unwrap().interval(vel[i]);
                    prop_assert!(u[i] >= lo && u[i] <= hi, "passivity: u = {}, [{}, {}]", u[i], lo, hi);
                }
            }
            last = [u[0], u[1]];
        }
    }
}

#[test]
fn loose_bounds_equal_the_unconstrained_controller_over_a_run() {
    let model = random_model(7);
    let gains = GpcGains::new(
        &model,
        &GpcSettings::default()
            .horizons(4, 3, 3)
            .q1(Weight::Scalar(1.0))
            .r1_scalar(0.05),
    )
    .unwrap();
    let mut c = ConstrainedGpc::new(gains.clone(), ConstraintSettings::symmetric(2, 1e6)).unwrap();
    let mut free = GpcController::new(gains);
    let mut r = rng(8);
    let y = gaussian(&mut r, 100, 2);
    let d = gaussian(&mut r, 103, 1);
    for k in 0..100 {
        let pv = [d[(k + 1, 0)], d[(k + 2, 0)], d[(k + 3, 0)]];
        let a = c
            .step(&[y[(k, 0)], y[(k, 1)]], &[d[(k, 0)]], &pv, &[])
            .unwrap()
            .to_vec();
        let b = free
            .step(&[y[(k, 0)], y[(k, 1)]], &[d[(k, 0)]], &pv)
            .unwrap()
            .to_vec();
        for i in 0..2 {
            assert!(
                (a[i] - b[i]).abs() <= 1e-6 * (1.0 + b[i].abs()),
                "step {k}: {a:?} vs {b:?}"
            );
        }
    }
}

#[test]
fn sequential_passivity_solves_and_keeps_the_applied_move_passive() {
    // Output 1 of the model stands for the stroke velocity of actuator 0 and output 0 for
    // actuator 1, so the sequential mode predicts both.
    let model = random_model(31);
    let gains = GpcGains::new(
        &model,
        &GpcSettings::default()
            .horizons(4, 3, 3)
            .q1(Weight::Diagonal(vec![1.0, 0.0]))
            .r1_scalar(0.05)
            .warm_up(WarmUp::ZeroHistory),
    )
    .unwrap();
    let passivity = |mode| Passivity {
        c_off: 0.2,
        f_controllable: 0.5,
        v_epsilon: 1e-3,
        mode,
    };
    let mut s = ConstraintSettings::symmetric(2, 5.0);
    s.passivity = Some(passivity(PassivityMode::Sequential {
        velocity_outputs: vec![1, 0],
        passes: 3,
    }));
    let mut seq = ConstrainedGpc::new(gains.clone(), s.clone()).unwrap();
    let mut first = ConstrainedGpc::new(
        gains,
        ConstraintSettings {
            passivity: Some(passivity(PassivityMode::FirstMove)),
            ..s.clone()
        },
    )
    .unwrap();
    let mut r = rng(32);
    let y = gaussian(&mut r, 60, 2);
    let d = gaussian(&mut r, 63, 1);
    let mut differ = 0;
    let mut solved = 0;
    for k in 0..60 {
        let v = [0.3 * y[(k, 1)], 0.3 * y[(k, 0)]];
        let pv = [d[(k + 1, 0)], d[(k + 2, 0)], d[(k + 3, 0)]];
        let a = seq
            .step(&[y[(k, 0)], y[(k, 1)]], &[d[(k, 0)]], &pv, &v)
            .unwrap()
            .to_vec();
        let b = first
            .step(&[y[(k, 0)], y[(k, 1)]], &[d[(k, 0)]], &pv, &v)
            .unwrap()
            .to_vec();
        if qp_solved(seq.status()) {
            solved += 1;
        }
        for i in 0..2 {
            let (lo, hi) = s.passivity.as_ref().unwrap().interval(v[i]);
            if !matches!(seq.status(), ConstrainedStatus::Fallback { .. }) {
                assert!(
                    a[i] >= lo && a[i] <= hi,
                    "step {k}: {a:?} outside [{lo}, {hi}]"
                );
            }
            if (a[i] - b[i]).abs() > 1e-9 {
                differ += 1;
            }
        }
        // Later moves (constrained by predicted velocities) stay within the box.
        for &x in &seq.future_commands()[2..] {
            assert!(x.abs() <= 5.0 + 1e-9);
        }
    }
    println!(
        "sequential passivity: {solved} QP solves in 60 steps, {differ} commands differ from first-move mode"
    );
    assert!(solved > 0, "the test never exercised the QP");
}

fn output_bounded(max_abs: f64) -> ConstrainedGpc {
    let s = GpcSettings::default()
        .variant(Variant::Implicit)
        .horizons(3, 3, 0)
        .q1(Weight::Scalar(1.0))
        .r1_scalar(0.1)
        .warm_up(WarmUp::ZeroHistory)
        .output_constraints(vec![OutputConstraint { output: 0, max_abs }]);
    let g = GpcGains::new(&oracle_model(), &s).unwrap();
    ConstrainedGpc::new(g, ConstraintSettings::symmetric(1, 10.0)).unwrap()
}

/// |y(t+j)| ≤ 1: the unconstrained law of docs/design.md §15.2 predicts y(t) = 1.216299, so the
/// bound on y(t) is active and the others are not. The soft QP must return the solution of
/// the equality-constrained problem (KKT system solved directly), with no slack.
#[test]
fn output_bound_matches_the_equality_constrained_kkt_solution() {
    let mut c = output_bounded(1.0);
    at_history(&mut c);
    assert!(
        matches!(
            c.status(),
            ConstrainedStatus::Solved { .. } | ConstrainedStatus::ActiveSet { .. }
        ),
        "{:?}",
        c.status()
    );
    let g = oracle_gains();
    let f = mat![[2.36], [3.09], [2.983]];
    // [2H aᵀ; a 0] [x; λ] = [−2TᵀQf; 1 − f₀], a = first row of T.
    let t = &g.prediction.t;
    let rhs_top = (t.transpose() * &f) * faer::Scale(-2.0);
    let kkt = Mat::from_fn(4, 4, |i, j| match (i < 3, j < 3) {
        (true, true) => 2.0 * g.h[(i, j)],
        (true, false) => t[(0, i)],
        (false, true) => t[(0, j)],
        (false, false) => 0.0,
    });
    let rhs = Mat::from_fn(
        4,
        1,
        |i, _| if i < 3 { rhs_top[(i, 0)] } else { 1.0 - 2.36 },
    );
    let sol = kkt.partial_piv_lu().solve(&rhs);
    for (i, &x) in c.future_commands().iter().enumerate() {
        assert!(
            (x - sol[(i, 0)]).abs() < 1e-6,
            "u_f[{i}] = {x}, KKT {}",
            sol[(i, 0)]
        );
    }
    let uf = Mat::from_fn(3, 1, |i, _| c.future_commands()[i]);
    let yf = t * &uf + &f;
    for j in 0..3 {
        assert!(yf[(j, 0)].abs() <= 1.0 + 1e-6, "y_f = {yf:?}");
    }
    assert!(c.output_slack()[0] < 1e-6, "slack {:?}", c.output_slack());
}

/// A bound no command can meet (|y| ≤ −0.1, as a margin larger than the travel gives)
/// still yields a finite move, and the slack says by how much the bound is missed.
#[test]
fn infeasible_output_bound_returns_a_move_and_reports_slack() {
    let mut c = output_bounded(-0.1);
    let u = at_history(&mut c);
    assert!(u.is_finite());
    assert!(qp_solved(c.status()), "{:?}", c.status());
    // |y| ≥ 0 > −0.1: the slack is at least 0.1.
    assert!(
        c.output_slack()[0] >= 0.1 - 1e-6,
        "slack {:?}",
        c.output_slack()
    );
}

/// Bounds the unconstrained law already meets: no solver call, and the same move as the
/// unconstrained controller, step by step.
#[test]
fn inactive_output_bounds_return_the_unconstrained_move() {
    let mut c = output_bounded(100.0);
    let mut free = GpcController::new(oracle_gains());
    let mut y = 0.3;
    for k in 0..30 {
        let u = c.step(&[y], &[], &[], &[]).unwrap()[0];
        let v = free.step(&[y], &[], &[]).unwrap()[0];
        assert_eq!(c.status(), ConstrainedStatus::Unconstrained, "step {k}");
        assert!(
            (u - v).abs() <= 1e-12 * (1.0 + v.abs()),
            "step {k}: {u} vs {v}"
        );
        assert_eq!(c.output_slack(), &[0.0]);
        y = 0.8 * y + 0.1 * u + 0.05 * (k as f64).sin();
    }
}

/// Move blocking: blocks of one sample are no blocking at all, and longer blocks give the
/// gain of the normal equations built from the summed columns of the full `T`, each move
/// charged `R₁` per sample it lasts.
#[test]
fn move_blocking_matches_its_normal_equations() {
    let base = GpcSettings::default()
        .variant(Variant::Implicit)
        .q1(Weight::Scalar(1.0))
        .r1_scalar(0.1);
    let plain = GpcGains::new(&oracle_model(), &base.clone().horizons(3, 3, 0)).unwrap();
    let ones = GpcGains::new(
        &oracle_model(),
        &base.clone().horizons(3, 3, 0).move_blocks(vec![1, 1, 1]),
    )
    .unwrap();
    assert!((&plain.k - &ones.k).norm_max() < 1e-12);
    let blocked = GpcGains::new(
        &oracle_model(),
        &base.clone().horizons(3, 2, 0).move_blocks(vec![1, 2]),
    )
    .unwrap();
    let tf = &plain.prediction.t;
    let tb = Mat::from_fn(3, 2, |i, j| {
        if j == 0 {
            tf[(i, 0)]
        } else {
            tf[(i, 1)] + tf[(i, 2)]
        }
    });
    let r = mat![[0.1, 0.0], [0.0, 0.2]];
    let h = tb.transpose() * &tb + &r;
    let k = -(h.partial_piv_lu().solve(tb.transpose()));
    assert!(
        (&blocked.k - &k).norm_max() < 1e-10,
        "{:?} vs {k:?}",
        blocked.k
    );
    // Blocks that outlast the horizon, or one per move missing, are refused.
    for (hc, b) in [(2, vec![2, 2]), (2, vec![1]), (2, vec![0, 1])] {
        assert!(
            GpcGains::new(
                &oracle_model(),
                &base.clone().horizons(3, hc, 0).move_blocks(b)
            )
            .is_err()
        );
    }
    // A bound on an output the model lacks is refused too.
    assert!(
        GpcGains::new(
            &oracle_model(),
            &base
                .horizons(3, 3, 0)
                .output_constraints(vec![OutputConstraint {
                    output: 1,
                    max_abs: 1.0
                }])
        )
        .is_err()
    );
}

/// The dual active-set method returns Clarabel's solution (a second method, an interior
/// point): the same commands as the same law solved by Clarabel alone, over runs in which
/// the output bounds bind most of the time, with loose and tight box limits (slack used)
/// and rate limits, and it solves every constrained step.
#[test]
fn dual_active_set_equals_clarabel() {
    let model = random_model(7);
    let s = GpcSettings::default()
        .variant(Variant::Implicit)
        .horizons(6, 4, 0)
        .q1(Weight::Scalar(1.0))
        .r1_scalar(5.0)
        .warm_up(WarmUp::ZeroHistory);
    let mut probe = GpcController::new(GpcGains::new(&model, &s).unwrap());
    let mut r = rng(9);
    let y = gaussian(&mut r, 300, model.n_outputs());
    // Bound every output at 0.3 × the measured outputs' typical peak.
    let bound = 0.3
        * (0..300)
            .map(|k| {
                let yk: Vec<f64> = (0..model.n_outputs()).map(|j| y[(k, j)]).collect();
                probe.step(&yk, &[], &[]).unwrap();
                yk.iter().fold(0.0f64, |a, v| a.max(v.abs()))
            })
            .sum::<f64>()
        / 300.0;
    let cons: Vec<OutputConstraint> = (0..model.n_outputs())
        .map(|output| OutputConstraint {
            output,
            max_abs: bound,
        })
        .collect();
    let g = GpcGains::new(&model, &s.clone().output_constraints(cons)).unwrap();
    let rc = model.n_controls();
    for (case, limit, rate) in [
        ("loose box", 10.0, None),
        ("tight box", 0.3, None),
        ("rate", 10.0, Some(0.2)),
    ] {
        let mut settings = ConstraintSettings::symmetric(rc, limit);
        settings.rate_max = rate.map(|r| vec![r; rc]);
        let mut dual = ConstrainedGpc::new(g.clone(), settings.clone()).unwrap();
        settings.qp.solver = QpSolver::Clarabel;
        let mut cold = ConstrainedGpc::new(g.clone(), settings).unwrap();
        let (mut active_set, mut clarabel, mut slack, mut cold_fallbacks) = (0, 0, 0, 0);
        for k in 0..300 {
            let yk: Vec<f64> = (0..model.n_outputs()).map(|j| y[(k, j)]).collect();
            let uw = dual.step(&yk, &[], &[], &[]).unwrap().to_vec();
            let uc = cold.step(&yk, &[], &[], &[]).unwrap().to_vec();
            match dual.status() {
                ConstrainedStatus::ActiveSet { .. } => active_set += 1,
                ConstrainedStatus::Solved { .. } | ConstrainedStatus::Fallback { .. } => {
                    clarabel += 1;
                }
                _ => {}
            }
            if dual.output_slack().iter().any(|&e| e > 1e-9) {
                slack += 1;
            }
            // Where Clarabel stops short (AlmostSolved with the large slack penalty) the
            // clipped fallback is not the QP's optimum: nothing to compare.
            if matches!(cold.status(), ConstrainedStatus::Fallback { .. }) {
                cold_fallbacks += 1;
                dual.set_applied(&uw).unwrap();
                cold.set_applied(&uw).unwrap();
                continue;
            }
            let scale = uc.iter().fold(1e-3f64, |a, v| a.max(v.abs()));
            for (a, b) in uw.iter().zip(&uc) {
                assert!(
                    (a - b).abs() <= 1e-5 * scale,
                    "{case}, step {k}: {uw:?} vs {uc:?} ({:?}, {:?})",
                    dual.status(),
                    cold.status()
                );
            }
            for (a, b) in dual.output_slack().iter().zip(cold.output_slack()) {
                assert!(
                    (a - b).abs() <= 1e-5 * bound,
                    "{case}, step {k}: slack {a} vs {b}"
                );
            }
            // The same applied history for both.
            dual.set_applied(&uc).unwrap();
            cold.set_applied(&uc).unwrap();
        }
        println!(
            "{case}: {active_set} active-set solves, Clarabel alone fell back {cold_fallbacks} times"
        );
        assert!(
            active_set > 100 && clarabel == 0 && cold_fallbacks < 30,
            "{case}: active set {active_set}, Clarabel {clarabel}, fallbacks {cold_fallbacks}"
        );
        if case == "tight box" {
            assert!(slack > 20, "{case}: slack used in only {slack} steps");
        }
    }
}
