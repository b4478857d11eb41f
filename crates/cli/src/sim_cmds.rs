//! `ridectl sweep`, `run`, `merge`, `roads`, `damper`, `presets`: argument handling over
//! the sim crate (all logic lives there).

use crate::args::{
    DamperArgs, FutureDisturbanceArg, MergeArgs, ReproduceArgs, RoadsArgs, RoadsCommand, RunArgs,
    SweepArgs,
};
use crate::error::CliError;
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use sim::config::{ControllerKind, Experiment};
use sim::merge::MergeError;
use sim::sweep::{Shard, SweepOptions};
use sim::{Setup, SimError};
use std::io::Write;
use std::path::Path;

fn load(config: Option<&Path>) -> Result<Experiment, CliError> {
    Ok(match config {
        Some(p) => Experiment::from_path(p).map_err(SimError::from)?,
        None => Experiment::embedded_default(),
    })
}

fn parse_controllers(flag: &str, names: &[String]) -> Result<Vec<ControllerKind>, CliError> {
    names
        .iter()
        .map(|n| {
            ControllerKind::from_name(n).ok_or_else(|| {
                let all: Vec<&str> = ControllerKind::ALL.iter().map(|c| c.name()).collect();
                CliError::InvalidOption(format!(
                    "{flag}: unknown controller `{n}`; choose from {}",
                    all.join(", ")
                ))
            })
        })
        .collect()
}

fn set_future_disturbance(e: &mut Experiment, f: Option<FutureDisturbanceArg>) {
    use sim::config::FutureDisturbance as F;
    if let Some(f) = f {
        let f = match f {
            FutureDisturbanceArg::Hold => F::Hold,
            FutureDisturbanceArg::Zero => F::Zero,
        };
        e.gpc.future_disturbance = f;
        for o in e.controller.values_mut() {
            o.future_disturbance = None;
        }
    }
}

/// Applies the command-line overrides and re-validates (so a bad override is reported
/// like a bad file field).
fn apply_overrides(
    mut e: Experiment,
    speeds: Option<&[f64]>,
    roads: Option<&[String]>,
    controllers: Option<&[String]>,
    log_speeds: Option<&[f64]>,
) -> Result<Experiment, CliError> {
    if let Some(s) = speeds {
        e.sweep.speeds_kmh = s.to_vec();
    }
    if let Some(r) = roads {
        e.sweep.roads = r.to_vec();
    }
    if let Some(c) = controllers {
        e.sweep.controllers = parse_controllers("--controllers", c)?;
    }
    if let Some(l) = log_speeds {
        e.sweep.log_speeds_kmh = l.to_vec();
    }
    e.validate().map_err(SimError::from)?;
    Ok(e)
}

fn progress_bar(total: usize, quiet: bool) -> ProgressBar {
    let pb = if quiet {
        ProgressBar::hidden()
    } else {
        // indicatif draws nothing when stderr is not a terminal.
        ProgressBar::with_draw_target(Some(total as u64), ProgressDrawTarget::stderr())
    };
    if let Ok(style) = ProgressStyle::with_template(
        "{spinner} {msg} [{wide_bar}] {pos}/{len} groups, {elapsed} (eta {eta})",
    ) {
        pb.set_style(style.progress_chars("=> "));
    }
    pb
}

fn execute(
    e: Experiment,
    out: &Path,
    threads: usize,
    shard: Option<Shard>,
    resume: bool,
    quiet: bool,
    w: &mut dyn Write,
) -> Result<(), CliError> {
    let t0 = std::time::Instant::now();
    let setup = Setup::new(e)?;
    let n_groups = sim::sweep::plan(&setup)
        .iter()
        .enumerate()
        .filter(|(i, _)| shard.is_none_or(|s| s.owns(*i)))
        .count();
    let pb = progress_bar(n_groups, quiet);
    pb.set_message("sweep");
    let opts = SweepOptions {
        threads,
        shard,
        resume_from: resume.then(|| out.to_owned()),
        points_dir: Some(out.to_owned()),
    };
    let results = sim::sweep::sweep(&setup, &opts, &|done, _| pb.set_position(done as u64))?;
    pb.finish_and_clear();
    sim::report::write_all(&setup, &results, out)?;
    let rows = sim::sweep::rows(&results);
    print_table(&setup, &rows, w).map_err(CliError::Print)?;
    writeln!(
        w,
        "\n{} runs in {:.2} s; wrote {}/summary.csv, summary.json, log.mcap, plots/",
        rows.len(),
        t0.elapsed().as_secs_f64(),
        out.display()
    )
    .map_err(CliError::Print)
}

/// The identification fits, the run table and the derived speeds, as `ridectl sweep`
/// prints them.
fn print_table(
    setup: &Setup,
    rows: &[sim::summary::SummaryRow],
    w: &mut dyn Write,
) -> std::io::Result<()> {
    print_fits(setup, w)?;
    print_runs(rows, w)?;
    print_matches(setup, rows, w)?;
    print_limits(setup, rows, w)
}

/// One line per identified model, with its held-out fit.
fn print_fits(setup: &Setup, w: &mut dyn Write) -> std::io::Result<()> {
    for f in &setup.fits {
        writeln!(
            w,
            "identified {:<9}: {} samples, {} regressors, rank {}, cond ≈ {:.2e}, {}, fit {}",
            f.model,
            f.samples,
            f.regressors,
            f.rank,
            f.condition_estimate,
            f.solver,
            f.fit
                .iter()
                .map(|v| format!("{v:.3}"))
                .collect::<Vec<_>>()
                .join(" ")
        )?;
        if let Some(h) = &f.held_out {
            let show = |v: &[f64]| {
                v.iter()
                    .map(|x| {
                        if *x < -9.99 {
                            "<-10".to_owned()
                        } else {
                            format!("{x:.3}")
                        }
                    })
                    .collect::<Vec<_>>()
                    .join(" ")
            };
            writeln!(
                w,
                "  held out (next seed): one-step fit {}; free run {}",
                show(&h.one_step),
                show(&h.free_run)
            )?;
        }
    }
    Ok(())
}

/// The table of runs (one line per road, speed and controller) and its legend.
fn print_runs(rows: &[sim::summary::SummaryRow], w: &mut dyn Write) -> std::io::Result<()> {
    writeln!(
        w,
        "\n{:<10} {:>6} {:<17} {:>10} {:>7} {:>10} {:>10} {:>10} {:>8} {:>8} {:>7}",
        "road",
        "km/h",
        "controller",
        "J_y",
        "Ĵ_y",
        "F rms N",
        "P rms W",
        "F peak N",
        "AP W",
        "AP CG W",
        "peak g"
    )?;
    let g = sim::metrics::STANDARD_GRAVITY_MPS2;
    let mut any_stop = false;
    for r in rows {
        // `*`: the run touched a bump or rebound stop.
        let touched = r.stop_contact_fraction > 0.0;
        any_stop |= touched;
        let name = format!("{}{}", r.controller, if touched { "*" } else { "" });
        writeln!(
            w,
            "{:<10} {:>6} {:<17} {:>10.4} {:>7.3} {:>10.1} {:>10.1} {:>10.1} {:>8.3} {:>8.3} {:>7.3}",
            r.road,
            sim::summary::fmt_speed(r.speed_kmh),
            name,
            r.j_y,
            r.j_y_hat,
            r.rms_force_n,
            r.rms_power_w,
            r.peak_force_n,
            r.absorbed_power_w,
            r.absorbed_power_cg_w,
            r.peak_driver_accel_mps2 / g
        )?;
    }
    writeln!(
        w,
        "AP: absorbed power at the driver (metrics.driver_x_m/y_m) and at the CG; peak g: peak \
         vertical acceleration at the driver"
    )?;
    if any_stop {
        writeln!(
            w,
            "*: the run touched a bump or rebound stop (stop_contact_fraction > 0 in summary.csv)"
        )?;
    }
    Ok(())
}

/// The response-matched runs, if any.
fn print_matches(
    setup: &Setup,
    rows: &[sim::summary::SummaryRow],
    w: &mut dyn Write,
) -> std::io::Result<()> {
    let matched: Vec<_> = rows
        .iter()
        .filter_map(|r| r.response_match.map(|m| (r, m)))
        .collect();
    if let Some((_, first)) = matched.first() {
        writeln!(
            w,
            "
response match (R1 chosen so that J_y matches {} within {:.1} %):",
            first.to.name(),
            100.0 * setup.experiment.response_match.tolerance
        )?;
        for (r, m) in &matched {
            let status = match m.status {
                sim::matching::MatchStatus::Matched => "matched",
                sim::matching::MatchStatus::BoundReached => "BOUND REACHED",
                sim::matching::MatchStatus::RunsExhausted => "RUNS EXHAUSTED",
            };
            writeln!(
                w,
                "  {:<10} {:>6} {:<16} R1 {:<10.3e} J_y/target {:.4} ({} runs, {status})",
                r.road,
                sim::summary::fmt_speed(r.speed_kmh),
                r.controller,
                m.r1,
                m.ratio(),
                m.runs
            )?;
        }
    }
    Ok(())
}

/// The ride-limited and obstacle-limited speeds, if the sweep gives any.
fn print_limits(
    setup: &Setup,
    rows: &[sim::summary::SummaryRow],
    w: &mut dyn Write,
) -> std::io::Result<()> {
    let fmt = |v: Option<f64>, status: &str| {
        v.map_or_else(|| status.to_owned(), |v| format!("{v:.1} km/h"))
    };
    let limits = sim::report::ride_limits(setup, rows).unwrap_or_default();
    if !limits.is_empty() {
        writeln!(
            w,
            "\nride-limited speed (6 W absorbed power; at the driver, at the CG):"
        )?;
        for l in limits {
            writeln!(
                w,
                "  {:<10} {:<16} {:<28} CG {}",
                l.road,
                l.controller,
                fmt(l.speed_kmh, l.status),
                fmt(l.cg_speed_kmh, l.cg_status)
            )?;
        }
    }
    let limits = sim::report::obstacle_limits(setup, rows).unwrap_or_default();
    if !limits.is_empty() {
        writeln!(
            w,
            "\nobstacle-limited speed (2.5 g peak vertical acceleration at the driver):"
        )?;
        for l in limits {
            writeln!(
                w,
                "  {:<10} {:<16} {}",
                l.road,
                l.controller,
                fmt(l.speed_kmh, l.status)
            )?;
        }
    }
    Ok(())
}

/// `ridectl sweep`.
pub fn sweep(a: &SweepArgs, w: &mut dyn Write) -> Result<(), CliError> {
    let mut e = load(a.config.as_deref())?;
    e.adaptive.enabled |= a.adaptive;
    set_future_disturbance(&mut e, a.future_disturbance);
    if let Some(name) = &a.match_response_to {
        e.response_match.to =
            Some(parse_controllers("--match-response-to", std::slice::from_ref(name))?[0]);
    }
    let e = apply_overrides(
        e,
        a.speeds.as_deref(),
        a.roads.as_deref(),
        a.controllers.as_deref(),
        a.log_speeds.as_deref(),
    )?;
    if a.print_config {
        return write!(w, "{}", e.to_toml()).map_err(CliError::Print);
    }
    let shard = match &a.shard {
        Some(s) => Some(Shard::parse(s).ok_or_else(|| {
            CliError::InvalidOption(format!("--shard `{s}`: expected K/N with 1 ≤ K ≤ N"))
        })?),
        None => None,
    };
    execute(e, &a.out, a.threads, shard, a.resume, a.quiet, w)
}

/// `ridectl run`: one road at one speed, every controller, full logs.
pub fn run(a: &RunArgs, w: &mut dyn Write) -> Result<(), CliError> {
    let speeds = [a.speed];
    let roads = a.road.clone().map(|r| vec![r]);
    let mut e = load(a.config.as_deref())?;
    e.adaptive.enabled |= a.adaptive;
    set_future_disturbance(&mut e, a.future_disturbance);
    let e = apply_overrides(
        e,
        Some(&speeds),
        roads.as_deref(),
        a.controllers.as_deref(),
        Some(&speeds),
    )?;
    execute(e, &a.out, 1, None, false, true, w)
}

/// `ridectl merge`.
pub fn merge(a: &MergeArgs, w: &mut dyn Write) -> Result<(), CliError> {
    let groups = sim::merge::merge(&a.dirs, &a.out).map_err(merge_error)?;
    writeln!(
        w,
        "merged {} groups from {} directories into {}",
        groups,
        a.dirs.len(),
        a.out.display()
    )
    .map_err(CliError::Print)
}

/// A merge failure as a CLI error: an unreadable or invalid summary, no directory and a
/// missing shard are the user's (exit code 2); the rest keeps its sim error.
fn merge_error(e: MergeError) -> CliError {
    match e {
        MergeError::Read { path, source } => CliError::ReadInput {
            path: path.display().to_string(),
            source,
        },
        MergeError::Summary { path, source } => {
            CliError::InvalidOption(format!("{}: {source}", path.display()))
        }
        MergeError::Sim(e) => CliError::Sim(e),
        e @ (MergeError::NoDirectories | MergeError::Missing { .. }) => {
            CliError::InvalidOption(format!("merge: {e}"))
        }
    }
}

/// `ridectl roads ...`.
pub fn roads(a: &RoadsArgs, w: &mut dyn Write) -> Result<(), CliError> {
    let p = |e: std::io::Error| CliError::Print(e);
    match &a.command {
        RoadsCommand::List => {
            for (name, what) in sim::roads::BUILTIN_DESCRIPTIONS {
                writeln!(w, "{name:<10} {what}").map_err(p)?;
            }
            writeln!(
                w,
                "\nor any CSV file `distance_m,left_m[,right_m]` (see roads/README.md)"
            )
            .map_err(p)?;
        }
        RoadsCommand::Show { road } => {
            let r = sim::roads::load_any(road).map_err(SimError::from)?;
            let s = sim::roads::describe(&r, road);
            writeln!(w, "{s}").map_err(p)?;
        }
        RoadsCommand::Generate {
            iso8608,
            preset,
            length_m,
            seed,
            out,
        } => {
            let text =
                sim::roads::generate_csv(iso8608.as_deref(), preset.as_deref(), *length_m, *seed)
                    .map_err(SimError::from)?;
            sim::output::write_atomic(out, text.as_bytes())?;
            writeln!(w, "wrote {}", out.display()).map_err(p)?;
        }
    }
    Ok(())
}

/// `ridectl damper characterize`.
pub fn damper(a: &DamperArgs, w: &mut dyn Write) -> Result<(), CliError> {
    let files = sim::damper::characterize(&a.out, &a.currents, a.amplitude_m, a.frequency_hz)?;
    for line in &files.table {
        writeln!(w, "{line}").map_err(CliError::Print)?;
    }
    for f in &files.written {
        writeln!(w, "wrote {}", f.display()).map_err(CliError::Print)?;
    }
    Ok(())
}

/// `ridectl presets`.
pub fn presets(w: &mut dyn Write) -> Result<(), CliError> {
    write!(w, "{}", sim::presets::describe()).map_err(CliError::Print)
}

/// `ridectl reproduce`.
pub fn reproduce(a: &ReproduceArgs, w: &mut dyn Write) -> Result<(), CliError> {
    let mut opts = if a.quick {
        sim::reproduce::ReproduceOptions::quick()
    } else {
        sim::reproduce::ReproduceOptions::full()
    };
    opts.threads = a.threads;
    let r = sim::reproduce::reproduce(&opts, &a.out)?;
    let p = |e: std::io::Error| CliError::Print(e);
    for c in &r.claims {
        let v = match c.verdict {
            sim::reproduce::Verdict::Agree => "agree   ",
            sim::reproduce::Verdict::Disagree => "DISAGREE",
        };
        writeln!(w, "{v} {:<32} {}", c.id, c.measured).map_err(p)?;
    }
    writeln!(
        w,
        "\nreport written to {}/README.md in {:.1} s",
        a.out.display(),
        r.elapsed_s
    )
    .map_err(p)
}

/// `ridectl calibrate`: the pitch inertia that puts the open-loop Sine peak at the target.
pub fn calibrate(a: &crate::args::CalibrateArgs, w: &mut dyn Write) -> Result<(), CliError> {
    let e = load(a.config.as_deref())?;
    if !(a.target_kmh.is_finite() && a.target_kmh > 0.0) {
        return Err(CliError::InvalidOption(format!(
            "--target-kmh: a speed > 0 km/h, got {}",
            a.target_kmh
        )));
    }
    let settings = sim::calibrate::CalibrationSettings {
        target_peak_kmh: a.target_kmh,
        ..Default::default()
    };
    let before = sim::calibrate::open_loop_peak_kmh(&e, &settings.speeds_kmh)?;
    let c = sim::calibrate::calibrate_pitch_inertia(&e, &settings)?;
    writeln!(
        w,
        "open-loop Sine J_y peak: {before:.2} km/h as given, {:.2} km/h fitted (target {} km/h)\n\
         pitch inertia {:.1} kg·m² ({:.4} × the experiment's), pitch dynamic index k²/(a·b) = {:.3}\n\
         {} open-loop sweeps\n\n\
         [vehicle]\npitch_inertia_kgm2 = {:.1}",
        c.peak_kmh,
        a.target_kmh,
        c.pitch_inertia_kgm2,
        c.scale,
        c.dynamic_index,
        c.sweeps,
        c.pitch_inertia_kgm2
    )
    .map_err(CliError::Print)
}
