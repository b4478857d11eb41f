//! The semi-active vehicle's model (issue 19, item 0): the MR damper acts along the strut at
//! the vehicle's motion ratio, so at 0 A it reproduces the stock damper it was designed to
//! replace, and the plant's substep resolves the damper's steepest slope.

use sim::config::{ControllerKind, Experiment};
use sim::mr_element::MrElement;
use sim::run::{RunSpec, run};
use sim::setup::Setup;
use sim::sweep::trace_metrics;
use std::path::Path;
use vehicle_dyn::{ForceElement, QuarterCarParams};

/// At 0 A (the permanent magnet's fail-safe field) and the design point, 0.5 m/s at the
/// strut, the damper's force at the wheel equals the stock front damper's at the wheel
/// (strut rate × motion ratio² × wheel velocity) within 2 %.
#[test]
fn fail_safe_damper_matches_the_stock_damper_at_the_wheel() {
    let s = QuarterCarParams::hmmwv_modified_front().suspension;
    let r = s.motion_ratio;
    let v_wheel = 0.5 / r;
    let mut e = MrElement::hmmwv(0.0).with_motion_ratio(r);
    // Run the hysteresis state to its steady value at this constant velocity.
    let mut st = e.state();
    let mut rate = [0.0; 4];
    for _ in 0..200_000 {
        e.evaluate(0.0, v_wheel, &st, &mut rate);
        for k in 0..4 {
            st[k] += 1e-6 * rate[k];
        }
    }
    e.set_state(&st);
    let f = e.evaluate(0.0, v_wheel, &st, &mut rate);
    let stock = -s.damper_rebound_strut_ns_per_m * r * r * v_wheel;
    assert!(
        ((f - stock) / stock).abs() < 0.02,
        "MR at 0 A: {f:.1} N at the wheel, stock damper {stock:.1} N"
    );
}

fn rms_accel(substeps: usize) -> (f64, usize) {
    let e = Experiment::from_toml_str(
        &format!(
            "[vehicle]\nsubsteps = {substeps}\n[actuator]\nkind = \"mr-damper\"\n\
             [sweep]\nroads = [\"perryman3\"]\nspeeds_kmh = [40]\ncontrollers = [\"skyhook\"]\n\
             run_length_m = 60.0\n"
        ),
        "test",
        Path::new("."),
    )
    .unwrap();
    let s = Setup::new(e).unwrap();
    let n = s
        .vehicle
        .semi_active_integrator(&s.vehicle.params)
        .substeps();
    let spec = RunSpec {
        road_name: "perryman3".into(),
        road: s.roads["perryman3"].clone(),
        speed_kmh: 40.0,
        controller: ControllerKind::Skyhook,
    };
    let t = run(&s, &spec).unwrap();
    (trace_metrics(&s, &t).unwrap().rms_body_accel_mps2, n)
}

/// The semi-active plant takes the substeps the damper's slope needs (15 at 10 ms, not the
/// configured 10), and halving the step from there changes a semi-active run's RMS body
/// acceleration by under 0.5 %.
#[test]
fn the_semi_active_substep_resolves_the_damper() {
    let (a, n) = rms_accel(10);
    assert_eq!(n, 15, "substeps chosen for the MR damper");
    let (b, m) = rms_accel(2 * n);
    assert_eq!(m, 2 * n);
    assert!(
        ((a - b) / b).abs() < 0.005,
        "RMS accel {a} at {n} substeps, {b} at {m}"
    );
}
