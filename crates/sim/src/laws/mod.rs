//! The runtime side of the control laws: one trait, [`RuntimeLaw`], that every controller
//! family implements, so that a run ([`crate::run`]) is one loop over any of them.
//!
//! A law is designed once per experiment ([`crate::law::Design`], from the set-up's
//! identified models) and instantiated per run ([`crate::law::Design::instantiate`], the
//! registry). Each step it reads what it senses at `t_k` ([`Sensed`]) and writes its
//! command: an actuator force (N, + up on the body) or an MR coil current (A),
//! [`CommandKind`]. It is then told the force really applied, and reports its diagnostics
//! ([`LawStats`], [`QpStep`]).
//!
//! | file | laws |
//! | --- | --- |
//! | `passive.rs` | the open loop |
//! | `baselines.rs` | skyhook, groundhook, mixed skyhook–ADD, a fixed coil current |
//! | `linear.rs` | linear GPC (implicit, explicit, preview) and adaptive GPC |
//! | `constrained.rs` | constrained GPC and the ride preset |
//! | `bilinear.rs` | bGPC in coil currents and in damping coefficients |

mod baselines;
mod bilinear;
mod constrained;
mod linear;
mod passive;
mod stats;

pub(crate) use baselines::{FixedCurrent, Groundhook, ShAdd, Skyhook};
pub(crate) use bilinear::{CoefficientBgpc, CurrentBgpc};
pub(crate) use constrained::{Constrained, Ride};
pub(crate) use linear::{Adaptive, LinearGpc};
pub(crate) use passive::Passive;
pub use stats::{LawStats, QpStep};

use crate::error::SimError;
use crate::vehicle::Vehicle;
use vehicle_dyn::Plant;

/// What a law's command is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CommandKind {
    /// No command: the open loop (the MR damper, if fitted, held at its passive current).
    None,
    /// An actuator force per corner, N (+ up on the body); on the MR vehicle it goes
    /// through the damper's inverse.
    Force,
    /// An MR coil current per corner, A.
    Current,
}

/// What a law senses at the start of a step, `t_k` (its `y(k−1)`, `d(k−1)`).
pub struct Sensed<'a> {
    /// The plant (laws that use ideal measurements, the baselines and the ride laws' own
    /// channels, read it).
    pub plant: &'a dyn Plant,
    /// The vehicle, for its sensor models.
    pub vehicle: &'a Vehicle,
    /// The report's sensor channels as measured (with the experiment's noise).
    pub y: &'a [f64],
    /// Measured road heights under the wheels, m (one per corner).
    pub d: &'a [f64],
    /// Measured road heights ahead, m: `hd` samples of one per corner, sample-major.
    pub preview: &'a [f64],
    /// Stroke velocities, m/s (0 on a plant without strokes).
    pub stroke_velocity_mps: &'a [f64],
    /// Whether the vehicle has MR dampers.
    pub semi_active: bool,
    /// The run's label, for errors.
    pub label: &'a str,
}

/// A controller running in one run.
pub trait RuntimeLaw: std::fmt::Debug {
    /// What [`Self::step`] writes.
    fn command(&self) -> CommandKind;

    /// The command for this step into `out` (one per corner).
    ///
    /// # Errors
    /// The controller or a sensor model fails.
    fn step(&mut self, s: &Sensed<'_>, out: &mut [f64]) -> Result<(), SimError>;

    /// The force really applied over the step, N (once after the actuator and, on the MR
    /// vehicle, again with the damper's realised force). Laws without a history ignore it.
    ///
    /// # Errors
    /// The force vector is malformed.
    fn set_applied(&mut self, _force_n: &[f64]) -> Result<(), gpc_core::ControlError> {
        Ok(())
    }

    /// Adds this step's diagnostics to `stats`; returns the step's QP record for the
    /// MCAP log, if the law logs one.
    fn record(&self, _stats: &mut LawStats) -> Option<QpStep> {
        None
    }

    /// Whether [`Self::record`] returns a QP record every step (the trace reserves room).
    fn logs_qp_steps(&self) -> bool {
        false
    }
}

/// The first `rd` road channels: what a GPC law identified with `rd` disturbances takes.
#[inline]
pub(crate) fn gpc_d(rd: usize, d: &[f64]) -> &[f64] {
    &d[..rd.min(d.len())]
}

/// A gpc-core error as the run's [`SimError`].
pub(crate) fn control_error(label: &str) -> impl FnOnce(gpc_core::ControlError) -> SimError + '_ {
    move |source| SimError::Control {
        controller: label.to_owned(),
        source,
    }
}
