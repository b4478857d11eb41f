//! Time histories at one speed (ARL-TR-6415 figs. 8, 10, 12): one response,
//! for open loop and each controller.
//!
//! Long runs (thousands of samples) are fine: lines are thinned to the
//! pixel resolution keeping each column's extremes, and markers are thinned
//! to about a dozen per series (see [`super::style::THINNED_MARKERS`]).

use super::{Figure, Series};

/// X axis description of every time history.
pub const TIME_LABEL: &str = "time (s)";

/// A response plotted in the report's time histories, with its axis label.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Response {
    /// Chassis pitch (deg).
    Pitch,
    /// Chassis roll (deg).
    Roll,
    /// Chassis vertical acceleration (g).
    BodyAcceleration,
    /// Low-pass-filtered response objective J_y (dimensionless).
    ResponseObjective,
    /// Actuator force of one corner (N).
    ActuatorForce,
}

impl Response {
    /// Short name, used in titles.
    pub fn name(self) -> &'static str {
        match self {
            Response::Pitch => "chassis pitch",
            Response::Roll => "chassis roll",
            Response::BodyAcceleration => "chassis vertical acceleration",
            Response::ResponseObjective => "response objective",
            Response::ActuatorForce => "actuator force",
        }
    }

    /// Y axis description with unit.
    pub fn y_label(self) -> &'static str {
        match self {
            Response::Pitch => "pitch (deg)",
            Response::Roll => "roll (deg)",
            Response::BodyAcceleration => "vertical acceleration (g)",
            Response::ResponseObjective => "low-pass objective J_y (–)",
            Response::ActuatorForce => "actuator force (N)",
        }
    }

    /// A time history of this response on `road` at `speed_kmh`, titled
    /// "`caption`: `name`" with `caption` from [`time_history_caption`].
    pub fn figure(
        self,
        road: &str,
        speed_kmh: f64,
        t_s: &[f64],
        series: &[(String, Vec<f64>)],
    ) -> Figure {
        let title = format!("{}: {}", time_history_caption(road, speed_kmh), self.name());
        time_history(&title, self.y_label(), t_s, series)
    }
}

/// The report's caption of figs. 10 and 12: "Time history of GPC algorithms
/// on `road` course at `speed` km/h" (speed printed without trailing zeros).
pub fn time_history_caption(road: &str, speed_kmh: f64) -> String {
    format!("Time history of GPC algorithms on {road} course at {speed_kmh} km/h")
}

/// A time-history figure: every series shares `t_s` as x, labelled
/// [`TIME_LABEL`].
///
/// Nothing is checked here: a series whose length differs from `t_s` is
/// reported by [`super::render_svg`] as [`super::PlotError::LengthMismatch`].
pub fn time_history(
    title: &str,
    y_label: &str,
    t_s: &[f64],
    series: &[(String, Vec<f64>)],
) -> Figure {
    Figure {
        title: title.to_string(),
        x_label: TIME_LABEL.to_string(),
        y_label: y_label.to_string(),
        series: series
            .iter()
            .map(|(label, y)| Series::new(label.clone(), t_s.to_vec(), y.clone()))
            .collect(),
        ..Figure::default()
    }
}

#[cfg(test)]
mod tests {
    use super::super::test_util::*;
    use super::super::{PlotError, render_svg};
    use super::*;

    fn run(n: usize) -> (Vec<f64>, Vec<(String, Vec<f64>)>) {
        let t: Vec<f64> = (0..n).map(|i| i as f64 * 1e-3).collect();
        let wave = |amp: f64| {
            t.iter()
                .map(|t| amp * (2.0 * std::f64::consts::PI * 1.4 * t).sin())
                .collect()
        };
        (
            t.clone(),
            vec![
                ("open loop".to_string(), wave(2.0)),
                ("GPC with implicit disturbance".to_string(), wave(1.0)),
                ("GPC with explicit disturbance".to_string(), wave(0.8)),
                ("GPC with preview control".to_string(), wave(0.7)),
            ],
        )
    }

    #[test]
    fn time_history_of_a_long_run() {
        let (t, s) = run(10_800); // 150 m at 50 km/h, 1 kHz
        let fig = Response::Pitch.figure("Sine", 50.0, &t, &s);
        assert_eq!(
            fig.title,
            "Time history of GPC algorithms on Sine course at 50 km/h: chassis pitch"
        );
        assert_eq!(fig.x_label, "time (s)");
        assert_eq!(fig.y_label, "pitch (deg)");
        assert!(fig.reference_line.is_none());
        let svg = render_svg(&fig).unwrap();
        assert_well_formed(&svg);
        let (x0, _, x1, _) = super::super::style::plot_rect((0, 0), fig.size_px);
        for colour in ["#000000", "#D55E00", "#0072B2", "#009E73"] {
            let lines = polylines(&svg, colour);
            assert_eq!(lines.len(), 1, "{colour}");
            let l = &lines[0];
            // Thinned to at most 4 points per pixel column, x never decreasing,
            // spanning the 5 %-margin range.
            assert!(l.len() <= 4 * (x1 - x0) as usize, "{colour}: {}", l.len());
            assert!(l.windows(2).all(|w| w[0].0 <= w[1].0));
            let span = l.last().unwrap().0 - l[0].0;
            assert!((f64::from(span) - f64::from(x1 - 1 - x0) / 1.1).abs() <= 2.0);
        }
        // Open loop has the largest amplitude: it reaches the highest row.
        let top = |c: &str| polylines(&svg, c)[0].iter().map(|p| p.1).min().unwrap();
        assert!(top("#000000") < top("#D55E00") && top("#D55E00") < top("#0072B2"));
        let texts = texts(&svg);
        for (label, _) in &s {
            assert!(texts.contains(label), "legend lacks {label}");
        }
        // The document stays small: well under 1 MB for 4 × 10 800 samples.
        assert!(svg.len() < 400_000, "{} bytes", svg.len());
    }

    #[test]
    fn time_history_is_deterministic_and_checks_lengths() {
        let (t, mut s) = run(500);
        let fig = time_history("Curb at 72 km/h", "vertical acceleration (g)", &t, &s);
        assert_eq!(render_svg(&fig).unwrap(), render_svg(&fig).unwrap());
        s[2].1.truncate(10);
        let fig = time_history("Curb", "vertical acceleration (g)", &t, &s);
        assert!(matches!(
            render_svg(&fig),
            Err(PlotError::LengthMismatch {
                x_len: 500,
                y_len: 10,
                ..
            })
        ));
    }

    #[test]
    fn caption_prints_speed_plainly() {
        assert_eq!(
            time_history_caption("Curb", 72.0),
            "Time history of GPC algorithms on Curb course at 72 km/h"
        );
        assert_eq!(
            time_history_caption("Perryman3", 32.5),
            "Time history of GPC algorithms on Perryman3 course at 32.5 km/h"
        );
    }
}
