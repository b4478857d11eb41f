//! Passive 7-DOF HMMWV, 150 m at 20 km/h on the Perryman 3 surrogate, 1 ms substeps.

use criterion::{Criterion, criterion_group, criterion_main};
use std::hint::black_box;
use vehicle_dyn::road::{WheelInputs, perryman3_surrogate};
use vehicle_dyn::{FullCar, FullCarParams, Integrator, Plant};

fn bench(c: &mut Criterion) {
    let params = FullCarParams::hmmwv_modified();
    let v = 20.0 / 3.6;
    let road = WheelInputs::new(perryman3_surrogate(3), v, params.wheelbase_m())
        .starting_at(params.wheelbase_m());
    let integ = Integrator::new(0.01, 10).unwrap();
    let n_steps = (150.0 / v / 0.01).round() as usize;
    let sim_time_s = n_steps as f64 * 0.01;
    let mut car = FullCar::new(&params, integ).unwrap();
    let mut g = c.benchmark_group("full_car");
    g.bench_function("passive_150m_20kmh_1ms", |b| {
        b.iter(|| {
            car.reset();
            for _ in 0..n_steps {
                car.step(&road, black_box(&[0.0; 4]), &mut []).unwrap();
            }
            black_box(car.state()[0])
        })
    });
    g.finish();
    // Real-time factor from a direct timing of the same run (criterion prints the time):
    // the median of single runs, so that a burst of load on the shared machine moves it
    // as little as it moves criterion's median.
    let mut per_run: Vec<f64> = (0..51)
        .map(|_| {
            let t0 = std::time::Instant::now();
            car.reset();
            for _ in 0..n_steps {
                car.step(&road, black_box(&[0.0; 4]), &mut []).unwrap();
            }
            t0.elapsed().as_secs_f64()
        })
        .collect();
    per_run.sort_by(f64::total_cmp);
    let median = per_run[per_run.len() / 2];
    println!(
        "full_car: {sim_time_s:.2} s simulated ({n_steps} control steps, {} substeps) in {:.3} ms (median of {} runs): {:.0}x real time",
        n_steps * 10,
        median * 1e3,
        per_run.len(),
        sim_time_s / median
    );
}

criterion_group!(benches, bench);
criterion_main!(benches);
