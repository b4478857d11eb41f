//! Model structure options: bilinear terms, mean removal, no direct feed-through, and the
//! model's predictions and file format.

use faer::{Mat, mat};
use gpc_core::{ArxCoefficients, ArxModel, ArxSpec, LstsqMethod, Segment, identify};
use ridectl_workspace::{gaussian, rng};

fn bilinear_truth() -> ArxModel {
    // m = 2, rc = 2, coupling on output 1 (w = [u0·y1, u1·y1]), p = 2.
    ArxModel::from_coefficients(ArxCoefficients {
        alpha: vec![
            mat![[0.6, 0.1], [-0.2, 0.5]],
            mat![[-0.1, 0.0], [0.05, -0.2]],
        ],
        beta: vec![
            mat![[0.3, 0.0], [0.1, 0.4]],
            mat![[1.0, 0.2], [0.0, 0.7]],
            mat![[0.1, -0.3], [0.2, 0.1]],
        ],
        gamma: vec![],
        eta: vec![
            mat![[0.2, -0.1], [0.05, 0.3]],
            mat![[0.0, 0.1], [-0.1, 0.0]],
        ],
        coupling: vec![1],
        offset: vec![0.0, 0.0],
    })
    .unwrap()
}

#[test]
fn bilinear_model_is_recovered_exactly() {
    let truth = bilinear_truth();
    let mut r = rng(3);
    let len = 600;
    // Amplitude-varying input so w is not collinear with u and y (docs/design.md §5.4).
    let g = gaussian(&mut r, len, 2);
    let u = Mat::from_fn(len, 2, |k, j| {
        0.5 * g[(k, j)] * (1.0 + 0.5 * ((k / 25) % 3) as f64)
    });
    let y = truth
        .simulate(&Segment::new(
            u.as_ref(),
            Mat::<f64>::zeros(len, 2).as_ref(),
        ))
        .unwrap();
    assert!(y.norm_max() < 50.0, "bilinear test plant diverged");
    for method in [LstsqMethod::Auto, LstsqMethod::Qr] {
        let model = identify(
            &ArxSpec::new(2, 2, 2).bilinear(vec![1]).method(method),
            &[Segment::new(u.as_ref(), y.as_ref())],
        )
        .unwrap();
        assert!(model.is_bilinear());
        for i in 1..=2 {
            let e =
                (model.eta(i).unwrap().to_owned() - truth.eta(i).unwrap().to_owned()).norm_max();
            let a = (model.alpha(i).to_owned() - truth.alpha(i).to_owned()).norm_max();
            assert!(
                e < 1e-10 && a < 1e-10,
                "{method:?} lag {i}: η err {e:.2e}, α err {a:.2e}"
            );
        }
        for i in 0..=2 {
            let b = (model.beta(i).to_owned() - truth.beta(i).to_owned()).norm_max();
            assert!(b < 1e-10, "{method:?} β{i}: {b:.2e}");
        }
    }
}

#[test]
fn mean_removal_recovers_the_offset() {
    // y(t) = 0.7 y(t−1) + 2 u(t−1) + γ0 d(t) + c, with u and d of nonzero mean.
    let c = 3.0;
    let mut r = rng(5);
    let len = 300;
    let g = gaussian(&mut r, len, 2);
    let u = Mat::from_fn(len, 1, |k, _| 5.0 + g[(k, 0)]);
    let d = Mat::from_fn(len, 1, |k, _| -2.0 + g[(k, 1)]);
    let mut y = Mat::<f64>::zeros(len, 1);
    for k in 1..len {
        y[(k, 0)] = 0.7 * y[(k - 1, 0)] + 2.0 * u[(k - 1, 0)] + 0.4 * d[(k, 0)] + c;
    }
    let exp = Segment::new(u.as_ref(), y.as_ref()).with_disturbances(d.as_ref());
    let spec = ArxSpec::new(1, 1, 1)
        .disturbances(1)
        .direct_control(false)
        .remove_mean(true);
    for method in [LstsqMethod::Auto, LstsqMethod::Qr] {
        let model = identify(&spec.clone().method(method), &[exp]).unwrap();
        assert!(
            (model.offset()[0] - c).abs() < 1e-9,
            "{method:?}: offset {}",
            model.offset()[0]
        );
        assert!((model.alpha(1)[(0, 0)] - 0.7).abs() < 1e-11);
        assert!((model.beta(1)[(0, 0)] - 2.0).abs() < 1e-11);
        assert!((model.gamma(0).unwrap()[(0, 0)] - 0.4).abs() < 1e-11);
        assert_eq!(model.beta(0)[(0, 0)], 0.0);
        // Predictions include the offset.
        let pred = model.predict(&exp).unwrap();
        assert!((pred[(100, 0)] - y[(100, 0)]).abs() < 1e-9);
    }
    // Without mean removal the constant is missing from the model: it cannot fit exactly.
    let plain = identify(
        &ArxSpec::new(1, 1, 1).disturbances(1).direct_control(false),
        &[exp],
    )
    .unwrap();
    assert!(plain.fit_report().unwrap().fit[0] < 1.0 - 1e-6);
}

#[test]
fn free_run_simulation_and_one_step_prediction_match_a_hand_simulation() {
    let truth = bilinear_truth();
    let mut r = rng(8);
    let len = 50;
    let u = gaussian(&mut r, len, 2) * faer::Scale(0.3);
    let y0 = gaussian(&mut r, len, 2) * faer::Scale(0.1);
    let sim = truth
        .simulate(&Segment::new(u.as_ref(), y0.as_ref()))
        .unwrap();
    // Hand simulation from docs/design.md §5.4, written out for p = 2 and coupling [1].
    let mut y = Mat::<f64>::zeros(len, 2);
    for k in 0..2 {
        for a in 0..2 {
            y[(k, a)] = y0[(k, a)];
        }
    }
    for k in 2..len {
        for a in 0..2 {
            let mut v = 0.0;
            for i in 1..=2 {
                for b in 0..2 {
                    v += truth.alpha(i)[(a, b)] * y[(k - i, b)];
                }
                for j in 0..2 {
                    v += truth.eta(i).unwrap()[(a, j)] * u[(k - i, j)] * y[(k - i, 1)];
                }
            }
            for i in 0..=2 {
                for j in 0..2 {
                    v += truth.beta(i)[(a, j)] * u[(k - i, j)];
                }
            }
            y[(k, a)] = v;
        }
    }
    assert!((&sim - &y).norm_max() < 1e-13);
    // One-step prediction on the simulated data is the data itself.
    let pred = truth
        .predict(&Segment::new(u.as_ref(), y.as_ref()))
        .unwrap();
    assert!((&pred - &y).norm_max() < 1e-13);
}

#[test]
fn model_file_round_trip_and_version_check() {
    let mut r = rng(9);
    let u = gaussian(&mut r, 200, 1);
    let d = gaussian(&mut r, 200, 1);
    let y = Mat::from_fn(200, 1, |k, _| {
        if k > 0 {
            u[(k - 1, 0)] + 0.3 * d[(k, 0)]
        } else {
            0.0
        }
    });
    let model = identify(
        &ArxSpec::new(2, 1, 1).disturbances(1),
        &[Segment::new(u.as_ref(), y.as_ref()).with_disturbances(d.as_ref())],
    )
    .unwrap();
    let model = model
        .with_metadata(gpc_core::ModelMetadata {
            output_names: vec!["accel".into()],
            control_names: vec!["force".into()],
            disturbance_names: vec!["road".into()],
            sample_time_s: Some(0.01),
        })
        .unwrap();
    assert!(
        model
            .clone()
            .with_metadata(gpc_core::ModelMetadata {
                output_names: vec!["a".into(), "b".into()],
                ..Default::default()
            })
            .is_err()
    );
    let json = serde_json::to_string(&model).unwrap();
    assert!(json.contains("\"output_names\":[\"accel\"]"));
    assert!(json.contains("\"format\":\"ridectl.arx-model\"") && json.contains("\"version\":1"));
    let back: ArxModel = serde_json::from_str(&json).unwrap();
    assert_eq!(back, model);
    let future = json.replace("\"version\":1", "\"version\":2");
    let err = serde_json::from_str::<ArxModel>(&future)
        .unwrap_err()
        .to_string();
    assert!(err.contains("version 2"), "{err}");
    let broken = json.replace("\"n_disturbances\":1", "\"n_disturbances\":2");
    assert!(serde_json::from_str::<ArxModel>(&broken).is_err());
}

#[test]
fn coefficient_shapes_are_checked() {
    let bad = ArxCoefficients {
        alpha: vec![mat![[0.5]]],
        beta: vec![mat![[1.0]]], // needs p + 1 = 2
        gamma: vec![],
        eta: vec![],
        coupling: vec![],
        offset: vec![0.0],
    };
    assert!(ArxModel::from_coefficients(bad).is_err());
    let nan = ArxCoefficients {
        alpha: vec![mat![[f64::NAN]]],
        beta: vec![mat![[1.0]], mat![[1.0]]],
        gamma: vec![],
        eta: vec![],
        coupling: vec![],
        offset: vec![0.0],
    };
    assert!(
        ArxModel::from_coefficients(nan)
            .unwrap_err()
            .to_string()
            .contains("non-finite")
    );
}
