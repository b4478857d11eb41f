//! Quantities by name: `"heave_accel"`, `"pitch"`, `"stroke[2]"`, `"tire_force[0]"` … (the
//! names the Python module's sensors and `Plant.quantity` take).

use crate::quantity::Quantity;
use std::str::FromStr;

/// The names [`Quantity::parse`] knows, for error messages: the body quantities, then the
/// per-corner ones with their corner index `i` (0 FL, 1 FR, 2 RL, 3 RR; 0 on a quarter car).
pub const QUANTITY_NAMES: &str = "heave, heave_velocity, heave_accel, pitch, pitch_rate, \
    pitch_accel, roll, roll_rate, roll_accel, or per corner i: stroke[i], stroke_velocity[i], \
    wheel_heave[i], wheel_accel[i], tire_force[i], wheel_load[i], suspension_force[i], \
    element_force[i], stop_force[i], road_height[i]";

impl Quantity {
    /// The quantity called `s` (one of [`QUANTITY_NAMES`]; case-insensitive, `-` for `_`
    /// allowed, a per-corner name without `[i]` is corner 0), or `None`.
    ///
    /// ```
    /// use vehicle_dyn::Quantity;
    /// assert_eq!(Quantity::parse("Heave-Accel"), Some(Quantity::HeaveAccel));
    /// assert_eq!(Quantity::parse("stroke[2]"), Some(Quantity::Stroke(2)));
    /// assert_eq!(Quantity::parse("stroke[x]"), None);
    /// ```
    #[must_use]
    pub fn parse(s: &str) -> Option<Quantity> {
        let s = s.trim().to_lowercase().replace('-', "_");
        let (base, index) = match s.find('[') {
            Some(i) if s.ends_with(']') => (&s[..i], s[i + 1..s.len() - 1].trim().parse().ok()?),
            Some(_) => return None,
            None => (s.as_str(), 0usize),
        };
        Some(match base {
            "heave" => Quantity::Heave,
            "heave_velocity" => Quantity::HeaveVelocity,
            "heave_accel" => Quantity::HeaveAccel,
            "pitch" => Quantity::Pitch,
            "pitch_rate" => Quantity::PitchRate,
            "pitch_accel" => Quantity::PitchAccel,
            "roll" => Quantity::Roll,
            "roll_rate" => Quantity::RollRate,
            "roll_accel" => Quantity::RollAccel,
            "stroke" => Quantity::Stroke(index),
            "stroke_velocity" => Quantity::StrokeVelocity(index),
            "wheel_heave" => Quantity::WheelHeave(index),
            "wheel_accel" => Quantity::WheelAccel(index),
            "tire_force" => Quantity::TireForce(index),
            "wheel_load" => Quantity::WheelLoad(index),
            "suspension_force" => Quantity::SuspensionForce(index),
            "element_force" => Quantity::ElementForce(index),
            "stop_force" => Quantity::StopForce(index),
            "road_height" => Quantity::RoadHeight(index),
            _ => return None,
        })
    }
}

impl FromStr for Quantity {
    type Err = UnknownQuantity;

    /// [`Quantity::parse`], with an error that names `s` and lists [`QUANTITY_NAMES`].
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Quantity::parse(s).ok_or_else(|| UnknownQuantity { name: s.to_owned() })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn body_and_corner_names_parse() {
        assert_eq!(Quantity::parse("heave"), Some(Quantity::Heave));
        assert_eq!(Quantity::parse(" PITCH_rate "), Some(Quantity::PitchRate));
        assert_eq!(Quantity::parse("roll-accel"), Some(Quantity::RollAccel));
        assert_eq!(
            Quantity::parse("tire_force[3]"),
            Some(Quantity::TireForce(3))
        );
        assert_eq!(
            Quantity::parse("wheel_load[ 1 ]"),
            Some(Quantity::WheelLoad(1))
        );
        assert_eq!(
            Quantity::parse("road_height"),
            Some(Quantity::RoadHeight(0))
        );
        assert_eq!(
            Quantity::parse("Stop-Force[2]"),
            Some(Quantity::StopForce(2))
        );
    }

    #[test]
    fn malformed_or_unknown_names_are_refused() {
        for s in [
            "",
            "heave[",
            "stroke[1",
            "stroke[-1]",
            "stroke[a]",
            "yaw",
            "heave_acc",
        ] {
            assert_eq!(Quantity::parse(s), None, "{s:?}");
        }
        // Names of quantities that are not offered by name stay unknown.
        assert_eq!(Quantity::parse("wheel_velocity[0]"), None);
    }

    #[test]
    fn the_error_names_the_input_and_lists_the_known_names() {
        let e = "body_accel".parse::<Quantity>().unwrap_err();
        assert_eq!(
            e.to_string(),
            format!("unknown quantity \"body_accel\" (known: {QUANTITY_NAMES})")
        );
        assert_eq!("stroke[1]".parse::<Quantity>(), Ok(Quantity::Stroke(1)));
    }
}

/// A quantity name that [`Quantity::parse`](crate::Quantity::parse) does not know.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("unknown quantity {name:?} (known: {})", QUANTITY_NAMES)]
pub struct UnknownQuantity {
    /// The name given.
    pub name: String,
}
