//! Regenerate the shipped road files: `cargo run -p vehicle-dyn --example write_roads -- DIR`
//! (DIR defaults to `roads`). Writes sine.csv, curb.csv and perryman3_surrogate.csv.

use std::path::PathBuf;
use vehicle_dyn::road::{
    CurbRoad, PERRYMAN3_SURROGATE_SEED, RoadProfile, SineRoad, TabulatedRoad, Track,
    perryman3_surrogate,
};

/// Sample an analytic profile at `dx` over [0, length].
fn sample(r: &dyn RoadProfile, length: f64, dx: f64) -> TabulatedRoad {
    let n = (length / dx).round() as usize + 1;
    let x: Vec<f64> = (0..n).map(|i| i as f64 * dx).collect();
    let z: Vec<f64> = x.iter().map(|&xi| r.height_m(Track::Left, xi)).collect();
    TabulatedRoad::new(x, z.clone(), z).expect("valid table")
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let dir = PathBuf::from(std::env::args().nth(1).unwrap_or_else(|| "roads".into()));
    std::fs::create_dir_all(&dir)?;
    std::fs::write(
        dir.join("sine.csv"),
        sample(&SineRoad::report(), 250.0, 0.05).to_csv_string(),
    )?;
    // The curb as a table: the steps become 1 mm ramps (29.999–30.000 m and 39.999–40.000 m);
    // use road::CurbRoad for the true step.
    let c = CurbRoad::report();
    let mut x = vec![0.0, 29.999, 30.0, 39.999, 40.0, 250.0];
    let mut z: Vec<f64> = x.iter().map(|&xi| c.height_m(Track::Left, xi)).collect();
    z[1] = 0.0;
    z[3] = 0.1;
    x.dedup();
    std::fs::write(
        dir.join("curb.csv"),
        TabulatedRoad::new(x, z.clone(), z)?.to_csv_string(),
    )?;
    std::fs::write(
        dir.join("perryman3_surrogate.csv"),
        perryman3_surrogate(PERRYMAN3_SURROGATE_SEED).to_csv_string(),
    )?;
    println!(
        "wrote sine.csv, curb.csv, perryman3_surrogate.csv to {}",
        dir.display()
    );
    Ok(())
}
