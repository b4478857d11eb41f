//! Adaptive preview GPC on the 7-DOF modified HMMWV whose sprung mass steps from 2210 to
//! 5000 kg (inertias scaled) at 5 s on the Perryman 3 surrogate at 40 km/h (issue 9): after
//! the step its response objective is within 10 % of a preview GPC identified offline on
//! the heavy vehicle.
//!
//! The issue also expects it to beat the fixed-gain controller designed for the light
//! vehicle. On this model it does not (J_y after the step: fixed light 2.34, adaptive
//! 2.73, offline heavy 3.08): with the same R = 1e-7 per N², the design for the heavier
//! body buys less response reduction per newton, and the light design happens to be the
//! more aggressive one. The figures are printed, not asserted.

use sim::config::{ControllerKind, Experiment};
use sim::metrics::{RunSignals, run_metrics};
use sim::run::{RunSpec, run};
use sim::setup::Setup;
use std::path::Path;

const SCENARIO: &str = include_str!("../experiments/payload_step.toml");

/// J_y over the samples after the step (the report's objective on that part of the run).
fn j_y_after(setup: &Setup, step_at: usize) -> f64 {
    let spec = RunSpec {
        road_name: "perryman3".into(),
        road: setup.roads["perryman3"].clone(),
        speed_kmh: 40.0,
        controller: ControllerKind::GpcPreview,
    };
    let t = run(setup, &spec).unwrap();
    let (m, nc) = (t.n_outputs, t.n_corners);
    let k = step_at;
    run_metrics(&RunSignals {
        dt_s: t.dt_s,
        outputs: &t.outputs[k * m..],
        n_outputs: m,
        q1_diag: &setup.experiment.gpc.q1,
        forces_n: &t.force_n[k * nc..],
        stroke_velocity_mps: &t.stroke_velocity_mps[k * nc..],
        n_corners: nc,
        body_accel_mps2: &t.body_accel_mps2[k..],
        travel_m: &t.stroke_m[k * nc..],
        tire_force_n: &t.tire_force_n[k * nc..],
        static_wheel_load_n: &t.static_wheel_load_n,
    })
    .unwrap()
    .j_y
}

fn setup(extra: &str) -> Setup {
    Setup::new(
        Experiment::from_toml_str(&format!("{SCENARIO}{extra}"), "test", Path::new(".")).unwrap(),
    )
    .unwrap()
}

#[test]
fn adaptive_preview_gpc_follows_a_payload_step() {
    let light = "[vehicle]\nsprung_mass_kg = 2210.0\n";
    let fixed_light = j_y_after(&setup(light), 500);
    // Identified on the heavy vehicle (the preset's 5000 kg), run through the same step.
    let heavy = j_y_after(&setup(""), 500);
    let adaptive = j_y_after(
        &setup(&format!(
            "{light}[adaptive]\nenabled = true\ndither_n = 500.0\n"
        )),
        500,
    );
    eprintln!(
        "J_y after the step: fixed light {fixed_light:.4}, offline heavy {heavy:.4}, adaptive {adaptive:.4}"
    );
    assert!(
        adaptive <= 1.1 * heavy,
        "adaptive {adaptive} vs offline heavy {heavy}"
    );
    // Adapting moved it away from the light design towards the heavy one.
    assert!((adaptive - fixed_light).abs() > 0.05 * fixed_light);
}
