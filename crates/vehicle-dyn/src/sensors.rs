//! Sensor models (docs/design.md §8): which quantities are measured and in what units.

use crate::GRAVITY_MPS2;
use crate::error::{SensorError, SensorSpecError};
use crate::quantity::{Quantity, QuantitySource};

/// One sensor channel: a quantity and the factor from SI to the reported unit.
#[derive(Debug, Clone, PartialEq)]
pub struct SensorChannel {
    /// Channel name with its unit, e.g. `"body_accel_g"`.
    pub name: String,
    /// The measured quantity (SI).
    pub quantity: Quantity,
    /// Reported value = SI value × `scale`.
    pub scale: f64,
}

impl SensorChannel {
    /// A channel reporting `quantity` × `scale` under `name`.
    pub fn new(name: &str, quantity: Quantity, scale: f64) -> Self {
        Self {
            name: name.to_owned(),
            quantity,
            scale,
        }
    }

    /// Channel `index` of a list given by names: `quantity` is parsed by
    /// [`Quantity::parse`] and reported × `scale` under `name`.
    ///
    /// # Errors
    /// [`SensorSpecError::Scale`] for a NaN or infinite scale (checked first), else
    /// [`SensorSpecError::Quantity`] for an unknown quantity name.
    pub fn from_spec(
        index: usize,
        name: &str,
        quantity: &str,
        scale: f64,
    ) -> Result<Self, SensorSpecError> {
        if !scale.is_finite() {
            return Err(SensorSpecError::Scale { index });
        }
        Ok(SensorChannel::new(name, quantity.parse()?, scale))
    }
}

/// A list of sensor channels.
///
/// ```
/// use vehicle_dyn::{FullCar, Plant, SensorModel};
/// let car = FullCar::new(&Default::default(), Default::default()).unwrap();
/// let sensors = SensorModel::default();
/// let mut y = [1.0; 3];
/// sensors.measure(&car, &mut y).unwrap();
/// assert_eq!(y, [0.0; 3]); // at rest at static equilibrium
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct SensorModel {
    /// The channels, in output order.
    pub channels: Vec<SensorChannel>,
}

impl Default for SensorModel {
    /// The default of docs/design.md §8 (report Table 2, TruckSim units): body vertical
    /// acceleration at the CG in g, pitch angle in degrees and roll angle in degrees.
    fn default() -> Self {
        let deg = 180.0 / std::f64::consts::PI;
        Self {
            channels: vec![
                SensorChannel::new("body_accel_g", Quantity::HeaveAccel, 1.0 / GRAVITY_MPS2),
                SensorChannel::new("pitch_deg", Quantity::Pitch, deg),
                SensorChannel::new("roll_deg", Quantity::Roll, deg),
            ],
        }
    }
}

impl SensorModel {
    /// A model of `channels` (e.g. built with [`SensorChannel::from_spec`]).
    ///
    /// # Errors
    /// [`SensorSpecError::Empty`] when there are none.
    pub fn from_channels(channels: Vec<SensorChannel>) -> Result<Self, SensorSpecError> {
        if channels.is_empty() {
            return Err(SensorSpecError::Empty);
        }
        Ok(SensorModel { channels })
    }

    /// Quarter-car default: sprung-mass acceleration in m/s² and suspension stroke in m.
    pub fn quarter_car() -> Self {
        Self {
            channels: vec![
                SensorChannel::new("body_accel_mps2", Quantity::HeaveAccel, 1.0),
                SensorChannel::new("susp_travel_m", Quantity::Stroke(0), 1.0),
            ],
        }
    }
    /// Ride channels of the full car, all SI: heave, pitch and roll accelerations
    /// (`heave_accel_mps2`, `pitch_accel_radps2`, `roll_accel_radps2`), then the four
    /// suspension strokes (`stroke_fl_m` … `stroke_rr_m`, + extension). A floor point's
    /// vertical acceleration is a linear combination of the first three.
    pub fn ride_full_car() -> Self {
        let mut channels = vec![
            SensorChannel::new("heave_accel_mps2", Quantity::HeaveAccel, 1.0),
            SensorChannel::new("pitch_accel_radps2", Quantity::PitchAccel, 1.0),
            SensorChannel::new("roll_accel_radps2", Quantity::RollAccel, 1.0),
        ];
        for (i, c) in ["fl", "fr", "rl", "rr"].iter().enumerate() {
            channels.push(SensorChannel::new(
                &format!("stroke_{c}_m"),
                Quantity::Stroke(i),
                1.0,
            ));
        }
        Self { channels }
    }

    /// Ride channels of the quarter car, SI: body acceleration, then the stroke.
    pub fn ride_quarter_car() -> Self {
        Self::quarter_car()
    }

    /// Every channel in SI (scale 1), same quantities.
    pub fn si(&self) -> Self {
        Self {
            channels: self
                .channels
                .iter()
                .map(|c| SensorChannel {
                    scale: 1.0,
                    ..c.clone()
                })
                .collect(),
        }
    }
    /// Number of channels.
    pub fn len(&self) -> usize {
        self.channels.len()
    }
    /// Whether there are no channels.
    pub fn is_empty(&self) -> bool {
        self.channels.is_empty()
    }
    /// Measure every channel into `out` (length = number of channels); allocates nothing.
    pub fn measure(
        &self,
        plant: &(impl QuantitySource + ?Sized),
        out: &mut [f64],
    ) -> Result<(), SensorError> {
        if out.len() != self.channels.len() {
            return Err(SensorError::Length {
                expected: self.channels.len(),
                got: out.len(),
            });
        }
        for (o, c) in out.iter_mut().zip(&self.channels) {
            *o = plant
                .quantity_of_plant(c.quantity)
                .ok_or(SensorError::Unsupported(c.quantity))?
                * c.scale;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn channels_from_names_check_scale_then_quantity() {
        let c = SensorChannel::from_spec(0, "pitch_deg", "pitch", 57.3).unwrap();
        assert_eq!(c, SensorChannel::new("pitch_deg", Quantity::Pitch, 57.3));
        assert_eq!(
            SensorChannel::from_spec(2, "x", "nothing", f64::NAN),
            Err(SensorSpecError::Scale { index: 2 })
        );
        let e = SensorChannel::from_spec(1, "x", "nothing", 1.0).unwrap_err();
        assert!(matches!(e, SensorSpecError::Quantity(_)));
        assert!(
            e.to_string()
                .starts_with("unknown quantity \"nothing\" (known: heave,")
        );
    }

    #[test]
    fn a_model_needs_a_channel() {
        assert_eq!(
            SensorModel::from_channels(Vec::new()),
            Err(SensorSpecError::Empty)
        );
        let c = SensorChannel::new("heave_m", Quantity::Heave, 1.0);
        let m = SensorModel::from_channels(vec![c.clone()]).unwrap();
        assert_eq!(m.channels, vec![c]);
    }
}
