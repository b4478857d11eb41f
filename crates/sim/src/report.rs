//! Everything a sweep writes into its output directory:
//!
//! | file | what |
//! | --- | --- |
//! | `summary.csv` | one row per road × speed × controller with every metric ([`crate::summary::CSV_COLUMNS`]) |
//! | `summary.json` | the same rows (with the contact metrics per corner), the ride-limited (6 W, driver and CG) and obstacle-limited (2.5 g) speeds, the identification fits, the experiment |
//! | `log.mcap` | time histories at the logged speeds and every run's metrics ([`crate::mcap_log`]) |
//! | `plots/<road>_<metric>.svg` | metric against speed (report figs 6, 7, 9, 11), absorbed power at the driver with the 6 W line and ride-limited speeds, bump-stop contact fraction, and a 2×3 panel of the four report metrics and these two |
//! | `plots/<road>_<speed>kmh_<signal>.svg` | time histories (report figs 8, 10, 12) |
//! | `identification/*.json` | the identified ARX models (gpc-core's model format) |
//! | `points/*.json` | finished groups, for `--resume` and `ridectl merge` |
//!
//! Every file is written atomically (temporary file, then rename).

use crate::error::SimError;
use crate::metrics::{
    ABSORBED_POWER_LIMIT_W, OBSTACLE_ACCEL_LIMIT_MPS2, RideLimit, obstacle_limited_speed,
    ride_limited_speed,
};
use crate::output::{write_atomic, write_atomic_with};
use crate::plots::{self, Metric, Response};
use crate::setup::Setup;
use crate::summary::{SummaryRow, fmt_speed, to_csv};
use crate::sweep::GroupResult;
use crate::trace::Trace;
use serde::Serialize;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// Format tag of `summary.json`.
pub const SUMMARY_FORMAT: &str = "ridectl.summary";

/// The ride-limited speed of one controller on one road (`docs/design.md` §13.4).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RideLimitRow {
    /// Road.
    pub road: String,
    /// Controller.
    pub controller: String,
    /// Speed at which the absorbed power at the driver reaches 6 W, km/h, interpolated
    /// over the sweep; `None` when it never does or is above 6 W already at the lowest speed.
    pub speed_kmh: Option<f64>,
    /// `reached`, `below-limit-at-all-speeds` or `above-limit-at-lowest-speed`.
    pub status: &'static str,
    /// The same from the absorbed power at the CG, km/h.
    pub cg_speed_kmh: Option<f64>,
    /// Status of `cg_speed_kmh`.
    pub cg_status: &'static str,
}

/// The obstacle-limited speed of one controller on one road: where the peak vertical
/// acceleration at the driver reaches 2.5 g (NRMM, `docs/design.md` §13.3).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ObstacleLimitRow {
    /// Road.
    pub road: String,
    /// Controller.
    pub controller: String,
    /// Lowest speed at which the peak driver acceleration reaches 2.5 g, km/h,
    /// interpolated over the sweep; `None` outside it.
    pub speed_kmh: Option<f64>,
    /// `reached`, `below-limit-at-all-speeds` or `above-limit-at-lowest-speed`.
    pub status: &'static str,
}

fn status(l: RideLimit) -> &'static str {
    match l {
        RideLimit::At(_) => "reached",
        RideLimit::Below => "below-limit-at-all-speeds",
        RideLimit::AboveAtLowest => "above-limit-at-lowest-speed",
    }
}

/// Per road and controller (in experiment order), the limit crossings of the metrics
/// `values` picks from each row, found by `find` over the swept speeds.
fn crossings<const K: usize>(
    setup: &Setup,
    rows: &[SummaryRow],
    values: impl Fn(&SummaryRow) -> [f64; K],
    find: impl Fn(&[f64], &[f64]) -> Result<RideLimit, crate::metrics::MetricsError>,
) -> Result<Vec<(String, String, [RideLimit; K])>, SimError> {
    let e = &setup.experiment;
    let mut out = Vec::new();
    for road in &e.sweep.roads {
        for c in e.controllers() {
            let mut pts: Vec<(f64, [f64; K])> = rows
                .iter()
                .filter(|r| &r.road == road && r.controller == c.name())
                .map(|r| (r.speed_kmh, values(r)))
                .collect();
            if pts.is_empty() {
                continue;
            }
            pts.sort_by(|a, b| a.0.total_cmp(&b.0));
            let v: Vec<f64> = pts.iter().map(|p| p.0).collect();
            let mut lims = [RideLimit::Below; K];
            for (k, lim) in lims.iter_mut().enumerate() {
                let p: Vec<f64> = pts.iter().map(|p| p.1[k]).collect();
                *lim = find(&v, &p).map_err(|err| SimError::Metrics {
                    run: format!("{road} {}", c.name()),
                    message: err.to_string(),
                })?;
            }
            out.push((road.clone(), c.name().to_owned(), lims));
        }
    }
    Ok(out)
}

/// Ride-limited speeds per road and controller, at the driver and at the CG.
///
/// # Errors
/// Never in practice (rows come sorted by speed per road); a failure names the road.
pub fn ride_limits(setup: &Setup, rows: &[SummaryRow]) -> Result<Vec<RideLimitRow>, SimError> {
    let found = crossings(
        setup,
        rows,
        |r| [r.absorbed_power_w, r.absorbed_power_cg_w],
        |v, p| ride_limited_speed(v, p, ABSORBED_POWER_LIMIT_W),
    )?;
    Ok(found
        .into_iter()
        .map(|(road, controller, [driver, cg])| RideLimitRow {
            road,
            controller,
            speed_kmh: driver.as_kmh(),
            status: status(driver),
            cg_speed_kmh: cg.as_kmh(),
            cg_status: status(cg),
        })
        .collect())
}

/// Obstacle-limited (2.5 g at the driver) speeds per road and controller.
///
/// # Errors
/// As [`ride_limits`].
pub fn obstacle_limits(
    setup: &Setup,
    rows: &[SummaryRow],
) -> Result<Vec<ObstacleLimitRow>, SimError> {
    let found = crossings(
        setup,
        rows,
        |r| [r.peak_driver_accel_mps2],
        |v, p| obstacle_limited_speed(v, p, OBSTACLE_ACCEL_LIMIT_MPS2),
    )?;
    Ok(found
        .into_iter()
        .map(|(road, controller, [l])| ObstacleLimitRow {
            road,
            controller,
            speed_kmh: l.as_kmh(),
            status: status(l),
        })
        .collect())
}

/// `summary.json`.
#[derive(Debug, Serialize)]
struct SummaryJson<'a> {
    format: &'static str,
    version: u32,
    ridectl_version: &'static str,
    experiment: String,
    experiment_dir: String,
    identification: &'a [crate::identification::FitSummary],
    ride_limited_speed: Vec<RideLimitRow>,
    obstacle_limited_speed: Vec<ObstacleLimitRow>,
    rows: &'a [SummaryRow],
}

/// Writes `summary.csv` and `summary.json` for `rows` (in grid order).
///
/// # Errors
/// Writing fails.
pub fn write_summary(setup: &Setup, rows: &[SummaryRow], out: &Path) -> Result<(), SimError> {
    write_atomic(&out.join("summary.csv"), to_csv(rows).as_bytes())?;
    let json = SummaryJson {
        format: SUMMARY_FORMAT,
        version: 1,
        ridectl_version: env!("CARGO_PKG_VERSION"),
        experiment: setup.experiment.to_toml(),
        experiment_dir: std::fs::canonicalize(&setup.experiment.base_dir)
            .unwrap_or_else(|_| setup.experiment.base_dir.clone())
            .display()
            .to_string(),
        identification: &setup.fits,
        ride_limited_speed: ride_limits(setup, rows)?,
        obstacle_limited_speed: obstacle_limits(setup, rows)?,
        rows,
    };
    let text = serde_json::to_string_pretty(&json).map_err(|e| SimError::Output {
        path: out.join("summary.json"),
        message: e.to_string(),
    })?;
    write_atomic(&out.join("summary.json"), text.as_bytes())
}

/// The metadata record of the log.
#[must_use]
pub fn log_metadata(setup: &Setup) -> BTreeMap<String, String> {
    let e = &setup.experiment;
    BTreeMap::from([
        ("ridectl_version".into(), env!("CARGO_PKG_VERSION").into()),
        ("experiment".into(), e.to_toml()),
        (
            "identification_seed".into(),
            e.identification.seed.to_string(),
        ),
        ("sensor_seed".into(), e.sensors.seed.to_string()),
    ])
}

/// Writes `log.mcap` from the groups' traces and every row.
///
/// # Errors
/// Writing fails.
pub fn write_log(setup: &Setup, results: &[GroupResult], out: &Path) -> Result<(), SimError> {
    let controllers = setup.experiment.controllers();
    let mut traces: Vec<(&str, f64, &str, &Trace)> = Vec::new();
    for r in results {
        for (t, c) in r.traces.iter().zip(&controllers) {
            traces.push((&r.group.road, r.group.speed_kmh, c.name(), t));
        }
    }
    let rows = crate::sweep::rows(results);
    let meta = log_metadata(setup);
    write_atomic_with(&out.join("log.mcap"), |f| {
        crate::mcap_log::write(std::io::BufWriter::new(f), &traces, &rows, meta)
    })
}

fn plot_err(path: &Path) -> impl Fn(plots::PlotError) -> SimError + '_ {
    move |e| SimError::Output {
        path: path.to_owned(),
        message: e.to_string(),
    }
}

/// Writes the SVG plots; returns the files written.
///
/// # Errors
/// Rendering or writing fails.
pub fn write_plots(
    setup: &Setup,
    results: &[GroupResult],
    out: &Path,
) -> Result<Vec<PathBuf>, SimError> {
    let e = &setup.experiment;
    let dir = out.join("plots");
    let rows = crate::sweep::rows(results);
    let controllers = e.controllers();
    let mut written = Vec::new();
    for road in &e.sweep.roads {
        write_road_plots(setup, &rows, road, &controllers, &dir, &mut written)?;
    }
    write_time_histories(results, &controllers, &dir, &mut written)?;
    Ok(written)
}

/// Writes `dir/name` and lists it in `written`.
fn save(written: &mut Vec<PathBuf>, dir: &Path, name: String, svg: String) -> Result<(), SimError> {
    let p = dir.join(name);
    write_atomic(&p, svg.as_bytes())?;
    written.push(p);
    Ok(())
}

/// Renders `fig` to `dir/name` and lists it in `written`.
fn save_figure(
    written: &mut Vec<PathBuf>,
    dir: &Path,
    name: String,
    fig: &plots::Figure,
) -> Result<(), SimError> {
    let svg = plots::render_svg(fig).map_err(plot_err(&dir.join(&name)))?;
    save(written, dir, name, svg)
}

/// One road's plots against speed: the report's metrics, the ride limit, the bump-stop
/// contact, the matched R1 and the panel.
fn write_road_plots(
    setup: &Setup,
    rows: &[SummaryRow],
    road: &str,
    controllers: &[crate::config::ControllerKind],
    dir: &Path,
    written: &mut Vec<PathBuf>,
) -> Result<(), SimError> {
    let mut speeds: Vec<f64> = rows
        .iter()
        .filter(|r| r.road == road)
        .map(|r| r.speed_kmh)
        .collect();
    speeds.sort_by(f64::total_cmp);
    speeds.dedup();
    if speeds.is_empty() {
        return Ok(());
    }
    let value = |c: &str, v: f64, m: Metric| -> f64 {
        rows.iter()
            .find(|r| r.road == road && r.controller == c && r.speed_kmh == v)
            .map_or(f64::NAN, |r| m.value(r))
    };
    let mut figs = Vec::new();
    for m in Metric::ALL {
        // The open loop has no force, and its normalised response is 1 by definition:
        // it is the dashed reference line of that plot, not a series of its own.
        let series: Vec<(String, Vec<f64>)> = controllers
            .iter()
            .filter(|c| c.name() != "passive")
            .map(|c| {
                (
                    label(c.name()),
                    speeds.iter().map(|&v| value(c.name(), v, m)).collect(),
                )
            })
            .collect();
        if series.is_empty() {
            continue;
        }
        let fig = m.figure(road, &speeds, &series);
        let file = format!("{road}_{}.svg", m.name().replace([' ', '-'], "_"));
        save_figure(written, dir, file, &fig)?;
        figs.push(fig);
    }
    // The ride limit (every controller, the open loop included) and the bump-stop
    // contact against speed.
    let limits = ride_limits(setup, rows)?;
    let per_controller = |f: &dyn Fn(&SummaryRow) -> f64| -> Vec<(String, Vec<f64>)> {
        controllers
            .iter()
            .map(|c| {
                let y = speeds
                    .iter()
                    .map(|&v| {
                        rows.iter()
                            .find(|r| {
                                r.road == road && r.controller == c.name() && r.speed_kmh == v
                            })
                            .map_or(f64::NAN, f)
                    })
                    .collect();
                (label(c.name()), y)
            })
            .collect()
    };
    let limit_of: Vec<Option<f64>> = controllers
        .iter()
        .map(|c| {
            limits
                .iter()
                .find(|l| l.road == road && l.controller == c.name())
                .and_then(|l| l.speed_kmh)
        })
        .collect();
    let ap = plots::absorbed_power_figure(
        road,
        &speeds,
        &per_controller(&|r| r.absorbed_power_w),
        &limit_of,
    );
    let file = format!("{road}_absorbed_power.svg");
    save_figure(written, dir, file, &ap)?;
    let stops =
        plots::stop_contact_figure(road, &speeds, &per_controller(&|r| r.stop_contact_fraction));
    let file = format!("{road}_stop_contact.svg");
    save_figure(written, dir, file, &stops)?;
    if let Some(to) = setup.experiment.response_match.to {
        // The report's protocol: the R1 each matched controller was given per speed.
        let matched: Vec<(String, Vec<f64>)> =
            per_controller(&|r| r.response_match.map_or(f64::NAN, |m| m.r1))
                .into_iter()
                .zip(controllers)
                .filter(|(_, c)| c.has_scalar_r1() && **c != to)
                .map(|(s, _)| s)
                .collect();
        let fig = plots::matched_r1_figure(road, &label(to.name()), &speeds, &matched);
        let file = format!("{road}_matched_r1.svg");
        save_figure(written, dir, file, &fig)?;
    }
    if figs.len() >= 4 {
        // The report's four panels, then the ride limit beside the contact.
        let mut panel = figs[..4].to_vec();
        panel.push(ap);
        panel.push(stops);
        let p = dir.join(format!("{road}_panel.svg"));
        let svg = plots::panel_svg(&panel, 2).map_err(plot_err(&p))?;
        save(written, dir, format!("{road}_panel.svg"), svg)?;
    }
    Ok(())
}

/// The time histories of the logged speeds (pitch, body acceleration, roll, front-left
/// force).
fn write_time_histories(
    results: &[GroupResult],
    controllers: &[crate::config::ControllerKind],
    dir: &Path,
    written: &mut Vec<PathBuf>,
) -> Result<(), SimError> {
    let deg = 180.0 / std::f64::consts::PI;
    let g = vehicle_dyn::GRAVITY_MPS2;
    for r in results.iter().filter(|r| !r.traces.is_empty()) {
        let t_s = &r.traces[0].t_s;
        let stem = r.group.stem();
        for (resp, file) in [
            (Response::Pitch, "pitch"),
            (Response::BodyAcceleration, "body_accel"),
            (Response::Roll, "roll"),
            (Response::ActuatorForce, "force_fl"),
        ] {
            let series: Vec<(String, Vec<f64>)> = r
                .traces
                .iter()
                .zip(controllers)
                .filter(|(_, c)| resp != Response::ActuatorForce || c.name() != "passive")
                .map(|(t, c)| {
                    let v: Vec<f64> = match resp {
                        Response::Pitch => t.pitch_rad.iter().map(|x| x * deg).collect(),
                        Response::Roll => t.roll_rad.iter().map(|x| x * deg).collect(),
                        Response::BodyAcceleration => {
                            t.body_accel_mps2.iter().map(|x| x / g).collect()
                        }
                        _ => t.force_n.iter().step_by(t.n_corners).copied().collect(),
                    };
                    (label(c.name()), v)
                })
                .collect();
            if series.is_empty() {
                continue;
            }
            let fig = resp.figure(&r.group.road, r.group.speed_kmh, t_s, &series);
            let name = format!("{stem}_{file}.svg");
            save_figure(written, dir, name, &fig)?;
        }
    }
    Ok(())
}

/// Legend label of a controller (the plot palette keys on these words).
#[must_use]
pub fn label(controller: &str) -> String {
    match controller {
        "passive" => "open loop".into(),
        "gpc-implicit" => "GPC implicit".into(),
        "gpc-explicit" => "GPC explicit".into(),
        "gpc-preview" => "GPC preview".into(),
        "gpc-constrained" => "GPC constrained".into(),
        "bgpc" => "bGPC".into(),
        "gpc-ride" => "GPC ride".into(),
        "skyhook" => "skyhook".into(),
        "groundhook" => "groundhook".into(),
        "sh-add" => "mixed SH-ADD".into(),
        "mr-min" => "MR min current".into(),
        "mr-max" => "MR max current".into(),
        other => other.into(),
    }
}

/// Writes the identified models as JSON.
///
/// # Errors
/// Writing fails.
pub fn write_models(setup: &Setup, out: &Path) -> Result<(), SimError> {
    if let Some(m) = &setup.models {
        for (name, model) in [
            ("implicit", &m.implicit),
            ("with_road", &m.with_disturbance),
        ] {
            let p = out.join("identification").join(format!("{name}.json"));
            let text = serde_json::to_string_pretty(model).map_err(|e| SimError::Output {
                path: p.clone(),
                message: e.to_string(),
            })?;
            write_atomic(&p, text.as_bytes())?;
        }
    }
    Ok(())
}

/// Writes every output of a finished sweep (summary, log, plots, models).
///
/// # Errors
/// Writing fails.
pub fn write_all(setup: &Setup, results: &[GroupResult], out: &Path) -> Result<(), SimError> {
    let rows = crate::sweep::rows(results);
    write_models(setup, out)?;
    write_log(setup, results, out)?;
    write_plots(setup, results, out)?;
    write_summary(setup, &rows, out)
}

/// `Sine 50 km/h` style label of a group.
#[must_use]
pub fn group_label(road: &str, speed_kmh: f64) -> String {
    format!("{road} {} km/h", fmt_speed(speed_kmh))
}
