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
    // Issue 9's scheme: the switch safeguards of issue 24 off.
    let adaptive = j_y_after(
        &setup(&format!("{light}[adaptive]\nenabled = true\n{ISSUE_9}")),
        500,
    );
    // The default [adaptive] settings: a switch needs closed-loop evidence and is reverted
    // on probation if the measured cost rises, so it adapts more slowly.
    let safe = j_y_after(&setup(&format!("{light}[adaptive]\nenabled = true\n")), 500);
    eprintln!(
        "J_y after the step (R = 1e-8): fixed light {fixed_light:.4}, offline heavy {heavy:.4}, adaptive {adaptive:.4}, with the defaults {safe:.4}"
    );
    assert!(
        adaptive <= 1.1 * heavy,
        "adaptive {adaptive} vs offline heavy {heavy}"
    );
    assert!(
        adaptive < fixed_light,
        "adaptive {adaptive} vs fixed light {fixed_light}"
    );
    assert!(
        safe < 0.5 * fixed_light,
        "defaults: adaptive {safe} vs fixed light {fixed_light}"
    );
}

/// Issue 9's adaptive scheme: no closed-loop test, no probation (issue 24's safeguards).
const ISSUE_9: &str = "closed_loop_margin = 0.0\nrevert_factor = 0.0\n";

/// Neighbouring settings of issue 9's scheme meet both parts too (one setting changed at a
/// time).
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
            &setup(&format!(
                "{light}[adaptive]\nenabled = true\n{ISSUE_9}{change}\n"
            )),
            500,
        );
        eprintln!("{change}: adaptive {adaptive:.4}");
        assert!(
            adaptive <= 1.1 * heavy && adaptive < fixed_light,
            "{change}: adaptive {adaptive}, offline heavy {heavy}, fixed light {fixed_light}"
        );
    }
}

/// Ĵ_y of `controller` on `road` at `speed` for an experiment, fixed and adaptive (the
/// default `[adaptive]` settings).
fn fixed_and_adaptive(
    toml: &str,
    road: &str,
    speed: f64,
    controller: ControllerKind,
) -> (f64, f64) {
    let j = |adaptive: bool| {
        let e = Experiment::from_toml_str(
            &format!(
                "{toml}[sweep]\nroads = [\"{road}\"]\nspeeds_kmh = [{speed}]\ncontrollers = [\"{}\"]\n[adaptive]\nenabled = {adaptive}\n",
                controller.name()
            ),
            "test",
            Path::new("."),
        )
        .unwrap();
        let s = Setup::new(e).unwrap();
        let spec = RunSpec {
            road_name: road.into(),
            road: s.roads[road].clone(),
            speed_kmh: speed,
            controller,
        };
        let t = run(&s, &spec).unwrap();
        let open = run(
            &s,
            &RunSpec {
                controller: ControllerKind::Passive,
                ..spec
            },
        )
        .unwrap();
        let j_y = |t: &sim::trace::Trace| sim::sweep::trace_metrics(&s, t).unwrap().j_y;
        j_y(&t) / j_y(&open)
    };
    (j(false), j(true))
}

/// Issue 24: on the full car, with the default settings, adaptive GPC is never more than
/// 2 % worse than the fixed law, in the cases where issue 9's scheme was worst (13.1 ×,
/// 469 ×, 7.0 × and 23.3 × the fixed law: no change, 6500 kg and 8000 kg payload steps at
/// 3 s, an ISO 8608 class C road turning to class E at 50 m; `docs/adaptive.md`).
#[test]
fn adaptive_gpc_is_never_worse_than_the_fixed_law() {
    let payload = |kg: f64| format!("[payload]\nat_s = 3.0\nsprung_mass_kg = {kg}\n");
    let road_change = "[[road]]\nname = \"isoC\"\niso8608_class = \"C\"\nlength_m = 400.0\n\
        [[road]]\nname = \"isoE\"\niso8608_class = \"E\"\nlength_m = 400.0\nseed = 2\n\
        [road_change]\nat_m = 50.0\nroad = \"isoE\"\n";
    for (what, toml, road, speed, c) in [
        (
            "no change",
            String::new(),
            "sine",
            5.0,
            ControllerKind::GpcImplicit,
        ),
        (
            "6500 kg",
            payload(6500.0),
            "perryman3",
            10.0,
            ControllerKind::GpcImplicit,
        ),
        (
            "8000 kg",
            payload(8000.0),
            "perryman3",
            20.0,
            ControllerKind::GpcImplicit,
        ),
        (
            "8000 kg",
            payload(8000.0),
            "perryman3",
            20.0,
            ControllerKind::GpcPreview,
        ),
        (
            "8000 kg",
            payload(8000.0),
            "perryman3",
            40.0,
            ControllerKind::GpcPreview,
        ),
        (
            "class C to E",
            road_change.to_owned(),
            "isoC",
            5.0,
            ControllerKind::GpcExplicit,
        ),
    ] {
        let (fixed, adaptive) = fixed_and_adaptive(&toml, road, speed, c);
        eprintln!(
            "{what}, {road} {speed} km/h, {}: Ĵ_y fixed {fixed:.4}, adaptive {adaptive:.4}",
            c.name()
        );
        assert!(
            adaptive <= 1.02 * fixed,
            "{what}, {road} {speed} km/h, {}: adaptive {adaptive} vs fixed {fixed}",
            c.name()
        );
    }
}
