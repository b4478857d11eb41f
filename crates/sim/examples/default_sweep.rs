//! Runs the embedded default experiment and prints Ĵ_y, RMS force and power per speed.
//! `cargo run --release -p ridectl-sim --example default_sweep`

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let t0 = std::time::Instant::now();
    let setup = sim::Setup::new(sim::Experiment::embedded_default())?;
    for f in &setup.fits {
        println!("{f:?}");
    }
    let t1 = t0.elapsed();
    let res = sim::sweep::sweep(&setup, &Default::default(), &|_, _| {})?;
    println!(
        "setup {:.3} s, sweep {:.3} s",
        t1.as_secs_f64(),
        t0.elapsed().as_secs_f64() - t1.as_secs_f64()
    );
    for r in sim::sweep::rows(&res) {
        println!(
            "{:>5} {:<14} J_y {:9.4} Ĵ {:6.3} F {:9.1} N P {:9.1} W peakF {:9.1} aw {:6.3} AP {:7.3} W",
            r.speed_kmh,
            r.controller,
            r.j_y,
            r.j_y_hat,
            r.rms_force_n,
            r.rms_power_w,
            r.peak_force_n,
            r.iso_aw_mps2,
            r.absorbed_power_w
        );
    }
    Ok(())
}
