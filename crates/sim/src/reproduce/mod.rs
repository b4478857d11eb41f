//! `ridectl reproduce`: the report's experiments (figures 6–12, 14, 15), a table of its
//! claims with what ridectl measures and a verdict, and the semi-active MR-damper study,
//! written as a Markdown report with SVG figures.
//!
//! Every experiment is an ordinary [`Experiment`] built from the embedded default, run by
//! the sweep machinery and written with [`crate::report::write_all`] into its own
//! sub-directory, so each figure can be re-run alone with `ridectl sweep --config`.

use crate::config::{ControllerKind, Experiment};
use crate::error::SimError;
use crate::report::write_all;
use crate::setup::Setup;
use crate::summary::{SummaryRow, fmt_speed};
use crate::sweep::{SweepOptions, sweep};
use serde::Serialize;
use std::fmt::Write as _;
use std::path::Path;

mod bgpc;
mod curb;
mod effect_of_r;
mod semi_active;
mod variants;

/// How much to run.
#[derive(Debug, Clone)]
pub struct ReproduceOptions {
    /// Speeds of the speed sweeps, km/h (the report: 5 … 80).
    pub speeds_kmh: Vec<f64>,
    /// Worker threads (0 = all cores).
    pub threads: usize,
}

impl ReproduceOptions {
    /// The report's grid: 5 … 80 km/h in steps of 5.
    #[must_use]
    pub fn full() -> Self {
        Self {
            speeds_kmh: (1..=16).map(|k| 5.0 * f64::from(k)).collect(),
            threads: 0,
        }
    }

    /// The reduced grid CI runs: a few speeds that bracket the report's claims.
    #[must_use]
    pub fn quick() -> Self {
        Self {
            speeds_kmh: vec![20.0, 40.0, 50.0, 55.0, 80.0],
            threads: 0,
        }
    }
}

/// Whether ridectl agrees with a claim of the report.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Verdict {
    /// The measured value is within the claim's stated tolerance.
    Agree,
    /// It is not.
    Disagree,
}

/// One claim of the report and what ridectl measured.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Claim {
    /// Short identifier (stable: CI compares verdicts by it).
    pub id: &'static str,
    /// The claim as the report makes it.
    pub claim: &'static str,
    /// What ridectl measured.
    pub measured: String,
    /// The pass rule, fixed from the report's words before measuring ("about 60 %" →
    /// 45–75 %); never loosened to turn a verdict.
    pub rule: String,
    /// Agree or disagree.
    pub verdict: Verdict,
    /// Why, where it disagrees ("meets the rule" where it agrees).
    pub reason: String,
    /// The counter-experiments `reproduce` ran with a suspected cause removed, each with the
    /// verdict the claim's rule gives on it (empty: none run).
    pub counter_experiments: Vec<String>,
}

impl Claim {
    fn with_counter(mut self, what: String) -> Self {
        self.counter_experiments.push(what);
        self
    }
}

fn verdict_word(ok: bool) -> &'static str {
    if ok { "agree" } else { "disagree" }
}

fn claim(
    id: &'static str,
    text: &'static str,
    measured: String,
    ok: bool,
    rule: &str,
    disagree: &str,
) -> Claim {
    Claim {
        id,
        claim: text,
        measured,
        rule: rule.to_owned(),
        verdict: if ok {
            Verdict::Agree
        } else {
            Verdict::Disagree
        },
        reason: if ok { "meets the rule" } else { disagree }.to_owned(),
        counter_experiments: Vec::new(),
    }
}

/// The outcome of a reproduction.
#[derive(Debug, Clone, Serialize)]
pub struct Reproduction {
    /// The claims table.
    pub claims: Vec<Claim>,
    /// Wall time per study, in the order run.
    pub profile: Vec<StudyTime>,
    /// Wall time, s.
    pub elapsed_s: f64,
}

/// Wall time of one study of the reproduction, s.
#[derive(Debug, Clone, Serialize)]
pub struct StudyTime {
    /// The study's output directory (relative to the report).
    pub study: String,
    /// Vehicle, roads, identification and controller design.
    pub setup_s: f64,
    /// The closed-loop runs (and response-match searches).
    pub runs_s: f64,
    /// Summary, MCAP log and plots.
    pub output_s: f64,
    /// Rows of its summary (roads × speeds × controllers).
    pub rows: usize,
}

fn base(name: &str, roads: &[&str], speeds: &[f64], controllers: &[ControllerKind]) -> Experiment {
    let mut e = Experiment::embedded_default();
    e.name = Some(name.to_owned());
    e.sweep.roads = roads.iter().map(|s| (*s).to_owned()).collect();
    e.sweep.speeds_kmh = speeds.to_vec();
    e.sweep.controllers = controllers.to_vec();
    e
}

/// The vehicle of the active-GPC claims (figures 6–12): the modified HMMWV with its pitch
/// inertia fitted to the report's open-loop pitch peak (`docs/vehicle.md`). The default
/// `hmmwv-modified` runs beside it in figures 7, 9 and 11; the semi-active study and
/// figures 14–15 stay on the default vehicle, as in `docs/semi-active.md`.
pub const REPORT_PRESET: &str = "hmmwv-modified-report";

fn on_report_vehicle(mut e: Experiment) -> Experiment {
    e.vehicle.preset = Some(REPORT_PRESET.to_owned());
    e
}

/// The rows of `road` among per-road results (empty if it was not run).
fn rows_for<'a>(set: &'a [(&str, Vec<SummaryRow>)], road: &str) -> &'a [SummaryRow] {
    set.iter()
        .find(|(r, _)| *r == road)
        .map_or(&[], |(_, rows)| rows.as_slice())
}

fn row<'a>(rows: &'a [SummaryRow], road: &str, v: f64, c: &str) -> Option<&'a SummaryRow> {
    rows.iter()
        .find(|r| r.road == road && r.controller == c && fmt_speed(r.speed_kmh) == fmt_speed(v))
}

fn col(
    rows: &[SummaryRow],
    road: &str,
    c: &str,
    f: impl Fn(&SummaryRow) -> f64,
) -> Vec<(f64, f64)> {
    rows.iter()
        .filter(|r| r.road == road && r.controller == c)
        .map(|r| (r.speed_kmh, f(r)))
        .collect()
}

fn mean(v: &[f64]) -> f64 {
    v.iter().sum::<f64>() / v.len().max(1) as f64
}

const VARIANTS: [ControllerKind; 3] = [
    ControllerKind::GpcImplicit,
    ControllerKind::GpcExplicit,
    ControllerKind::GpcPreview,
];

/// What the studies share while the reproduction runs: the grid, the output directory, the
/// report's Markdown so far, the claims and the wall times.
pub(super) struct Ctx<'a> {
    /// Speeds, km/h.
    pub v: &'a Vec<f64>,
    /// The highest speed, km/h.
    pub vmax: f64,
    /// Worker threads (0 = all cores).
    pub threads: usize,
    /// The report's directory.
    pub out: &'a Path,
    /// The report's sections, in order.
    pub md: String,
    /// The claims, in the table's order.
    pub claims: Vec<Claim>,
    /// Wall time per study, in the order run.
    pub profile: Vec<StudyTime>,
}

impl Ctx<'_> {
    /// Runs one study's experiment into `dir` (a directory inside the report's) and times
    /// it.
    fn run(&mut self, e: Experiment, dir: &Path) -> Result<(Setup, Vec<SummaryRow>), SimError> {
        let t0 = std::time::Instant::now();
        let setup = Setup::new(e)?;
        let t1 = std::time::Instant::now();
        let opts = SweepOptions {
            threads: self.threads,
            points_dir: Some(dir.to_owned()),
            ..Default::default()
        };
        let results = sweep(&setup, &opts, &|_, _| {})?;
        let t2 = std::time::Instant::now();
        write_all(&setup, &results, dir)?;
        let rows = crate::sweep::rows(&results);
        self.profile.push(StudyTime {
            study: dir.to_string_lossy().into_owned(),
            setup_s: (t1 - t0).as_secs_f64(),
            runs_s: (t2 - t1).as_secs_f64(),
            output_s: t2.elapsed().as_secs_f64(),
            rows: rows.len(),
        });
        Ok((setup, rows))
    }
}

/// Runs every experiment into `out` and writes `out/README.md`, `out/claims.json` (the
/// claims) and `out/timing.json` (the wall time per study).
///
/// # Errors
/// A run fails or a file cannot be written.
pub fn reproduce(opts: &ReproduceOptions, out: &Path) -> Result<Reproduction, SimError> {
    let t0 = std::time::Instant::now();
    let v = &opts.speeds_kmh;
    let mut cx = Ctx {
        v,
        vmax: v.iter().copied().fold(0.0, f64::max),
        threads: opts.threads,
        out,
        md: String::new(),
        claims: Vec::new(),
        profile: Vec::new(),
    };
    effect_of_r::figure(&mut cx)?;
    let rows = variants::figures(&mut cx)?;
    variants::sine_claims(&mut cx, &rows)?;
    variants::perryman_claim(&mut cx, &rows)?;
    curb::claims(&mut cx, &rows)?;
    bgpc::figures(&mut cx)?;
    semi_active::study(&mut cx)?;
    semi_active::fail_safe(&mut cx)?;
    write_report(cx, t0.elapsed().as_secs_f64())
}

/// The claims table, the studies' sections and the wall times as `README.md`, and the
/// JSON files.
fn write_report(mut cx: Ctx<'_>, elapsed_s: f64) -> Result<Reproduction, SimError> {
    let out = cx.out;
    let root = out.to_string_lossy().into_owned();
    for p in &mut cx.profile {
        if let Some(rel) = p.study.strip_prefix(&root) {
            p.study = rel.trim_start_matches(std::path::MAIN_SEPARATOR).to_owned();
        }
    }
    let _ = writeln!(
        cx.md,
        "\n## Where the time goes\n\nWall time per study ({} threads; set-up is the vehicle, roads, identification and design; runs include the response-match searches; output is the summary, MCAP and plots):\n\n| study | rows | set-up s | runs s | output s |\n| --- | --- | --- | --- | --- |",
        if cx.threads == 0 {
            "one per core".to_owned()
        } else {
            cx.threads.to_string()
        }
    );
    for p in &cx.profile {
        let _ = writeln!(
            cx.md,
            "| `{}` | {} | {:.2} | {:.2} | {:.2} |",
            p.study, p.rows, p.setup_s, p.runs_s, p.output_s
        );
    }
    let total = |f: fn(&StudyTime) -> f64| cx.profile.iter().map(f).sum::<f64>();
    let _ = writeln!(
        cx.md,
        "| all | {} | {:.2} | {:.2} | {:.2} |",
        cx.profile.iter().map(|p| p.rows).sum::<usize>(),
        total(|p| p.setup_s),
        total(|p| p.runs_s),
        total(|p| p.output_s)
    );
    let mut top = String::from("# ridectl reproduction of ARL-TR-6415\n\n");
    let _ = writeln!(
        top,
        "Plant: ridectl's 7-DOF modified HMMWV (the report used TruckSim), quarter car where the report used one. Figures 6–12 and their claims use `{REPORT_PRESET}`, the modified HMMWV with its pitch inertia fitted so that the open-loop Sine objective peaks at the report's 50 km/h (`ridectl calibrate`, docs/vehicle.md); the default `hmmwv-modified` is shown beside in figures 7, 9 and 11; the semi-active study and figures 14–15 use the default vehicle. Speeds: {} km/h. Generated in {elapsed_s:.1} s by `ridectl reproduce`.\n\n## Claims\n\n| claim | pass rule | ridectl measures | verdict | why | counter-experiments (cause removed: what the rule gives) |\n| --- | --- | --- | --- | --- | --- |",
        cx.v.iter()
            .map(|s| fmt_speed(*s))
            .collect::<Vec<_>>()
            .join(", ")
    );
    for c in &cx.claims {
        let _ = writeln!(
            top,
            "| {} | {} | {} | {} | {} | {} |",
            c.claim,
            c.rule,
            c.measured,
            match c.verdict {
                Verdict::Agree => "agree",
                Verdict::Disagree => "disagree",
            },
            c.reason,
            if c.counter_experiments.is_empty() {
                "none run".to_owned()
            } else {
                c.counter_experiments.join("; ")
            }
        );
    }
    top.push('\n');
    top.push_str(&cx.md);
    crate::output::write_atomic(&out.join("README.md"), top.as_bytes())?;
    let rep = Reproduction {
        claims: cx.claims,
        elapsed_s,
        profile: cx.profile,
    };
    // The claims alone in claims.json, so that a rerun of the same build writes the same
    // bytes; the wall times go to timing.json.
    write_json(
        out,
        "claims.json",
        &serde_json::json!({ "claims": &rep.claims }),
    )?;
    write_json(
        out,
        "timing.json",
        &serde_json::json!({ "profile": &rep.profile, "elapsed_s": rep.elapsed_s }),
    )?;
    Ok(rep)
}

fn write_json(out: &Path, name: &str, value: &serde_json::Value) -> Result<(), SimError> {
    let json = serde_json::to_string_pretty(value).map_err(|e| SimError::Output {
        path: out.join(name),
        message: e.to_string(),
    })?;
    crate::output::write_atomic(&out.join(name), json.as_bytes())
}
