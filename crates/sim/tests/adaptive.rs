//! Adaptive preview GPC on the 7-DOF modified HMMWV whose sprung mass steps from 2210 to
//! 5000 kg (inertias scaled) at 5 s on the Perryman 3 surrogate at 40 km/h (issue 9, test
//! item 3b), at the design weight R = 1e-8 per N² (`[gpc] r1`): after the step its response
//! objective J_y is within 10 % of a preview GPC identified offline on the heavy vehicle
//! and better than the fixed-gain controller designed for the light vehicle.
//!
//! At the default R = 1e-7 per N² the two parts exclude each other (fixed light 2.34 is
//! below offline heavy 3.08 there; see docs/adaptive.md). At R = 1e-8 (fixed light 0.970,
//! offline heavy 0.286) the adaptive controller with the default `[adaptive]` settings
//! reaches 0.224: it starts its recursive identification from the identification data,
//! validates each candidate on fresh samples and rejects candidates unstable on their own
//! model. It is *below* the heavy design: the closed-loop re-identification gives a better
//! control model than the 400-sample offline fit, on both vehicles.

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
        driver_accel_mps2: &t.driver_accel_mps2[k..],
        stop_force_n: &t.stop_force_n[k * nc..],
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

/// The design weight of the test, per N².
const R: &str = "[gpc]\nr1 = 1e-8\n";

#[test]
fn adaptive_preview_gpc_follows_a_payload_step() {
    let light = format!("[vehicle]\nsprung_mass_kg = 2210.0\n{R}");
    let fixed_light = j_y_after(&setup(&light), 500);
    // Identified on the heavy vehicle (the preset's 5000 kg), run through the same step.
    let heavy = j_y_after(&setup(R), 500);
    // The default [adaptive] settings.
    let adaptive = j_y_after(&setup(&format!("{light}[adaptive]\nenabled = true\n")), 500);
    eprintln!(
        "J_y after the step (R = 1e-8): fixed light {fixed_light:.4}, offline heavy {heavy:.4}, adaptive {adaptive:.4}"
    );
    assert!(
        adaptive <= 1.1 * heavy,
        "adaptive {adaptive} vs offline heavy {heavy}"
    );
    assert!(
        adaptive < fixed_light,
        "adaptive {adaptive} vs fixed light {fixed_light}"
    );
}

/// Neighbouring settings meet both parts too (one setting changed at a time).
#[test]
fn neighbouring_adaptive_settings_also_meet_both_parts() {
    let light = format!("[vehicle]\nsprung_mass_kg = 2210.0\n{R}");
    let fixed_light = j_y_after(&setup(&light), 500);
    let heavy = j_y_after(&setup(R), 500);
    for change in [
        "forgetting = 0.997",
        "forgetting = 0.999",
        "redesign_every = 50",
        "redesign_every = 100",
        "check_every = 5",
        "window = 100",
        "error_trigger = 1.5",
        "validation_samples = 10",
        "validation_margin = 1.1",
    ] {
        let adaptive = j_y_after(
            &setup(&format!("{light}[adaptive]\nenabled = true\n{change}\n")),
            500,
        );
        eprintln!("{change}: adaptive {adaptive:.4}");
        assert!(
            adaptive <= 1.1 * heavy && adaptive < fixed_light,
            "{change}: adaptive {adaptive}, offline heavy {heavy}, fixed light {fixed_light}"
        );
    }
}
