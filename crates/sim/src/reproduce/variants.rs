//! Figures 7–12: the three GPC variants against speed on Sine, Perryman 3 and the curb
//! (equal R, the report's response-matched protocol, and the default vehicle), and the
//! claims on Sine and Perryman 3.

use super::{
    Ctx, VARIANTS, base, claim, col, mean, on_report_vehicle, row, rows_for, verdict_word,
};
use crate::config::{ControllerKind, Experiment};
use crate::error::SimError;
use crate::summary::{SummaryRow, fmt_speed};
use std::fmt::Write as _;

/// The rows of figures 7–12, per road.
pub(super) struct VariantRows {
    /// At equal R on the calibrated vehicle (the claims are measured on these).
    pub equal: Vec<(&'static str, Vec<SummaryRow>)>,
    /// The report's protocol: implicit and preview at the R matching explicit's response.
    pub matched: Vec<(&'static str, Vec<SummaryRow>)>,
    /// At equal R on the default vehicle.
    pub default_vehicle: Vec<(&'static str, Vec<SummaryRow>)>,
}

/// Runs figures 7–12 and writes their sections.
pub(super) fn figures(cx: &mut Ctx<'_>) -> Result<VariantRows, SimError> {
    let (v, out) = (cx.v, cx.out);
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
        let (_, drows) = cx.run(e.clone(), &out.join(&ddir))?;
        default_rows.push((road, drows));
        let mut e = on_report_vehicle(e);
        e.sweep.log_speeds_kmh = vec![log];
        // The report's protocol (§6.2): explicit at its R at every speed, implicit and
        // preview at the R that matches explicit's response there.
        let mut matched = e.clone();
        matched.name = Some(format!("fig{fig:02} matched"));
        matched.response_match.to = Some(ControllerKind::GpcExplicit);
        let mdir = format!("fig{fig:02}_{road}_matched");
        let (_, mrows) = cx.run(matched, &out.join(&mdir))?;
        let dir = format!("fig{fig:02}_{road}");
        let (_, rows) = cx.run(e, &out.join(&dir))?;
        let s = fmt_speed(log);
        let unmatched = mrows
            .iter()
            .filter(|r| {
                r.response_match
                    .is_some_and(|m| m.status != crate::matching::MatchStatus::Matched)
            })
            .count();
        let _ = writeln!(
            cx.md,
            "## Figure {fig}: GPC variants against speed, {road}\n\nThe report's protocol: explicit GPC at R = {:e} at every speed, implicit and preview at the R that matches explicit's J_y within {:.0} % at each speed ({unmatched} of {} searches stopped short of it, flagged in `{mdir}/summary.json`).\n\n![fig {fig}]({mdir}/plots/{road}_panel.svg)\n\n![fig {fig} R]({mdir}/plots/{road}_matched_r1.svg)\n\nThe same variants at equal R = {:e} (the claims below are measured on these):\n\n![fig {fig} equal R]({dir}/plots/{road}_panel.svg)\n\n![fig {fig} power]({dir}/plots/{road}_actuator_power.svg)\n\nThe same at equal R on the default vehicle (`hmmwv-modified`, its open-loop Sine peak at 56 km/h):\n\n![fig {fig} default vehicle]({ddir}/plots/{road}_panel.svg)\n\n## Figure {th_fig}: time history, {road} {s} km/h\n\n![pitch]({dir}/plots/{road}_{s}kmh_pitch.svg) ![accel]({dir}/plots/{road}_{s}kmh_body_accel.svg) ![force]({dir}/plots/{road}_{s}kmh_force_fl.svg)\n",
            defaults.gpc.r1,
            100.0 * defaults.response_match.tolerance,
            mrows.iter().filter(|r| r.response_match.is_some()).count(),
            defaults.gpc.r1,
        );
        road_rows.push((road, rows));
        matched_rows.push((road, mrows));
    }

    Ok(VariantRows {
        equal: road_rows,
        matched: matched_rows,
        default_vehicle: default_rows,
    })
}

/// The Sine claims (and explicit against preview on Sine and Perryman 3).
pub(super) fn sine_claims(cx: &mut Ctx<'_>, rows: &VariantRows) -> Result<(), SimError> {
    let (v, vmax) = (cx.v, cx.vmax);
    // Sine claims.
    let sine = rows_for(&rows.equal, "sine");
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
    let sine_matched = rows_for(&rows.matched, "sine");
    let v_peak = peak_of(sine);
    let cuts = cuts_at(sine, v_peak);
    let cut = mean(&cuts);
    let cuts_m = cuts_at(sine_matched, v_peak);
    let cut_m = mean(&cuts_m);
    let sine_d = rows_for(&rows.default_vehicle, "sine");
    let v_peak_default = peak_of(sine_d);
    let cut_default = mean(&cuts_at(sine_d, v_peak_default));
    cx.claims.push(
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
    for (road, rows) in [
        ("sine", sine),
        ("perryman3", rows_for(&rows.equal, "perryman3")),
    ] {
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
    cx.claims.push(claim(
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
    cx.claims.push(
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

    Ok(())
}

/// The Perryman 3 claim.
pub(super) fn perryman_claim(cx: &mut Ctx<'_>, rows: &VariantRows) -> Result<(), SimError> {
    // Perryman 3.
    let p3 = rows_for(&rows.equal, "perryman3");
    let olp = col(p3, "perryman3", "passive", |x| x.j_y);
    let (vp, _) = olp
        .iter()
        .copied()
        .fold((0.0, f64::MIN), |a, b| if b.1 > a.1 { b } else { a });
    let cut_p: Vec<f64> = VARIANTS
        .iter()
        .filter_map(|c| row(p3, "perryman3", vp, c.name()).map(|x| 1.0 - x.j_y_hat))
        .collect();
    cx.claims.push(claim(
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

    Ok(())
}
