//! The report's curb (docs/design.md §11.1).

use super::{RoadProfile, Track, finite};
use crate::error::RoadError;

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
    /// A curb `height_m` high from `start_m` to `end_m`, with true steps unless
    /// `envelope_length_m` (a tire-envelope moving average) is given (all m).
    ///
    /// ```
    /// use vehicle_dyn::road::CurbRoad;
    /// assert_eq!(CurbRoad::new(0.10, 30.0, 40.0, None).unwrap(), CurbRoad::report());
    /// assert!(CurbRoad::new(0.10, 40.0, 30.0, None).is_err());
    /// ```
    ///
    /// # Errors
    /// [`RoadError::NotFinite`] for a NaN or infinite height, start or end (in that order),
    /// [`RoadError::CurbEnds`] when the end is before the start, [`RoadError::OutOfBound`]
    /// for an envelope length that is not finite and ≥ 0.
    pub fn new(
        height_m: f64,
        start_m: f64,
        end_m: f64,
        envelope_length_m: Option<f64>,
    ) -> Result<Self, RoadError> {
        finite("height_m", height_m)?;
        finite("start_m", start_m)?;
        finite("end_m", end_m)?;
        if end_m < start_m {
            return Err(RoadError::CurbEnds { start_m, end_m });
        }
        if let Some(l) = envelope_length_m
            && !(l.is_finite() && l >= 0.0)
        {
            return Err(RoadError::OutOfBound {
                field: "envelope_length_m",
                value: l,
                bound: ">= 0",
            });
        }
        Ok(Self {
            height_m,
            start_m,
            end_m,
            envelope_length_m,
        })
    }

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
