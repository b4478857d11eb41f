//! Summary rows: one per road × speed × controller with every metric, written as CSV and
//! JSON and read back (for `--resume` and `ridectl merge`).

use columns::COLUMNS;
pub mod columns;

use crate::error::SimError;
use crate::metrics::{CornerContact, RunMetrics, normalised};
use serde::{Deserialize, Serialize};
use std::path::Path;

pub use crate::units::fmt_speed;

/// One run's metrics with the open loop's at the same road and speed.
///
/// Units are in the field names; `j_*` are the report's eqs 27–29 (run means of the
/// 1 Hz low-passed squared signals), `j_y_hat` eq 30, `e_force_per_n` / `e_power_per_w`
/// eqs 31–32 with the RMS values (`docs/design.md` §13.1). Effectiveness is empty for the open
/// loop.
#[derive(Default, Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SummaryRow {
    /// Road name.
    pub road: String,
    /// Speed, km/h.
    pub speed_kmh: f64,
    /// Controller name.
    pub controller: String,
    /// Steps simulated.
    pub steps: usize,
    /// J_y = mean(LPF(yᵀQ1y)) in sensor units squared.
    pub j_y: f64,
    /// Ĵ_y = J_y / J_y,open loop.
    pub j_y_hat: f64,
    /// J_F = mean(LPF(ΣF²)), N².
    pub j_f_n2: f64,
    /// J_P = mean(LPF(Σ(F·v)²)), W².
    pub j_p_w2: f64,
    /// √J_F, N.
    pub rms_force_n: f64,
    /// √J_P, W.
    pub rms_power_w: f64,
    /// (1 − Ĵ_y)/√J_F, 1/N.
    pub e_force_per_n: Option<f64>,
    /// (1 − Ĵ_y)/√J_P, 1/W.
    pub e_power_per_w: Option<f64>,
    /// Peak |F| over corners, N.
    pub peak_force_n: f64,
    /// RMS body vertical acceleration at the CG, m/s².
    pub rms_body_accel_mps2: f64,
    /// Peak |body acceleration|, m/s².
    pub peak_body_accel_mps2: f64,
    /// RMS suspension travel, m.
    pub rms_travel_m: f64,
    /// Peak |suspension travel|, m.
    pub peak_travel_m: f64,
    /// RMS dynamic tire load / static load.
    pub rms_dynamic_tire_load_ratio: f64,
    /// Peak |dynamic tire load| / static load.
    pub peak_dynamic_tire_load_ratio: f64,
    /// ISO 2631-1 Wk-weighted RMS vertical acceleration a_w at the driver's floor point
    /// (`[metrics]`), m/s².
    pub iso_aw_mps2: f64,
    /// ISO 2631-1 vibration dose value at the driver, m/s^1.75.
    pub vdv_mps175: f64,
    /// Vertical absorbed power at the driver, W (6 W criterion).
    pub absorbed_power_w: f64,
    /// Vertical absorbed power at the CG, W.
    pub absorbed_power_cg_w: f64,
    /// ISO 2631-1 a_w at the CG, m/s².
    pub iso_aw_cg_mps2: f64,
    /// ISO 2631-1 VDV at the CG, m/s^1.75.
    pub vdv_cg_mps175: f64,
    /// Peak |vertical acceleration| at the driver, m/s² (NRMM obstacle limit 2.5 g).
    pub peak_driver_accel_mps2: f64,
    /// Fraction of the run on a bump or rebound stop, the largest over the corners (0 … 1).
    pub stop_contact_fraction: f64,
    /// Peak |bump-stop force|, the largest over the corners, N.
    pub peak_stop_force_n: f64,
    /// Fraction of the run with the tire lifted off, the largest over the corners (0 … 1).
    pub lift_off_fraction: f64,
    /// RMS driver-point vertical acceleration, m/s² (beside the CG's
    /// `rms_body_accel_mps2`).
    pub rms_driver_accel_mps2: f64,
    /// The contact metrics per corner (FL, FR, RL, RR); JSON only (not in `summary.csv`,
    /// empty when read back from it).
    #[serde(default)]
    pub corners: Vec<CornerContact>,
    /// What a constrained law did over the run (QP solves, fallbacks, output-bound slack);
    /// JSON only, absent for the other laws.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub law: Option<crate::laws::LawStats>,
    /// The response match that chose this run's R1 (`[response_match]`), if any.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub response_match: Option<crate::matching::ResponseMatch>,
}

/// Column order of `summary.csv` (the table in [`crate::summary::columns`]).
pub use columns::CSV_COLUMNS;

impl SummaryRow {
    /// A row from a run's metrics and the open loop's at the same road and speed.
    ///
    /// # Errors
    /// The open-loop response is zero (nothing to normalise by).
    pub fn new(
        road: &str,
        speed_kmh: f64,
        controller: &str,
        steps: usize,
        m: &RunMetrics,
        open: &RunMetrics,
    ) -> Result<Self, SimError> {
        let n = normalised(m, open).map_err(|e| SimError::Metrics {
            run: format!("{road} {} km/h {controller}", fmt_speed(speed_kmh)),
            message: e.to_string(),
        })?;
        let is_open = controller == "passive";
        Ok(Self {
            road: road.to_owned(),
            speed_kmh,
            controller: controller.to_owned(),
            steps,
            j_y: m.j_y,
            j_y_hat: n.j_y_hat,
            j_f_n2: m.j_f,
            j_p_w2: m.j_p,
            rms_force_n: m.rms_force_n,
            rms_power_w: m.rms_power_w,
            e_force_per_n: if is_open { None } else { n.e_force_per_n },
            e_power_per_w: if is_open { None } else { n.e_power_per_w },
            peak_force_n: m.peak_force_n,
            rms_body_accel_mps2: m.rms_body_accel_mps2,
            peak_body_accel_mps2: m.peak_body_accel_mps2,
            rms_travel_m: m.rms_travel_m,
            peak_travel_m: m.peak_travel_m,
            rms_dynamic_tire_load_ratio: m.rms_dynamic_tire_load_ratio,
            peak_dynamic_tire_load_ratio: m.peak_dynamic_tire_load_ratio,
            iso_aw_mps2: m.iso_aw_mps2,
            vdv_mps175: m.vdv_mps175,
            absorbed_power_w: m.absorbed_power_w,
            absorbed_power_cg_w: m.absorbed_power_cg_w,
            iso_aw_cg_mps2: m.iso_aw_cg_mps2,
            vdv_cg_mps175: m.vdv_cg_mps175,
            peak_driver_accel_mps2: m.peak_driver_accel_mps2,
            stop_contact_fraction: m.stop_contact_fraction(),
            peak_stop_force_n: m.peak_stop_force_n(),
            lift_off_fraction: m.lift_off_fraction(),
            rms_driver_accel_mps2: m.rms_driver_accel_mps2,
            corners: m.corners.clone(),
            law: None,
            response_match: None,
        })
    }

    /// The row's cells in [`CSV_COLUMNS`] order; floats in Rust's shortest round-trip
    /// form, so a value read back is bit-identical.
    #[must_use]
    pub fn csv_cells(&self) -> Vec<String> {
        COLUMNS.iter().map(|c| (c.get)(self).to_csv()).collect()
    }

    /// The key that identifies a grid point.
    #[must_use]
    pub fn key(&self) -> (String, String, String) {
        (
            self.road.clone(),
            fmt_speed(self.speed_kmh),
            self.controller.clone(),
        )
    }
}

/// `summary.csv` text for rows.
#[must_use]
pub fn to_csv(rows: &[SummaryRow]) -> String {
    let mut s = CSV_COLUMNS.join(",");
    s.push('\n');
    for r in rows {
        s.push_str(&r.csv_cells().join(","));
        s.push('\n');
    }
    s
}

/// Parses `summary.csv` text (as written by [`to_csv`]). The response match's R1 and
/// J_y ratio are not read back (`summary.json` holds the whole match).
///
/// # Errors
/// A wrong header, a bad cell (naming the line and column).
pub fn from_csv(text: &str, file: &Path) -> Result<Vec<SummaryRow>, SimError> {
    let bad = |line: usize, msg: String| SimError::Output {
        path: file.to_owned(),
        message: format!("line {line}: {msg}"),
    };
    let mut lines = text.lines();
    let header = lines.next().unwrap_or("");
    if header != CSV_COLUMNS.join(",") {
        return Err(bad(1, "not a ridectl summary.csv header".into()));
    }
    let mut rows = Vec::new();
    for (i, line) in lines.enumerate() {
        let ln = i + 2;
        let c: Vec<&str> = line.split(',').collect();
        if c.len() != CSV_COLUMNS.len() {
            return Err(bad(
                ln,
                format!("{} cells, expected {}", c.len(), CSV_COLUMNS.len()),
            ));
        }
        let mut row = SummaryRow::default();
        for (col, text) in COLUMNS.iter().zip(&c) {
            if let Some(set) = col.set {
                set(&mut row, col.parse(text).map_err(|m| bad(ln, m))?);
            }
        }
        rows.push(row);
    }
    Ok(rows)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row(v: f64) -> SummaryRow {
        SummaryRow {
            road: "sine".into(),
            speed_kmh: v,
            controller: "gpc-preview".into(),
            steps: 10,
            j_y: 0.1 + v,
            j_y_hat: 1.0 / 3.0,
            j_f_n2: 1e7,
            j_p_w2: 2.5e5,
            rms_force_n: 3162.2776601683795,
            rms_power_w: 500.0,
            e_force_per_n: Some(2.1e-4),
            e_power_per_w: None,
            peak_force_n: 1.0,
            rms_body_accel_mps2: 0.2,
            peak_body_accel_mps2: 0.7,
            rms_travel_m: 0.01,
            peak_travel_m: 0.03,
            rms_dynamic_tire_load_ratio: 0.1,
            peak_dynamic_tire_load_ratio: 0.4,
            iso_aw_mps2: 0.3,
            vdv_mps175: 1.1,
            absorbed_power_w: 2.0,
            absorbed_power_cg_w: 1.5,
            iso_aw_cg_mps2: 0.25,
            vdv_cg_mps175: 0.9,
            peak_driver_accel_mps2: 3.5,
            stop_contact_fraction: 0.0,
            peak_stop_force_n: 0.0,
            lift_off_fraction: 0.125,
            rms_driver_accel_mps2: 0.7,
            corners: Vec::new(),
            law: None,
            response_match: None,
        }
    }

    #[test]
    fn csv_round_trips_bit_for_bit() {
        let rows = vec![row(5.0), row(52.5)];
        let text = to_csv(&rows);
        let back = from_csv(&text, Path::new("s.csv")).unwrap();
        assert_eq!(back, rows);
        assert_eq!(to_csv(&back), text);
    }

    #[test]
    fn bad_cells_are_located() {
        let mut text = to_csv(&[row(5.0)]);
        text = text.replace("0.2,", "zero,");
        let e = from_csv(&text, Path::new("s.csv")).unwrap_err().to_string();
        assert!(
            e.contains("line 2") && e.contains("rms_body_accel_mps2"),
            "{e}"
        );
    }

    #[test]
    fn speeds_format_compactly() {
        assert_eq!(fmt_speed(50.0), "50");
        assert_eq!(fmt_speed(52.5), "52.5");
    }
}
