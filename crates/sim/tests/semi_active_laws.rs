//! The semi-active GPC laws (issue 19, items 2, 4 and 6): the force models identified on
//! the vehicle that is driven predict it on data they were not fitted to, far better than a
//! model of the passive vehicle does; and the semi-active ride law beats the stock vehicle
//! and skyhook on the same damper, on the full car and the quarter car.

use faer::Mat;
use gpc_core::{ArxSpec, Segment, identify};
use sim::config::{ControllerKind, Experiment};
use sim::identification::{IdData, simulate, simulate_semi_active};
use sim::roads;
use sim::run::{RunSpec, run};
use sim::setup::Setup;
use sim::sweep::trace_metrics;
use std::path::Path;

fn experiment(toml: &str) -> Experiment {
    Experiment::from_toml_str(toml, "test", Path::new(".")).unwrap()
}

/// `1 − ‖y − ŷ‖ / ‖y − ȳ‖` of column `j` from row `from` on (1 − NRMSE).
fn fit(y: &Mat<f64>, yhat: &Mat<f64>, j: usize, from: usize) -> f64 {
    let n = (y.nrows() - from) as f64;
    let mean = (from..y.nrows()).map(|k| y[(k, j)]).sum::<f64>() / n;
    let err: f64 = (from..y.nrows())
        .map(|k| (y[(k, j)] - yhat[(k, j)]).powi(2))
        .sum();
    let var: f64 = (from..y.nrows()).map(|k| (y[(k, j)] - mean).powi(2)).sum();
    1.0 - (err / var).sqrt()
}

/// Fits of each ride output of a model fitted to `train`, on `test`: one-step-ahead
/// prediction and free-run simulation.
fn held_out_ride_fit(train: &IdData, test: &IdData, order: usize) -> (Vec<f64>, Vec<f64>) {
    let (m, rc, rd) = (train.y_ride.ncols(), train.u.ncols(), train.d.ncols());
    let model = identify(
        &ArxSpec::new(order, m, rc).disturbances(rd),
        &[Segment::new(train.u.as_ref(), train.y_ride.as_ref())
            .with_disturbances(train.d.as_ref())],
    )
    .unwrap();
    let data =
        Segment::new(test.u.as_ref(), test.y_ride.as_ref()).with_disturbances(test.d.as_ref());
    let pred = model.predict(&data).unwrap();
    let sim = model.simulate(&data).unwrap();
    (
        (0..m).map(|j| fit(&test.y_ride, &pred, j, 50)).collect(),
        (0..m).map(|j| fit(&test.y_ride, &sim, j, 50)).collect(),
    )
}

/// The ride model identified on the semi-active vehicle (random coil currents, the realised
/// damper force as the input) predicts a second experiment (another seed) one step ahead
/// with a fit (1 − NRMSE) of at least 0.8 on every weighted output (body accelerations and
/// strokes), the floor `docs/semi-active.md` documents; in free run, from the forces and
/// the road alone, its fit is lower (reported, and at least 0.55). The model of the passive
/// vehicle (force on top of its stock dampers) misses the semi-active vehicle's strokes in
/// free run by far more: it assumes a damper that is not there.
#[test]
fn the_model_of_the_driven_vehicle_predicts_it_held_out() {
    let e = experiment(
        "[actuator]\nkind = \"mr-damper\"\n[sweep]\nroads = [\"perryman3\"]\nspeeds_kmh = [40]\n\
         controllers = [\"gpc-ride\"]\n",
    );
    let setup = Setup::new(e.clone()).unwrap();
    let v = &setup.vehicle;
    let l = 2000;
    let dt = e.vehicle.control_period_s;
    let road = roads::build(&e, "perryman3", 40.0 / 3.6 * dt * l as f64 + 4.0).unwrap();
    let train = simulate_semi_active(&e, v, &road, l, 11).unwrap();
    let test = simulate_semi_active(&e, v, &road, l, 12).unwrap();
    let (one_step, fits) = held_out_ride_fit(&train, &test, e.gpc.order);
    println!(
        "held-out fit of the semi-active ride model: one step {one_step:.3?}, free run {fits:.3?}"
    );
    // Weighted outputs: 3 accelerations and 4 strokes (the stroke velocities after them
    // only bound the plan).
    for j in 0..7 {
        assert!(
            one_step[j] >= 0.8,
            "output {j}: held-out one-step fit {:.3}",
            one_step[j]
        );
        assert!(
            fits[j] >= 0.55,
            "output {j}: held-out free-run fit {:.3}",
            fits[j]
        );
    }
    // The passive vehicle's model on the semi-active vehicle's data.
    let mut passive = e.clone();
    passive.identification.samples = l;
    let passive_data = simulate(&passive, v, &road).unwrap();
    let (_, wrong) = held_out_ride_fit(&passive_data, &test, e.gpc.order);
    let worst = wrong.iter().fold(f64::INFINITY, |a, &b| a.min(b));
    println!("the passive vehicle's model on the same data, free run: worst fit {worst:.2e}");
    let worst_wrong = wrong[3..7].iter().fold(f64::INFINITY, |a, &b| a.min(b));
    let worst_right = fits[3..7].iter().fold(f64::INFINITY, |a, &b| a.min(b));
    assert!(
        worst_wrong < worst_right - 0.2,
        "strokes: passive model {worst_wrong:.3}, driven-vehicle model {worst_right:.3}"
    );
}

fn rms_driver(toml: &str, c: ControllerKind) -> f64 {
    let s = Setup::new(experiment(toml)).unwrap();
    let spec = RunSpec {
        road_name: "perryman3".into(),
        road: s.roads["perryman3"].clone(),
        speed_kmh: 40.0,
        controller: c,
    };
    trace_metrics(&s, &run(&s, &spec).unwrap())
        .unwrap()
        .rms_driver_accel_mps2
}

/// Perryman 3 at 40 km/h, 100 m: the semi-active ride law (a model of the MR vehicle, every
/// planned force within the damper's range) and bGPC in damping coefficients each cut the
/// driver's RMS acceleration by at least 15 % against the stock passive vehicle and beat
/// skyhook on the same damper, on both vehicles.
#[test]
fn the_semi_active_gpc_laws_beat_passive_and_skyhook() {
    for (name, vehicle) in [
        ("full car", ""),
        (
            "quarter car",
            "[vehicle]\nmodel = \"quarter-car\"\n[gpc]\nq1 = [1.0, 0.0]\n",
        ),
    ] {
        let sweep = "[sweep]\nroads = [\"perryman3\"]\nspeeds_kmh = [40]\nrun_length_m = 100.0\n";
        let stock = rms_driver(
            &format!("{vehicle}{sweep}controllers = []\n"),
            ControllerKind::Passive,
        );
        let mr = format!(
            "{vehicle}[actuator]\nkind = \"mr-damper\"\n{sweep}controllers = [\"skyhook\", \"gpc-ride\", \"bgpc\"]\n"
        );
        let sky = rms_driver(&mr, ControllerKind::Skyhook);
        let ride = rms_driver(&mr, ControllerKind::GpcRide);
        let bgpc = rms_driver(&mr, ControllerKind::Bgpc);
        println!(
            "{name}: driver RMS accel stock {stock:.4}, skyhook {sky:.4}, GPC ride {ride:.4}, bGPC {bgpc:.4} m/s²"
        );
        for (law, v) in [("GPC ride", ride), ("bGPC", bgpc)] {
            assert!(v <= 0.85 * stock, "{name}: {law} {v} vs stock {stock}");
            assert!(v < sky, "{name}: {law} {v} vs skyhook {sky}");
        }
    }
}

/// The semi-active ride settings stay on the MR damper: the active ride preset keeps its
/// diagonal weights (`[ride] q_accel`, `q_travel`), no driver-point term and no passivity;
/// on the MR damper the law has the driver-point term `q_driver·[1, −x, y]ᵀ[1, −x, y]` added
/// to `semi_active_q_accel`, zero weight on the predicted stroke velocities and sequential
/// passivity.
#[test]
fn semi_active_ride_settings_apply_on_the_mr_damper_only() {
    use gpc_core::control::{PassivityMode, Weight};
    use sim::law::Design;
    let sweep =
        "[sweep]\nroads = [\"perryman3\"]\nspeeds_kmh = [40]\ncontrollers = [\"gpc-ride\"]\n";
    let active = Setup::new(experiment(sweep)).unwrap();
    let Design::Ride(g, c) = active.design(ControllerKind::GpcRide).unwrap() else {
        panic!("not the ride design");
    };
    let r = &active.experiment.ride;
    let mut diag: Vec<f64> = r.q_accel.clone();
    diag.extend([r.q_travel; 4]);
    assert_eq!(g.settings.q1, Weight::Diagonal(diag));
    assert!(c.passivity.is_none());
    let mr = Setup::new(experiment(&format!(
        "[actuator]\nkind = \"mr-damper\"\n{sweep}"
    )))
    .unwrap();
    let Design::Ride(g, c) = mr.design(ControllerKind::GpcRide).unwrap() else {
        panic!("not the ride design");
    };
    let Weight::Full(q) = &g.settings.q1 else {
        panic!(
            "the MR ride law has no driver-point term: {:?}",
            g.settings.q1
        );
    };
    let (x, y) = (
        mr.experiment.metrics.driver_x_m,
        mr.experiment.metrics.driver_y_m,
    );
    let cvec = [1.0, -x, y];
    let qa = &mr.experiment.ride.semi_active_q_accel;
    let w = mr.experiment.ride.semi_active_q_driver;
    for i in 0..3 {
        for j in 0..3 {
            let want = w * cvec[i] * cvec[j] + if i == j { qa[i] } else { 0.0 };
            assert!(
                (q[i][j] - want).abs() < 1e-12,
                "Q[{i}][{j}] = {} vs {want}",
                q[i][j]
            );
        }
    }
    assert_eq!(q.len(), 3 + 4 + 4);
    assert!((7..11).all(|k| q[k][k] == 0.0));
    assert!(matches!(
        c.passivity.as_ref().map(|p| &p.mode),
        Some(PassivityMode::Sequential { .. })
    ));
}

/// bGPC's model is identified on the MR vehicle even when the experiment's actuator is the
/// ideal one (bGPC always drives the damper), and it predicts a held-out experiment one step
/// ahead at ≥ 0.8 on every weighted output (the fit report's `bgpc` entry); the implicit
/// form's model too.
#[test]
fn bgpc_models_the_mr_vehicle_and_fits_held_out() {
    let s = Setup::new(experiment(
        "[sweep]\nroads = [\"perryman3\"]\nspeeds_kmh = [40]\ncontrollers = [\"bgpc\"]\n",
    ))
    .unwrap();
    for name in ["bgpc", "bgpc-implicit"] {
        let f = s.fits.iter().find(|f| f.model == name).unwrap();
        let h = f.held_out.as_ref().unwrap();
        println!("{name}: held-out one-step fit {:.3?}", h.one_step);
        // 3 accelerations and 4 strokes are weighted; the 4 stroke velocities are not.
        assert_eq!(h.one_step.len(), 11);
        for (j, v) in h.one_step[..7].iter().enumerate() {
            assert!(*v >= 0.8, "{name} output {j}: {v:.3}");
        }
    }
    // Identified from the realised damper force with random currents: the model's input is
    // a force (N), its last outputs the stroke velocities.
    let m = s.models.as_ref().unwrap().damper.as_ref().unwrap();
    assert_eq!(m.with_road.n_controls(), 4);
    assert_eq!(m.with_road.n_disturbances(), 4);
    assert_eq!(m.implicit.n_disturbances(), 0);
    assert!(
        m.with_road.metadata().output_names[7..]
            .iter()
            .all(|n| n.starts_with("stroke_velocity"))
    );
}

/// The MR driver loses power 2 s into a bGPC run: the dampers fall to their fail-safe field
/// and the run completes with the body no worse than on the stock dampers' passive run by
/// more than half again (the law keeps planning; the damper simply gives its 0 A force).
#[test]
fn bgpc_with_a_power_loss_stays_bounded() {
    let sweep = "[sweep]\nroads = [\"perryman3\"]\nspeeds_kmh = [40]\nrun_length_m = 100.0\n";
    let stock = rms_driver(
        &format!("{sweep}controllers = []\n"),
        ControllerKind::Passive,
    );
    let lost = rms_driver(
        &format!("{sweep}controllers = [\"bgpc\"]\n[mr_damper]\npower_loss_at_s = 2.0\n"),
        ControllerKind::Bgpc,
    );
    let kept = rms_driver(
        &format!("{sweep}controllers = [\"bgpc\"]\n"),
        ControllerKind::Bgpc,
    );
    println!(
        "driver RMS accel: stock {stock:.4}, bGPC {kept:.4}, bGPC with power lost at 2 s {lost:.4}"
    );
    assert!(
        lost.is_finite() && lost < 1.5 * stock,
        "{lost} vs stock {stock}"
    );
    assert!(
        lost > kept,
        "losing the field should cost: {lost} vs {kept}"
    );
}
