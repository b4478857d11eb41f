//! Calibration of the full car's pitch inertia to the report's open-loop pitch peak
//! (`ridectl calibrate`, `docs/vehicle.md`).
//!
//! The report's figure 7 has the open-loop Sine objective J_y peaking at 50 km/h (its
//! TruckSim vehicle's pitch resonance); ridectl's modified HMMWV peaks at 55–62 km/h. The
//! pitch inertia is the least certain parameter of the model (`docs/design.md` §9.2: Chrono's value
//! scaled with the sprung mass), and it moves the pitch resonance, so it is the one fitted.
//!
//! The peak speed of a passive sweep is located on a speed grid and refined by the vertex
//! of the parabola through the largest sample and its neighbours, so it varies smoothly with
//! the inertia. The inertia is then found by bisection on the scale factor of the
//! experiment's pitch inertia: a larger inertia lowers the pitch frequency, and so the speed
//! at which the Sine road's wavelength excites it.

use crate::config::{ControllerKind, Experiment};
use crate::error::{ConfigError, SimError};
use crate::run::{RunSpec, run};
use crate::setup::Setup;
use crate::trace::trace_metrics;
use crate::vehicle::{Vehicle, VehicleParams};

/// What the calibration found.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PitchCalibration {
    /// The fitted pitch inertia, kg·m².
    pub pitch_inertia_kgm2: f64,
    /// The fitted inertia over the experiment's, dimensionless.
    pub scale: f64,
    /// The open-loop peak speed at the fitted inertia, km/h.
    pub peak_kmh: f64,
    /// The pitch dynamic index `k_y² / (a·b)` at the fitted inertia (`k_y² = I_yy / m_s`),
    /// dimensionless: about 0.8–1.2 on most road vehicles (Milliken & Milliken 1995, ch. 20).
    pub dynamic_index: f64,
    /// Open-loop sweeps the search ran.
    pub sweeps: usize,
}

/// Settings of [`calibrate_pitch_inertia`].
#[derive(Debug, Clone, PartialEq)]
pub struct CalibrationSettings {
    /// Where the open-loop Sine objective should peak, km/h (default 50: the report's fig. 7).
    pub target_peak_kmh: f64,
    /// Range of the scale factor on the experiment's pitch inertia (default 0.5 … 3).
    pub scale_range: (f64, f64),
    /// Speed grid on which the peak is located, km/h (default 30 … 75 by 1).
    pub speeds_kmh: Vec<f64>,
    /// The bisection stops when the bracket of the scale is narrower than this, relative
    /// (default 1e-4).
    pub scale_tolerance: f64,
}

impl Default for CalibrationSettings {
    fn default() -> Self {
        Self {
            target_peak_kmh: 50.0,
            scale_range: (0.5, 3.0),
            speeds_kmh: (30..=75).map(f64::from).collect(),
            scale_tolerance: 1e-4,
        }
    }
}

fn invalid(e: &Experiment, field: &str, reason: String) -> SimError {
    SimError::Config(ConfigError::Invalid {
        file: e.source.clone(),
        field: field.into(),
        reason,
    })
}

/// The full-car parameters of `e` (its preset or file, with its overrides applied).
fn full_car(e: &Experiment) -> Result<vehicle_dyn::FullCarParams, SimError> {
    match Vehicle::from_experiment(e)?.params {
        VehicleParams::Full(p) => Ok(p),
        VehicleParams::Quarter(_) => Err(invalid(
            e,
            "vehicle.model",
            "the pitch calibration needs the full car".into(),
        )),
    }
}

/// The speed (km/h) at which the passive vehicle's J_y on the Sine road peaks, over
/// `speeds_kmh`, refined by the vertex of the parabola through the largest sample and its
/// neighbours (the grid point itself at either end of the grid).
///
/// # Errors
/// A grid of fewer than 3 speeds, or a run fails.
pub fn open_loop_peak_kmh(e: &Experiment, speeds_kmh: &[f64]) -> Result<f64, SimError> {
    if speeds_kmh.len() < 3 || !speeds_kmh.windows(2).all(|w| w[1] > w[0]) {
        return Err(invalid(
            e,
            "speeds_kmh",
            "give at least 3 speeds in increasing order".into(),
        ));
    }
    let mut x = e.clone();
    x.sweep.roads = vec!["sine".into()];
    x.sweep.controllers = vec![ControllerKind::Passive];
    x.sweep.speeds_kmh = speeds_kmh.to_vec();
    x.sweep.log_speeds_kmh = vec![];
    x.response_match.to = None;
    let setup = Setup::new(x)?;
    let road = setup.roads["sine"].clone();
    let mut j = Vec::with_capacity(speeds_kmh.len());
    for &v in speeds_kmh {
        let spec = RunSpec {
            road_name: "sine".into(),
            road: road.clone(),
            speed_kmh: v,
            controller: ControllerKind::Passive,
        };
        j.push(trace_metrics(&setup, &run(&setup, &spec)?)?.j_y);
    }
    let k = (0..j.len())
        .max_by(|&a, &b| j[a].total_cmp(&j[b]))
        .unwrap_or(0);
    if k == 0 || k + 1 == j.len() {
        return Ok(speeds_kmh[k]);
    }
    let (x0, x1, x2) = (speeds_kmh[k - 1], speeds_kmh[k], speeds_kmh[k + 1]);
    let (y0, y1, y2) = (j[k - 1], j[k], j[k + 1]);
    // Vertex of the parabola through the three points (unequal spacing allowed).
    let num = (x1 - x0).powi(2) * (y1 - y2) - (x1 - x2).powi(2) * (y1 - y0);
    let den = (x1 - x0) * (y1 - y2) - (x1 - x2) * (y1 - y0);
    Ok(if den == 0.0 { x1 } else { x1 - 0.5 * num / den })
}

/// Fits the full car's pitch inertia so that the open-loop Sine objective peaks at
/// `settings.target_peak_kmh`, by bisection on the scale of the experiment's inertia.
///
/// # Errors
/// Not a full car, bad settings, the target outside what the scale range reaches, or a
/// run fails.
pub fn calibrate_pitch_inertia(
    e: &Experiment,
    settings: &CalibrationSettings,
) -> Result<PitchCalibration, SimError> {
    let base = full_car(e)?;
    let (lo, hi) = settings.scale_range;
    if !(lo.is_finite() && hi.is_finite() && lo > 0.0 && lo < hi) {
        return Err(invalid(
            e,
            "scale_range",
            format!("need 0 < low < high, got ({lo}, {hi})"),
        ));
    }
    let mut sweeps = 0;
    let mut peak_at = |scale: f64| -> Result<f64, SimError> {
        sweeps += 1;
        let mut x = e.clone();
        x.vehicle.pitch_inertia_kgm2 = Some(base.pitch_inertia_kgm2 * scale);
        open_loop_peak_kmh(&x, &settings.speeds_kmh)
    };
    let target = settings.target_peak_kmh;
    let (mut a, mut b) = (lo, hi);
    let (pa, pb) = (peak_at(a)?, peak_at(b)?);
    // The peak speed falls as the inertia rises.
    if !(pa >= target && target >= pb) {
        return Err(invalid(
            e,
            "target_peak_kmh",
            format!(
                "{target} km/h is outside the peaks {pb:.1} … {pa:.1} km/h that pitch inertias of {lo} … {hi} × {:.0} kg·m² give",
                base.pitch_inertia_kgm2
            ),
        ));
    }
    while (b - a) > settings.scale_tolerance * b {
        let mid = 0.5 * (a + b);
        if peak_at(mid)? > target {
            a = mid;
        } else {
            b = mid;
        }
    }
    let scale = 0.5 * (a + b);
    let peak_kmh = peak_at(scale)?;
    let pitch = base.pitch_inertia_kgm2 * scale;
    Ok(PitchCalibration {
        pitch_inertia_kgm2: pitch,
        scale,
        peak_kmh,
        dynamic_index: pitch
            / base.sprung_mass_kg
            / (base.cg_to_front_axle_m * base.cg_to_rear_axle_m),
        sweeps,
    })
}
