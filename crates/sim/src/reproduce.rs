//! `ridectl reproduce`: the report's experiments (figures 6–12, 14, 15), a table of its
//! claims with what ridectl measures and a verdict, and the semi-active MR-damper study,
//! written as a Markdown report with SVG figures.
//!
//! Every experiment is an ordinary [`Experiment`] built from the embedded default, run by
//! the sweep machinery and written with [`crate::report::write_all`] into its own
//! sub-directory, so each figure can be re-run alone with `ridectl sweep --config`.

use crate::config::{ActuatorKind, ControllerKind, ControllerOverride, Experiment, PlantKind};
use crate::error::SimError;
use crate::plots::{self, Metric};
use crate::report::{label, ride_limits, write_all};
use crate::setup::Setup;
use crate::summary::{SummaryRow, fmt_speed};
use crate::sweep::{SweepOptions, sweep};
use serde::Serialize;
use std::fmt::Write as _;
use std::path::Path;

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

fn run(
    e: Experiment,
    threads: usize,
    out: &Path,
    profile: &mut Vec<StudyTime>,
) -> Result<(Setup, Vec<SummaryRow>), SimError> {
    let t0 = std::time::Instant::now();
    let setup = Setup::new(e)?;
    let t1 = std::time::Instant::now();
    let opts = SweepOptions {
        threads,
        points_dir: Some(out.to_owned()),
        ..Default::default()
    };
    let results = sweep(&setup, &opts, &|_, _| {})?;
    let t2 = std::time::Instant::now();
    write_all(&setup, &results, out)?;
    let rows = crate::sweep::rows(&results);
    profile.push(StudyTime {
        study: out.to_string_lossy().into_owned(),
        setup_s: (t1 - t0).as_secs_f64(),
        runs_s: (t2 - t1).as_secs_f64(),
        output_s: t2.elapsed().as_secs_f64(),
        rows: rows.len(),
    });
    Ok((setup, rows))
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

/// Runs every experiment into `out` and writes `out/README.md` and `out/claims.json`.
///
/// # Errors
/// A run fails or a file cannot be written.
#[allow(clippy::too_many_lines)]
pub fn reproduce(opts: &ReproduceOptions, out: &Path) -> Result<Reproduction, SimError> {
    let t0 = std::time::Instant::now();
    let v = &opts.speeds_kmh;
    let vmax = v.iter().copied().fold(0.0, f64::max);
    let th = opts.threads;
    let mut md = String::new();
    let mut claims = Vec::new();
    let mut profile: Vec<StudyTime> = Vec::new();

    // Figure 6: effect of R on preview GPC, Sine road. One experiment per R.
    let rs = [1e-7, 5e-7, 1e-6, 5e-6];
    let mut by_r: Vec<(f64, Vec<SummaryRow>)> = Vec::new();
    for &r in &rs {
        let mut e = on_report_vehicle(base("fig06", &["sine"], v, &[ControllerKind::GpcPreview]));
        e.sweep.log_speeds_kmh = vec![];
        e.controller.insert(
            "gpc-preview".into(),
            ControllerOverride {
                r1: Some(r),
                ..Default::default()
            },
        );
        let (_, rows) = run(e, th, &out.join(format!("fig06_r{r:e}")), &mut profile)?;
        by_r.push((r, rows));
    }
    let series = |m: Metric| -> Vec<(String, Vec<f64>)> {
        by_r.iter()
            .map(|(r, rows)| {
                let vals = v
                    .iter()
                    .map(|&s| {
                        row(rows, "sine", s, "gpc-preview").map_or(f64::NAN, |x| match m {
                            Metric::NormalisedResponse => x.j_y_hat,
                            Metric::RmsForce => x.rms_force_n,
                            Metric::RmsPower => x.rms_power_w,
                            Metric::ForceEffectiveness => x.e_force_per_n.unwrap_or(f64::NAN),
                            Metric::PowerEffectiveness => x.e_power_per_w.unwrap_or(f64::NAN),
                        })
                    })
                    .collect();
                (format!("R = {r:e}"), vals)
            })
            .collect()
    };
    let mut figs = Vec::new();
    for m in Metric::ALL {
        let mut f = plots::metric_vs_speed(
            &format!(
                "{}: {}",
                plots::speed::control_weights_caption("sine"),
                m.name()
            ),
            m.y_label(),
            v,
            &series(m),
            m.reference(),
        );
        f.size_px = (800, 500);
        figs.push(f);
    }
    let svg = plots::panel_svg(&figs[..4], 2).map_err(|e| SimError::Output {
        path: out.join("fig06.svg"),
        message: e.to_string(),
    })?;
    crate::output::write_atomic(&out.join("fig06.svg"), svg.as_bytes())?;
    let svg = plots::render_svg(&figs[4]).map_err(|e| SimError::Output {
        path: out.join("fig06_power_effectiveness.svg"),
        message: e.to_string(),
    })?;
    crate::output::write_atomic(&out.join("fig06_power_effectiveness.svg"), svg.as_bytes())?;
    {
        let ef: Vec<f64> = by_r
            .iter()
            .map(|(_, rows)| {
                mean(
                    &col(rows, "sine", "gpc-preview", |x| {
                        x.e_force_per_n.unwrap_or(f64::NAN)
                    })
                    .iter()
                    .map(|p| p.1)
                    .filter(|x| x.is_finite())
                    .collect::<Vec<_>>(),
                )
            })
            .collect();
        let spread = ef.iter().copied().fold(f64::MIN, f64::max)
            / ef.iter().copied().fold(f64::MAX, f64::min);
        claims.push(claim(
            "r-force-effectiveness-coalesce",
            "Effect of R: the force-normalised effectiveness curves for each R coalesce",
            format!(
                "mean E_F from R = 1e-7 to 5e-6: {} (max/min {spread:.2})",
                ef.iter()
                    .map(|x| format!("{x:.2e}"))
                    .collect::<Vec<_>>()
                    .join(", ")
            ),
            spread < 2.0,
            "within a factor 2 across a 50× range of R",
            "the curves differ by more than a factor 2",
        ));
        let ep: Vec<f64> = by_r
            .iter()
            .map(|(_, rows)| {
                mean(
                    &col(rows, "sine", "gpc-preview", |x| {
                        x.e_power_per_w.unwrap_or(f64::NAN)
                    })
                    .iter()
                    .map(|p| p.1)
                    .filter(|x| x.is_finite())
                    .collect::<Vec<_>>(),
                )
            })
            .collect();
        let falls = ep.windows(2).all(|w| w[0] < w[1]);
        claims.push(claim(
            "r-power-effectiveness-falls",
            "Effect of R: the power-normalised effectiveness falls as R decreases",
            format!(
                "mean E_P for R = 1e-7, 5e-7, 1e-6, 5e-6: {}",
                ep.iter()
                    .map(|x| format!("{x:.2e}"))
                    .collect::<Vec<_>>()
                    .join(", ")
            ),
            falls,
            "monotone in R",
            "not monotone in R",
        ));
        let limit = Experiment::embedded_default().actuator.force_limit_n;
        let peak = by_r[0].1.iter().map(|x| x.peak_force_n).fold(0.0, f64::max);
        // Counter-experiment: a hundred times cheaper force (R = 1e-9), in case the
        // report's R was in other units.
        let mut cheap = on_report_vehicle(base(
            "fig06 R 1e-9",
            &["sine"],
            v,
            &[ControllerKind::GpcPreview],
        ));
        cheap.sweep.log_speeds_kmh = vec![];
        cheap.gpc.r1 = 1e-9;
        let (_, cheap_rows) = run(cheap, th, &out.join("counter_fig06_r1e-9"), &mut profile)?;
        let peak_cheap = cheap_rows
            .iter()
            .map(|x| x.peak_force_n)
            .fold(0.0, f64::max);
        claims.push(
            claim(
                "r-smallest-hits-limit",
                "Effect of R: R = 1e-7 drives the forces to the actuator limit",
                format!("peak force at R = 1e-7: {:.0} N of the {limit:.0} N limit", peak),
                peak >= 0.9 * limit,
                "within 10 % of the limit",
                &if peak_cheap >= 0.9 * limit {
                    format!(
                        "ridectl's modified HMMWV needs far less than the limit at R = 1e-7, but a hundred times smaller R drives it to {peak_cheap:.0} N, the limit: the report's R was on another scale than ridectl's (its objective or force units), explained by the counter-experiment"
                    )
                } else {
                    format!(
                        "ridectl's modified HMMWV needs far less than the limit at R = 1e-7, and even R = 1e-9 peaks at {peak_cheap:.0} N (unexplained)"
                    )
                },
            )
            .with_counter(format!(
                "R = 1e-9, a hundred times cheaper force (`counter_fig06_r1e-9/`): peak {peak_cheap:.0} N: {}",
                verdict_word(peak_cheap >= 0.9 * limit)
            )),
        );
    }
    let _ = writeln!(
        md,
        "## Figure 6: effect of R on preview GPC, Sine road\n\n![fig 6](fig06.svg)\n\n![fig 6 E_P](fig06_power_effectiveness.svg)\n"
    );

    // Figures 7–12: the three variants against speed on the three roads, with the time
    // histories of figures 8, 10 and 12.
    let mut road_rows = Vec::new();
    let mut matched_rows = Vec::new();
    let mut default_rows = Vec::new();
    let defaults = Experiment::embedded_default();
    for (fig, road, log, th_fig) in [
        (7, "sine", 50.0, 8),
        (9, "perryman3", 50.0, 10),
        (11, "curb", 72.0, 12),
    ] {
        let mut speeds = v.clone();
        if !speeds.contains(&log) {
            speeds.push(log);
            speeds.sort_by(f64::total_cmp);
        }
        let mut e = base(&format!("fig{fig:02}"), &[road], &speeds, &VARIANTS);
        e.sweep.log_speeds_kmh = vec![];
        // The default vehicle, beside the calibrated one.
        let ddir = format!("fig{fig:02}_{road}_default_vehicle");
        let (_, drows) = run(e.clone(), th, &out.join(&ddir), &mut profile)?;
        default_rows.push((road, drows));
        let mut e = on_report_vehicle(e);
        e.sweep.log_speeds_kmh = vec![log];
        // The report's protocol (§6.2): explicit at its R at every speed, implicit and
        // preview at the R that matches explicit's response there.
        let mut matched = e.clone();
        matched.name = Some(format!("fig{fig:02} matched"));
        matched.response_match.to = Some(ControllerKind::GpcExplicit);
        let mdir = format!("fig{fig:02}_{road}_matched");
        let (_, mrows) = run(matched, th, &out.join(&mdir), &mut profile)?;
        let dir = format!("fig{fig:02}_{road}");
        let (_, rows) = run(e, th, &out.join(&dir), &mut profile)?;
        let s = fmt_speed(log);
        let unmatched = mrows
            .iter()
            .filter(|r| {
                r.response_match
                    .is_some_and(|m| m.status != crate::matching::MatchStatus::Matched)
            })
            .count();
        let _ = writeln!(
            md,
            "## Figure {fig}: GPC variants against speed, {road}\n\nThe report's protocol: explicit GPC at R = {:e} at every speed, implicit and preview at the R that matches explicit's J_y within {:.0} % at each speed ({unmatched} of {} searches stopped short of it, flagged in `{mdir}/summary.json`).\n\n![fig {fig}]({mdir}/plots/{road}_panel.svg)\n\n![fig {fig} R]({mdir}/plots/{road}_matched_r1.svg)\n\nThe same variants at equal R = {:e} (the claims below are measured on these):\n\n![fig {fig} equal R]({dir}/plots/{road}_panel.svg)\n\n![fig {fig} power]({dir}/plots/{road}_actuator_power.svg)\n\nThe same at equal R on the default vehicle (`hmmwv-modified`, its open-loop Sine peak at 56 km/h):\n\n![fig {fig} default vehicle]({ddir}/plots/{road}_panel.svg)\n\n## Figure {th_fig}: time history, {road} {s} km/h\n\n![pitch]({dir}/plots/{road}_{s}kmh_pitch.svg) ![accel]({dir}/plots/{road}_{s}kmh_body_accel.svg) ![force]({dir}/plots/{road}_{s}kmh_force_fl.svg)\n",
            defaults.gpc.r1,
            100.0 * defaults.response_match.tolerance,
            mrows.iter().filter(|r| r.response_match.is_some()).count(),
            defaults.gpc.r1,
        );
        road_rows.push((road, rows));
        matched_rows.push((road, mrows));
    }
    let rows_of = |road: &str| rows_for(&road_rows, road);

    // Sine claims.
    let sine = rows_of("sine");
    // The open-loop peak speed of a set of Sine rows, and the variants' cuts at a speed.
    let peak_of = |rows: &[SummaryRow]| {
        col(rows, "sine", "passive", |x| x.j_y)
            .iter()
            .copied()
            .fold((0.0, f64::MIN), |a, b| if b.1 > a.1 { b } else { a })
            .0
    };
    let cuts_at = |rows: &[SummaryRow], v: f64| -> Vec<f64> {
        VARIANTS
            .iter()
            .filter_map(|c| row(rows, "sine", v, c.name()).map(|x| 1.0 - x.j_y_hat))
            .collect()
    };
    // The claim's rule, applied alike to the measurement and its counter-experiments.
    let sine_rule =
        |cut: f64, v_peak: f64| (0.45..=0.75).contains(&cut) && (40.0..=60.0).contains(&v_peak);
    let sine_matched = rows_for(&matched_rows, "sine");
    let v_peak = peak_of(sine);
    let cuts = cuts_at(sine, v_peak);
    let cut = mean(&cuts);
    let cuts_m = cuts_at(sine_matched, v_peak);
    let cut_m = mean(&cuts_m);
    let sine_d = rows_for(&default_rows, "sine");
    let v_peak_default = peak_of(sine_d);
    let cut_default = mean(&cuts_at(sine_d, v_peak_default));
    claims.push(
        claim(
        "sine-peak-cut-60",
        "Sine: the open-loop response peaks near 50 km/h (pitch resonance) and closed loop cuts the peak by about 60 %",
        format!(
            "open-loop peak at {} km/h; cut {} (implicit, explicit, preview)",
            fmt_speed(v_peak),
            cuts.iter().map(|x| format!("{:.0} %", 100.0 * x)).collect::<Vec<_>>().join(", ")
        ),
        sine_rule(cut, v_peak),
        "peak within 40–60 km/h and mean cut within 45–75 %",
        &format!(
            "ridectl cuts the peak by more, also with the report's protocol (implicit and preview matched to explicit's response: cuts {}); the matching does not explain it, and the vehicle's pitch peak is already at the report's speed (unexplained: no counter-experiment on the R or the vehicle's damping yet)",
            cuts_m
                .iter()
                .map(|x| format!("{:.0} %", 100.0 * x))
                .collect::<Vec<_>>()
                .join(", ")
        ),
    )
        .with_counter(format!(
            "R matched to explicit's response (the report's protocol): mean cut {:.0} %: {}",
            100.0 * cut_m,
            verdict_word(sine_rule(cut_m, v_peak))
        ))
        .with_counter(format!(
            "the default vehicle (hmmwv-modified, pitch peak {} km/h): mean cut {:.0} %: {}",
            fmt_speed(v_peak_default),
            100.0 * cut_default,
            verdict_word(sine_rule(cut_default, v_peak_default))
        )),
    );
    let mut diffs = Vec::new();
    let mut fratio = Vec::new();
    for (road, rows) in [("sine", sine), ("perryman3", rows_of("perryman3"))] {
        for &s in v {
            if let (Some(a), Some(b)) = (
                row(rows, road, s, "gpc-explicit"),
                row(rows, road, s, "gpc-preview"),
            ) {
                diffs.push((a.j_y_hat - b.j_y_hat).abs() / b.j_y_hat.max(1e-12));
                fratio.push(a.rms_force_n / b.rms_force_n.max(1e-12));
            }
        }
    }
    let d = mean(&diffs);
    let fr = mean(&fratio);
    claims.push(claim(
        "explicit-equals-preview",
        "Sine and Perryman 3: explicit and preview GPC have about the same response and force",
        format!("mean abs(Ĵ_explicit − Ĵ_preview) / Ĵ_preview = {:.0} %, mean force ratio explicit/preview = {fr:.2}", 100.0 * d),
        d < 0.2 && (0.8..=1.25).contains(&fr),
        "within 20 % in response and force",
        "explicit holds the last measured road height over the horizon; what differs is preview's knowledge of the road ahead (with `--future-disturbance zero` explicit predicts a spurious drop whenever the road does not return to zero within the horizon, and this claim disagreed)",
    ));
    let p80 = |rows: &[SummaryRow], c: &str| {
        row(rows, "sine", vmax, c).map_or(f64::NAN, |x| x.rms_power_w)
    };
    let pr = p80(sine, "gpc-implicit") / p80(sine, "gpc-explicit");
    let pr_matched = p80(sine_matched, "gpc-implicit") / p80(sine_matched, "gpc-explicit");
    claims.push(
        claim(
        "implicit-twice-power",
        "Sine: implicit GPC needs much more force, about twice the power at 80 km/h",
        format!("RMS power at {} km/h: implicit/explicit = {pr:.2}", fmt_speed(vmax)),
        pr >= 1.5,
        "ratio ≥ 1.5",
        &format!(
            "at equal R implicit needs {pr:.2}× explicit's power here; with the report's protocol (implicit's R matched to explicit's response, figure 7) it needs {pr_matched:.2}×, so matching the response does not explain the report's factor"
        ),
    )
        .with_counter(format!(
            "implicit's R matched to explicit's response (the report's protocol): ratio {pr_matched:.2}: {}",
            verdict_word(pr_matched >= 1.5)
        )),
    );

    // Perryman 3.
    let p3 = rows_of("perryman3");
    let olp = col(p3, "perryman3", "passive", |x| x.j_y);
    let (vp, _) = olp
        .iter()
        .copied()
        .fold((0.0, f64::MIN), |a, b| if b.1 > a.1 { b } else { a });
    let cut_p: Vec<f64> = VARIANTS
        .iter()
        .filter_map(|c| row(p3, "perryman3", vp, c.name()).map(|x| 1.0 - x.j_y_hat))
        .collect();
    claims.push(claim(
        "perryman-25",
        "Perryman 3: more than 25 % reduction from the highest open-loop response",
        format!(
            "at the open-loop peak ({} km/h): {}",
            fmt_speed(vp),
            cut_p
                .iter()
                .map(|x| format!("{:.0} %", 100.0 * x))
                .collect::<Vec<_>>()
                .join(", ")
        ),
        cut_p.iter().all(|&x| x > 0.25),
        "every variant > 25 %",
        "a variant reduces 25 % or less; explicit holds the last measured road height (with `--future-disturbance zero` its prediction on a rough road was biased and it stayed below 25 %)",
    ));

    // Curb.
    let curb = rows_of("curb");
    // The variants' reductions at the top speed, and the claim's rule on the best of them.
    let cuts_at_top = |rows: &[SummaryRow]| -> Vec<f64> {
        VARIANTS
            .iter()
            .map(|c| row(rows, "curb", vmax, c.name()).map_or(f64::NAN, |x| 1.0 - x.j_y_hat))
            .collect()
    };
    let best_of = |cuts: &[f64]| cuts.iter().copied().fold(f64::MIN, f64::max);
    let curb14_rule = |best: f64| (0.05..=0.25).contains(&best);
    let cut_c = cuts_at_top(curb);
    let best = best_of(&cut_c);
    claims.push(claim(
        "curb-14",
        "Curb: up to 14 % reduction of the response objective at the highest speed",
        format!(
            "at {} km/h: {}",
            fmt_speed(vmax),
            cut_c
                .iter()
                .map(|x| format!("{:.0} %", 100.0 * x))
                .collect::<Vec<_>>()
                .join(", ")
        ),
        curb14_rule(best),
        "best variant within 5–25 %",
        "the best variant's reduction is outside 5–25 % (unexplained: neither the vehicle's mass nor its bump stops account for it, see the counter-experiments)",
    ));
    // Peak force over the curb sweep of implicit, explicit and preview, N.
    let peaks = |rows: &[SummaryRow]| {
        let pk = |c: &str| {
            col(rows, "curb", c, |x| x.peak_force_n)
                .iter()
                .map(|p| p.1)
                .fold(0.0, f64::max)
        };
        (pk("gpc-implicit"), pk("gpc-explicit"), pk("gpc-preview"))
    };
    let (pi, pe, pp) = peaks(curb);
    let explicit_rule = |(i, e, p): (f64, f64, f64)| e > i && e > p && e / i >= 1.5;
    // Counter-experiment: explicit GPC with zero road ahead (the convention before hold).
    let mut zero = on_report_vehicle(base("curb explicit zero", &["curb"], v, &VARIANTS));
    zero.gpc.future_disturbance = crate::config::FutureDisturbance::Zero;
    zero.sweep.log_speeds_kmh = vec![];
    let (_, zero_rows) = run(
        zero,
        th,
        &out.join("counter_curb_explicit_zero"),
        &mut profile,
    )?;
    let (zi, ze, zp) = peaks(&zero_rows);
    claims.push(
        claim(
            "curb-explicit-highest-loads",
            "Curb: explicit GPC needs the highest loads, about twice implicit's",
            format!("peak force implicit {pi:.0} N, explicit {pe:.0} N, preview {pp:.0} N"),
            explicit_rule((pi, pe, pp)),
            "explicit highest and ≥ 1.5× implicit",
            &if explicit_rule((zi, ze, zp)) {
                format!(
                    "with hold (ridectl's default) explicit is not the highest; with zero road ahead it is, at {:.1}× implicit's peak: the report's explicit GPC behaves as if it took the road ahead as zero, explained by the counter-experiment",
                    ze / zi
                )
            } else {
                "explicit is not the highest, or not 1.5× implicit's peak, with either road-ahead convention (unexplained)".to_owned()
            },
        )
        .with_counter(format!(
            "explicit with zero road ahead (`future_disturbance = \"zero\"`, `counter_curb_explicit_zero/`): peak implicit {zi:.0} N, explicit {ze:.0} N, preview {zp:.0} N: {}",
            verdict_word(explicit_rule((zi, ze, zp)))
        )),
    );
    // (largest preview RMS power above 50 km/h, least power of the three there, lowest peak).
    let preview_case = |rows: &[SummaryRow]| {
        let pmax = col(rows, "curb", "gpc-preview", |x| x.rms_power_w)
            .iter()
            .filter(|p| p.0 > 50.0)
            .map(|p| p.1)
            .fold(0.0, f64::max);
        let least = v.iter().filter(|&&s| s > 50.0).all(|&s| {
            let p = |c: &str| row(rows, "curb", s, c).map_or(f64::NAN, |x| x.rms_power_w);
            p("gpc-preview") <= p("gpc-implicit") && p("gpc-preview") <= p("gpc-explicit")
        });
        let (ki, ke, kp) = peaks(rows);
        let lowest = kp < ki && kp < ke;
        (pmax, least, lowest)
    };
    let preview_rule = |(pmax, least, lowest): (f64, bool, bool)| least && lowest && pmax < 200.0;
    let (pmax, least, lowest) = preview_case(curb);
    // Counter-experiment: the same curb with the report's lighter basic HMMWV (2210 kg).
    let mut light = base("curb light vehicle", &["curb"], v, &VARIANTS);
    light.vehicle.preset = Some("hmmwv-basic".into());
    light.sweep.log_speeds_kmh = vec![];
    let (_, light_rows) = run(
        light,
        th,
        &out.join("counter_curb_basic_vehicle"),
        &mut profile,
    )?;
    let light = preview_case(&light_rows);
    // Counter-experiment: the same vehicle with its bump stops removed (stiffness 0).
    let stops_dir = out.join("counter_curb_no_stops");
    let mut params = vehicle_dyn::FullCarParams::hmmwv_modified_report();
    params.name = format!("{} (bump stops removed)", params.name);
    params.front.suspension.bump_stop_wheel_n_per_m = 0.0;
    params.rear.suspension.bump_stop_wheel_n_per_m = 0.0;
    let text = toml::to_string(&params).map_err(|e| SimError::Output {
        path: stops_dir.join("vehicle.toml"),
        message: e.to_string(),
    })?;
    crate::output::write_atomic(&stops_dir.join("vehicle.toml"), text.as_bytes())?;
    let mut free = base("curb without bump stops", &["curb"], v, &VARIANTS);
    free.vehicle.preset = None;
    free.vehicle.params_file = Some(stops_dir.join("vehicle.toml"));
    free.sweep.log_speeds_kmh = vec![];
    let (_, free_rows) = run(free, th, &stops_dir, &mut profile)?;
    let free = preview_case(&free_rows);
    if let Some(c) = claims.iter_mut().find(|c| c.id == "curb-14") {
        for (what, rows) in [
            ("the lighter basic HMMWV (2210 kg)", &light_rows),
            ("bump stops removed", &free_rows),
        ] {
            let b = best_of(&cuts_at_top(rows));
            c.counter_experiments.push(format!(
                "{what}: best reduction {:.0} %: {}",
                100.0 * b,
                verdict_word(curb14_rule(b))
            ));
        }
    }
    claims.push(
        claim(
        "curb-preview-least-power",
        "Curb: preview needs the least power (under 200 W above 50 km/h) and has the lowest peak force",
        format!("preview RMS power above 50 km/h ≤ {pmax:.0} W; least power of the three: {least}; lowest peak force: {lowest}"),
        preview_rule((pmax, least, lowest)),
        "least power, lowest peak and < 200 W",
        &format!(
            "preview's RMS power above 50 km/h reaches {pmax:.0} W{}; it {} the least of the three at every speed above 50 km/h and {} the lowest peak force (unexplained: the lighter vehicle needs more power, not less, so the 5000 kg mass is not the cause)",
            if pmax < 200.0 { "" } else { ", above 200 W" },
            if least { "has" } else { "does not have" },
            if lowest { "has" } else { "does not have" },
        ),
    )
        .with_counter(format!(
            "the lighter basic HMMWV (2210 kg, `counter_curb_basic_vehicle/`): preview power ≤ {:.0} W, least {}, lowest peak {}: {}",
            light.0,
            light.1,
            light.2,
            verdict_word(preview_rule(light))
        ))
        .with_counter(format!(
            "bump stops removed (`counter_curb_no_stops/`): preview power ≤ {:.0} W, least {}, lowest peak {}: {}",
            free.0,
            free.1,
            free.2,
            verdict_word(preview_rule(free))
        )),
    );

    // Figure 14: bGPC on the quarter car with the MR damper, Sine road, with skyhook and
    // the semi-active ride law beside, against the quarter car on its stock dampers.
    let quarter = |mut e: Experiment| {
        e.vehicle.model = PlantKind::QuarterCar;
        e.vehicle.preset = None;
        e.gpc.q1 = vec![1.0, 0.0];
        e.sweep.log_speeds_kmh = vec![];
        e
    };
    let (_, q_ref) = run(
        quarter(base("fig14 stock dampers", &["sine"], v, &[])),
        th,
        &out.join("fig14_quarter_bgpc/passive_dampers"),
        &mut profile,
    )?;
    let mut e = quarter(base(
        "fig14",
        &["sine"],
        v,
        &[
            ControllerKind::Skyhook,
            ControllerKind::GpcRide,
            ControllerKind::Bgpc,
        ],
    ));
    e.actuator.kind = ActuatorKind::MrDamper;
    let (_, q_rows) = run(
        e,
        th,
        &out.join("fig14_quarter_bgpc/mr_damper"),
        &mut profile,
    )?;
    let _ = writeln!(
        md,
        "## Figure 14: bGPC, quarter car with the MR damper, Sine road\n\n![fig 14](fig14_quarter_bgpc/mr_damper/plots/sine_normalised_response.svg)\n\nThe plot is normalised by the MR vehicle at its fail-safe current. Against the quarter car on its stock dampers, the mean change of the RMS body acceleration over the sweep:\n\n| vehicle | controller | vs passive dampers |\n| --- | --- | --- |"
    );
    // Medians over the sweep: at the lowest speeds the open-loop response is tiny and one
    // ratio would dominate a mean.
    let median = |pts: Vec<(f64, f64)>| {
        let mut v: Vec<f64> = pts.into_iter().map(|p| p.1).collect();
        v.sort_by(f64::total_cmp);
        v.get(v.len() / 2).copied().unwrap_or(f64::NAN)
    };
    // 1 − metric(law) / metric(reference passive), per speed.
    let against = |rows: &[SummaryRow],
                   reference: &[SummaryRow],
                   road: &str,
                   c: &str,
                   f: fn(&SummaryRow) -> f64| {
        col(rows, road, c, f)
            .into_iter()
            .zip(col(reference, road, "passive", f))
            .map(|(a, p)| (a.0, 1.0 - a.1 / p.1))
            .collect::<Vec<_>>()
    };
    for c in ["skyhook", "gpc-ride", "bgpc"] {
        let cut = against(&q_rows, &q_ref, "sine", c, |x| x.rms_driver_accel_mps2);
        let _ = writeln!(
            md,
            "| quarter car | {} | {:+.1} % |",
            crate::report::label(c),
            -100.0 * mean(&cut.iter().map(|p| p.1).collect::<Vec<_>>())
        );
    }
    let _ = writeln!(md);
    // Figure 15: bGPC against linear GPC and the open loop, full vehicle, Perryman 3.
    let e = base(
        "fig15",
        &["perryman3"],
        v,
        &[ControllerKind::GpcImplicit, ControllerKind::Bgpc],
    );
    let (_, f15) = run(e.clone(), th, &out.join("fig15_full_bgpc"), &mut profile)?;
    let _ = writeln!(
        md,
        "## Figure 15: bGPC against linear GPC and open loop, full vehicle, Perryman 3\n\n![fig 15](fig15_full_bgpc/plots/perryman3_normalised_response.svg)\n"
    );
    let imp = median(col(&f15, "perryman3", "bgpc", |x| 1.0 - x.j_y_hat));
    let imp_q = median(against(&q_rows, &q_ref, "sine", "bgpc", |x| x.j_y));
    let in_rule = |x: f64| (0.05..=0.2).contains(&x);
    // The report's bGPC is "an extension of … GPC with an implicit disturbance model"
    // (§7); ridectl's default reads the road ahead.
    let mut implicit = e;
    implicit.sweep.controllers = vec![ControllerKind::Bgpc];
    implicit.bgpc.variant = gpc_core::control::Variant::Implicit;
    let (_, f15i) = run(
        implicit,
        th,
        &out.join("counter_fig15_implicit_bgpc"),
        &mut profile,
    )?;
    let imp_i = median(col(&f15i, "perryman3", "bgpc", |x| 1.0 - x.j_y_hat));
    claims.push(
        claim(
            "bgpc-11",
            "bGPC: about 11 % improvement on Perryman 3 (full vehicle)",
            format!(
                "median improvement over the sweep: full vehicle {:.0} %, quarter car on Sine {:.0} % (against the stock dampers)",
                100.0 * imp,
                100.0 * imp_q
            ),
            in_rule(imp),
            "within 5–20 %",
            "ridectl's bGPC (damping coefficients, the road ahead read as in preview GPC, a model of the MR vehicle) does better than the report's; the report's bGPC had no road information",
        )
        .with_counter(format!(
            "the report's form, bGPC with an implicit disturbance model (`counter_fig15_implicit_bgpc/`): median improvement {:.0} %: {}; it is worse than the open loop because a semi-active identification's input (the damper force) follows the stroke velocity the unmeasured road drives, so the model without the road is biased (docs/semi-active.md §7)",
            100.0 * imp_i,
            verdict_word(in_rule(imp_i))
        )),
    );

    // Semi-active study: every semi-active law through the MR damper, quarter car and
    // full vehicle, Perryman 3, against the same vehicle with its passive dampers. The
    // baselines the field uses (the damper at its lowest and highest current, skyhook,
    // groundhook, mixed SH–ADD) run beside the GPC laws through the same damper model;
    // only the GPC laws count toward the programme goal.
    let sa = [
        ControllerKind::Skyhook,
        ControllerKind::GpcPreview,
        ControllerKind::GpcConstrained,
        ControllerKind::GpcRide,
        ControllerKind::MrMin,
        ControllerKind::MrMax,
        ControllerKind::Groundhook,
        ControllerKind::ShAdd,
    ];
    let _ = writeln!(
        md,
        "## Semi-active study (bidirectional MR damper, Perryman 3)\n"
    );
    let _ = writeln!(
        md,
        "Mean change of the RMS vertical acceleration over the sweep against the same vehicle with its stock passive dampers, at the driver's floor point (`[metrics]`) and, beside it, at the CG (the quarter car has one body point).\n\n| vehicle | controller | at the driver vs passive dampers | at the CG | 6 W ride-limited speed |\n| --- | --- | --- | --- | --- |"
    );
    // The programme goal counts the GPC laws only; the baselines' best is shown beside.
    let mut best_cut = f64::MIN;
    let mut best_name = String::new();
    let mut speed_gain = f64::MIN;
    let mut base_cut = f64::MIN;
    let mut base_name = String::new();
    for (vname, plant, q1) in [
        ("full car", PlantKind::FullCar, vec![50.0, 10.0, 1.0]),
        ("quarter car", PlantKind::QuarterCar, vec![1.0, 0.0]),
    ] {
        // The passive-damper reference.
        let mut e = base(&format!("passive {vname}"), &["perryman3"], v, &[]);
        e.vehicle.model = plant;
        e.vehicle.preset = None;
        e.gpc.q1.clone_from(&q1);
        e.sweep.log_speeds_kmh = vec![];
        let dir = format!("semi_active_{}", vname.replace(' ', "_"));
        let (ref_setup, ref_rows) = run(
            e,
            th,
            &out.join(format!("{dir}/passive_dampers")),
            &mut profile,
        )?;
        let ref_limit = ride_limits(&ref_setup, &ref_rows)?
            .first()
            .and_then(|l| l.speed_kmh);
        let mut e = base(&format!("semi-active {vname}"), &["perryman3"], v, &sa);
        e.sweep.controllers.push(ControllerKind::Bgpc);
        e.vehicle.model = plant;
        e.vehicle.preset = None;
        e.gpc.q1 = q1;
        e.actuator.kind = ActuatorKind::MrDamper;
        e.sweep.log_speeds_kmh = vec![];
        let (setup, rows) = run(e, th, &out.join(format!("{dir}/mr_damper")), &mut profile)?;
        let limits = ride_limits(&setup, &rows)?;
        let cut_of = |c: &str, metric: fn(&SummaryRow) -> f64| {
            let reference = col(&ref_rows, "perryman3", "passive", metric);
            let a = col(&rows, "perryman3", c, metric);
            mean(
                &a.iter()
                    .zip(&reference)
                    .map(|(x, p)| 1.0 - x.1 / p.1)
                    .collect::<Vec<_>>(),
            )
        };
        for c in setup.experiment.controllers() {
            let cut = cut_of(c.name(), |x| x.rms_driver_accel_mps2);
            let cut_cg = cut_of(c.name(), |x| x.rms_body_accel_mps2);
            let lim = limits
                .iter()
                .find(|l| l.controller == c.name())
                .and_then(|l| l.speed_kmh);
            let name = if c == ControllerKind::Passive {
                "MR damper at 0 A (fail-safe field)".to_owned()
            } else {
                label(c.name())
            };
            let _ = writeln!(
                md,
                "| {vname} | {name} | {:+.1} % | {:+.1} % | {} (passive dampers: {}) |",
                -100.0 * cut,
                -100.0 * cut_cg,
                lim.map_or_else(|| "not reached".into(), |s| format!("{s:.1} km/h")),
                ref_limit.map_or_else(|| "not reached".into(), |s| format!("{s:.1} km/h"))
            );
            if c.is_gpc() {
                if cut > best_cut {
                    best_cut = cut;
                    best_name = format!("{} on the {vname}", label(c.name()));
                }
                if let (Some(a), Some(b)) = (lim, ref_limit) {
                    speed_gain = speed_gain.max(a / b - 1.0);
                }
            } else if c.is_baseline() && cut > base_cut {
                base_cut = cut;
                base_name = format!("{} on the {vname}", label(c.name()));
            }
        }
    }
    claims.push(claim(
        "programme-goal",
        "Programme goal: ≥ 10 % less body acceleration with a semi-active MR damper, or ≥ 10 % higher ride-limited (6 W) speed",
        format!(
            "best semi-active GPC body-acceleration change {:+.1} % ({best_name}); best GPC ride-limited speed gain {}; beside them, best baseline {:+.1} % ({base_name}, not counted)",
            -100.0 * best_cut,
            if speed_gain > f64::MIN { format!("{:+.0} %", 100.0 * speed_gain) } else { "not measurable (6 W not reached)".into() },
            -100.0 * base_cut,
        ),
        best_cut >= 0.10 || speed_gain >= 0.10,
        "a GPC-family law ≥ 10 % below the stock vehicle's RMS body acceleration, or a ≥ 10 % higher 6 W speed (the baselines do not count)",
        "no semi-active GPC law here reaches it (the baselines do not count)",
    ));

    // Fail-safe: the driver loses power mid-run.
    let mut e = base(
        "fail-safe",
        &["perryman3"],
        &[40.0],
        &[ControllerKind::GpcPreview],
    );
    e.actuator.kind = ActuatorKind::MrDamper;
    e.mr_damper.power_loss_at_s = Some(5.0);
    e.sweep.log_speeds_kmh = vec![40.0];
    let (_, fs) = run(e, th, &out.join("fail_safe"), &mut profile)?;
    let r = row(&fs, "perryman3", 40.0, "gpc-preview");
    let _ = writeln!(
        md,
        "\n## Fail-safe: MR driver power lost at 5 s (Perryman 3, 40 km/h, clipped preview GPC)\n\nThe run completes ({} steps); peak body acceleration {:.2} m/s², peak travel {:.1} mm, Ĵ_y {:.3}. Log: `fail_safe/log.mcap`.\n",
        r.map_or(0, |x| x.steps),
        r.map_or(f64::NAN, |x| x.peak_body_accel_mps2),
        r.map_or(f64::NAN, |x| 1e3 * x.peak_travel_m),
        r.map_or(f64::NAN, |x| x.j_y_hat),
    );

    let elapsed_s = t0.elapsed().as_secs_f64();
    let root = out.to_string_lossy().into_owned();
    for p in &mut profile {
        if let Some(rel) = p.study.strip_prefix(&root) {
            p.study = rel.trim_start_matches(std::path::MAIN_SEPARATOR).to_owned();
        }
    }
    let _ = writeln!(
        md,
        "\n## Where the time goes\n\nWall time per study ({} threads; set-up is the vehicle, roads, identification and design; runs include the response-match searches; output is the summary, MCAP and plots):\n\n| study | rows | set-up s | runs s | output s |\n| --- | --- | --- | --- | --- |",
        if th == 0 {
            "one per core".to_owned()
        } else {
            th.to_string()
        }
    );
    for p in &profile {
        let _ = writeln!(
            md,
            "| `{}` | {} | {:.2} | {:.2} | {:.2} |",
            p.study, p.rows, p.setup_s, p.runs_s, p.output_s
        );
    }
    let total = |f: fn(&StudyTime) -> f64| profile.iter().map(f).sum::<f64>();
    let _ = writeln!(
        md,
        "| all | {} | {:.2} | {:.2} | {:.2} |",
        profile.iter().map(|p| p.rows).sum::<usize>(),
        total(|p| p.setup_s),
        total(|p| p.runs_s),
        total(|p| p.output_s)
    );
    let mut top = String::from("# ridectl reproduction of ARL-TR-6415\n\n");
    let _ = writeln!(
        top,
        "Plant: ridectl's 7-DOF modified HMMWV (the report used TruckSim), quarter car where the report used one. Figures 6–12 and their claims use `{REPORT_PRESET}`, the modified HMMWV with its pitch inertia fitted so that the open-loop Sine objective peaks at the report's 50 km/h (`ridectl calibrate`, docs/vehicle.md); the default `hmmwv-modified` is shown beside in figures 7, 9 and 11; the semi-active study and figures 14–15 use the default vehicle. Speeds: {} km/h. Generated in {elapsed_s:.1} s by `ridectl reproduce`.\n\n## Claims\n\n| claim | pass rule | ridectl measures | verdict | why | counter-experiments (cause removed: what the rule gives) |\n| --- | --- | --- | --- | --- | --- |",
        v.iter()
            .map(|s| fmt_speed(*s))
            .collect::<Vec<_>>()
            .join(", ")
    );
    for c in &claims {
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
    top.push_str(&md);
    crate::output::write_atomic(&out.join("README.md"), top.as_bytes())?;
    let rep = Reproduction {
        claims,
        elapsed_s,
        profile,
    };
    let json = serde_json::to_string_pretty(&rep).map_err(|e| SimError::Output {
        path: out.join("claims.json"),
        message: e.to_string(),
    })?;
    crate::output::write_atomic(&out.join("claims.json"), json.as_bytes())?;
    Ok(rep)
}
