//! Figure 6: the effect of the control weight R on preview GPC, Sine road, and its three
//! claims.

use super::{Ctx, base, claim, col, mean, on_report_vehicle, row, verdict_word};
use crate::config::{ControllerKind, ControllerOverride, Experiment};
use crate::error::SimError;
use crate::plots::{self, Metric};
use crate::summary::SummaryRow;
use std::fmt::Write as _;

/// Runs figure 6 (one experiment per R), plots it and checks its claims.
pub(super) fn figure(cx: &mut Ctx<'_>) -> Result<(), SimError> {
    let (v, out) = (cx.v, cx.out);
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
        let (_, rows) = cx.run(e, &out.join(format!("fig06_r{r:e}")))?;
        by_r.push((r, rows));
    }
    plots_of(cx, &by_r)?;
    claims_of(cx, &by_r)?;
    let _ = writeln!(
        cx.md,
        "## Figure 6: effect of R on preview GPC, Sine road\n\n![fig 6](fig06.svg)\n\n![fig 6 E_P](fig06_power_effectiveness.svg)\n"
    );

    Ok(())
}

/// Figure 6's panel and its power-effectiveness plot.
pub(super) fn plots_of(cx: &mut Ctx<'_>, by_r: &[(f64, Vec<SummaryRow>)]) -> Result<(), SimError> {
    let (v, out) = (cx.v, cx.out);
    let series = |m: Metric| -> Vec<(String, Vec<f64>)> {
        by_r.iter()
            .map(|(r, rows)| {
                let vals = v
                    .iter()
                    .map(|&s| row(rows, "sine", s, "gpc-preview").map_or(f64::NAN, |x| m.value(x)))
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
    Ok(())
}

/// Per R, the mean over the sweep of preview GPC's finite values of `f` on Sine.
fn per_r_means(by_r: &[(f64, Vec<SummaryRow>)], f: fn(&SummaryRow) -> Option<f64>) -> Vec<f64> {
    by_r.iter()
        .map(|(_, rows)| {
            mean(
                &col(rows, "sine", "gpc-preview", |x| f(x).unwrap_or(f64::NAN))
                    .iter()
                    .map(|p| p.1)
                    .filter(|x| x.is_finite())
                    .collect::<Vec<_>>(),
            )
        })
        .collect()
}

/// The effect-of-R claims, with the R = 1e-9 counter-experiment.
pub(super) fn claims_of(cx: &mut Ctx<'_>, by_r: &[(f64, Vec<SummaryRow>)]) -> Result<(), SimError> {
    let (v, out) = (cx.v, cx.out);
    let ef = per_r_means(by_r, |x| x.e_force_per_n);
    let spread =
        ef.iter().copied().fold(f64::MIN, f64::max) / ef.iter().copied().fold(f64::MAX, f64::min);
    cx.claims.push(claim(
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
    let ep = per_r_means(by_r, |x| x.e_power_per_w);
    let falls = ep.windows(2).all(|w| w[0] < w[1]);
    cx.claims.push(claim(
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
    let (_, cheap_rows) = cx.run(cheap, &out.join("counter_fig06_r1e-9"))?;
    let peak_cheap = cheap_rows
        .iter()
        .map(|x| x.peak_force_n)
        .fold(0.0, f64::max);
    cx.claims.push(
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

    Ok(())
}
