//! The per-corner force element of docs/design.md §9.4: a force law evaluated at every RK4 substep
//! from the instantaneous stroke and stroke velocity, with its own internal state integrated
//! at the same substeps.

/// Maximum number of internal states of one force element.
pub const ELEMENT_STATES: usize = 4;

/// Internal state of a force element (unused entries are ignored and stay zero).
pub type ElementState = [f64; ELEMENT_STATES];

/// A suspension force element in parallel with the spring, e.g. an MR damper.
///
/// Sign convention: `stroke_m` is the suspension extension from static equilibrium
/// (body minus wheel, m, + = rebound/extension) and `stroke_velocity_mps` its rate (m/s).
/// The returned force acts on the body, + up, N (and its reaction on the wheel), the same
/// convention as the actuator force. A passive damper of rate `c` returns `-c * v`.
///
/// The element owns its state; the integrator reads it with [`state`](Self::state) at the
/// start of a step, integrates it with RK4 alongside the vehicle state (calling
/// [`evaluate`](Self::evaluate) at every stage) and writes it back with
/// [`set_state`](Self::set_state) at the end of the step. Commands (e.g. a coil current) are
/// set on the element by its owner between steps.
///
/// ```
/// use vehicle_dyn::{ElementState, ForceElement};
/// /// A linear damper with a first-order force lag.
/// struct LaggedDamper { c: f64, tau: f64, f: f64 }
/// impl ForceElement for LaggedDamper {
///     fn state(&self) -> ElementState { [self.f, 0.0, 0.0, 0.0] }
///     fn set_state(&mut self, s: &ElementState) { self.f = s[0]; }
///     fn evaluate(&self, _x: f64, v: f64, s: &ElementState, rate: &mut ElementState) -> f64 {
///         rate[0] = (-self.c * v - s[0]) / self.tau;
///         s[0]
///     }
/// }
/// let d = LaggedDamper { c: 1000.0, tau: 0.01, f: 0.0 };
/// let mut rate = [0.0; 4];
/// assert_eq!(d.evaluate(0.0, 0.1, &d.state(), &mut rate), 0.0);
/// assert!((rate[0] + 10_000.0).abs() < 1e-9);
/// ```
pub trait ForceElement {
    /// The current internal state.
    fn state(&self) -> ElementState {
        [0.0; ELEMENT_STATES]
    }

    /// Store the internal state at the end of a step.
    fn set_state(&mut self, _state: &ElementState) {}

    /// The steepest slope `|dF/dv|` of the element's force at the wheel, N·s/m (0: none
    /// known). The integrator's substep must resolve it: see
    /// [`crate::integrate::stable_substeps`].
    fn max_slope_ns_per_m(&self) -> f64 {
        0.0
    }

    /// Force on the body (N, + up) at stroke `stroke_m` (m) and stroke velocity
    /// `stroke_velocity_mps` (m/s) with internal state `state`; writes the state's time
    /// derivative into `state_rate` (entries not used must be set to zero, which is how
    /// they arrive). Must not allocate.
    fn evaluate(
        &self,
        stroke_m: f64,
        stroke_velocity_mps: f64,
        state: &ElementState,
        state_rate: &mut ElementState,
    ) -> f64;
}
