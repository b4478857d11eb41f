//! The quantities a plant reports and the corner indices, with the one trait the sensor
//! models read them through. This module depends on nothing else in the crate, so that
//! errors, plants and sensors can all name a quantity.

/// Corner indices of the full vehicle (the quarter car has only [`Corner::FrontLeft`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Corner {
    /// Front left, index 0.
    FrontLeft = 0,
    /// Front right, index 1.
    FrontRight = 1,
    /// Rear left, index 2.
    RearLeft = 2,
    /// Rear right, index 3.
    RearRight = 3,
}

/// A physical quantity a plant can report, in SI units (sensor models scale it).
///
/// Body quantities are at the centre of gravity; the quarter car's "heave" is its sprung
/// mass and it has no pitch or roll. Corner quantities take the corner index (0 = FL, 1 = FR,
/// 2 = RL, 3 = RR). Accelerations and forces are those at the end of the last step
/// (inputs as held over it).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Quantity {
    /// Body vertical displacement from static, m (+ up).
    Heave,
    /// Body vertical velocity, m/s.
    HeaveVelocity,
    /// Body vertical acceleration, m/s².
    HeaveAccel,
    /// Pitch angle, rad (+ nose down, right-hand about +y).
    Pitch,
    /// Pitch rate, rad/s.
    PitchRate,
    /// Pitch acceleration, rad/s².
    PitchAccel,
    /// Roll angle, rad (+ left side up, right-hand about +x).
    Roll,
    /// Roll rate, rad/s.
    RollRate,
    /// Roll acceleration, rad/s².
    RollAccel,
    /// Suspension stroke (body minus wheel, from static), m (+ extension).
    Stroke(usize),
    /// Suspension stroke velocity (the actuator stroke velocity), m/s.
    StrokeVelocity(usize),
    /// Absolute vertical velocity of the body at the corner's suspension mount, m/s (+ up):
    /// what a skyhook damper reacts to.
    BodyVelocityAtCorner(usize),
    /// Absolute vertical acceleration of the body at the corner's suspension mount, m/s²
    /// (+ up): `z̈ − x_i θ̈ + y_i φ̈` on the full car (x_i ahead of the CG, y_i to the left),
    /// the sprung mass's on the quarter car. What an acceleration-driven damper reacts to.
    BodyAccelAtCorner(usize),
    /// Wheel (unsprung mass) absolute vertical velocity, m/s (+ up): what a groundhook
    /// damper reacts to. The stroke velocity is `BodyVelocityAtCorner − WheelVelocity`.
    WheelVelocity(usize),
    /// Wheel vertical displacement from static, m.
    WheelHeave(usize),
    /// Wheel vertical acceleration, m/s².
    WheelAccel(usize),
    /// Dynamic tire force (relative to the static load), N, + pushing the wheel up.
    TireForce(usize),
    /// Total tire normal load (static + dynamic), N; never negative.
    WheelLoad(usize),
    /// Total suspension force on the body at the corner (spring, damper, bump stop,
    /// actuator, force element, anti-roll bar), N, + up, relative to static.
    SuspensionForce(usize),
    /// Force of the corner's force element, N, + up on the body (0 without one).
    ElementForce(usize),
    /// Bump-stop (or rebound-stop) part of the suspension force on the body, N, + up: 0
    /// while the stroke is within its travel, `−k_stop · excursion` past a stop. Computed
    /// from the end-of-step state on demand (the step does no extra work for it).
    StopForce(usize),
    /// Road height under the tire, m.
    RoadHeight(usize),
}

/// Something that reports [`Quantity`]s: every [`crate::Plant`] (a blanket impl), so that
/// [`crate::SensorModel::measure`] needs no plant type.
pub trait QuantitySource {
    /// The quantity in SI units, or `None` where this source has no such quantity.
    fn quantity_of_plant(&self, q: Quantity) -> Option<f64>;
}
