//! The ride preset `gpc-ride` in closed loop: the travel bound keeps the wheels off the
//! stops where the same law without it hits them, it beats the passive vehicle at the
//! driver on the Perryman 3 surrogate, and it runs on the quarter car.

use sim::config::{ControllerKind, Experiment};
use sim::run::{RunSpec, run};
use sim::setup::Setup;
use sim::sweep::trace_metrics;
use std::path::Path;

fn setup(text: &str) -> Setup {
    Setup::new(Experiment::from_toml_str(text, "test", Path::new(".")).unwrap()).unwrap()
}

fn metrics(s: &Setup, road: &str, kmh: f64, c: ControllerKind) -> sim::metrics::RunMetrics {
    let spec = RunSpec {
        road_name: road.into(),
        road: s.roads[road].clone(),
        speed_kmh: kmh,
        controller: c,
    };
    let t = run(s, &spec).unwrap();
    trace_metrics(s, &t).unwrap()
}

/// A lighter travel weight lets the unconstrained law run the wheels into the stops on Sine
/// at 80 km/h; the same law with the travel bound stays off them.
#[test]
fn travel_bound_keeps_the_wheels_off_the_stops() {
    let base = "[sweep]\nroads = [\"sine\"]\nspeeds_kmh = [80]\ncontrollers = [\"gpc-ride\"]\n\
                [ride]\nq_travel = 300.0\n";
    let free = setup(&format!("{base}constrain_travel = false\n"));
    let bounded = setup(&format!("{base}constrain_travel = true\n"));
    let clearance = bounded.vehicle.stop_clearance_m();
    let mf = metrics(&free, "sine", 80.0, ControllerKind::GpcRide);
    let mb = metrics(&bounded, "sine", 80.0, ControllerKind::GpcRide);
    assert!(
        mf.stop_contact_fraction() > 0.0 && mf.peak_travel_m > clearance,
        "without the bound: contact {} travel {}",
        mf.stop_contact_fraction(),
        mf.peak_travel_m
    );
    assert_eq!(
        mb.stop_contact_fraction(),
        0.0,
        "travel {}",
        mb.peak_travel_m
    );
    assert!(mb.peak_travel_m < clearance, "travel {}", mb.peak_travel_m);
}

/// At 40 km/h on the Perryman 3 surrogate the ride preset absorbs at most 0.4 × the passive
/// vehicle's power at the driver, with no more stop contact.
#[test]
fn ride_preset_beats_passive_on_perryman3() {
    let s = setup(
        "[sweep]\nroads = [\"perryman3\"]\nspeeds_kmh = [40]\ncontrollers = [\"gpc-ride\"]\n",
    );
    let p = metrics(&s, "perryman3", 40.0, ControllerKind::Passive);
    let r = metrics(&s, "perryman3", 40.0, ControllerKind::GpcRide);
    assert!(
        r.absorbed_power_w <= 0.4 * p.absorbed_power_w,
        "gpc-ride {} W vs passive {} W",
        r.absorbed_power_w,
        p.absorbed_power_w
    );
    assert!(r.stop_contact_fraction() <= p.stop_contact_fraction());
}

/// The quarter car: the same preset (body acceleration and stroke) beats passive there too.
#[test]
fn ride_preset_runs_on_the_quarter_car() {
    let s = setup(
        "[vehicle]\nmodel = \"quarter-car\"\n[gpc]\nq1 = [1.0, 100.0]\n[sweep]\nroads = [\"perryman3\"]\nspeeds_kmh = [40]\n\
         controllers = [\"gpc-ride\"]\n[ride]\nq_accel = [1.0]\n",
    );
    let p = metrics(&s, "perryman3", 40.0, ControllerKind::Passive);
    let r = metrics(&s, "perryman3", 40.0, ControllerKind::GpcRide);
    assert!(
        r.absorbed_power_w < 0.5 * p.absorbed_power_w,
        "gpc-ride {} W vs passive {} W",
        r.absorbed_power_w,
        p.absorbed_power_w
    );
    assert!(r.peak_travel_m < s.vehicle.stop_clearance_m());
}
