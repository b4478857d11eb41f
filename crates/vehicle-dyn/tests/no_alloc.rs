//! `step` allocates nothing (counted by `allocation_counter`'s global allocator, on the
//! stepping thread only: the test harness's own thread allocates now and then, which made
//! a process-wide count fail spuriously under load).

use vehicle_dyn::road::{WheelInputs, perryman3_surrogate};
use vehicle_dyn::{
    ElementState, ForceElement, FullCar, FullCarParams, Integrator, Plant, QuarterCar, SensorModel,
};

struct Lag(f64);
impl ForceElement for Lag {
    fn state(&self) -> ElementState {
        [self.0, 0.0, 0.0, 0.0]
    }
    fn set_state(&mut self, s: &ElementState) {
        self.0 = s[0];
    }
    fn evaluate(&self, _s: f64, v: f64, st: &ElementState, r: &mut ElementState) -> f64 {
        r[0] = (-2000.0 * v - st[0]) / 0.01;
        st[0]
    }
}

#[test]
fn step_and_measure_do_not_allocate() {
    let p = FullCarParams::hmmwv_modified();
    let road = WheelInputs::new(perryman3_surrogate(3), 40.0 / 3.6, p.wheelbase_m());
    let mut car = FullCar::new(&p, Integrator::default()).unwrap();
    let mut qc = QuarterCar::new(&Default::default(), Integrator::default()).unwrap();
    let sensors = SensorModel::default();
    let mut y = [0.0; 3];
    let mut e0 = Lag(0.0);
    let mut e1 = Lag(0.0);
    let mut d = [[0.0; 4]; 8];
    // The counter counts (else the assertion below could not fail).
    let one = allocation_counter::measure(|| drop(std::hint::black_box(vec![1_u8])));
    assert_eq!(one.count_total, 1);
    let counted = allocation_counter::measure(|| {
        for k in 0..500 {
            car.step(&road, &[100.0; 4], &mut [Some(&mut e0), None, None, None])
                .unwrap();
            qc.step(&road, &[100.0], &mut [Some(&mut e1)]).unwrap();
            sensors.measure(&car, &mut y).unwrap();
            road.preview(k as f64 * 0.01, 0.01, &mut d);
        }
    });
    assert_eq!(counted.count_total, 0, "allocations during stepping");
}

/// The kernel switch (gpc-core's variable): set, the plain build of the passive step runs.
#[test]
fn the_switch_decides_the_passive_build() {
    let forced = std::env::var_os(vehicle_dyn::kernels::PORTABLE_ENV)
        .is_some_and(|v| !v.is_empty() && v != "0")
        || cfg!(feature = "portable");
    #[cfg(target_arch = "x86_64")]
    let has = std::arch::is_x86_feature_detected!("avx");
    #[cfg(not(target_arch = "x86_64"))]
    let has = false;
    assert_eq!(vehicle_dyn::kernels::avx(), has && !forced);
}
