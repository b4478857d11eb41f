//! Magnetorheological (MR) damper models for semi-active suspension control.
//!
//! The crate knows nothing of vehicles or control. Each model implements [`DamperModel`]:
//! its force and the time derivative of its internal state, so a plant integrator can
//! evaluate it at its own substeps and integrate its state there (ridectl's
//! `docs/design.md` §9.4). Models:
//!
//! | model | file | state |
//! | --- | --- | --- |
//! | [`BidirectionalPmDamper`]: permanent magnet + coil, MRF-132DG fluid curve | `bidirectional_pm.rs` | [`PmState`] (Dahl hysteresis variable, unused without hysteresis) |
//! | [`SpencerBoucWen`]: Spencer et al. (1997) modified Bouc–Wen | `bouc_wen.rs` | [`BoucWenState`] |
//! | [`TanhDamper`]: hyperbolic-tangent model (Kwok et al. 2006) | `tanh.rs` | `()` |
//!
//! plus [`FluidCurve`] (yield stress vs flux density), [`CoilDriver`] (coil and current
//! driver dynamics, power-loss mode), [`InverseModel`] (current for a wanted force, the
//! achievable force interval), [`characterize`] (a software damper dyno) and [`presets`].
//!
//! # Sign convention
//!
//! The stroke `x` (m) and stroke velocity `v` (m/s) are positive in extension. The force
//! `F` (N) is the force the damper applies to its mounts, positive when it acts to extend
//! the damper (ridectl `docs/design.md` §10.1). A passive damper's force opposes the motion:
//! the power it dissipates is `P = −F·v ≥ 0`. The literature's models (Spencer, Kwok) give the
//! resisting force `F_lit = −F`; the models here return `F`.
//!
//! # Example
//!
//! ```
//! use mr_damper::{presets, DamperModel};
//!
//! let d = presets::hmmwv_bidirectional();
//! let s = d.initial_state();
//! let f = d.force(&s, 0.0, 0.5, 0.0); // 0.5 m/s extension, zero current
//! assert!(f < 0.0); // opposes the extension
//! ```

mod bidirectional_pm;
mod bouc_wen;
pub mod characterize;
mod coil;
mod error;
mod fluid;
mod inverse;
pub mod presets;
mod tanh;

pub use bidirectional_pm::{BidirectionalPmDamper, BidirectionalPmParams, Hysteresis, PmState};
pub use bouc_wen::{BoucWenState, SpencerBoucWen, SpencerParams};
pub use coil::{CoilCommand, CoilDriver, CoilParams};
pub use error::DamperError;
pub use fluid::{FluidCurve, MU_0};
pub use inverse::{ForceInterval, InverseModel};
pub use presets::PresetError;
pub use tanh::{TanhDamper, TanhParams};

/// tanh(x) without libm's `tanh` (which costs ≈ 15–20 ns on glibc): an odd Taylor polynomial
/// to x⁹ for |x| < 0.05 (truncation error < 1e-15 relative), 1 − 2/(e^{2|x|} + 1) above
/// (error < 1e-14 relative), ±1 beyond |x| = 20; odd in x and sign-exact (tanh(x)·x ≥ 0).
#[inline]
pub(crate) fn tanh(x: f64) -> f64 {
    let a = x.abs();
    let t = if a < 0.05 {
        let a2 = a * a;
        a * (1.0
            + a2 * (-1.0 / 3.0 + a2 * (2.0 / 15.0 + a2 * (-17.0 / 315.0 + a2 * (62.0 / 2835.0)))))
    } else if a > 20.0 {
        1.0
    } else {
        1.0 - 2.0 / ((2.0 * a).exp() + 1.0)
    };
    t.copysign(x)
}

/// The internal state of a damper model: a small vector the integrator can advance.
///
/// # Example
///
/// ```
/// use mr_damper::DamperState;
///
/// let s = 1.0_f64.add_scaled(&2.0, 0.5);
/// assert_eq!(s, 2.0);
/// ```
pub trait DamperState: Copy + core::fmt::Debug + PartialEq {
    /// Returns `self + h·derivative` (one explicit-Euler/Runge–Kutta stage).
    ///
    /// # Example
    ///
    /// ```
    /// use mr_damper::DamperState;
    /// assert_eq!(().add_scaled(&(), 1.0), ());
    /// ```
    fn add_scaled(&self, derivative: &Self, h: f64) -> Self;
}

impl DamperState for () {
    #[inline]
    fn add_scaled(&self, _derivative: &Self, _h: f64) -> Self {}
}

impl DamperState for f64 {
    #[inline]
    fn add_scaled(&self, derivative: &Self, h: f64) -> Self {
        self + h * derivative
    }
}

/// A damper model: force and internal-state derivative from the stroke, stroke velocity and
/// coil current (argmin style: one trait, one file per model).
///
/// `current_a` is the coil current in A that is actually flowing (the output of a
/// [`CoilDriver`]), not the command. For the Spencer preset it is Spencer's filtered command
/// voltage `u` in V (see [`SpencerBoucWen`]).
///
/// # Example
///
/// ```
/// use mr_damper::{presets, DamperModel};
///
/// let d = presets::rd_8040_1_tanh();
/// let (i_min, i_max) = d.current_limits();
/// let f_soft = d.force(&(), 0.0, 0.2, i_min);
/// let f_hard = d.force(&(), 0.0, 0.2, i_max);
/// assert!(f_hard < f_soft && f_soft < 0.0);
/// ```
pub trait DamperModel {
    /// The model's internal state (`()` for memoryless models).
    type State: DamperState;

    /// The state at rest (used at the start of a simulation).
    ///
    /// # Example
    ///
    /// ```
    /// use mr_damper::{presets, DamperModel};
    /// let s = presets::spencer_1997().initial_state();
    /// assert_eq!(s.z_m, 0.0);
    /// ```
    fn initial_state(&self) -> Self::State;

    /// Force in N on the mounts, positive when it acts to extend the damper.
    ///
    /// # Example
    ///
    /// ```
    /// use mr_damper::{presets, DamperModel};
    /// let d = presets::rd_8040_1_tanh();
    /// assert!(d.force(&(), 0.0, -0.1, 0.5) > 0.0); // compression is resisted
    /// ```
    fn force(
        &self,
        state: &Self::State,
        stroke_m: f64,
        stroke_velocity_mps: f64,
        current_a: f64,
    ) -> f64;

    /// Time derivative of the state (per s) at the given stroke, stroke velocity and current.
    ///
    /// # Example
    ///
    /// ```
    /// use mr_damper::{presets, DamperModel};
    /// let d = presets::spencer_1997();
    /// let ds = d.state_derivative(&d.initial_state(), 0.0, 0.1, 1.0);
    /// assert!(ds.z_m > 0.0); // the evolutionary variable grows in extension
    /// ```
    fn state_derivative(
        &self,
        state: &Self::State,
        stroke_m: f64,
        stroke_velocity_mps: f64,
        current_a: f64,
    ) -> Self::State;

    /// The admissible coil current range `(i_min, i_max)` in A.
    ///
    /// # Example
    ///
    /// ```
    /// use mr_damper::{presets, DamperModel};
    /// assert_eq!(presets::hmmwv_bidirectional().current_limits(), (-1.0, 1.5));
    /// ```
    fn current_limits(&self) -> (f64, f64);
}

/// One classical Runge–Kutta (RK4) step of a damper's state over `h` seconds with the stroke
/// and stroke velocity given at the start, midpoint and end of the step and the current held.
///
/// This is what a plant integrator does at each of its substeps; it is offered for
/// characterisation and tests.
///
/// # Example
///
/// ```
/// use mr_damper::{presets, rk4_step, DamperModel};
///
/// let d = presets::spencer_1997();
/// let s0 = d.initial_state();
/// let v = 0.1; // constant velocity
/// let h = 1e-5;
/// let s1 = rk4_step(&d, &s0, h, [(0.0, v), (0.5 * h * v, v), (h * v, v)], 1.0);
/// assert!(s1.z_m > 0.0);
/// ```
pub fn rk4_step<M: DamperModel + ?Sized>(
    model: &M,
    state: &M::State,
    h: f64,
    stroke: [(f64, f64); 3],
    current_a: f64,
) -> M::State {
    let [(x0, v0), (xm, vm), (x1, v1)] = stroke;
    let k1 = model.state_derivative(state, x0, v0, current_a);
    let s2 = state.add_scaled(&k1, 0.5 * h);
    let k2 = model.state_derivative(&s2, xm, vm, current_a);
    let s3 = state.add_scaled(&k2, 0.5 * h);
    let k3 = model.state_derivative(&s3, xm, vm, current_a);
    let s4 = state.add_scaled(&k3, h);
    let k4 = model.state_derivative(&s4, x1, v1, current_a);
    state
        .add_scaled(&k1, h / 6.0)
        .add_scaled(&k2, h / 3.0)
        .add_scaled(&k3, h / 3.0)
        .add_scaled(&k4, h / 6.0)
}

#[cfg(test)]
mod tests {
    #[test]
    fn fast_tanh_matches_libm() {
        let mut x = 1e-12;
        while x < 40.0 {
            for s in [x, -x] {
                let (a, b) = (super::tanh(s), s.tanh());
                assert!((a - b).abs() <= 1e-14 * b.abs(), "tanh({s}): {a} vs {b}");
            }
            x *= 1.01;
        }
        assert!(super::tanh(f64::NAN).is_nan());
        assert_eq!(super::tanh(0.0), 0.0);
    }
}
