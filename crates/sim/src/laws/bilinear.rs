//! bGPC: in MR coil currents (the report's law) and in damping coefficients.

use super::{CommandKind, LawStats, RuntimeLaw, Sensed, control_error, gpc_d};
use crate::error::SimError;
use gpc_core::control::{BilinearGpc, CoefficientGpc};

/// bGPC commanding coil currents, A. Its outputs are the sensors, then the stroke
/// velocities (its coupling outputs).
#[derive(Debug, Clone)]
pub(crate) struct CurrentBgpc {
    law: Box<BilinearGpc>,
    y: Vec<f64>,
}

impl CurrentBgpc {
    /// The law, for `m` sensor channels and `nc` corners.
    pub(crate) fn new(law: Box<BilinearGpc>, m: usize, nc: usize) -> Self {
        Self {
            law,
            y: vec![0.0; m + nc],
        }
    }
}

impl RuntimeLaw for CurrentBgpc {
    fn command(&self) -> CommandKind {
        CommandKind::Current
    }

    fn step(&mut self, s: &Sensed<'_>, out: &mut [f64]) -> Result<(), SimError> {
        let m = s.y.len();
        self.y[..m].copy_from_slice(s.y);
        self.y[m..].copy_from_slice(s.stroke_velocity_mps);
        let i = self.law.step(&self.y).map_err(control_error(s.label))?;
        out.copy_from_slice(i);
        Ok(())
    }

    fn set_applied(&mut self, force_n: &[f64]) -> Result<(), gpc_core::ControlError> {
        self.law.set_applied(force_n)
    }

    fn record(&self, stats: &mut LawStats) -> Option<super::QpStep> {
        stats.record_bilinear(self.law.status());
        None
    }
}

/// bGPC in damping coefficients: its outputs are the damper sensors (the ride channels with
/// the stroke velocities), measured noise-free; its command the damper force `−c·v`, N,
/// which goes through the damper's inverse.
#[derive(Debug, Clone)]
pub(crate) struct CoefficientBgpc {
    law: Box<CoefficientGpc>,
    y_damper: Vec<f64>,
}

impl CoefficientBgpc {
    /// The law, with room for `n_damper` damper-sensor channels.
    pub(crate) fn new(law: Box<CoefficientGpc>, n_damper: usize) -> Self {
        Self {
            law,
            y_damper: vec![0.0; n_damper],
        }
    }
}

impl RuntimeLaw for CoefficientBgpc {
    fn command(&self) -> CommandKind {
        CommandKind::Force
    }

    fn step(&mut self, s: &Sensed<'_>, out: &mut [f64]) -> Result<(), SimError> {
        s.vehicle
            .damper_sensors
            .measure(s.plant, &mut self.y_damper)?;
        let rd = self.law.gains().n_disturbances;
        let u = self
            .law
            .step(&self.y_damper, gpc_d(rd, s.d), s.preview)
            .map_err(control_error(s.label))?;
        out.copy_from_slice(u);
        Ok(())
    }

    fn set_applied(&mut self, force_n: &[f64]) -> Result<(), gpc_core::ControlError> {
        self.law.set_applied(force_n)
    }

    fn record(&self, stats: &mut LawStats) -> Option<super::QpStep> {
        stats.record_coefficient(self.law.status());
        None
    }
}
