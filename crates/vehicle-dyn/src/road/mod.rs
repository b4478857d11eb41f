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

/// Left or right wheel track (ISO 8855: y left).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Track {
    /// The left wheel path.
    Left,
    /// The right wheel path.
    Right,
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
