//! bGPC: the oracle of docs/design.md §15.3 and the reduction to linear GPC when η = 0.

use faer::mat;
use gpc_core::control::{
    BilinearGpc, BilinearMethod, BilinearSettings, BilinearStatus, GpcController, GpcGains,
    GpcSettings, Variant, WarmUp, Weight,
};
use gpc_core::{ArxCoefficients, ArxModel};
use ridectl_workspace::{gaussian, rng};

fn model(eta: [f64; 2]) -> ArxModel {
    ArxModel::from_coefficients(ArxCoefficients {
        alpha: vec![mat![[1.5]], mat![[-0.7]]],
        beta: vec![mat![[0.5]], mat![[1.0]], mat![[0.25]]],
        gamma: vec![],
        eta: vec![mat![[eta[0]]], mat![[eta[1]]]],
        coupling: vec![0],
        offset: vec![0.0],
    })
    .unwrap()
}

fn settings(method: BilinearMethod) -> BilinearSettings {
    BilinearSettings {
        gpc: GpcSettings::default()
            .variant(Variant::Implicit)
            .horizons(3, 3, 0)
            .q1(Weight::Scalar(1.0))
            .r1_scalar(0.1)
            .warm_up(WarmUp::ZeroHistory),
        method,
        max_iterations: 100,
        tolerance: 1e-13,
    }
}

/// Drives the controller to the §15.2 history: y(t−2) = 0.2, u(t−2) = 0, y(t−1) = 1, u(t−1) = 1.
fn at_oracle_history(c: &mut BilinearGpc) -> f64 {
    c.step(&[0.2]).unwrap();
    c.set_applied(&[1.0]).unwrap();
    c.step(&[1.0]).unwrap()[0]
}

fn cost(y: &[f64], u: &[f64]) -> f64 {
    y.iter().map(|v| v * v).sum::<f64>() + 0.1 * u.iter().map(|v| v * v).sum::<f64>()
}

#[test]
fn prediction_matrices_of_gpc_md_5_4() {
    let c = BilinearGpc::new(&model([0.3, -0.1]), settings(BilinearMethod::GaussNewton)).unwrap();
    let pm = c.prediction();
    let tw = [[0.0, 0.0, 0.0], [0.3, 0.0, 0.0], [0.35, 0.3, 0.0]];
    let bw = [[-0.1, 0.3], [-0.15, 0.35], [-0.155, 0.315]];
    for i in 0..3 {
        for j in 0..3 {
            assert!((pm.tw[(i, j)] - tw[i][j]).abs() < 1e-12, "T_w[{i},{j}]");
        }
        for j in 0..2 {
            assert!((pm.bw[(i, j)] - bw[i][j]).abs() < 1e-12, "B_w[{i},{j}]");
        }
    }
}

#[test]
fn gauss_newton_oracle_of_gpc_md_5_4() {
    let mut c =
        BilinearGpc::new(&model([0.3, -0.1]), settings(BilinearMethod::GaussNewton)).unwrap();
    let u = at_oracle_history(&mut c);
    assert!(
        matches!(c.status(), BilinearStatus::Converged { .. }),
        "{:?}",
        c.status()
    );
    let want_u = [-2.058420, 1.795296, 0.112778];
    let want_y = [1.630790, -0.271643, -0.022556];
    for (g, w) in c.future_commands().iter().zip(want_u) {
        assert!((g - w).abs() < 2e-6, "u_f = {:?}", c.future_commands());
    }
    for (g, w) in c.predicted_outputs().iter().zip(want_y) {
        assert!((g - w).abs() < 2e-6, "y_f = {:?}", c.predicted_outputs());
    }
    let j = cost(c.predicted_outputs(), c.future_commands());
    assert!((j - 3.481064).abs() < 2e-6, "J = {j}");
    assert_eq!(u, c.future_commands()[0]);
}

#[test]
fn fixed_point_oracle_of_gpc_md_5_4() {
    let mut c = BilinearGpc::new(
        &model([0.3, -0.1]),
        settings(BilinearMethod::FrozenCoupling {
            fixed_point_iterations: 200,
        }),
    )
    .unwrap();
    at_oracle_history(&mut c);
    assert!(
        matches!(c.status(), BilinearStatus::Converged { .. }),
        "{:?}",
        c.status()
    );
    let want_u = [-2.013982, 1.694422, 0.153179];
    for (g, w) in c.future_commands().iter().zip(want_u) {
        assert!((g - w).abs() < 2e-6, "u_f = {:?}", c.future_commands());
    }
    let j = cost(c.predicted_outputs(), c.future_commands());
    assert!((j - 3.484137).abs() < 2e-6, "J = {j}");
}

#[test]
fn zero_bilinear_terms_reproduce_linear_gpc() {
    let lin_model = ArxModel::from_coefficients(ArxCoefficients {
        alpha: vec![mat![[1.5]], mat![[-0.7]]],
        beta: vec![mat![[0.5]], mat![[1.0]], mat![[0.25]]],
        gamma: vec![],
        eta: vec![],
        coupling: vec![],
        offset: vec![0.0],
    })
    .unwrap();
    for method in [
        BilinearMethod::GaussNewton,
        BilinearMethod::FrozenCoupling {
            fixed_point_iterations: 0,
        },
    ] {
        let s = settings(method);
        let mut b = BilinearGpc::new(&model([0.0, 0.0]), s.clone()).unwrap();
        let mut l = GpcController::new(GpcGains::new(&lin_model, &s.gpc).unwrap());
        let mut r = rng(3);
        let y = gaussian(&mut r, 50, 1);
        for k in 0..50 {
            let ub = b.step(&[y[(k, 0)]]).unwrap()[0];
            let ul = l.step(&[y[(k, 0)]], &[], &[]).unwrap()[0];
            assert!(
                (ub - ul).abs() <= 1e-12 * (1.0 + ul.abs()),
                "{method:?} step {k}: {ub} vs {ul}"
            );
        }
    }
}
