//! The report's sine road (docs/design.md §11.1).

use super::{RoadProfile, Track, finite};
use crate::error::RoadError;
use std::f64::consts::PI;

/// `z = 0` for `x < lead_in_m`, then `z = amplitude_m · sin(2π (x − lead_in_m) / wavelength_m)`,
/// the same on both tracks.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SineRoad {
    /// Amplitude, m.
    pub amplitude_m: f64,
    /// Wavelength, m.
    pub wavelength_m: f64,
    /// Flat lead-in, m.
    pub lead_in_m: f64,
}

impl SineRoad {
    /// A sine road of `amplitude_m` and `wavelength_m` after a flat `lead_in_m` (all m).
    ///
    /// ```
    /// use vehicle_dyn::road::SineRoad;
    /// assert_eq!(SineRoad::new(0.10, 10.0, 30.0).unwrap(), SineRoad::report());
    /// assert!(SineRoad::new(0.10, 0.0, 30.0).is_err());
    /// ```
    ///
    /// # Errors
    /// [`RoadError::NotFinite`] for a NaN or infinite amplitude or lead-in (checked in that
    /// order), then [`RoadError::OutOfBound`] for a wavelength that is not finite and > 0.
    pub fn new(amplitude_m: f64, wavelength_m: f64, lead_in_m: f64) -> Result<Self, RoadError> {
        finite("amplitude_m", amplitude_m)?;
        finite("lead_in_m", lead_in_m)?;
        if !(wavelength_m.is_finite() && wavelength_m > 0.0) {
            return Err(RoadError::OutOfBound {
                field: "wavelength_m",
                value: wavelength_m,
                bound: "> 0",
            });
        }
        Ok(Self {
            amplitude_m,
            wavelength_m,
            lead_in_m,
        })
    }

    /// The report's road: 0.10 m amplitude, 10 m wavelength, 30 m lead-in.
    ///
    /// ```
    /// use vehicle_dyn::road::{RoadProfile, SineRoad, Track};
    /// let r = SineRoad::report();
    /// assert_eq!(r.height_m(Track::Left, 10.0), 0.0);
    /// assert!((r.height_m(Track::Right, 32.5) - 0.1).abs() < 1e-12);
    /// ```
    pub fn report() -> Self {
        Self {
            amplitude_m: 0.10,
            wavelength_m: 10.0,
            lead_in_m: 30.0,
        }
    }
}

impl RoadProfile for SineRoad {
    fn height_m(&self, _track: Track, x_m: f64) -> f64 {
        if x_m < self.lead_in_m {
            0.0
        } else {
            self.amplitude_m * (2.0 * PI * (x_m - self.lead_in_m) / self.wavelength_m).sin()
        }
    }
    fn slope(&self, _track: Track, x_m: f64) -> f64 {
        if x_m < self.lead_in_m {
            0.0
        } else {
            let k = 2.0 * PI / self.wavelength_m;
            self.amplitude_m * k * (k * (x_m - self.lead_in_m)).cos()
        }
    }
    /// One `sin_cos` instead of a `sin` and a `cos`: the road is evaluated at every tire
    /// and RK4 stage, and the two libm calls were a third of a sweep's time.
    #[inline]
    fn height_and_slope(&self, _track: Track, x_m: f64) -> (f64, f64) {
        if x_m < self.lead_in_m {
            (0.0, 0.0)
        } else {
            let k = 2.0 * PI / self.wavelength_m;
            let (s, c) = (k * (x_m - self.lead_in_m)).sin_cos();
            (self.amplitude_m * s, self.amplitude_m * k * c)
        }
    }
}
