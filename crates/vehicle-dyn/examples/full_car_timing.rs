//! Times the passive 7-DOF HMMWV (modified) over the Perryman 3 surrogate, for
//! `benches/compare_python.py`. Usage: `full_car_timing [ROAD_CSV] [SPEED_KMH] [DISTANCE_M] [REPS]`
//! (defaults: the generated surrogate, 20 km/h, 150 m, 50). Prints `key=value` lines: the
//! median wall time per run, the simulated time, and the final state for a cross-check.

use std::path::Path;
use std::time::Instant;
use vehicle_dyn::road::{TabulatedRoad, WheelInputs, perryman3_surrogate};
use vehicle_dyn::{FullCar, FullCarParams, Integrator, Plant};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().collect();
    let road = match args.get(1) {
        Some(p) if p == "flat" => return flat(),
        Some(p) if p != "-" => TabulatedRoad::from_csv_path(Path::new(p))?,
        _ => perryman3_surrogate(3),
    };
    let kmh: f64 = args.get(2).map_or(Ok(20.0), |s| s.parse())?;
    let dist: f64 = args.get(3).map_or(Ok(150.0), |s| s.parse())?;
    let reps: usize = args.get(4).map_or(Ok(50), |s| s.parse())?;
    let p = FullCarParams::hmmwv_modified();
    let v = kmh / 3.6;
    let wheels = WheelInputs::new(&road, v, p.wheelbase_m()).starting_at(p.wheelbase_m());
    let integ = Integrator::new(0.01, 10)?;
    let n = (dist / v / 0.01).round() as usize;
    let mut car = FullCar::new(&p, integ)?;
    let mut times = Vec::with_capacity(reps);
    for _ in 0..reps {
        car.reset();
        let t0 = Instant::now();
        for _ in 0..n {
            car.step(&wheels, std::hint::black_box(&[0.0; 4]), &mut [])?;
        }
        times.push(t0.elapsed().as_secs_f64());
    }
    times.sort_by(f64::total_cmp);
    let med = times[times.len() / 2];
    let sim = n as f64 * 0.01;
    println!("control_steps={n}");
    println!("substeps={}", n * 10);
    println!("sim_time_s={sim}");
    println!("median_wall_s={med:.9}");
    println!("real_time_factor={:.1}", sim / med);
    println!(
        "final_state={}",
        car.state()
            .iter()
            .map(|x| format!("{x:.15e}"))
            .collect::<Vec<_>>()
            .join(",")
    );
    Ok(())
}

/// The same run on a flat road (isolates the cost of the road lookup).
fn flat() -> Result<(), Box<dyn std::error::Error>> {
    let p = FullCarParams::hmmwv_modified();
    let n = 2700;
    let mut car = FullCar::new(&p, Integrator::new(0.01, 10)?)?;
    let t0 = Instant::now();
    for _ in 0..20 {
        car.reset();
        for _ in 0..n {
            car.step(
                &vehicle_dyn::road::FlatRoad,
                std::hint::black_box(&[1.0; 4]),
                &mut [],
            )?;
        }
    }
    let per = t0.elapsed().as_secs_f64() / 20.0;
    println!(
        "flat road: median_wall_s={per:.9} real_time_factor={:.1}",
        27.0 / per
    );
    Ok(())
}
