//! `ridectl damper characterize`: the software dyno of mr-damper on the HMMWV preset, as a
//! force–velocity table per coil current, CSV files and an SVG plot.

use crate::error::SimError;
use crate::output::write_atomic;
use crate::plots::{Figure, Series, render_svg};
use mr_damper::characterize::{CycleResult, SineTest, run_sine};
use std::path::{Path, PathBuf};

/// What a characterisation wrote.
#[derive(Debug, Clone)]
pub struct Characterization {
    /// A printable summary table.
    pub table: Vec<String>,
    /// Files written.
    pub written: Vec<PathBuf>,
}

/// Runs sinusoidal stroke tests of amplitude `amplitude_m` (m) at `frequency_hz` (Hz) at
/// each coil current (A) on the HMMWV bidirectional damper, writes `damper_cycles.csv`
/// (one summary row per current), `damper_loops.csv` (force, stroke and velocity over
/// the recorded cycle) and `damper_force_velocity.svg` into `out`.
///
/// # Errors
/// Invalid test parameters (named by mr-damper), or writing fails.
pub fn characterize(
    out: &Path,
    currents_a: &[f64],
    amplitude_m: f64,
    frequency_hz: f64,
) -> Result<Characterization, SimError> {
    let d = mr_damper::presets::hmmwv_bidirectional();
    let err = |source| SimError::Damper {
        run: "damper characterize".into(),
        source,
    };
    let mut results: Vec<CycleResult> = Vec::new();
    for &i in currents_a {
        results.push(run_sine(&d, &SineTest::new(amplitude_m, frequency_hz, i)).map_err(err)?);
    }
    let mut table = vec![format!(
        "HMMWV bidirectional PM MR damper, stroke {:.1} mm at {frequency_hz} Hz (peak velocity {:.3} m/s)",
        amplitude_m * 1e3,
        2.0 * std::f64::consts::PI * frequency_hz * amplitude_m
    )];
    table.push(format!(
        "{:>10} {:>12} {:>12} {:>14}",
        "current A", "F min N", "F max N", "energy J/cycle"
    ));
    let mut cycles = format!("{}\n", CycleResult::csv_summary_header());
    let mut loops = format!(
        "current_a,{}\n",
        mr_damper::characterize::LoopSample::csv_header()
    );
    let mut series = Vec::new();
    for r in &results {
        table.push(format!(
            "{:>10.3} {:>12.1} {:>12.1} {:>14.2}",
            r.test.current_a, r.min_force_n, r.max_force_n, r.energy_dissipated_j
        ));
        cycles.push_str(&r.csv_summary_row());
        cycles.push('\n');
        for s in &r.samples {
            loops.push_str(&format!("{},{}\n", r.test.current_a, s.csv_row()));
        }
        series.push(Series::new(
            format!("{:.2} A", r.test.current_a),
            r.samples.iter().map(|s| s.stroke_velocity_mps).collect(),
            r.samples.iter().map(|s| s.force_n).collect(),
        ));
    }
    let mut fig = Figure::new(
        "HMMWV bidirectional MR damper: force against stroke velocity",
        "stroke velocity (m/s)",
        "damper force (N)",
    );
    fig.series = series;
    let svg = render_svg(&fig).map_err(|e| SimError::Output {
        path: out.join("damper_force_velocity.svg"),
        message: e.to_string(),
    })?;
    let files = [
        ("damper_cycles.csv", cycles),
        ("damper_loops.csv", loops),
        ("damper_force_velocity.svg", svg),
    ];
    let mut written = Vec::new();
    for (name, text) in files {
        let p = out.join(name);
        write_atomic(&p, text.as_bytes())?;
        written.push(p);
    }
    Ok(Characterization { table, written })
}
