//! The identification experiment of `docs/design.md` §12: the default excitation amplitude makes
//! the actuator-driven response the same order as the road-driven one, and the models
//! identified from it predict the experiment's own outputs.

use sim::config::Experiment;
use sim::identification::{fit, simulate};
use sim::roads;
use sim::vehicle::Vehicle;
use std::path::Path;

fn rms_col(m: &faer::Mat<f64>, c: usize) -> f64 {
    let n = m.nrows();
    ((0..n).map(|k| m[(k, c)].powi(2)).sum::<f64>() / n as f64).sqrt()
}

#[test]
fn default_amplitude_balances_actuator_and_road_response() {
    let e = Experiment::embedded_default();
    let v = Vehicle::from_experiment(&e).unwrap();
    let needed = 40.0 / 3.6 * 0.01 * 400.0 + v.wheelbase_m();
    let p3 = roads::build(&e, "perryman3", needed).unwrap();
    // Actuators only (flat road) and road only (a negligible excitation).
    let act = simulate(&e, &v, &roads::builtin("flat").unwrap()).unwrap();
    let mut quiet = e.clone();
    quiet.identification.amplitude_n = 1e-9;
    let road = simulate(&quiet, &v, &p3).unwrap();
    for (c, name) in ["body accel", "pitch", "roll"].iter().enumerate() {
        let ratio = rms_col(&act.y, c) / rms_col(&road.y, c);
        // "Of the same order": within a factor 3 either way on the dominant outputs.
        if c < 2 {
            assert!(
                ratio > 1.0 / 3.0 && ratio < 3.0,
                "{name}: actuator/road RMS = {ratio}"
            );
        }
    }
}

#[test]
fn identified_models_fit_their_data_and_road_information_helps() {
    let e = Experiment::from_toml_str("", "t", Path::new(".")).unwrap();
    let v = Vehicle::from_experiment(&e).unwrap();
    let needed = 40.0 / 3.6 * 0.01 * 400.0 + v.wheelbase_m();
    let p3 = roads::build(&e, "perryman3", needed).unwrap();
    let data = simulate(&e, &v, &p3).unwrap();
    assert_eq!(data.u.nrows(), 400);
    let m = fit(&e, data).unwrap();
    let fi = &m.implicit.fit_report().unwrap().fit;
    let fd = &m.with_disturbance.fit_report().unwrap().fit;
    // Pitch and roll are predicted well by both; measuring the road improves every output.
    assert!(fi[1] > 0.99 && fi[2] > 0.99, "{fi:?}");
    for j in 0..3 {
        assert!(
            fd[j] > fi[j],
            "output {j}: with road {} vs without {}",
            fd[j],
            fi[j]
        );
    }
    // The report's explicit/preview model size (docs/design.md §5.2).
    assert_eq!(m.with_disturbance.fit_report().unwrap().n_regressors, 96);
}
