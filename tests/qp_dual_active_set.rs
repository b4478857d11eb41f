//! The dual active-set QP solver (Goldfarb–Idnani): a hand-solved problem, the KKT
//! conditions on random strictly convex QPs, agreement with Clarabel (a second method, an
//! interior point), infeasibility and bad input.

use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettingsBuilder, DefaultSolver, IPSolver, NonnegativeConeT, SolverStatus,
};
use faer::{Mat, mat};
use gpc_core::control::{DualActiveSet, DualQpError};
use ridectl_workspace::{gaussian, rng};

/// `min ½xᵀPx + qᵀx, Ax ≤ b` by Clarabel, tight tolerances.
fn clarabel(p: &Mat<f64>, q: &[f64], a: &Mat<f64>, b: &[f64]) -> Vec<f64> {
    let n = p.nrows();
    let (mut cp, mut ri, mut v) = (vec![0usize], Vec::new(), Vec::new());
    for j in 0..n {
        for i in 0..=j {
            ri.push(i);
            v.push(p[(i, j)]);
        }
        cp.push(ri.len());
    }
    let pc = CscMatrix::new(n, n, cp, ri, v);
    let (mut cp, mut ri, mut v) = (vec![0usize], Vec::new(), Vec::new());
    for j in 0..n {
        for i in 0..a.nrows() {
            ri.push(i);
            v.push(a[(i, j)]);
        }
        cp.push(ri.len());
    }
    let ac = CscMatrix::new(a.nrows(), n, cp, ri, v);
    let s = DefaultSettingsBuilder::default()
        .verbose(false)
        .tol_gap_abs(1e-11)
        .tol_gap_rel(1e-11)
        .tol_feas(1e-11)
        .build()
        .unwrap();
    let mut solver = DefaultSolver::new(&pc, q, &ac, b, &[NonnegativeConeT(a.nrows())], s).unwrap();
    solver.solve();
    assert_eq!(solver.solution.status, SolverStatus::Solved);
    solver.solution.x.clone()
}

/// A random strictly convex QP whose unconstrained optimum breaks about half the rows.
fn random_qp(seed: u64, n: usize, rows: usize) -> (Mat<f64>, Vec<f64>, Mat<f64>, Vec<f64>) {
    let mut r = rng(seed);
    let g = gaussian(&mut r, n, n);
    let p = &g * g.transpose() + Mat::<f64>::identity(n, n) * 0.1;
    let q: Vec<f64> = gaussian(&mut r, n, 1)
        .col(0)
        .iter()
        .map(|v| 3.0 * v)
        .collect();
    let a = gaussian(&mut r, rows, n);
    let b: Vec<f64> = gaussian(&mut r, rows, 1)
        .col(0)
        .iter()
        .map(|v| v.abs() + 0.1)
        .collect();
    (p, q, a, b)
}

#[test]
fn hand_solved_two_variable_problem() {
    // min (x−3)² + (y−2)² s.t. x + y ≤ 2, x ≥ 0, y ≥ 0: the projection of (3, 2) on the
    // simplex edge is (1.5, 0.5), with multiplier 2·1.5 = 3 on x + y ≤ 2.
    let p = mat![[2.0, 0.0], [0.0, 2.0]];
    let a = mat![[1.0, 1.0], [-1.0, 0.0], [0.0, -1.0]];
    let mut qp = DualActiveSet::new(p.as_ref(), a.as_ref()).unwrap();
    qp.solve(&[-6.0, -4.0], &[2.0, 0.0, 0.0], 50, 1e-12)
        .unwrap();
    let x = qp.solution();
    assert!(
        (x[0] - 1.5).abs() < 1e-12 && (x[1] - 0.5).abs() < 1e-12,
        "{x:?}"
    );
    assert_eq!(qp.active(), &[0]);
    assert!((qp.multipliers()[0] - 3.0).abs() < 1e-12);
    // Moving the optimum to (3, −1): y ≥ 0 binds as well, x + y ≤ 2 gives x = 2.
    qp.solve(&[-6.0, 2.0], &[2.0, 0.0, 0.0], 50, 1e-12).unwrap();
    let x = qp.solution();
    assert!((x[0] - 2.0).abs() < 1e-12 && x[1].abs() < 1e-12, "{x:?}");
    let mut act = qp.active().to_vec();
    act.sort_unstable();
    assert_eq!(act, vec![0, 2]);
}

#[test]
fn random_problems_meet_kkt_and_agree_with_clarabel() {
    let mut bound = 0;
    for seed in 0..40 {
        let (n, rows) = (4 + (seed as usize % 7) * 5, 10 + (seed as usize % 5) * 20);
        let (p, q, a, b) = random_qp(seed, n, rows);
        let mut qp = DualActiveSet::new(p.as_ref(), a.as_ref()).unwrap();
        qp.solve(&q, &b, 10 * (n + rows), 1e-12).unwrap();
        let x = qp.solution().to_vec();
        // KKT: primal feasibility, λ ≥ 0, stationarity Px + q + Aᵀλ = 0, complementarity.
        let mut lambda = vec![0.0; rows];
        for (&i, &l) in qp.active().iter().zip(qp.multipliers()) {
            assert!(l >= -1e-12, "seed {seed}: multiplier {l}");
            lambda[i] = l;
        }
        let scale = 1.0 + x.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        for i in 0..rows {
            let ax: f64 = (0..n).map(|j| a[(i, j)] * x[j]).sum();
            assert!(
                ax - b[i] <= 1e-9 * scale,
                "seed {seed}: row {i} broken by {}",
                ax - b[i]
            );
            assert!(
                lambda[i] * (b[i] - ax) <= 1e-8 * scale,
                "seed {seed}: row {i} slack"
            );
        }
        for j in 0..n {
            let g: f64 = (0..n).map(|k| p[(j, k)] * x[k]).sum::<f64>()
                + q[j]
                + (0..rows).map(|i| a[(i, j)] * lambda[i]).sum::<f64>();
            assert!(
                g.abs() <= 1e-8 * scale * 10.0,
                "seed {seed}: gradient {j} = {g}"
            );
        }
        let xc = clarabel(&p, &q, &a, &b);
        let diff = x
            .iter()
            .zip(&xc)
            .fold(0.0f64, |m, (u, v)| m.max((u - v).abs()));
        assert!(
            diff <= 1e-6 * scale,
            "seed {seed}: differs from Clarabel by {diff}"
        );
        bound += usize::from(qp.active().len() >= 2);
    }
    // The cases must exercise the active set, not only the unconstrained optimum.
    assert!(
        bound >= 30,
        "only {bound} of 40 problems had two or more active rows"
    );
}

#[test]
fn unconstrained_optimum_needs_no_iteration() {
    let (p, q, a, _) = random_qp(7, 6, 12);
    let mut qp = DualActiveSet::new(p.as_ref(), a.as_ref()).unwrap();
    qp.solve(&q, &[1e9; 12], 10, 1e-12).unwrap();
    assert_eq!(qp.iterations(), 0);
    let inv = p.llt(faer::Side::Lower).unwrap();
    use faer::linalg::solvers::Solve;
    let x = inv.solve(Mat::from_fn(6, 1, |i, _| -q[i]));
    for i in 0..6 {
        assert!((qp.solution()[i] - x[(i, 0)]).abs() < 1e-10);
    }
}

#[test]
fn infeasible_and_bad_input_are_typed_errors() {
    // x ≤ −1 and −x ≤ −1 (x ≥ 1) cannot both hold.
    let p = mat![[1.0]];
    let a = mat![[1.0], [-1.0]];
    let mut qp = DualActiveSet::new(p.as_ref(), a.as_ref()).unwrap();
    assert_eq!(
        qp.solve(&[0.0], &[-1.0, -1.0], 50, 1e-12),
        Err(DualQpError::Infeasible)
    );
    assert!(matches!(
        qp.solve(&[0.0, 1.0], &[1.0, 1.0], 50, 1e-12),
        Err(DualQpError::Dimension { what: "q", .. })
    ));
    assert_eq!(
        qp.solve(&[f64::NAN], &[1.0, 1.0], 50, 1e-12),
        Err(DualQpError::NotFinite)
    );
    // +∞ rows never bind; −∞ cannot be met.
    qp.solve(&[-2.0], &[f64::INFINITY, f64::INFINITY], 50, 1e-12)
        .unwrap();
    assert!((qp.solution()[0] - 2.0).abs() < 1e-14);
    assert_eq!(
        qp.solve(&[0.0], &[f64::NEG_INFINITY, 1.0], 50, 1e-12),
        Err(DualQpError::NotFinite)
    );
    let not_pd = mat![[1.0, 2.0], [2.0, 1.0]];
    assert_eq!(
        DualActiveSet::new(not_pd.as_ref(), Mat::<f64>::zeros(0, 2).as_ref()).err(),
        Some(DualQpError::NotPositiveDefinite)
    );
    // An iteration cap is reported, not looped past.
    let (p, q, a, b) = random_qp(3, 20, 60);
    let mut qp = DualActiveSet::new(p.as_ref(), a.as_ref()).unwrap();
    assert_eq!(
        qp.solve(&q, &b, 1, 1e-12),
        Err(DualQpError::IterationLimit(1))
    );
}

#[test]
fn degenerate_rows_agree_with_clarabel() {
    // Box and rate rows of a move sequence, as the constrained law builds them: many
    // rows active at once, some of them linearly dependent at the optimum.
    for seed in 0..30 {
        let (rc, hc) = (2usize, 4usize);
        let n = rc * hc;
        let (p, q, _, _) = random_qp(100 + seed, n, 1);
        let mut rows: Vec<Vec<f64>> = Vec::new();
        let mut b = Vec::new();
        let mut r = rng(200 + seed);
        let u_last = gaussian(&mut r, rc, 1);
        for v in 0..n {
            let mut up = vec![0.0; n];
            up[v] = 1.0;
            rows.push(up.clone());
            b.push(0.5);
            rows.push(up.iter().map(|x| -x).collect());
            b.push(0.5);
            let mut ru = vec![0.0; n];
            ru[v] = 1.0;
            if v >= rc {
                ru[v - rc] = -1.0;
            }
            let prev = if v < rc {
                u_last[(v, 0)].clamp(-0.6, 0.6)
            } else {
                0.0
            };
            rows.push(ru.clone());
            b.push(0.2 + prev);
            rows.push(ru.iter().map(|x| -x).collect());
            b.push(0.2 - prev);
        }
        let a = Mat::from_fn(rows.len(), n, |i, j| rows[i][j]);
        let mut qp = DualActiveSet::new(p.as_ref(), a.as_ref()).unwrap();
        let res = qp.solve(&q, &b, 10 * (n + rows.len()), 1e-12);
        let xc = clarabel(&p, &q, &a, &b);
        if res.is_err() {
            // Contradictory rows (|u_last| > 0.7): Clarabel must fail too, which it
            // asserts against; so here the rows must be consistent.
            panic!("seed {seed}: {res:?}");
        }
        let diff = qp
            .solution()
            .iter()
            .zip(&xc)
            .fold(0.0f64, |m, (u, v)| m.max((u - v).abs()));
        assert!(diff <= 1e-6, "seed {seed}: differs from Clarabel by {diff}");
    }
}

#[test]
fn a_new_hessian_set_in_place_solves_as_a_fresh_solver() {
    // Second method: the same problem set up from scratch.
    let n = 6;
    let a = faer::Mat::from_fn(2 * n, n, |r, c| {
        if r == c {
            1.0
        } else if r == n + c {
            -1.0
        } else {
            0.0
        }
    });
    let b: Vec<f64> = (0..2 * n).map(|r| if r < n { 0.3 } else { 0.2 }).collect();
    let mut reused =
        DualActiveSet::new(faer::Mat::<f64>::identity(n, n).as_ref(), a.as_ref()).unwrap();
    for seed in 0..5u64 {
        let m = faer::Mat::from_fn(n, n, |r, c| {
            ((r * 7 + c * 3 + seed as usize * 5) % 11) as f64 - 5.0
        });
        let p = m.transpose() * &m + faer::Mat::<f64>::identity(n, n);
        let q: Vec<f64> = (0..n)
            .map(|i| 40.0 * (i as f64 - 2.5) * (seed as f64 + 1.0))
            .collect();
        reused.set_hessian(p.as_ref()).unwrap();
        reused.solve(&q, &b, 100, 1e-12).unwrap();
        let mut fresh = DualActiveSet::new(p.as_ref(), a.as_ref()).unwrap();
        fresh.solve(&q, &b, 100, 1e-12).unwrap();
        for (x, y) in reused.solution().iter().zip(fresh.solution()) {
            assert!((x - y).abs() <= 1e-10, "seed {seed}: {x} vs {y}");
        }
        assert!(
            !reused.active().is_empty(),
            "seed {seed}: the example should bind"
        );
    }
    let not_pd = -faer::Mat::<f64>::identity(n, n);
    assert_eq!(
        reused.set_hessian(not_pd.as_ref()),
        Err(DualQpError::NotPositiveDefinite)
    );
}
