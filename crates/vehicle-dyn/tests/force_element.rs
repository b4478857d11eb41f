//! Force elements (docs/design.md §9.4): evaluated at every substep, internal state integrated.

use vehicle_dyn::road::{SineRoad, WheelInputs};
use vehicle_dyn::{
    ElementState, ForceElement, FullCar, FullCarParams, Integrator, Plant, Quantity, QuarterCar,
    QuarterCarParams,
};

/// A linear damper as a force element.
struct Damper(f64);
impl ForceElement for Damper {
    fn evaluate(&self, _s: f64, v: f64, _st: &ElementState, _r: &mut ElementState) -> f64 {
        -self.0 * v
    }
}

/// An element whose state integrates stroke velocity (state = stroke) and time.
struct Integrating {
    state: ElementState,
}
impl ForceElement for Integrating {
    fn state(&self) -> ElementState {
        self.state
    }
    fn set_state(&mut self, s: &ElementState) {
        self.state = *s;
    }
    fn evaluate(&self, _s: f64, v: f64, _st: &ElementState, r: &mut ElementState) -> f64 {
        r[0] = v;
        r[1] = 1.0;
        0.0
    }
}

#[test]
fn damper_element_equals_the_built_in_damper() {
    let p = QuarterCarParams::hmmwv_modified_front();
    let c = p.suspension.wheel_damping_rebound_ns_per_m();
    let mut bare = p.clone();
    bare.suspension.damper_compression_strut_ns_per_m = 0.0;
    bare.suspension.damper_rebound_strut_ns_per_m = 0.0;
    let road = WheelInputs::new(SineRoad::report(), 40.0 / 3.6, 3.3);
    let mut a = QuarterCar::new(&p, Integrator::default()).unwrap();
    let mut b = QuarterCar::new(&bare, Integrator::default()).unwrap();
    let mut d = Damper(c);
    let mut worst: f64 = 0.0;
    for _ in 0..1000 {
        a.step(&road, &[0.0], &mut []).unwrap();
        b.step(&road, &[0.0], &mut [Some(&mut d)]).unwrap();
        for (x, y) in a.state().iter().zip(b.state()) {
            worst = worst.max((x - y).abs());
        }
        let fe = b.quantity(Quantity::ElementForce(0)).unwrap();
        assert!((fe + c * b.stroke_velocity_mps(0).unwrap()).abs() <= 1e-9 * c);
    }
    println!("damper element vs built-in damper: max state difference {worst:.2e}");
    assert!(worst <= 1e-12);
}

#[test]
fn element_state_is_integrated_at_the_substeps() {
    let p = FullCarParams::hmmwv_modified();
    let road = WheelInputs::new(SineRoad::report(), 50.0 / 3.6, p.wheelbase_m());
    let mut car = FullCar::new(&p, Integrator::new(0.01, 10).unwrap()).unwrap();
    let mut e = Integrating { state: [0.0; 4] };
    for _ in 0..300 {
        car.step(&road, &[0.0; 4], &mut [None, None, Some(&mut e), None])
            .unwrap();
    }
    // ∫ stroke velocity dt = stroke (stroke starts at 0); ∫ 1 dt = t.
    let stroke = car.stroke_m(2).unwrap();
    println!(
        "integrated stroke {:.9} m vs stroke {stroke:.9} m; integrated time {:.12} s",
        e.state[0], e.state[1]
    );
    assert!((e.state[0] - stroke).abs() <= 1e-9);
    assert!((e.state[1] - car.time_s()).abs() <= 1e-12);
    // A wrong number of elements is an error, and the element keeps its state.
    let before = e.state;
    assert!(car.step(&road, &[0.0; 4], &mut [Some(&mut e)]).is_err());
    assert_eq!(e.state, before);
}
