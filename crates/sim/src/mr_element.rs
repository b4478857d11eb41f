//! The MR damper adapted to vehicle-dyn's per-corner force element (`docs/design.md` §9.4): the
//! damper force follows the instantaneous stroke velocity at every RK4 substep, and the
//! Dahl hysteresis variable and the coil current are integrated at the same substeps.

use mr_damper::{
    BidirectionalPmDamper, CoilCommand, CoilDriver, DamperModel, InverseModel, PmState,
};
use vehicle_dyn::{ELEMENT_STATES, ElementState, ForceElement};

// The element keeps two states (Dahl variable, coil current).
const _: () = assert!(ELEMENT_STATES >= 2);

/// A bidirectional permanent-magnet MR damper behind its coil driver, as a force element.
///
/// The damper acts along the strut, as the stock damper it replaces: with motion ratio `r`
/// (strut/wheel, [`MrElement::with_motion_ratio`]) its stroke and stroke velocity are `r`
/// times the wheel's, and the force at the wheel is `r` times the strut force, so its
/// damping at the wheel is `r²` times the strut's (the stock dampers' rule, `docs/design.md` §9.2).
///
/// Element state: `[z, i, 0, 0]` with `z` the damper's Dahl variable (at the strut) and `i`
/// the coil current in A. The command (current set-point, or power loss) is set between
/// steps.
///
/// ```
/// use sim::mr_element::MrElement;
/// use vehicle_dyn::ForceElement;
/// let e = MrElement::hmmwv(0.0);
/// let mut rate = [0.0; 4];
/// let f = e.evaluate(0.0, 0.3, &e.state(), &mut rate);
/// assert!(f < 0.0); // resists extension even at zero current (permanent magnet)
/// ```
#[derive(Debug, Clone)]
pub struct MrElement {
    damper: BidirectionalPmDamper,
    /// The damper the inverse believes in (the nominal one; differs from `damper` only
    /// after [`MrElement::with_yield_scale`], a mismatch study).
    believed: BidirectionalPmDamper,
    coil: CoilDriver,
    command: CoilCommand,
    state: ElementState,
    /// Strut stroke per wheel stroke (dimensionless).
    motion_ratio: f64,
}

impl MrElement {
    /// The HMMWV preset damper and default coil driver, starting at `current_a` (A).
    #[must_use]
    pub fn hmmwv(current_a: f64) -> Self {
        let damper = mr_damper::presets::hmmwv_bidirectional();
        let (lo, hi) = damper.current_limits();
        let i = current_a.clamp(lo, hi);
        Self {
            believed: damper.clone(),
            damper,
            coil: mr_damper::presets::default_coil(),
            command: CoilCommand::CurrentSetPoint(i),
            state: [0.0, i, 0.0, 0.0],
            motion_ratio: 1.0,
        }
    }

    /// The same damper mounted with motion ratio `r` (strut stroke per wheel stroke, > 0;
    /// 1, the default, makes it a wheel-rate damper). Non-positive or non-finite values
    /// keep 1.
    #[must_use]
    pub fn with_motion_ratio(mut self, r: f64) -> Self {
        if r.is_finite() && r > 0.0 {
            self.motion_ratio = r;
        }
        self
    }

    /// The same element whose real damper yields `scale` times the nominal force (its
    /// yield area scaled), while its inverse ([`MrElement::current_for`]) still believes in
    /// the nominal damper: the ±20 % yield-force mismatch of `docs/semi-active.md`. A scale
    /// that is not finite and > 0 keeps the nominal damper.
    ///
    /// ```
    /// use sim::mr_element::MrElement;
    /// let e = MrElement::hmmwv(0.0).with_yield_scale(1.2);
    /// let nominal = MrElement::hmmwv(0.0);
    /// assert!(e.force_n(0.0, 0.5).abs() > nominal.force_n(0.0, 0.5).abs());
    /// assert_eq!(e.current_for(0.0, 0.5, -3000.0), nominal.current_for(0.0, 0.5, -3000.0));
    /// ```
    #[must_use]
    pub fn with_yield_scale(mut self, scale: f64) -> Self {
        if scale.is_finite() && scale > 0.0 {
            let mut p = self.believed.params().clone();
            p.yield_area_m2 *= scale;
            if let Ok(d) = BidirectionalPmDamper::new(p) {
                self.damper = d;
            }
        }
        self
    }

    /// The motion ratio (strut stroke per wheel stroke).
    #[must_use]
    pub fn motion_ratio(&self) -> f64 {
        self.motion_ratio
    }

    /// The damper model.
    #[must_use]
    pub fn damper(&self) -> &BidirectionalPmDamper {
        &self.damper
    }

    /// Commands a coil current set-point, A (clamped to the damper's current limits).
    pub fn set_current(&mut self, current_a: f64) {
        if matches!(self.command, CoilCommand::PowerLoss) {
            return;
        }
        let (lo, hi) = self.damper.current_limits();
        self.command = CoilCommand::CurrentSetPoint(current_a.clamp(lo, hi));
    }

    /// The driver loses power: the coil freewheels and the current decays to zero, leaving
    /// the permanent magnet's fail-safe field. Later set-points are ignored.
    pub fn lose_power(&mut self) {
        self.command = CoilCommand::PowerLoss;
    }

    /// Whether the driver has lost power.
    #[must_use]
    pub fn has_power(&self) -> bool {
        !matches!(self.command, CoilCommand::PowerLoss)
    }

    /// The current set-point in force, A (0 after a power loss).
    #[must_use]
    pub fn commanded_current_a(&self) -> f64 {
        match self.command {
            CoilCommand::CurrentSetPoint(i) => i,
            _ => 0.0,
        }
    }

    /// The coil current now flowing, A.
    #[must_use]
    pub fn current_a(&self) -> f64 {
        self.state[1]
    }

    /// The current set-point that makes the damper's force at the wheel closest to
    /// `wanted_n` (N, at the wheel) at the wheel stroke and stroke velocity now, with the
    /// wheel force it aims for (the wanted force clipped into the achievable interval).
    #[must_use]
    pub fn current_for(
        &self,
        stroke_m: f64,
        stroke_velocity_mps: f64,
        wanted_n: f64,
    ) -> (f64, f64) {
        let r = self.motion_ratio;
        let (x, v, f) = (r * stroke_m, r * stroke_velocity_mps, wanted_n / r);
        let s = PmState { z: self.state[0] };
        let bounds = self.believed.force_bounds(&s, x, v);
        let i = self.believed.current_for_force(&s, x, v, f).unwrap_or(0.0);
        (i, r * bounds.clip(f))
    }

    /// The force at the wheel at the current state, N, for the wheel stroke (m) and stroke
    /// velocity (m/s).
    #[must_use]
    pub fn force_n(&self, stroke_m: f64, stroke_velocity_mps: f64) -> f64 {
        let r = self.motion_ratio;
        r * self.damper.force(
            &PmState { z: self.state[0] },
            r * stroke_m,
            r * stroke_velocity_mps,
            self.state[1],
        )
    }
}

impl ForceElement for MrElement {
    fn state(&self) -> ElementState {
        self.state
    }

    fn set_state(&mut self, state: &ElementState) {
        self.state = *state;
    }

    #[inline]
    fn evaluate(
        &self,
        stroke_m: f64,
        stroke_velocity_mps: f64,
        state: &ElementState,
        state_rate: &mut ElementState,
    ) -> f64 {
        let s = PmState { z: state[0] };
        let i = state[1];
        let r = self.motion_ratio;
        let (x, v) = (r * stroke_m, r * stroke_velocity_mps);
        let ds = self.damper.state_derivative(&s, x, v, i);
        state_rate[0] = ds.z;
        state_rate[1] = self.coil.current_derivative_aps(i, self.command);
        r * self.damper.force(&s, x, v, i)
    }

    fn max_slope_ns_per_m(&self) -> f64 {
        self.motion_ratio * self.motion_ratio * self.damper.max_damping_slope_nspm()
    }
}
