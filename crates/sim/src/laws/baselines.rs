//! The baselines: skyhook, groundhook, mixed skyhook–ADD and a fixed coil current. They
//! read ideal body and wheel velocities from the plant.

use super::{CommandKind, RuntimeLaw, Sensed};
use crate::baselines::ShAddGains;
use crate::error::SimError;
use vehicle_dyn::Quantity;

/// Skyhook: `F = −c_sky · v_body` at each corner (coefficients N·s/m).
#[derive(Debug, Clone)]
pub(crate) struct Skyhook(pub Vec<f64>);

impl RuntimeLaw for Skyhook {
    fn command(&self) -> CommandKind {
        CommandKind::Force
    }

    fn step(&mut self, s: &Sensed<'_>, out: &mut [f64]) -> Result<(), SimError> {
        for (c, f) in out.iter_mut().enumerate() {
            let vb = s
                .plant
                .quantity(Quantity::BodyVelocityAtCorner(c))
                .unwrap_or(0.0);
            *f = -self.0[c] * vb;
        }
        Ok(())
    }
}

/// Groundhook at each corner (coefficients N·s/m).
#[derive(Debug, Clone)]
pub(crate) struct Groundhook(pub Vec<f64>);

impl RuntimeLaw for Groundhook {
    fn command(&self) -> CommandKind {
        CommandKind::Force
    }

    fn step(&mut self, s: &Sensed<'_>, out: &mut [f64]) -> Result<(), SimError> {
        for (c, f) in out.iter_mut().enumerate() {
            let vw = s.plant.quantity(Quantity::WheelVelocity(c)).unwrap_or(0.0);
            *f = crate::baselines::groundhook_force_n(self.0[c], vw);
        }
        Ok(())
    }
}

/// Mixed skyhook–ADD: the coil at its high or low current (A).
#[derive(Debug, Clone)]
pub(crate) struct ShAdd(pub Box<ShAddGains>);

impl RuntimeLaw for ShAdd {
    fn command(&self) -> CommandKind {
        CommandKind::Current
    }

    fn step(&mut self, s: &Sensed<'_>, out: &mut [f64]) -> Result<(), SimError> {
        let g = &self.0;
        for (c, i) in out.iter_mut().enumerate() {
            let vb = s
                .plant
                .quantity(Quantity::BodyVelocityAtCorner(c))
                .unwrap_or(0.0);
            let ab = s
                .plant
                .quantity(Quantity::BodyAccelAtCorner(c))
                .unwrap_or(0.0);
            let high = crate::baselines::sh_add_high_damping(
                vb,
                ab,
                s.stroke_velocity_mps[c],
                g.alpha_rad_per_s[c],
            );
            *i = if high {
                g.current_high_a
            } else {
                g.current_low_a
            };
        }
        Ok(())
    }
}

/// The MR damper held at one coil current, A.
#[derive(Debug, Clone, Copy)]
pub(crate) struct FixedCurrent(pub f64);

impl RuntimeLaw for FixedCurrent {
    fn command(&self) -> CommandKind {
        CommandKind::Current
    }

    fn step(&mut self, _s: &Sensed<'_>, out: &mut [f64]) -> Result<(), SimError> {
        out.fill(self.0);
        Ok(())
    }
}
