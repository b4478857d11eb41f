//! Road profiles and the wheel inputs they give a vehicle at constant speed.
//!
//! A [`RoadProfile`] is a height over distance on two tracks (left and right wheel paths);
//! [`WheelInputs`] turns it into the road height and vertical velocity under each tire at
//! time t (rear axle delayed by wheelbase / V), which is the [`WheelRoad`] a plant steps on.

pub mod csv;
pub mod curb;
pub mod iso8608;
pub mod perryman;
pub mod sine;
pub mod wheel_inputs;

pub use self::csv::TabulatedRoad;
pub use curb::CurbRoad;
pub use iso8608::{Iso8608Params, RoadClass, isotropic_coherence};
pub use perryman::{PERRYMAN3_SURROGATE_SEED, perryman3_surrogate, perryman3_surrogate_params};
pub use sine::SineRoad;
pub use wheel_inputs::WheelInputs;

use crate::error::RoadError;

/// Left or right wheel track (ISO 8855: y left).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Track {
    /// The left wheel path.
    Left,
    /// The right wheel path.
    Right,
}

impl Track {
    /// The track called `name`: `"left"` or `"l"`, `"right"` or `"r"` (as given: callers
    /// normalise case and separators).
    ///
    /// ```
    /// use vehicle_dyn::road::Track;
    /// assert_eq!(Track::from_name("r").unwrap(), Track::Right);
    /// assert!(Track::from_name("middle").is_err());
    /// ```
    ///
    /// # Errors
    /// [`RoadError::UnknownTrack`] for any other name.
    pub fn from_name(name: &str) -> Result<Track, RoadError> {
        match name {
            "left" | "l" => Ok(Track::Left),
            "right" | "r" => Ok(Track::Right),
            other => Err(RoadError::UnknownTrack {
                name: other.to_owned(),
            }),
        }
    }
}

/// `value` if it is finite, else [`RoadError::NotFinite`] naming `field`.
pub(crate) fn finite(field: &'static str, value: f64) -> Result<f64, RoadError> {
    if value.is_finite() {
        Ok(value)
    } else {
        Err(RoadError::NotFinite { field, value })
    }
}

/// A road height profile over distance, m, on two tracks.
pub trait RoadProfile {
    /// Height at distance `x_m` on `track`, m.
    fn height_m(&self, track: Track, x_m: f64) -> f64;
    /// Slope dz/dx at `x_m` (dimensionless); 0 where the profile has a true step.
    fn slope(&self, track: Track, x_m: f64) -> f64;
    /// Height (m) and slope together; override when one lookup serves both.
    #[inline]
    fn height_and_slope(&self, track: Track, x_m: f64) -> (f64, f64) {
        (self.height_m(track, x_m), self.slope(track, x_m))
    }
    /// Heights (m) and slopes of both tracks at `x_m`, `([left, right], [left, right])`;
    /// override when the tracks share a distance grid, so that one lookup serves both
    /// (a full car samples both tracks at the same distance on each axle).
    #[inline]
    fn both_tracks(&self, x_m: f64) -> ([f64; 2], [f64; 2]) {
        let (hl, sl) = self.height_and_slope(Track::Left, x_m);
        let (hr, sr) = self.height_and_slope(Track::Right, x_m);
        ([hl, hr], [sl, sr])
    }
    /// [`Self::both_tracks`] at each distance of `x_m` (m): `height_m[k]`, `slope[k]` for
    /// `x_m[k]`, over the shortest of the three slices. Override when consecutive lookups
    /// can share work (a vehicle's stage distances are close together and increasing, so a
    /// table lookup can start from the previous segment). Must not allocate.
    #[inline]
    fn both_tracks_at(&self, x_m: &[f64], height_m: &mut [[f64; 2]], slope: &mut [[f64; 2]]) {
        both_tracks_each(self, x_m, height_m, slope);
    }
}

/// The default body of [`RoadProfile::both_tracks_at`]: [`RoadProfile::both_tracks`] at
/// each distance (for an override to fall back on, e.g. a road type that dispatches to a
/// table only for some of its variants).
#[inline]
pub fn both_tracks_each<R: RoadProfile + ?Sized>(
    road: &R,
    x_m: &[f64],
    height_m: &mut [[f64; 2]],
    slope: &mut [[f64; 2]],
) {
    for ((&x, h), s) in x_m.iter().zip(height_m).zip(slope) {
        (*h, *s) = road.both_tracks(x);
    }
}

impl<R: RoadProfile + ?Sized> RoadProfile for &R {
    fn height_m(&self, track: Track, x_m: f64) -> f64 {
        (**self).height_m(track, x_m)
    }
    fn slope(&self, track: Track, x_m: f64) -> f64 {
        (**self).slope(track, x_m)
    }
    fn height_and_slope(&self, track: Track, x_m: f64) -> (f64, f64) {
        (**self).height_and_slope(track, x_m)
    }
    #[inline]
    fn both_tracks(&self, x_m: f64) -> ([f64; 2], [f64; 2]) {
        (**self).both_tracks(x_m)
    }
    #[inline]
    fn both_tracks_at(&self, x_m: &[f64], height_m: &mut [[f64; 2]], slope: &mut [[f64; 2]]) {
        (**self).both_tracks_at(x_m, height_m, slope)
    }
}

/// What a plant steps on: road height and vertical velocity under each tire at time t.
pub trait WheelRoad {
    /// Fill `height_m[i]` (m) and `velocity_mps[i]` (m/s) for tires i = 0 … len−1 in the
    /// order FL, FR, RL, RR at time `t_s`; the two slices have the same length (1 for a
    /// quarter car, which is the front-left tire). Must not allocate.
    fn sample(&self, t_s: f64, height_m: &mut [f64], velocity_mps: &mut [f64]);

    /// [`Self::sample`] at each time of `t_s` for `n_tires` tires: row k (entries
    /// k·n … (k+1)·n − 1 of `height_m` and `velocity_mps`) is time `t_s[k]`; rows past
    /// the shorter of the three are left alone. One dynamic call serves many times (a
    /// plant looks a control step's stage times up at once), and in this default body
    /// `sample` is a static call that can inline. Must not allocate.
    fn sample_times(
        &self,
        t_s: &[f64],
        n_tires: usize,
        height_m: &mut [f64],
        velocity_mps: &mut [f64],
    ) {
        sample_each(self, t_s, n_tires, height_m, velocity_mps);
    }
}

/// The default body of [`WheelRoad::sample_times`]: [`WheelRoad::sample`] row by row (for
/// an override to fall back on).
#[inline]
pub(crate) fn sample_each<W: WheelRoad + ?Sized>(
    road: &W,
    t_s: &[f64],
    n_tires: usize,
    height_m: &mut [f64],
    velocity_mps: &mut [f64],
) {
    if n_tires == 0 {
        return;
    }
    let rows = height_m
        .chunks_exact_mut(n_tires)
        .zip(velocity_mps.chunks_exact_mut(n_tires));
    for (&t, (h, v)) in t_s.iter().zip(rows) {
        road.sample(t, h, v);
    }
}

/// A flat road: zero height everywhere.
#[derive(Debug, Clone, Copy, Default)]
pub struct FlatRoad;

impl WheelRoad for FlatRoad {
    fn sample(&self, _t_s: f64, height_m: &mut [f64], velocity_mps: &mut [f64]) {
        height_m.fill(0.0);
        velocity_mps.fill(0.0);
    }
}

impl RoadProfile for FlatRoad {
    fn height_m(&self, _track: Track, _x_m: f64) -> f64 {
        0.0
    }
    fn slope(&self, _track: Track, _x_m: f64) -> f64 {
        0.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn track_names() {
        assert_eq!(Track::from_name("left").unwrap(), Track::Left);
        assert_eq!(Track::from_name("l").unwrap(), Track::Left);
        assert_eq!(Track::from_name("right").unwrap(), Track::Right);
        assert_eq!(
            Track::from_name("centre").unwrap_err().to_string(),
            "track must be \"left\" or \"right\", got \"centre\""
        );
    }

    #[test]
    fn sine_checks_in_order() {
        let msg = |r: Result<SineRoad, RoadError>| r.unwrap_err().to_string();
        assert_eq!(
            msg(SineRoad::new(f64::NAN, f64::NAN, f64::NAN)),
            "amplitude_m must be finite, got NaN"
        );
        assert_eq!(
            msg(SineRoad::new(0.1, 0.0, f64::INFINITY)),
            "lead_in_m must be finite, got inf"
        );
        assert_eq!(
            msg(SineRoad::new(0.1, -2.0, 0.0)),
            "wavelength_m must be finite and > 0, got -2"
        );
        let r = SineRoad::new(0.05, 4.0, 1.0).unwrap();
        assert_eq!(
            (r.amplitude_m, r.wavelength_m, r.lead_in_m),
            (0.05, 4.0, 1.0)
        );
    }

    #[test]
    fn curb_checks_in_order() {
        let msg = |r: Result<CurbRoad, RoadError>| r.unwrap_err().to_string();
        assert_eq!(
            msg(CurbRoad::new(0.1, f64::NAN, 1.0, None)),
            "start_m must be finite, got NaN"
        );
        assert_eq!(
            msg(CurbRoad::new(0.1, 5.0, 4.0, Some(-1.0))),
            "end_m (4) must not be before start_m (5)"
        );
        assert_eq!(
            msg(CurbRoad::new(0.1, 4.0, 5.0, Some(-1.0))),
            "envelope_length_m must be finite and >= 0, got -1"
        );
        let c = CurbRoad::new(0.2, 4.0, 4.0, Some(0.25)).unwrap();
        assert_eq!(c.envelope_length_m, Some(0.25));
    }

    #[test]
    fn sampling_needs_a_positive_length_and_spacing() {
        for (length, dx) in [(0.0, 0.05), (10.0, 0.0), (f64::NAN, 0.05), (1e6, 0.05)] {
            assert!(
                matches!(
                    TabulatedRoad::sampled(&FlatRoad, length, dx),
                    Err(RoadError::Sampling { .. })
                ),
                "{length} {dx}"
            );
        }
        assert_eq!(
            TabulatedRoad::sampled(&FlatRoad, 0.0, 0.05)
                .unwrap_err()
                .to_string(),
            "length_m (0) and dx_m (0.05) must be > 0 and give at most 1e7 points"
        );
        let c = CurbRoad::report();
        let t = TabulatedRoad::sampled(&c, 50.0, 0.1).unwrap();
        assert_eq!(t.distances_m().len(), 501);
        assert_eq!(t.distances_m()[300], 300.0 * 0.1);
        assert_eq!(
            t.heights_m(Track::Right)[350],
            c.height_m(Track::Right, 35.0)
        );
    }
}
