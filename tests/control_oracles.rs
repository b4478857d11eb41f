//! The numeric oracles of docs/design.md §15.1 (prediction matrices) and §15.2 (control law).

use faer::{Mat, mat};
use gpc_core::control::{
    BeyondControlHorizon, FutureDisturbance, GpcController, GpcGains, GpcSettings, Horizons,
    PredictionMatrices, Variant, Weight,
};
use gpc_core::{ArxCoefficients, ArxModel};

fn oracle_model() -> ArxModel {
    ArxModel::from_coefficients(ArxCoefficients {
        alpha: vec![mat![[1.5]], mat![[-0.7]]],
        beta: vec![mat![[0.5]], mat![[1.0]], mat![[0.25]]],
        gamma: vec![mat![[0.2]], mat![[0.1]], mat![[0.05]]],
        eta: vec![],
        coupling: vec![],
        offset: vec![0.0],
    })
    .unwrap()
}

fn assert_mat(name: &str, got: &Mat<f64>, want: &[&[f64]], tol: f64) {
    assert_eq!(got.nrows(), want.len(), "{name} rows");
    for (i, row) in want.iter().enumerate() {
        assert_eq!(got.ncols(), row.len(), "{name} cols");
        for (j, w) in row.iter().enumerate() {
            assert!(
                (got[(i, j)] - w).abs() <= tol,
                "{name}[{i},{j}] = {} ≠ {w}",
                got[(i, j)]
            );
        }
    }
}

#[test]
fn prediction_matrices_of_gpc_md_3_3() {
    let h = Horizons {
        prediction: 3,
        control: 3,
        preview: 3,
        beyond_control: BeyondControlHorizon::Zero,
    };
    let pm = PredictionMatrices::new(&oracle_model(), h).unwrap();
    let tol = 1e-12;
    assert_mat(
        "T",
        &pm.t,
        &[&[0.5, 0.0, 0.0], &[1.75, 0.5, 0.0], &[2.525, 1.75, 0.5]],
        tol,
    );
    assert_mat(
        "B",
        &pm.b,
        &[&[0.25, 1.0], &[0.375, 1.75], &[0.3875, 1.925]],
        tol,
    );
    assert_mat(
        "A",
        &pm.a,
        &[&[-0.7, 1.5], &[-1.05, 1.55], &[-1.085, 1.275]],
        tol,
    );
    assert_mat(
        "Γ",
        &pm.gamma,
        &[&[0.2, 0.0, 0.0], &[0.4, 0.2, 0.0], &[0.51, 0.4, 0.2]],
        tol,
    );
    assert_mat(
        "G",
        &pm.g,
        &[&[0.05, 0.1], &[0.075, 0.2], &[0.0775, 0.23]],
        tol,
    );
}

fn settings(hc: usize, variant: Variant) -> GpcSettings {
    GpcSettings::default()
        .variant(variant)
        .horizons(3, hc, 3)
        .q1(Weight::Scalar(1.0))
        .r1_scalar(0.1)
}

/// History of §15.2: y(t−2) = 0.2, y(t−1) = 1.0, u(t−2) = 0, u(t−1) = 1.
fn history() -> (Mat<f64>, Mat<f64>) {
    (mat![[0.0], [1.0]], mat![[0.2], [1.0]])
}

#[test]
fn control_law_of_gpc_md_4_6() {
    let model = oracle_model();
    let (up, yp) = history();
    let zero2 = Mat::<f64>::zeros(2, 1);
    let zero3 = Mat::<f64>::zeros(3, 1);
    let g = GpcGains::new(&model, &settings(3, Variant::Implicit)).unwrap();
    let f = g.free_response(&up, &yp, &zero2, &zero3);
    assert_mat("f", &f, &[&[2.36], &[3.09], &[2.983]], 1e-12);
    assert_mat(
        "H",
        &g.h,
        &[
            &[9.788125, 5.29375, 1.2625],
            &[5.29375, 3.4125, 0.875],
            &[1.2625, 0.875, 0.35],
        ],
        1e-12,
    );
    let tol = 5e-7;
    assert_mat(
        "K1",
        &g.k.as_ref().subrows(0, 1).to_owned(),
        &[&[-0.332361, -0.583328, 0.100387]],
        tol,
    );
    let uf = &g.k * &f;
    assert_mat("u_f", &uf, &[&[-2.287401], &[1.512507], &[0.208289]], tol);
    let yf = &g.prediction.t * &uf + &f;
    assert_mat("y_f", &yf, &[&[1.216299], &[-0.156699], &[-0.041658]], tol);
    let j = yf.squared_norm_l2() + 0.1 * uf.squared_norm_l2();
    assert!((j - 2.262001).abs() < tol, "J = {j}");
    assert_mat("α_c", &g.alpha_c, &[&[0.736227, -1.274707]], tol);
    assert_mat("β_c", &g.beta_c, &[&[-0.262938, -1.159940]], tol);

    for (hc, conv, want) in [
        (2, BeyondControlHorizon::Zero, vec![-2.299940, 1.585364]),
        (2, BeyondControlHorizon::Hold, vec![-2.230268, 1.176064]),
        (1, BeyondControlHorizon::Zero, vec![-1.442521]),
    ] {
        let g = GpcGains::new(
            &model,
            &settings(hc, Variant::Implicit).beyond_control(conv),
        )
        .unwrap();
        let uf = &g.k * &g.free_response(&up, &yp, &zero2, &zero3);
        let rows: Vec<Vec<f64>> = want.iter().map(|&w| vec![w]).collect();
        let rows: Vec<&[f64]> = rows.iter().map(Vec::as_slice).collect();
        assert_mat(&format!("u_f hc={hc} {conv:?}"), &uf, &rows, tol);
        if hc == 2 && conv == BeyondControlHorizon::Zero {
            let yf = &g.prediction.t * &uf + g.free_response(&up, &yp, &zero2, &zero3);
            let j = yf.squared_norm_l2() + 0.1 * uf.squared_norm_l2();
            assert!((j - 2.267204).abs() < tol, "J(hc=2) = {j}");
        }
    }
}

#[test]
fn disturbance_terms_of_gpc_md_4_6() {
    let model = oracle_model();
    let (up, yp) = history();
    let tol = 5e-7;
    let preview = GpcGains::new(&model, &settings(3, Variant::Preview)).unwrap();
    assert_mat(
        "K1Γ",
        &preview.delta_c,
        &[&[-0.248606, -0.076511, 0.020077]],
        tol,
    );
    let u = (&preview.k
        * &preview.free_response(&up, &yp, &Mat::zeros(2, 1), &mat![[1.0], [0.0], [0.0]]))[(0, 0)];
    assert!((u + 2.536008).abs() < tol, "preview u(t) = {u}");
    // Explicit with d_f = 0 (the `zero` option): the oracle of docs/design.md §15.2.
    let explicit = GpcGains::new(
        &model,
        &settings(3, Variant::Explicit).future_disturbance(FutureDisturbance::Zero),
    )
    .unwrap();
    assert_mat("K1G", &explicit.gamma_c, &[&[-0.052588, -0.126813]], tol);
    assert_eq!(explicit.delta_c.ncols(), 0);
    let u = (&explicit.k
        * &explicit.free_response(&up, &yp, &mat![[0.0], [1.0]], &Mat::zeros(0, 1)))[(0, 0)];
    assert!((u + 2.414214).abs() < tol, "explicit u(t) = {u}");

    // Explicit with the last measured d held (the default): K1G plus K1Γ·1 on the newest
    // d, i.e. the §15.2 numbers −0.126813 + (−0.248606 − 0.076511 + 0.020077).
    let hold = GpcGains::new(&model, &settings(3, Variant::Explicit)).unwrap();
    // Four 6-digit figures summed: up to 4 × 5e-7 of rounding.
    assert_mat("K1G hold", &hold.gamma_c, &[&[-0.052588, -0.431853]], 2e-6);
    assert_eq!(hold.delta_c.ncols(), 0);
    // The same move as preview fed d_f = [1, 1, 1] with the same past, d(t−1) = 1.
    let d_p = mat![[0.0], [1.0]];
    let u_hold = (&hold.k * &hold.free_response(&up, &yp, &d_p, &Mat::zeros(0, 1)))[(0, 0)];
    let u_prev =
        (&preview.k * &preview.free_response(&up, &yp, &d_p, &mat![[1.0], [1.0], [1.0]]))[(0, 0)];
    assert!(
        (u_hold - u_prev).abs() < 1e-12,
        "hold {u_hold} vs preview {u_prev}"
    );
}

/// With a constant disturbance, the running explicit-hold controller gives the preview
/// controller's move when preview is fed that constant, step after step (to rounding).
#[test]
fn explicit_hold_equals_preview_of_a_constant_disturbance() {
    let model = oracle_model();
    let base = settings(3, Variant::Explicit).warm_up(gpc_core::control::WarmUp::ZeroHistory);
    let mut hold = GpcController::new(GpcGains::new(&model, &base).unwrap());
    let mut zero = GpcController::new(
        GpcGains::new(
            &model,
            &base.clone().future_disturbance(FutureDisturbance::Zero),
        )
        .unwrap(),
    );
    let mut prev =
        GpcController::new(GpcGains::new(&model, &base.variant(Variant::Preview)).unwrap());
    let d = 0.7;
    let mut y = 0.1;
    let mut differs = 0.0f64;
    for k in 0..40 {
        let uh = hold.step(&[y], &[d], &[]).unwrap()[0];
        let up = prev.step(&[y], &[d], &[d, d, d]).unwrap()[0];
        let uz = zero.step(&[y], &[d], &[]).unwrap()[0];
        assert!(
            (uh - up).abs() <= 1e-12 * (1.0 + up.abs()),
            "step {k}: hold {uh} vs preview {up}"
        );
        differs = differs.max((uz - up).abs());
        // Feed every law the same applied command so their histories stay equal.
        for c in [&mut hold, &mut prev, &mut zero] {
            c.set_applied(&[up]).unwrap();
        }
        y = 0.9 * y + 0.05 * up + 0.2 * d;
    }
    assert!(
        differs > 1e-3,
        "zero should differ from preview, by {differs}"
    );
}

/// Only the preview variant reads h_d: the implicit and explicit variants accept any h_d,
/// even one above h_p (the Python and CLI defaults set h_d = 8 whatever h_p is).
#[test]
fn non_preview_variants_ignore_the_preview_horizon() {
    let model = oracle_model();
    for v in [Variant::Implicit, Variant::Explicit] {
        let s = GpcSettings::default()
            .variant(v)
            .horizons(3, 3, 8)
            .q1(Weight::Scalar(1.0))
            .r1_scalar(0.1);
        let g = GpcGains::new(&model, &s).unwrap();
        assert_eq!(g.preview(), 0, "{v:?}");
    }
    let s = settings(3, Variant::Preview).horizons(3, 3, 8);
    assert!(GpcGains::new(&model, &s).is_err());
}
