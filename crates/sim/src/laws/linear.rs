//! Linear GPC (implicit, explicit, preview) and adaptive GPC.

use super::{CommandKind, RuntimeLaw, Sensed, control_error, gpc_d};
use crate::error::SimError;
use gpc_core::control::{AdaptiveGpc, GpcController};

/// Linear GPC on the report's sensor channels.
#[derive(Debug, Clone)]
pub(crate) struct LinearGpc(pub Box<GpcController>);

impl RuntimeLaw for LinearGpc {
    fn command(&self) -> CommandKind {
        CommandKind::Force
    }

    fn step(&mut self, s: &Sensed<'_>, out: &mut [f64]) -> Result<(), SimError> {
        let g = &mut self.0;
        let rd = g.export().n_disturbances;
        let u = g
            .step(s.y, gpc_d(rd, s.d), s.preview)
            .map_err(control_error(s.label))?;
        out.copy_from_slice(u);
        Ok(())
    }

    fn set_applied(&mut self, force_n: &[f64]) -> Result<(), gpc_core::ControlError> {
        self.0.set_applied(force_n)
    }
}

/// Adaptive linear GPC (online identification and redesign).
#[derive(Debug, Clone)]
pub(crate) struct Adaptive(pub Box<AdaptiveGpc>);

impl RuntimeLaw for Adaptive {
    fn command(&self) -> CommandKind {
        CommandKind::Force
    }

    fn step(&mut self, s: &Sensed<'_>, out: &mut [f64]) -> Result<(), SimError> {
        let a = &mut self.0;
        let rd = a.controller().export().n_disturbances;
        let u = a
            .step(s.y, gpc_d(rd, s.d), s.preview)
            .map_err(control_error(s.label))?;
        out.copy_from_slice(u);
        Ok(())
    }

    fn set_applied(&mut self, force_n: &[f64]) -> Result<(), gpc_core::ControlError> {
        self.0.set_applied(force_n)
    }
}
