//! The report's curb (docs/design.md §11.1).

use super::{RoadProfile, Track};

/// `z = height_m` for `start_m ≤ x < end_m`, otherwise 0, on both tracks. By default the
/// steps are true steps (infinite slope, reported as slope 0); with
/// `envelope_length_m = Some(ℓ)` the profile is the moving average over ℓ (a tire-envelope
/// filter), i.e. linear ramps of length ℓ centred on each edge.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CurbRoad {
    /// Curb height, m.
    pub height_m: f64,
    /// Start of the curb, m.
    pub start_m: f64,
    /// End of the curb, m.
    pub end_m: f64,
    /// Optional tire-envelope moving-average length, m (docs/design.md §11.1 suggests ≈ 0.25 m).
    pub envelope_length_m: Option<f64>,
}

impl CurbRoad {
    /// The report's curb: 0.10 m high from 30 m to 40 m, true steps.
    ///
    /// ```
    /// use vehicle_dyn::road::{CurbRoad, RoadProfile, Track};
    /// let c = CurbRoad::report();
    /// assert_eq!(c.height_m(Track::Left, 29.999), 0.0);
    /// assert_eq!(c.height_m(Track::Left, 30.0), 0.1);
    /// assert_eq!(c.height_m(Track::Left, 40.0), 0.0);
    /// ```
    pub fn report() -> Self {
        Self {
            height_m: 0.10,
            start_m: 30.0,
            end_m: 40.0,
            envelope_length_m: None,
        }
    }

    fn ramp(&self, x: f64, edge: f64) -> (f64, f64) {
        match self.envelope_length_m {
            Some(l) if l > 0.0 => {
                let r = ((x - edge) / l + 0.5).clamp(0.0, 1.0);
                let dr = if (x - edge).abs() < 0.5 * l {
                    1.0 / l
                } else {
                    0.0
                };
                (r, dr)
            }
            _ => (if x >= edge { 1.0 } else { 0.0 }, 0.0),
        }
    }
}

impl RoadProfile for CurbRoad {
    fn height_m(&self, _track: Track, x_m: f64) -> f64 {
        self.height_m * (self.ramp(x_m, self.start_m).0 - self.ramp(x_m, self.end_m).0)
    }
    fn slope(&self, _track: Track, x_m: f64) -> f64 {
        self.height_m * (self.ramp(x_m, self.start_m).1 - self.ramp(x_m, self.end_m).1)
    }
}
