//! Contact metrics of whole runs (issue 18, item 6) and the driver point (item 2): the
//! passive HMMWV stays off its stops and on the ground on a gentle road at low speed, and
//! reaches them where the road is hard enough.

use sim::config::{ControllerKind, Experiment};
use sim::metrics::RunMetrics;
use sim::run::{RunSpec, run};
use sim::setup::Setup;
use sim::sweep::trace_metrics;
use std::path::Path;

fn setup(extra: &str) -> Setup {
    let text = format!(
        "[sweep]\nroads = [\"sine\", \"curb\", \"perryman3\"]\nspeeds_kmh = [5]\ncontrollers = [\"passive\"]\n{extra}"
    );
    Setup::new(Experiment::from_toml_str(&text, "test", Path::new(".")).unwrap()).unwrap()
}

fn passive(setup: &Setup, road: &str, speed_kmh: f64) -> (sim::trace::Trace, RunMetrics) {
    let spec = RunSpec {
        road_name: road.into(),
        road: setup.roads[road].clone(),
        speed_kmh,
        controller: ControllerKind::Passive,
    };
    let t = run(setup, &spec).unwrap();
    let m = trace_metrics(setup, &t).unwrap();
    (t, m)
}

#[test]
fn no_stop_contact_or_lift_off_on_a_gentle_road_at_low_speed() {
    let s = setup("");
    for road in ["sine", "perryman3"] {
        let (t, m) = passive(&s, road, 5.0);
        assert_eq!(m.corners.len(), 4);
        assert_eq!(m.stop_contact_fraction(), 0.0, "{road}");
        assert_eq!(m.peak_stop_force_n(), 0.0, "{road}");
        assert_eq!(m.lift_off_fraction(), 0.0, "{road}");
        assert!(t.stop_force_n.iter().all(|&f| f == 0.0));
    }
}

#[test]
fn the_passive_car_reaches_its_stops_and_lifts_a_tire_at_speed() {
    // Measured: the Sine road at 80 km/h puts every corner on a stop 36–45 % of the time
    // and lifts the tires 16–45 % of it; the 0.1 m curb at 80 km/h touches the front stops
    // (1.2 %) and lifts every tire (0.9 %).
    let s = setup("");
    for road in ["sine", "curb"] {
        let (t, m) = passive(&s, road, 80.0);
        assert!(m.stop_contact_fraction() > 0.0, "{road}: {:?}", m.corners);
        assert!(m.peak_stop_force_n() > 1000.0, "{road}: {:?}", m.corners);
        assert!(m.lift_off_fraction() > 0.0, "{road}: {:?}", m.corners);
        // Lift-off is the tire force at its bound: −static load exactly, in the trace.
        let nc = t.n_corners;
        let lifted = (0..t.len() * nc)
            .filter(|&j| t.tire_force_n[j] == -t.static_wheel_load_n[j % nc])
            .count();
        assert!(lifted > 0, "{road}");
        let frac: f64 = m.corners.iter().map(|c| c.lift_off_fraction).sum();
        assert!(
            (frac * t.len() as f64 - lifted as f64).abs() < 1e-6,
            "{road}"
        );
        // The stop force in the trace gives the contact fraction.
        let on_stop = (0..t.len())
            .filter(|&k| t.stop_force_n[k * nc] != 0.0)
            .count();
        assert_eq!(
            on_stop as f64 / t.len() as f64,
            m.corners[0].stop_contact_fraction
        );
    }
}

#[test]
fn the_driver_point_is_configurable_and_the_cg_is_its_origin() {
    // At the CG the driver metrics equal the CG metrics, bit for bit.
    let at_cg = setup("[metrics]\ndriver_x_m = 0.0\ndriver_y_m = 0.0\n");
    let (t, m) = passive(&at_cg, "perryman3", 40.0);
    assert_eq!(t.driver_accel_mps2, t.body_accel_mps2);
    assert_eq!(m.absorbed_power_w, m.absorbed_power_cg_w);
    assert_eq!(m.iso_aw_mps2, m.iso_aw_cg_mps2);
    assert_eq!(m.vdv_mps175, m.vdv_cg_mps175);
    assert_eq!(m.peak_driver_accel_mps2, m.peak_body_accel_mps2);
    // The default point (0.8 m ahead, 0.5 m left) feels the pitch and roll too.
    let (t, m) = passive(&setup(""), "perryman3", 40.0);
    assert_ne!(t.driver_accel_mps2, t.body_accel_mps2);
    assert_ne!(m.absorbed_power_w, m.absorbed_power_cg_w);
}
