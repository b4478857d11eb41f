//! Constrained GPC (force limit, passivity, output bounds as a QP) and the ride preset,
//! the same law on the ride model's own channels.

use super::{CommandKind, LawStats, QpStep, RuntimeLaw, Sensed, control_error};
use crate::error::SimError;
use gpc_core::control::ConstrainedGpc;

/// Constrained GPC on the report's sensor channels; logs its QP status every step.
#[derive(Debug)]
pub(crate) struct Constrained(pub Box<ConstrainedGpc>);

impl RuntimeLaw for Constrained {
    fn command(&self) -> CommandKind {
        CommandKind::Force
    }

    fn step(&mut self, s: &Sensed<'_>, out: &mut [f64]) -> Result<(), SimError> {
        let u = self
            .0
            .step(s.y, s.d, s.preview, s.stroke_velocity_mps)
            .map_err(control_error(s.label))?;
        out.copy_from_slice(u);
        Ok(())
    }

    fn set_applied(&mut self, force_n: &[f64]) -> Result<(), gpc_core::ControlError> {
        self.0.set_applied(force_n)
    }

    fn record(&self, stats: &mut LawStats) -> Option<QpStep> {
        stats.record(&self.0);
        Some(QpStep::of(&self.0))
    }

    fn logs_qp_steps(&self) -> bool {
        true
    }
}

/// The ride preset: constrained preview GPC on the ride sensors (SI accelerations and
/// strokes), which it measures itself, noise-free: the sensor-noise settings are per report
/// channel.
#[derive(Debug)]
pub(crate) struct Ride {
    law: Box<ConstrainedGpc>,
    y_ride: Vec<f64>,
}

impl Ride {
    /// The law, with room for `n_ride` ride channels.
    pub(crate) fn new(law: Box<ConstrainedGpc>, n_ride: usize) -> Self {
        Self {
            law,
            y_ride: vec![0.0; n_ride],
        }
    }
}

impl RuntimeLaw for Ride {
    fn command(&self) -> CommandKind {
        CommandKind::Force
    }

    fn step(&mut self, s: &Sensed<'_>, out: &mut [f64]) -> Result<(), SimError> {
        s.vehicle.ride_sensors.measure(s.plant, &mut self.y_ride)?;
        // The semi-active ride law bounds its first move by the measured stroke velocities
        // (ignored by the active one).
        let vel: &[f64] = if s.semi_active {
            s.stroke_velocity_mps
        } else {
            &[]
        };
        let u = self
            .law
            .step(&self.y_ride, s.d, s.preview, vel)
            .map_err(control_error(s.label))?;
        out.copy_from_slice(u);
        Ok(())
    }

    fn set_applied(&mut self, force_n: &[f64]) -> Result<(), gpc_core::ControlError> {
        self.law.set_applied(force_n)
    }

    fn record(&self, stats: &mut LawStats) -> Option<QpStep> {
        stats.record(&self.law);
        None
    }
}
