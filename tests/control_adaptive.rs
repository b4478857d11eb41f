//! Adaptive GPC (issue 9): recovery of the prediction error after a sprung-mass step on
//! the linear quarter car, no redesign from data that are not persistently exciting, a
//! seeded identification that starts from the offline data, the closed-loop stability
//! test on candidates, and a bumpless switch of gains.

use faer::Mat;
use gpc_core::control::{
    AdaptiveEvent, AdaptiveGpc, AdaptiveSettings, GpcController, GpcGains, GpcSettings, Variant,
    WarmUp, Weight,
};
use gpc_core::{ArxSpec, Segment, identify};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};
use ridectl_workspace::{StateSpace, quarter_car};

const P: usize = 4;

fn car(ms: f64) -> StateSpace {
    quarter_car(ms, 40.0, 16_000.0, 1_000.0, 160_000.0, 0.01, 10)
}

fn spec() -> ArxSpec {
    ArxSpec::new(P, 2, 1).disturbances(1)
}

fn settings() -> GpcSettings {
    GpcSettings::default()
        .variant(Variant::Explicit)
        .horizons(8, 8, 0)
        .q1(Weight::Diagonal(vec![1.0, 0.0]))
        .r1_scalar(1e-5)
        .warm_up(WarmUp::ZeroHistory)
}

/// A rough random road: leaky random walk, m.
struct Road {
    z: f64,
    rng: ChaCha8Rng,
}

impl Road {
    fn next(&mut self) -> f64 {
        let n = Normal::new(0.0, 0.002).unwrap();
        self.z = 0.98 * self.z + n.sample(&mut self.rng);
        self.z
    }
}

/// Offline identification data on the light car with random actuator forces: (u, y, d).
fn identification_data() -> (Mat<f64>, Mat<f64>, Mat<f64>) {
    let plant = car(250.0);
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let mut road = Road {
        z: 0.0,
        rng: ChaCha8Rng::seed_from_u64(4),
    };
    let n = Normal::new(0.0, 300.0).unwrap();
    let l = 600;
    let u = Mat::from_fn(l, 1, |_, _| n.sample(&mut rng));
    let d = Mat::from_fn(l, 1, |_, _| road.next());
    let y = plant.simulate(&u, &d);
    (u, y, d)
}

/// The model identified offline on [`identification_data`].
fn initial_model() -> gpc_core::ArxModel {
    let (u, y, d) = identification_data();
    identify(
        &spec(),
        &[Segment::new(u.as_ref(), y.as_ref()).with_disturbances(d.as_ref())],
    )
    .unwrap()
}

#[test]
fn prediction_error_recovers_within_5_s_after_a_mass_step() {
    let adaptive = AdaptiveSettings {
        gpc: settings(),
        dither_std: 100.0,
        dither_seed: 9,
        // 18 regressors (p = 4) need far less memory than the report's 96: 1 s.
        forgetting: 0.99,
        ..AdaptiveSettings::default()
    };
    let mut ctl = AdaptiveGpc::new(initial_model(), spec(), adaptive).unwrap();
    let mut plant = car(250.0);
    let mut x = Mat::<f64>::zeros(4, 1);
    let mut road = Road {
        z: 0.0,
        rng: ChaCha8Rng::seed_from_u64(5),
    };
    let (mut y_prev, mut d_prev) = (vec![0.0; 2], vec![0.0]);
    let step_at = 3000; // 30 s on the light car, then 250 → 400 kg
    let mut history = Vec::new();
    let mut redesigns_before = 0;
    let (mut sensor, noise) = (ChaCha8Rng::seed_from_u64(6), Normal::new(0.0, 1.0).unwrap());
    for k in 0..step_at + 1500 {
        if k == step_at {
            plant = car(400.0);
            redesigns_before = ctl.redesigns();
        }
        let u = ctl.step(&y_prev, &d_prev, &[]).unwrap()[0];
        let d = road.next();
        // Sensor noise (0.01 m/s², 0.1 mm) sets the floor the prediction error returns to.
        y_prev = plant.step(&mut x, &[u], &[d]);
        y_prev[0] += 0.01 * noise.sample(&mut sensor);
        y_prev[1] += 1e-4 * noise.sample(&mut sensor);
        d_prev = vec![d];
        if matches!(ctl.last_event(), AdaptiveEvent::None) {
            continue;
        }
        history.push((k, ctl.prediction_rms()));
    }
    let pre: Vec<f64> = history
        .iter()
        .filter(|(k, _)| (step_at - 500..step_at).contains(k))
        .map(|h| h.1)
        .collect();
    let pre = pre.iter().sum::<f64>() / pre.len() as f64;
    let after: Vec<(usize, f64)> = history
        .iter()
        .copied()
        .filter(|(k, _)| *k >= step_at)
        .collect();
    let peak = after.iter().map(|h| h.1).fold(0.0, f64::max);
    assert!(
        peak > 2.0 * pre,
        "the mass step must matter: peak {peak:e} vs pre {pre:e}"
    );
    let recovered = after
        .iter()
        .skip_while(|h| h.1 <= 2.0 * pre) // before the error has grown
        .find(|h| h.1 <= 2.0 * pre)
        .map(|h| h.0 - step_at);
    let recovered = recovered.expect("the prediction error never came back");
    println!(
        "prediction error: pre-step {pre:.3e}, peak {peak:.3e}, back within 2x after {:.2} s",
        recovered as f64 * 0.01
    );
    assert!(
        recovered <= 500,
        "recovered after {} s",
        recovered as f64 * 0.01
    );
    assert!(ctl.redesigns() > redesigns_before);
    // The adapted model knows the heavier body: the direct force-to-acceleration term
    // β0 = 1/m_s (outputs: acceleration in m/s²).
    let b0 = ctl.model().beta(0)[(0, 0)];
    println!("adapted β0 = {b0:.4e} (1/400 kg = {:.4e})", 1.0 / 400.0);
    assert!(
        (b0 - 1.0 / 400.0).abs() < 0.1 / 400.0,
        "β0 = {b0}, 1/400 = {}",
        1.0 / 400.0
    );
}

#[test]
fn no_redesign_from_zero_or_constant_data_and_gains_are_kept() {
    for level in [0.0, 0.05] {
        let s = AdaptiveSettings {
            gpc: settings(),
            ..AdaptiveSettings::default()
        };
        let mut ctl = AdaptiveGpc::new(initial_model(), spec(), s).unwrap();
        let before = ctl.controller().export().clone();
        let mut failed = 0;
        for _ in 0..1000 {
            // A vehicle at rest on a flat (or constant) road: nothing excites the inputs.
            ctl.step(&[0.0, 0.0], &[level], &[]).unwrap();
            ctl.set_applied(&[0.0]).unwrap();
            match ctl.last_event() {
                AdaptiveEvent::KeptEstimateFailed(_) => failed += 1,
                AdaptiveEvent::Redesigned => panic!("redesigned from unexciting data"),
                _ => {}
            }
        }
        assert_eq!(ctl.redesigns(), 0);
        assert!(failed >= 4, "{failed} failed redesigns flagged");
        assert_eq!(ctl.controller().export(), &before, "gains changed");
    }
}

#[test]
fn switching_gains_is_bumpless() {
    let model = initial_model();
    let g1 = GpcGains::new(&model, &settings()).unwrap();
    let g2 = GpcGains::new(&model, &settings().r1_scalar(1e-4)).unwrap();
    let mut a = GpcController::new(g1);
    let mut b = GpcController::new(g2.clone());
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    let n = Normal::new(0.0, 1.0).unwrap();
    for _ in 0..20 {
        let (y, d, u) = (
            [n.sample(&mut rng), n.sample(&mut rng)],
            [n.sample(&mut rng)],
            [n.sample(&mut rng)],
        );
        a.step(&y, &d, &[]).unwrap();
        b.step(&y, &d, &[]).unwrap();
        a.set_applied(&u).unwrap();
        b.set_applied(&u).unwrap();
    }
    let mut switched = a.with_gains(g2).unwrap();
    let (y, d) = ([0.3, -0.01], [0.02]);
    let us = switched.step(&y, &d, &[]).unwrap()[0];
    let ub = b.step(&y, &d, &[]).unwrap()[0];
    // The switched controller commands exactly what the new law asks on the same past.
    assert_eq!(us, ub);
}

#[test]
fn seeded_identification_starts_from_the_offline_data() {
    let (u, y, d) = identification_data();
    let data = Segment::new(u.as_ref(), y.as_ref()).with_disturbances(d.as_ref());
    let s = AdaptiveSettings {
        gpc: settings(),
        redesign_every: 25,
        ..AdaptiveSettings::default()
    };
    let initial = initial_model();
    let mut ctl = AdaptiveGpc::new(initial.clone(), spec(), s).unwrap();
    ctl.seed(&data).unwrap();
    // At rest, the closed-loop samples carry no information: unseeded, every estimate
    // fails (see above); seeded, the estimate is the offline one and it is switched to.
    for _ in 0..300 {
        ctl.step(&[0.0, 0.0], &[0.0], &[]).unwrap();
        ctl.set_applied(&[0.0]).unwrap();
        assert!(!matches!(
            ctl.last_event(),
            AdaptiveEvent::KeptEstimateFailed(_)
        ));
    }
    assert!(ctl.redesigns() > 0);
    let (b0, b0_offline) = (ctl.model().beta(0)[(0, 0)], initial.beta(0)[(0, 0)]);
    assert!(
        (b0 - b0_offline).abs() < 1e-6 * b0_offline.abs(),
        "β0 {b0} vs offline {b0_offline}"
    );
    // Data of other channels are refused.
    let bad = Mat::<f64>::zeros(50, 2);
    assert!(ctl.seed(&Segment::new(bad.as_ref(), y.as_ref())).is_err());
}

#[test]
fn candidates_unstable_on_their_own_model_are_rejected() {
    let (u, y, d) = identification_data();
    for (radius, expect_redesign) in [(1e-6, false), (f64::INFINITY, true)] {
        let s = AdaptiveSettings {
            gpc: settings(),
            redesign_every: 25,
            validation_samples: 0,
            max_closed_loop_radius: radius,
            ..AdaptiveSettings::default()
        };
        let mut ctl = AdaptiveGpc::new(initial_model(), spec(), s).unwrap();
        let mut unstable = 0;
        // Replay the (exciting) identification data as if measured in closed loop.
        for k in 0..u.nrows() {
            ctl.step(&[y[(k, 0)], y[(k, 1)]], &[d[(k, 0)]], &[])
                .unwrap();
            ctl.set_applied(&[u[(k, 0)]]).unwrap();
            if let AdaptiveEvent::KeptUnstable { radius: r } = ctl.last_event() {
                assert!(*r >= 1e-6);
                unstable += 1;
            }
        }
        if expect_redesign {
            assert!(ctl.redesigns() > 0);
            assert_eq!(unstable, 0);
        } else {
            assert_eq!(ctl.redesigns(), 0);
            assert!(unstable > 0);
        }
    }
}

/// Issue 24's closed-loop test: the gains that made a record, closed around any plant
/// model with that model's residuals as its output disturbance, reproduce the record, so
/// their predicted cost is the recorded one (here on the identified model and on a model of
/// another vehicle); other gains give another cost; a window of other channels is refused.
#[test]
fn predicted_closed_loop_cost_reproduces_the_record_of_its_own_gains() {
    use gpc_core::control::predicted_closed_loop_cost;
    let model = initial_model();
    let gains = GpcGains::new(&model, &settings()).unwrap();
    let mut ctl = GpcController::new(gains.clone());
    let plant = car(250.0);
    let mut x = Mat::<f64>::zeros(plant.a.nrows(), 1);
    let mut road = Road {
        z: 0.0,
        rng: ChaCha8Rng::seed_from_u64(9),
    };
    let l = 200;
    let (mut u, mut y, mut d) = (Mat::zeros(l, 1), Mat::zeros(l, 2), Mat::zeros(l, 1));
    for k in 0..l {
        d[(k, 0)] = road.next();
        if k > 0 {
            u[(k, 0)] = ctl
                .step(&[y[(k - 1, 0)], y[(k - 1, 1)]], &[d[(k - 1, 0)]], &[])
                .unwrap()[0];
        }
        let yk = plant.step(&mut x, &[u[(k, 0)]], &[d[(k, 0)]]);
        y[(k, 0)] = yk[0];
        y[(k, 1)] = yk[1];
    }
    // Settings' weights: Q₁ = diag(1, 0), R₁ = 1e-5; summed from sample p.
    let recorded: f64 = (P..l)
        .map(|k| y[(k, 0)].powi(2) + 1e-5 * u[(k, 0)].powi(2))
        .sum();
    let on_own = predicted_closed_loop_cost(&model, &gains, &u, &y, &d).unwrap();
    assert!(
        (on_own / recorded - 1.0).abs() < 1e-9,
        "{on_own} vs recorded {recorded}"
    );
    // A model of the heavy car.
    let heavy = car(400.0);
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    let n = Normal::new(0.0, 300.0).unwrap();
    let uh = Mat::from_fn(600, 1, |_, _| n.sample(&mut rng));
    let dh = Mat::from_fn(600, 1, |_, _| road.next());
    let yh = heavy.simulate(&uh, &dh);
    let other = identify(
        &spec(),
        &[Segment::new(uh.as_ref(), yh.as_ref()).with_disturbances(dh.as_ref())],
    )
    .unwrap();
    let on_other = predicted_closed_loop_cost(&other, &gains, &u, &y, &d).unwrap();
    assert!(
        (on_other / recorded - 1.0).abs() < 1e-6,
        "{on_other} vs recorded {recorded}"
    );
    let soft = GpcGains::new(&model, &settings().r1_scalar(1e-2)).unwrap();
    let j_soft = predicted_closed_loop_cost(&model, &soft, &u, &y, &d).unwrap();
    assert!(
        (j_soft / recorded - 1.0).abs() > 1e-3,
        "{j_soft} vs {recorded}"
    );
    let wrong = Mat::<f64>::zeros(l, 3);
    assert!(predicted_closed_loop_cost(&model, &gains, &u, &wrong, &d).is_err());
}
