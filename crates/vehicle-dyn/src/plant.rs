//! The one plant interface shared by the quarter car and the full vehicle.

use crate::error::{SensorError, StepError};
use crate::force_element::ForceElement;
use crate::integrate::Integrator;
use crate::linear::LinearModel;
use crate::quantity::QuantitySource;
pub use crate::quantity::{Corner, Quantity};
use crate::road::WheelRoad;
use crate::sensors::SensorModel;

/// A vehicle ride model stepped over one control period with its inputs held.
///
/// States are deviations from static equilibrium on a flat road (gravity cancels), so a new
/// or reset plant is at rest with no transient.
pub trait Plant {
    /// Number of corners (actuators): 1 for the quarter car, 4 for the full car.
    fn n_corners(&self) -> usize;

    /// The vehicle state (see each model for the layout), SI.
    fn state(&self) -> &[f64];

    /// Overwrite the vehicle state (e.g. an initial condition); `x.len()` must equal
    /// `state().len()` and every entry be finite. Time is unchanged.
    fn set_state(&mut self, x: &[f64]) -> Result<(), StepError>;

    /// Back to static equilibrium at t = 0.
    fn reset(&mut self);

    /// Time at the end of the last step, s.
    fn time_s(&self) -> f64;

    /// The integration settings.
    fn integrator(&self) -> Integrator;

    /// Advance one control period with `actuator_force_n` (one per corner, N, + up on the
    /// body) held, the road evaluated at every RK4 stage time, and, if `elements` is not
    /// empty (then one entry per corner), each present force element evaluated at every
    /// stage with its state integrated alongside. Allocates nothing. On error the plant and
    /// the elements keep their state.
    fn step(
        &mut self,
        road: &dyn WheelRoad,
        actuator_force_n: &[f64],
        elements: &mut [Option<&mut dyn ForceElement>],
    ) -> Result<(), StepError>;

    /// A quantity at the end of the last step, SI; `None` if the plant has no such quantity.
    fn quantity(&self, q: Quantity) -> Option<f64>;

    /// Static tire load of a corner, N.
    fn static_wheel_load_n(&self, corner: usize) -> Option<f64>;

    /// The linear model about static equilibrium (no lift-off, no bump stops, mean damping
    /// rate) with outputs given by `sensors`.
    fn linearize(&self, sensors: &SensorModel) -> Result<LinearModel, SensorError>;

    /// Suspension stroke of a corner, m.
    fn stroke_m(&self, corner: usize) -> Option<f64> {
        self.quantity(Quantity::Stroke(corner))
    }
    /// Actuator stroke velocity of a corner, m/s.
    fn stroke_velocity_mps(&self, corner: usize) -> Option<f64> {
        self.quantity(Quantity::StrokeVelocity(corner))
    }
    /// Total tire normal load of a corner, N (never negative).
    fn wheel_load_n(&self, corner: usize) -> Option<f64> {
        self.quantity(Quantity::WheelLoad(corner))
    }
    /// Dynamic tire force of a corner, N.
    fn tire_force_n(&self, corner: usize) -> Option<f64> {
        self.quantity(Quantity::TireForce(corner))
    }
}

pub(crate) fn check_inputs(
    n: usize,
    actuator_force_n: &[f64],
    n_elements: usize,
) -> Result<(), StepError> {
    if actuator_force_n.len() != n {
        return Err(StepError::Length {
            what: "actuator_force_n",
            expected: n,
            got: actuator_force_n.len(),
        });
    }
    if n_elements != 0 && n_elements != n {
        return Err(StepError::Length {
            what: "elements (0 or one per corner)",
            expected: n,
            got: n_elements,
        });
    }
    for (corner, &value) in actuator_force_n.iter().enumerate() {
        if !value.is_finite() {
            return Err(StepError::NonFiniteInput { corner, value });
        }
    }
    Ok(())
}

/// Every plant is a source of its quantities for the sensor models.
impl<P: Plant + ?Sized> QuantitySource for P {
    fn quantity_of_plant(&self, q: Quantity) -> Option<f64> {
        Plant::quantity(self, q)
    }
}
