//! The least-squares solvers against independent solutions: the Gram fast path against
//! QR, ill-conditioned data routed to QR within the QR-grade bound, ridge against its
//! closed form, and several experiments against the stacked regressor of their definition.

use faer::linalg::solvers::{Solve, SolveLstsq};
use faer::{Mat, Side};
use gpc_core::{ArxSpec, LstsqMethod, Segment, SolverUsed, identify};
use ridectl_workspace::{StateSpace, gaussian, parameter_matrix, regressor_matrix, rel_diff, rng};

/// A well-conditioned full-rank problem: random plant plus white output noise.
fn noisy_case(
    seed: u64,
    len: usize,
    n: usize,
    m: usize,
    rc: usize,
    rd: usize,
) -> (Mat<f64>, Mat<f64>, Mat<f64>) {
    let mut r = rng(seed);
    let plant = StateSpace::random(&mut r, n, m, rc, rd, 0.9);
    let u = gaussian(&mut r, len, rc);
    let d = gaussian(&mut r, len, rd);
    let mut y = plant.simulate(&u, &d);
    y += gaussian(&mut r, len, m) * faer::Scale(0.05);
    (u, d, y)
}

/// Long data runs the Gram path in fixed-size pieces (parallel, summed in piece order):
/// the result still equals QR, and it is the same bit for bit on 1 and 2 threads.
#[test]
fn long_data_in_pieces_equals_qr_and_does_not_depend_on_threads() {
    // 40 000 samples in two experiments: pieces of 16 384 windows, one of them short.
    let (u1, d1, y1) = noisy_case(300, 30_000, 4, 2, 2, 1);
    let (u2, d2, y2) = noisy_case(301, 10_000, 4, 2, 2, 1);
    let exps = [
        Segment::new(u1.as_ref(), y1.as_ref()).with_disturbances(d1.as_ref()),
        Segment::new(u2.as_ref(), y2.as_ref()).with_disturbances(d2.as_ref()),
    ];
    let spec = ArxSpec::new(4, 2, 2).disturbances(1);
    let on = |threads: usize| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| identify(&spec, &exps).unwrap())
    };
    let (one, two) = (on(1), on(2));
    assert_eq!(one.fit_report().unwrap().solver, SolverUsed::GramCholesky);
    let (p1, p2) = (
        parameter_matrix(&one, true, true),
        parameter_matrix(&two, true, true),
    );
    assert_eq!(rel_diff(&p1, &p2), 0.0, "1 vs 2 threads");
    assert_eq!(
        one.fit_report().unwrap().residual_rms,
        two.fit_report().unwrap().residual_rms
    );
    let qr = identify(&spec.clone().method(LstsqMethod::Qr), &exps).unwrap();
    let e = rel_diff(&p1, &parameter_matrix(&qr, true, true));
    assert!(e < 1e-10, "pieces vs QR: {e:.3e}");
}

#[test]
fn gram_fast_path_equals_qr_on_well_conditioned_data() {
    for seed in 0..10u64 {
        let (u, d, y) = noisy_case(100 + seed, 400, 8, 3, 4, 4);
        let exp = Segment::new(u.as_ref(), y.as_ref()).with_disturbances(d.as_ref());
        let spec = ArxSpec::new(8, 3, 4).disturbances(4);
        let fast = identify(&spec, &[exp]).unwrap();
        let qr = identify(&spec.clone().method(LstsqMethod::Qr), &[exp]).unwrap();
        let rf = fast.fit_report().unwrap();
        assert_eq!(
            rf.solver,
            SolverUsed::GramCholesky,
            "seed {seed}: cond {}",
            rf.condition_estimate
        );
        assert_eq!(qr.fit_report().unwrap().solver, SolverUsed::ColPivQr);
        let (pf, pq) = (
            parameter_matrix(&fast, true, true),
            parameter_matrix(&qr, true, true),
        );
        let e = rel_diff(&pf, &pq);
        println!(
            "seed {seed}: cond {:.1}, |fast − qr|/|qr| = {e:.2e}",
            rf.condition_estimate
        );
        assert!(
            e < 1e-10,
            "seed {seed}: fast path differs from QR by {e:.3e}"
        );
        // The fit reports agree too.
        for (a, b) in rf
            .residual_rms
            .iter()
            .zip(&qr.fit_report().unwrap().residual_rms)
        {
            assert!((a - b).abs() <= 1e-9 * b, "residual RMS {a} vs {b}");
        }
    }
}

/// SISO ARX y(t) = 1.5 y(t−1) − 0.7 y(t−2) + u(t−1) + 0.5 u(t−2) driven by a sine plus
/// `eps`·white noise: the sine satisfies a 2nd-order recurrence, so the lagged columns are
/// dependent up to `eps` and cond(V) ≈ 1/eps.
fn near_dependent_case(eps: f64, seed: u64) -> (Mat<f64>, Mat<f64>) {
    let len = 2000;
    let mut r = rng(seed);
    let e = gaussian(&mut r, len, 1);
    let u = Mat::from_fn(len, 1, |k, _| (0.05 * k as f64).sin() + eps * e[(k, 0)]);
    let mut y = Mat::<f64>::zeros(len, 1);
    for k in 2..len {
        y[(k, 0)] = 1.5 * y[(k - 1, 0)] - 0.7 * y[(k - 2, 0)] + u[(k - 1, 0)] + 0.5 * u[(k - 2, 0)];
    }
    (u, y)
}

fn true_cond(vt: &Mat<f64>) -> f64 {
    let s = vt.thin_svd().unwrap();
    let sv: Vec<f64> = s.S().column_vector().iter().copied().collect();
    sv.iter().copied().fold(0.0, f64::max) / sv.iter().copied().fold(f64::INFINITY, f64::min)
}

/// Fits the near-dependent case and returns (true cond(V), fit report, coefficient error,
/// the QR-grade bound 10·cond·ε·‖θ‖), against θ = [β0, β1, α1, β2, α2] in docs/design.md §5.2
/// order.
fn fit_near_dependent(eps: f64, seed: u64) -> (f64, gpc_core::FitReport, f64, f64) {
    let theta = Mat::from_fn(1, 5, |_, j| [0.0, 1.0, 1.5, 0.5, -0.7][j]);
    let (u, y) = near_dependent_case(eps, seed);
    let (vt, _) = regressor_matrix(&u, &y, None, 2, true, false);
    let cond = true_cond(&vt);
    let model = identify(
        &ArxSpec::new(2, 1, 1),
        &[Segment::new(u.as_ref(), y.as_ref())],
    )
    .unwrap();
    let rep = model.fit_report().unwrap().clone();
    let err = (parameter_matrix(&model, true, false) - &theta).norm_l2();
    let bound = 10.0 * cond * f64::EPSILON * theta.norm_l2();
    println!(
        "eps {eps:.0e}: cond(V) {cond:.2e}, estimate {:.2e}, solver {:?}, error {err:.2e}, bound {bound:.2e}",
        rep.condition_estimate, rep.solver
    );
    (cond, rep, err, bound)
}

#[test]
fn ill_conditioned_data_routes_to_qr_and_meets_the_qr_grade_bound() {
    for (eps, seed) in [(1e-6, 1u64), (1e-7, 2), (1e-8, 3), (1e-9, 4)] {
        let (cond, rep, err, bound) = fit_near_dependent(eps, seed);
        assert!(
            (1e6..=1e10).contains(&cond),
            "test data cond {cond:.2e} outside 1e6–1e10"
        );
        assert_eq!(rep.solver, SolverUsed::ColPivQr, "eps {eps}");
        assert_eq!(rep.rank, 5);
        assert!(
            err <= bound,
            "eps {eps}: error {err:.3e} exceeds 10·cond·ε·‖θ‖ = {bound:.3e}"
        );
    }
}

#[test]
fn gram_fast_path_meets_the_qr_grade_bound_at_moderate_condition() {
    for (eps, seed) in [(3e-2, 5u64), (1e-2, 6), (3e-3, 7), (1e-3, 8), (1e-4, 9)] {
        let (_, rep, err, bound) = fit_near_dependent(eps, seed);
        assert_eq!(rep.solver, SolverUsed::GramCholesky, "eps {eps}");
        assert!(
            err <= bound,
            "eps {eps}: error {err:.3e} exceeds {bound:.3e}"
        );
    }
}

/// On unscaled channels the Gram path's estimate is of `cond₂(V)` itself: incremental
/// condition estimation on the Cholesky factor never exceeds it (both singular values it
/// reports are attained by actual vectors) and should not fall far short.
#[test]
fn gram_condition_estimate_is_a_close_lower_bound_of_cond2() {
    let mut worst: f64 = 1.0;
    for (eps, seed) in [(1.0, 10u64), (3e-2, 5), (1e-2, 6), (3e-3, 7), (1e-3, 8)] {
        let (u, y) = near_dependent_case(eps, seed);
        let (vt, _) = regressor_matrix(&u, &y, None, 2, true, false);
        let cond = true_cond(&vt);
        let spec = ArxSpec::new(2, 1, 1).scale_channels(false);
        let model = identify(&spec, &[Segment::new(u.as_ref(), y.as_ref())]).unwrap();
        let rep = model.fit_report().unwrap();
        assert_eq!(rep.solver, SolverUsed::GramCholesky, "eps {eps}");
        let est = rep.condition_estimate;
        println!("eps {eps:.0e}: cond₂(V) {cond:.4e}, Gram-path estimate {est:.4e}");
        assert!(
            est <= cond * (1.0 + 1e-6),
            "eps {eps}: estimate {est:.4e} > cond {cond:.4e}"
        );
        worst = worst.max(cond / est);
    }
    println!("worst cond₂(V) / estimate: {worst:.3}");
    assert!(
        worst < 10.0,
        "estimate short of cond₂(V) by a factor {worst:.2}"
    );
}

#[test]
fn ridge_equals_its_closed_form() {
    let (u, d, y) = noisy_case(7, 300, 4, 2, 2, 1);
    let p = 3;
    let (vt, targets) = regressor_matrix(&u, &y, Some(&d), p, true, true);
    let windows = vt.nrows() as f64;
    for lambda in [1e-3, 0.1] {
        // (VVᵀ + λN I)⁻¹ V yᵀ, by Cholesky, unscaled channels.
        let mut h = vt.transpose() * &vt;
        for i in 0..h.nrows() {
            h[(i, i)] += lambda * windows;
        }
        let expected = h
            .llt(Side::Lower)
            .unwrap()
            .solve(vt.transpose() * &targets)
            .transpose()
            .to_owned();
        for method in [LstsqMethod::Auto, LstsqMethod::Qr] {
            let spec = ArxSpec::new(p, 2, 2)
                .disturbances(1)
                .ridge(lambda)
                .scale_channels(false)
                .method(method);
            let model = identify(
                &spec,
                &[Segment::new(u.as_ref(), y.as_ref()).with_disturbances(d.as_ref())],
            )
            .unwrap();
            let e = rel_diff(&parameter_matrix(&model, true, true), &expected);
            assert!(e < 1e-10, "λ = {lambda}, {method:?}: {e:.3e}");
        }
    }
}

#[test]
fn several_experiments_equal_the_stacked_regressor_of_their_definition() {
    let p = 4;
    let mut stacked_v: Vec<Mat<f64>> = Vec::new();
    let mut stacked_y: Vec<Mat<f64>> = Vec::new();
    let mut data = Vec::new();
    for (seed, len) in [(11u64, 150usize), (12, 90), (13, 230)] {
        let (u, d, y) = noisy_case(seed, len, 5, 2, 3, 2);
        let (vt, ty) = regressor_matrix(&u, &y, Some(&d), p, true, true);
        stacked_v.push(vt);
        stacked_y.push(ty);
        data.push((u, d, y));
    }
    let rows: usize = stacked_v.iter().map(Mat::nrows).sum();
    let cols = stacked_v[0].ncols();
    let mut v = Mat::<f64>::zeros(rows, cols);
    let mut t = Mat::<f64>::zeros(rows, 2);
    let mut at = 0;
    for (vt, ty) in stacked_v.iter().zip(&stacked_y) {
        v.as_mut().subrows_mut(at, vt.nrows()).copy_from(vt);
        t.as_mut().subrows_mut(at, ty.nrows()).copy_from(ty);
        at += vt.nrows();
    }
    let expected = v.qr().solve_lstsq(&t).transpose().to_owned();
    let exps: Vec<Segment<'_>> = data
        .iter()
        .map(|(u, d, y)| Segment::new(u.as_ref(), y.as_ref()).with_disturbances(d.as_ref()))
        .collect();
    for method in [LstsqMethod::Auto, LstsqMethod::Qr] {
        let model = identify(&ArxSpec::new(p, 2, 3).disturbances(2).method(method), &exps).unwrap();
        assert_eq!(model.fit_report().unwrap().windows, rows);
        let e = rel_diff(&parameter_matrix(&model, true, true), &expected);
        assert!(e < 1e-10, "{method:?}: {e:.3e}");
    }
    // Concatenating the experiments into one would add windows that straddle them.
    let (u_all, d_all, y_all) = {
        let total: usize = data.iter().map(|x| x.0.nrows()).sum();
        let mut u_all = Mat::<f64>::zeros(total, 3);
        let mut d_all = Mat::<f64>::zeros(total, 2);
        let mut y_all = Mat::<f64>::zeros(total, 2);
        let mut at = 0;
        for (u, d, y) in &data {
            u_all.as_mut().subrows_mut(at, u.nrows()).copy_from(u);
            d_all.as_mut().subrows_mut(at, u.nrows()).copy_from(d);
            y_all.as_mut().subrows_mut(at, u.nrows()).copy_from(y);
            at += u.nrows();
        }
        (u_all, d_all, y_all)
    };
    let joined = identify(
        &ArxSpec::new(p, 2, 3).disturbances(2),
        &[Segment::new(u_all.as_ref(), y_all.as_ref()).with_disturbances(d_all.as_ref())],
    )
    .unwrap();
    assert_eq!(joined.fit_report().unwrap().windows, rows + 2 * p);
    assert!(rel_diff(&parameter_matrix(&joined, true, true), &expected) > 1e-6);
}

#[test]
fn minimum_norm_solution_matches_the_pseudoinverse() {
    // Noise-free, over-ordered: V is rank-deficient; the COD result must equal pinv(V)·y
    // computed from an SVD of the scaled system (same scaling as the library: unit RMS per
    // channel), once scaled back.
    let mut r = rng(21);
    let plant = StateSpace::random(&mut r, 2, 2, 1, 0, 0.8);
    let u = gaussian(&mut r, 300, 1);
    let d = Mat::<f64>::zeros(300, 0);
    let y = plant.simulate(&u, &d);
    let p = 4;
    let spec = ArxSpec::new(p, 2, 1).scale_channels(false);
    let model = identify(&spec, &[Segment::new(u.as_ref(), y.as_ref())]).unwrap();
    let rep = model.fit_report().unwrap();
    assert_eq!(rep.solver, SolverUsed::CompleteOrthogonal);
    let (vt, t) = regressor_matrix(&u, &y, None, p, true, false);
    let svd = vt.thin_svd().unwrap();
    let s: Vec<f64> = svd.S().column_vector().iter().copied().collect();
    let tol = 1e-11 * s[0];
    let rank = s.iter().filter(|&&x| x > tol).count();
    assert_eq!(rep.rank, rank, "rank from QR vs SVD");
    let mut x = Mat::<f64>::zeros(vt.ncols(), 2);
    for i in 0..rank {
        let ui = svd.U().col(i);
        let vi = svd.V().col(i);
        for a in 0..2 {
            let c: f64 = ui
                .iter()
                .zip(t.col(a).iter())
                .map(|(p, q)| p * q)
                .sum::<f64>()
                / s[i];
            for j in 0..vt.ncols() {
                x[(j, a)] += c * vi[j];
            }
        }
    }
    let e = rel_diff(
        &parameter_matrix(&model, true, false),
        &x.transpose().to_owned(),
    );
    println!(
        "rank {rank} of {}: |cod − pinv|/|pinv| = {e:.2e}",
        vt.ncols()
    );
    assert!(e < 1e-9, "{e:.3e}");
}
