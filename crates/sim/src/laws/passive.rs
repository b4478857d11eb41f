//! The open loop: no command.

use super::{CommandKind, RuntimeLaw, Sensed};
use crate::error::SimError;

/// The passive vehicle (its MR dampers, if fitted, at the passive current).
#[derive(Debug, Clone, Copy)]
pub(crate) struct Passive;

impl RuntimeLaw for Passive {
    fn command(&self) -> CommandKind {
        CommandKind::None
    }

    fn step(&mut self, _s: &Sensed<'_>, out: &mut [f64]) -> Result<(), SimError> {
        out.fill(0.0);
        Ok(())
    }
}
