//! Tire lift-off on the report's curb at 80 km/h; a tire never pulls.

use vehicle_dyn::road::{CurbRoad, WheelInputs};
use vehicle_dyn::{
    FullCar, FullCarParams, Integrator, Plant, Quantity, QuarterCar, QuarterCarParams,
};

#[test]
fn quarter_car_lifts_off_the_curb_and_never_pulls() {
    let p = QuarterCarParams::hmmwv_modified_front();
    let v = 80.0 / 3.6;
    let road = WheelInputs::new(CurbRoad::report(), v, 3.3);
    // Observe at every 1 ms substep: control period 1 ms, one substep.
    let mut qc = QuarterCar::new(&p, Integrator::new(1e-3, 1).unwrap()).unwrap();
    let w = qc.static_wheel_load_n(0).unwrap();
    let (mut airborne, mut min_load, mut max_load) = (0usize, f64::INFINITY, 0.0f64);
    let n = (60.0 / v / 1e-3) as usize;
    for _ in 0..n {
        qc.step(&road, &[0.0], &mut []).unwrap();
        let load = qc.wheel_load_n(0).unwrap();
        let ft = qc.tire_force_n(0).unwrap();
        assert!(
            load >= 0.0 && ft >= -w,
            "tire pulls: load {load}, dynamic force {ft}"
        );
        if load == 0.0 {
            airborne += 1;
            // In the air the wheel is above the road (tire spring extended beyond static).
            let gap = qc.quantity(Quantity::WheelHeave(0)).unwrap()
                - qc.quantity(Quantity::RoadHeight(0)).unwrap();
            assert!(gap > 0.0);
        }
        min_load = min_load.min(load);
        max_load = max_load.max(load);
    }
    println!(
        "curb at 80 km/h: airborne {airborne} ms, min load {min_load} N, max load {max_load:.0} N (static {w:.0} N)"
    );
    assert!(airborne > 0, "no lift-off");
    assert_eq!(min_load, 0.0);
}

#[test]
fn full_car_lifts_off_the_curb() {
    let p = FullCarParams::hmmwv_modified();
    let v = 80.0 / 3.6;
    let road = WheelInputs::new(CurbRoad::report(), v, p.wheelbase_m());
    let mut car = FullCar::new(&p, Integrator::new(1e-3, 1).unwrap()).unwrap();
    let mut airborne = [0usize; 4];
    for _ in 0..(60.0 / v / 1e-3) as usize {
        car.step(&road, &[0.0; 4], &mut []).unwrap();
        for i in 0..4 {
            let load = car.wheel_load_n(i).unwrap();
            assert!(load >= 0.0);
            if load == 0.0 {
                airborne[i] += 1;
            }
        }
    }
    println!("full car, curb at 80 km/h: airborne ms per tire FL FR RL RR {airborne:?}");
    assert!(airborne.iter().all(|&a| a > 0));
    assert_eq!(airborne[0], airborne[1]);
}
