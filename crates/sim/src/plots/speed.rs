//! Controller metrics against vehicle speed (ARL-TR-6415 figs. 6, 7, 9, 11).
//!
//! The report shows, per road, four panels: normalised response Ĵ_y (with
//! open loop at 1), RMS actuator force, RMS actuator power, and the force-
//! and power-normalised effectiveness E_F = (1 − Ĵ_y)/F_rms, E_P = (1 − Ĵ_y)/P_rms.

use super::{Figure, Series};

/// X axis description of every metric-vs-speed figure.
pub const SPEED_LABEL: &str = "speed (km/h)";

/// A metric of the report's metric-vs-speed figures, with its axis label.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Metric {
    /// Ĵ_y = J̄_y,CL / J̄_y,OL (dimensionless); open loop is 1.
    NormalisedResponse,
    /// √J̄_F, RMS actuator force (N).
    RmsForce,
    /// √J̄_P, RMS actuator power (W).
    RmsPower,
    /// E_F = (1 − Ĵ_y) / F_rms (1/N).
    ForceEffectiveness,
    /// E_P = (1 − Ĵ_y) / P_rms (1/W).
    PowerEffectiveness,
}

impl Metric {
    /// All metrics, in the report's panel order.
    pub const ALL: [Metric; 5] = [
        Metric::NormalisedResponse,
        Metric::RmsForce,
        Metric::RmsPower,
        Metric::ForceEffectiveness,
        Metric::PowerEffectiveness,
    ];

    /// Its column of the metrics table ([`crate::summary::columns`]), where its values are read.
    #[must_use]
    pub fn column(self) -> &'static str {
        match self {
            Metric::NormalisedResponse => "j_y_hat",
            Metric::RmsForce => "rms_force_n",
            Metric::RmsPower => "rms_power_w",
            Metric::ForceEffectiveness => "e_force_per_n",
            Metric::PowerEffectiveness => "e_power_per_w",
        }
    }

    /// Its value in a summary row (NaN where absent: the open loop's effectiveness).
    #[must_use]
    pub fn value(self, row: &crate::summary::SummaryRow) -> f64 {
        crate::summary::columns::number(row, self.column())
    }

    /// Short name, used in titles.
    pub fn name(self) -> &'static str {
        match self {
            Metric::NormalisedResponse => "normalised response",
            Metric::RmsForce => "actuator force",
            Metric::RmsPower => "actuator power",
            Metric::ForceEffectiveness => "force-normalised effectiveness",
            Metric::PowerEffectiveness => "power-normalised effectiveness",
        }
    }

    /// Y axis description with unit.
    pub fn y_label(self) -> &'static str {
        match self {
            Metric::NormalisedResponse => "normalised response Ĵ_y (–)",
            Metric::RmsForce => "RMS actuator force (N)",
            Metric::RmsPower => "RMS actuator power (W)",
            Metric::ForceEffectiveness => "force-normalised effectiveness (1/N)",
            Metric::PowerEffectiveness => "power-normalised effectiveness (1/W)",
        }
    }

    /// The reference line the report draws for this metric: open loop at 1
    /// on the normalised response, none elsewhere.
    pub fn reference(self) -> Option<(f64, &'static str)> {
        match self {
            Metric::NormalisedResponse => Some((1.0, "open loop")),
            _ => None,
        }
    }

    /// A metric-vs-speed figure of this metric on `road`, titled
    /// "`caption`: `name`" with `caption` from [`algorithms_caption`].
    pub fn figure(self, road: &str, speeds_kmh: &[f64], series: &[(String, Vec<f64>)]) -> Figure {
        let title = format!("{}: {}", algorithms_caption(road), self.name());
        metric_vs_speed(&title, self.y_label(), speeds_kmh, series, self.reference())
    }
}

/// Absorbed power at the driver against speed (the programme's ride-limit figure): one
/// series per controller, the 6 W limit as the dashed reference line and each controller's
/// ride-limited speed (`limits_kmh`, one per series, `None` outside the sweep) as a dotted
/// vertical line in its colour; logarithmic y axis.
pub fn absorbed_power_figure(
    road: &str,
    speeds_kmh: &[f64],
    series: &[(String, Vec<f64>)],
    limits_kmh: &[Option<f64>],
) -> Figure {
    let mut fig = metric_vs_speed(
        &format!("Ride limit on {road} road profile: absorbed power at the driver"),
        "vertical absorbed power at the driver (W)",
        speeds_kmh,
        series,
        Some((crate::metrics::ABSORBED_POWER_LIMIT_W, "6 W ride limit")),
    );
    // Absorbed power spans decades over a sweep (mW at walking pace, tens of W on the
    // stops): a log axis keeps the 6 W line and both ends readable.
    fig.log_y = true;
    fig.marks = limits_kmh
        .iter()
        .enumerate()
        .filter_map(|(k, v)| v.map(|v| (k, v)))
        .collect();
    fig
}

/// Fraction of each run spent on a bump or rebound stop (the largest over the corners)
/// against speed, one series per controller.
pub fn stop_contact_figure(
    road: &str,
    speeds_kmh: &[f64],
    series: &[(String, Vec<f64>)],
) -> Figure {
    metric_vs_speed(
        &format!("Bump-stop contact on {road} road profile"),
        "time on a bump/rebound stop, worst corner (fraction)",
        speeds_kmh,
        series,
        None,
    )
}

/// The control weight R1 the response-matched protocol chose per speed (`[response_match]`),
/// one series per matched controller, logarithmic y axis.
pub fn matched_r1_figure(
    road: &str,
    reference: &str,
    speeds_kmh: &[f64],
    series: &[(String, Vec<f64>)],
) -> Figure {
    let mut fig = metric_vs_speed(
        &format!("Control weights matching the response of {reference} on {road} road profile"),
        "control weight R1 (1/N²)",
        speeds_kmh,
        series,
        None,
    );
    fig.log_y = true;
    fig
}

/// The report's caption of figs. 7, 9 and 11: "Effect of GPC algorithms on
/// `road` road profile".
pub fn algorithms_caption(road: &str) -> String {
    format!("Effect of GPC algorithms on {road} road profile")
}

/// The report's caption of fig. 6: "Effect of control weights on GPC with
/// preview control on `road` road profile".
pub fn control_weights_caption(road: &str) -> String {
    format!("Effect of control weights on GPC with preview control on {road} road profile")
}

/// A figure of one metric against speed: every series shares `speeds_kmh`
/// as x, x is labelled [`SPEED_LABEL`], and `reference` (e.g. `(1.0, "open
/// loop")`) becomes a horizontal dashed line.
///
/// Nothing is checked here: a series whose length differs from `speeds_kmh`
/// is reported by [`super::render_svg`] as [`super::PlotError::LengthMismatch`].
pub fn metric_vs_speed(
    title: &str,
    y_label: &str,
    speeds_kmh: &[f64],
    series: &[(String, Vec<f64>)],
    reference: Option<(f64, &str)>,
) -> Figure {
    Figure {
        title: title.to_string(),
        x_label: SPEED_LABEL.to_string(),
        y_label: y_label.to_string(),
        series: series
            .iter()
            .map(|(label, y)| Series::new(label.clone(), speeds_kmh.to_vec(), y.clone()))
            .collect(),
        reference_line: reference.map(|(v, l)| (v, l.to_string())),
        ..Figure::default()
    }
}

#[cfg(test)]
mod tests {
    use super::super::test_util::*;
    use super::super::{PlotError, panel_svg, render_svg};
    use super::*;

    #[test]
    fn absorbed_power_figure_marks_the_limits() {
        let v = speeds();
        let series = vec![
            ("open loop".to_string(), v.iter().map(|s| s / 8.0).collect()),
            (
                "GPC with preview".to_string(),
                v.iter().map(|s| s / 12.0).collect(),
            ),
        ];
        let fig = absorbed_power_figure("Sine", &v, &series, &[Some(48.0), Some(72.0)]);
        assert_eq!(fig.marks, [(0, 48.0), (1, 72.0)]);
        assert_eq!(fig.reference_line.as_ref().map(|r| r.0), Some(6.0));
        let svg = render_svg(&fig).unwrap();
        assert_well_formed(&svg);
        assert!(texts(&svg).iter().any(|t| t.contains("6 W ride limit")));
        let none = absorbed_power_figure("Sine", &v, &series, &[None, None]);
        assert!(none.marks.is_empty());
        // A mark draws one more line than the unmarked figure.
        let lines = |s: &str| tags(s, "polyline").len() + tags(s, "line").len();
        assert!(lines(&svg) > lines(&render_svg(&none).unwrap()));
    }

    fn speeds() -> Vec<f64> {
        (0..=8).map(|i| f64::from(i) * 10.0).collect()
    }

    fn controllers(open_loop: bool) -> Vec<(String, Vec<f64>)> {
        let mut v = vec![
            (
                "GPC with implicit disturbance".to_string(),
                vec![0.9, 0.8, 0.6, 0.5, 0.4, 0.45, 0.5, 0.55, 0.6],
            ),
            (
                "GPC with explicit disturbance".to_string(),
                vec![0.85, 0.7, 0.55, 0.45, 0.4, f64::NAN, 0.45, 0.5, 0.55],
            ),
            (
                "GPC with preview control".to_string(),
                vec![0.8, 0.65, 0.5, 0.42, 0.38, 0.4, 0.44, 0.48, 0.52],
            ),
        ];
        if open_loop {
            v.insert(0, ("open loop".to_string(), vec![1.0; 9]));
        }
        v
    }

    #[test]
    fn metric_figure_has_speed_axis_reference_and_series() {
        let fig = Metric::NormalisedResponse.figure("Sine", &speeds(), &controllers(false));
        assert_eq!(fig.x_label, "speed (km/h)");
        assert_eq!(
            fig.title,
            "Effect of GPC algorithms on Sine road profile: normalised response"
        );
        assert_eq!(fig.reference_line, Some((1.0, "open loop".to_string())));
        assert_eq!(fig.series.len(), 3);
        assert!(fig.series.iter().all(|s| s.x == speeds()));

        let svg = render_svg(&fig).unwrap();
        assert_well_formed(&svg);
        // Implicit (vermillion) and preview (green) unbroken; explicit (blue)
        // has a NaN at 50 km/h → two polylines.
        assert_eq!(polylines(&svg, "#D55E00").len(), 1);
        assert_eq!(polylines(&svg, "#009E73").len(), 1);
        let blue = polylines(&svg, "#0072B2");
        assert_eq!(blue.len(), 2);
        assert_eq!((blue[0].len(), blue[1].len()), (5, 3));
        // Reference dashes present and labelled.
        assert!(polylines(&svg, "#555555").len() > 10);
        let texts = texts(&svg);
        for s in &fig.series {
            assert!(texts.contains(&s.label), "legend lacks {:?}", s.label);
        }
        assert!(texts.iter().any(|t| t == "open loop"));
        assert!(texts.iter().any(|t| t == "normalised response Ĵ_y (–)"));
    }

    #[test]
    fn y_order_is_preserved_at_each_speed() {
        let fig = metric_vs_speed(
            "t",
            "RMS actuator force (N)",
            &speeds(),
            &controllers(true),
            None,
        );
        let svg = render_svg(&fig).unwrap();
        let ol = &polylines(&svg, "#000000")[0];
        let imp = &polylines(&svg, "#D55E00")[0];
        let pre = &polylines(&svg, "#009E73")[0];
        for i in 0..9 {
            assert_eq!(ol[i].0, imp[i].0);
            // Data: open loop > implicit > preview at every speed, so SVG y
            // (downwards) is in the opposite order.
            assert!(ol[i].1 < imp[i].1 && imp[i].1 < pre[i].1, "speed index {i}");
        }
    }

    #[test]
    fn a_road_panel_of_four_metrics() {
        let s = speeds();
        let c = controllers(false);
        let figs: Vec<Figure> = [
            Metric::NormalisedResponse,
            Metric::RmsForce,
            Metric::ForceEffectiveness,
            Metric::PowerEffectiveness,
        ]
        .iter()
        .map(|m| m.figure("Curb", &s, &c))
        .collect();
        let svg = panel_svg(&figs, 2).unwrap();
        assert_well_formed(&svg);
        assert!(svg.contains(r#"width="1600" height="1000""#));
        // Four figures × one unbroken preview line each.
        assert_eq!(polylines(&svg, "#009E73").len(), 4);
        let texts = texts(&svg);
        for m in Metric::ALL.iter().filter(|m| **m != Metric::RmsPower) {
            assert!(texts.iter().any(|t| t == m.y_label()), "{m:?}");
        }
    }

    #[test]
    fn mismatched_speed_count_is_an_error() {
        let mut c = controllers(false);
        c[1].1.pop();
        let fig = metric_vs_speed("t", "y", &speeds(), &c, None);
        assert_eq!(
            render_svg(&fig),
            Err(PlotError::LengthMismatch {
                label: "GPC with explicit disturbance".into(),
                x_len: 9,
                y_len: 8
            })
        );
    }

    #[test]
    fn log_effectiveness_plot_renders() {
        let c = vec![(
            "GPC with preview control".to_string(),
            vec![1e-4, 2e-4, 5e-4, 1e-3, 0.0, 2e-3, 3e-3, 4e-3, 5e-3],
        )];
        let mut fig = Metric::ForceEffectiveness.figure("Sine", &speeds(), &c);
        fig.log_y = true;
        let svg = render_svg(&fig).unwrap();
        // The zero at 40 km/h is skipped: two runs.
        assert_eq!(polylines(&svg, "#009E73").len(), 2);
        assert!(texts(&svg).iter().any(|t| t == "0.001"));
    }
}
