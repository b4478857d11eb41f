//! `step` allocates nothing (counted with a global allocator, on the stepping thread only:
//! the test harness's own thread allocates now and then, which made a process-wide count
//! fail spuriously under load).

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::sync::atomic::{AtomicUsize, Ordering};
use vehicle_dyn::road::{WheelInputs, perryman3_surrogate};
use vehicle_dyn::{
    ElementState, ForceElement, FullCar, FullCarParams, Integrator, Plant, QuarterCar, SensorModel,
};

struct Counting;
static ALLOCS: AtomicUsize = AtomicUsize::new(0);
thread_local! {
    /// Whether this thread's allocations are counted (constant-initialised, so reading it
    /// inside the allocator allocates nothing).
    static WATCHED: Cell<bool> = const { Cell::new(false) };
}
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, l: Layout) -> *mut u8 {
        if WATCHED.with(Cell::get) {
            ALLOCS.fetch_add(1, Ordering::SeqCst);
        }
        unsafe { System.alloc(l) }
    }
    unsafe fn dealloc(&self, p: *mut u8, l: Layout) {
        unsafe { System.dealloc(p, l) }
    }
}
#[global_allocator]
static A: Counting = Counting;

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
    WATCHED.with(|w| w.set(true));
    let before = ALLOCS.load(Ordering::SeqCst);
    for k in 0..500 {
        car.step(&road, &[100.0; 4], &mut [Some(&mut e0), None, None, None])
            .unwrap();
        qc.step(&road, &[100.0], &mut [Some(&mut e1)]).unwrap();
        sensors.measure(&car, &mut y).unwrap();
        road.preview(k as f64 * 0.01, 0.01, &mut d);
    }
    let after = ALLOCS.load(Ordering::SeqCst);
    WATCHED.with(|w| w.set(false));
    assert_eq!(after - before, 0, "allocations during stepping");
}
