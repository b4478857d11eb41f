//! Static equilibrium, wheel loads and left/right symmetry of the 7-DOF model.

use vehicle_dyn::road::{FlatRoad, SineRoad, WheelInputs};
use vehicle_dyn::{
    FullCar, FullCarParams, GRAVITY_MPS2, Integrator, Plant, Quantity, QuarterCar, QuarterCarParams,
};

#[test]
fn static_wheel_loads_sum_to_weight_and_balance_moments() {
    for p in [
        FullCarParams::hmmwv_basic(),
        FullCarParams::hmmwv_modified(),
    ] {
        let car = FullCar::new(&p, Integrator::default()).unwrap();
        let w: Vec<f64> = (0..4)
            .map(|i| car.static_wheel_load_n(i).unwrap())
            .collect();
        let m = p.sprung_mass_kg + 4.0 * 100.0;
        let total = w.iter().sum::<f64>();
        let rel = (total - m * GRAVITY_MPS2).abs() / (m * GRAVITY_MPS2);
        println!(
            "{}: wheel loads {w:.1?} N, sum rel. error {rel:.2e}",
            p.name
        );
        assert!(rel <= 1e-9);
        // Pitch moment of the sprung weight about the CG vanishes.
        let ws: Vec<f64> = w.iter().map(|wi| wi - 100.0 * GRAVITY_MPS2).collect();
        let moment = p.cg_to_front_axle_m * (ws[0] + ws[1]) - p.cg_to_rear_axle_m * (ws[2] + ws[3]);
        assert!(moment.abs() <= 1e-9 * p.sprung_mass_kg * GRAVITY_MPS2);
        // The wheel loads the plant reports at rest are the static loads.
        for (i, wi) in w.iter().enumerate() {
            assert_eq!(car.wheel_load_n(i), Some(*wi));
        }
    }
}

#[test]
fn starts_at_rest_on_a_flat_road() {
    let mut car = FullCar::new(&FullCarParams::default(), Integrator::default()).unwrap();
    let mut qc = QuarterCar::new(&QuarterCarParams::default(), Integrator::default()).unwrap();
    for _ in 0..200 {
        car.step(&FlatRoad, &[0.0; 4], &mut []).unwrap();
        qc.step(&FlatRoad, &[0.0], &mut []).unwrap();
    }
    assert!(car.state().iter().all(|&v| v == 0.0));
    assert!(qc.state().iter().all(|&v| v == 0.0));
    assert_eq!(car.quantity(Quantity::HeaveAccel), Some(0.0));
}

#[test]
fn symmetric_road_gives_no_roll() {
    let p = FullCarParams::hmmwv_modified();
    let mut car = FullCar::new(&p, Integrator::default()).unwrap();
    let v = 50.0 / 3.6;
    let road = WheelInputs::new(SineRoad::report(), v, p.wheelbase_m());
    let mut max_roll: f64 = 0.0;
    let mut max_pitch: f64 = 0.0;
    for _ in 0..(150.0 / v / 0.01) as usize {
        car.step(&road, &[0.0; 4], &mut []).unwrap();
        max_roll = max_roll.max(car.quantity(Quantity::Roll).unwrap().abs());
        max_roll = max_roll.max(car.quantity(Quantity::RollRate).unwrap().abs());
        max_pitch = max_pitch.max(car.quantity(Quantity::Pitch).unwrap().abs());
    }
    println!(
        "sine road 50 km/h: max |roll|, |roll rate| = {max_roll:e}, max |pitch| = {max_pitch:.4} rad"
    );
    assert!(max_roll <= 1e-12);
    assert!(max_pitch > 1e-3, "the road must excite the car");
}

#[test]
fn bad_inputs_are_errors_not_panics() {
    let mut car = FullCar::new(&FullCarParams::default(), Integrator::default()).unwrap();
    assert!(car.step(&FlatRoad, &[0.0; 3], &mut []).is_err());
    assert!(
        car.step(&FlatRoad, &[0.0, f64::NAN, 0.0, 0.0], &mut [])
            .is_err()
    );
    assert!(car.set_state(&[f64::INFINITY; 14]).is_err());
    assert_eq!(car.quantity(Quantity::Stroke(7)), None);
    let p = FullCarParams {
        sprung_mass_kg: -1.0,
        ..Default::default()
    };
    assert!(FullCar::new(&p, Integrator::default()).is_err());
    assert!(Integrator::new(f64::NAN, 10).is_err());
    assert!(Integrator::new(0.01, 0).is_err());
    let e = FullCarParams::from_toml_str("name = 3", "x.toml").unwrap_err();
    assert!(e.to_string().contains("x.toml"), "{e}");
}
