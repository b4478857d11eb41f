//! The clairvoyant bound: its discrete model against the nonlinear plant, its closed loop
//! against the passive vehicle, and its settings' validation.

use sim::bound::{
    BoundModel, BoundSettings, DiscreteModel, block_lengths, bound_roads, bound_row, run_with,
};
use sim::config::{ControllerKind, Experiment};
use sim::run::{RunSpec, run};
use sim::setup::Setup;
use sim::{ConfigError, SimError};
use std::path::Path;
use vehicle_dyn::road::{FlatRoad, WheelInputs};
use vehicle_dyn::{
    FullCar, FullCarParams, Integrator, Plant, Quantity, SensorChannel, SensorModel,
};

fn setup(text: &str) -> Setup {
    Setup::new(Experiment::from_toml_str(text, "test", Path::new(".")).unwrap()).unwrap()
}

const SINE: &str = "[sweep]\nroads = [\"sine\"]\nspeeds_kmh = [50]\ncontrollers = []\n";

fn rel_err(a: &[f64], b: &[f64]) -> f64 {
    let d: f64 = a.iter().zip(b).map(|(x, y)| (x - y).powi(2)).sum::<f64>();
    let n: f64 = b.iter().map(|y| y * y).sum::<f64>();
    (d / n).sqrt()
}

/// One period of a 2 kN force pulse at each corner from static equilibrium on a flat road
/// (far from the stops): the exact discretisation equals the plant's RK4 step. The plant's
/// dampers are made symmetric (compression rate = rebound rate) because the linear model
/// uses their mean; with the preset's asymmetric dampers the same check is done at 2 %.
#[test]
fn discrete_model_matches_the_plant_one_step() {
    let dt = 0.01;
    let channels = SensorModel {
        channels: vec![
            SensorChannel::new("a", Quantity::HeaveAccel, 1.0),
            SensorChannel::new("s0", Quantity::Stroke(0), 1.0),
        ],
    };
    let preset = FullCarParams::hmmwv_modified();
    let mut symmetric = preset.clone();
    for c in [&mut symmetric.front, &mut symmetric.rear] {
        let s = &mut c.suspension;
        let mean = 0.5 * (s.damper_compression_strut_ns_per_m + s.damper_rebound_strut_ns_per_m);
        s.damper_compression_strut_ns_per_m = mean;
        s.damper_rebound_strut_ns_per_m = mean;
    }
    let road = WheelInputs::new(FlatRoad, 10.0, preset.wheelbase_m());
    for (params, tol) in [(&symmetric, 1e-3), (&preset, 2e-2)] {
        for corner in 0..4 {
            let mut plant = FullCar::new(params, Integrator::new(dt, 10).unwrap()).unwrap();
            let model = DiscreteModel::of(&plant, &channels, dt).unwrap();
            let mut u = [0.0; 4];
            u[corner] = 2000.0;
            plant.step(&road, &u, &mut []).unwrap();
            // And a second period with the force off: the pulse's free response.
            let mut lin = vec![0.0; model.n_states];
            let zero = vec![0.0; model.n_states];
            model.step(&zero, &u, &[0.0; 8], &mut lin);
            let e1 = rel_err(&lin, plant.state());
            assert!(e1 < tol, "corner {corner}: one-step error {e1:e} ≥ {tol:e}");
            // The force pushes the body up at its corner: heave velocity > 0.
            assert!(plant.state()[7] > 0.0 && lin[7] > 0.0);
            plant.step(&road, &[0.0; 4], &mut []).unwrap();
            let mut lin2 = vec![0.0; model.n_states];
            model.step(&lin, &[0.0; 4], &[0.0; 8], &mut lin2);
            let e2 = rel_err(&lin2, plant.state());
            assert!(
                e2 < tol,
                "corner {corner}: free-response error {e2:e} ≥ {tol:e}"
            );
        }
    }
}

#[test]
fn blocks_cover_the_horizon_and_grow() {
    let b = block_lengths(100, 12);
    assert_eq!(b.len(), 12);
    assert_eq!(b.iter().sum::<usize>(), 100);
    assert_eq!(b[0], 1);
    assert!(b.windows(2).all(|w| w[0] <= w[1]), "{b:?}");
    let b = block_lengths(5, 5);
    assert_eq!(b, vec![1; 5]);
}

/// The passive run through the bound's loop is the passive run of `run::run`, bit for bit.
#[test]
fn passive_loop_equals_the_normal_run() {
    let s = setup(SINE);
    let spec = RunSpec {
        road_name: "sine".into(),
        road: s.roads["sine"].clone(),
        speed_kmh: 50.0,
        controller: ControllerKind::Passive,
    };
    let a = run(&s, &spec).unwrap();
    let b = run_with(&s, &spec, None).unwrap().trace;
    assert_eq!(a.body_accel_mps2, b.body_accel_mps2);
    assert_eq!(a.stroke_m, b.stroke_m);
    assert_eq!(a.pitch_rad, b.pitch_rad);
    assert_eq!(a.outputs, b.outputs);
}

/// Sine at 50 km/h: the bound absorbs less power 1 m ahead of the CG than the passive
/// vehicle and keeps the travel within 0.09 m (+ 2 mm for the model's mismatch).
#[test]
fn bound_beats_passive_on_sine_within_travel() {
    let s = setup(SINE);
    let settings = BoundSettings::default();
    let roads = bound_roads(&s, &["sine".into()], &[50.0], &settings).unwrap();
    let spec = RunSpec {
        road_name: "sine".into(),
        road: roads[0].1.clone(),
        speed_kmh: 50.0,
        controller: ControllerKind::Passive,
    };
    let bm = BoundModel::new(&s, &settings).unwrap();
    let passive = run_with(&s, &spec, None).unwrap();
    let bound = run_with(&s, &spec, Some(&bm)).unwrap();
    let p = bound_row(&s, "sine", 50.0, &passive, 1.0).unwrap();
    let b = bound_row(&s, "sine", 50.0, &bound, 1.0).unwrap();
    eprintln!("passive {p:?}\nbound {b:?}");
    assert!(
        b.absorbed_power_front_w < p.absorbed_power_front_w,
        "bound {} W ≥ passive {} W",
        b.absorbed_power_front_w,
        p.absorbed_power_front_w
    );
    assert!(
        b.peak_travel_m <= 0.092,
        "peak travel {} m",
        b.peak_travel_m
    );
    assert!(!b.stop_contact);
    assert_eq!(b.qp_failures, 0);
}

fn field_of(e: SimError) -> String {
    match e {
        SimError::Config(ConfigError::Invalid { field, .. }) => field,
        other => panic!("expected an invalid-field error, got {other}"),
    }
}

#[test]
fn bad_settings_are_refused_with_their_field() {
    let bad = [
        (
            BoundSettings {
                horizon_steps: 0,
                ..BoundSettings::default()
            },
            "bound.horizon_steps",
        ),
        (
            BoundSettings {
                travel_limit_m: -0.05,
                ..BoundSettings::default()
            },
            "bound.travel_limit_m",
        ),
        (
            BoundSettings {
                n_blocks: 200,
                ..BoundSettings::default()
            },
            "bound.n_blocks",
        ),
        (
            BoundSettings {
                force_limit_n: f64::NAN,
                ..BoundSettings::default()
            },
            "bound.force_limit_n",
        ),
    ];
    let s = setup(SINE);
    for (settings, field) in bad {
        let err = settings.validate().unwrap_err();
        assert!(err.to_string().contains(field), "{err}");
        assert_eq!(field_of(BoundModel::new(&s, &settings).unwrap_err()), field);
    }
    BoundSettings::default().validate().unwrap();
}

/// The warm-started active set (KKT verified) gives Clarabel's moves: Sine at 80 km/h,
/// where the travel constraints are active, with and without it.
#[test]
fn warm_active_set_agrees_with_clarabel() {
    let s = setup(
        "[sweep]\nroads = [\"sine\"]\nspeeds_kmh = [80]\ncontrollers = []\nrun_length_m = 70\n",
    );
    let warm = BoundSettings::default();
    let cold = BoundSettings {
        warm_active_set: false,
        ..BoundSettings::default()
    };
    let roads = bound_roads(&s, &["sine".into()], &[80.0], &warm).unwrap();
    let spec = RunSpec {
        road_name: "sine".into(),
        road: roads[0].1.clone(),
        speed_kmh: 80.0,
        controller: ControllerKind::Passive,
    };
    let a = run_with(&s, &spec, Some(&BoundModel::new(&s, &warm).unwrap())).unwrap();
    let b = run_with(&s, &spec, Some(&BoundModel::new(&s, &cold).unwrap())).unwrap();
    assert!(a.warm_solves > 0 && b.warm_solves == 0 && b.qp_solves > a.qp_solves);
    assert_eq!((a.qp_failures, b.qp_failures), (0, 0));
    let worst = a
        .trace
        .force_n
        .iter()
        .zip(&b.trace.force_n)
        .fold(0.0f64, |m, (x, y)| m.max((x - y).abs()));
    // Clarabel stops at its tolerance (1e-7), and the closed loop carries the difference
    // on; the moves agree to 0.5 % of the peak force, the absorbed power to 0.5 %.
    let peak = b.trace.force_n.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    assert!(
        worst < 5e-3 * peak,
        "moves differ by up to {worst} N (peak {peak} N)"
    );
    let pa = bound_row(&s, "sine", 80.0, &a, 1.0).unwrap();
    let pb = bound_row(&s, "sine", 80.0, &b, 1.0).unwrap();
    let rel = (pa.absorbed_power_front_w / pb.absorbed_power_front_w - 1.0).abs();
    assert!(rel < 5e-3, "absorbed power differs by {rel:e}");
}
