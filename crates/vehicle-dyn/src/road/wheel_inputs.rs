//! Wheel inputs at constant speed: the road under each tire, with the rear axle delayed by
//! wheelbase / V, and the road preview.

use super::{RoadProfile, Track, WheelRoad, sample_each};

const TRACKS: [Track; 4] = [Track::Left, Track::Right, Track::Left, Track::Right];

/// A road profile driven at constant speed. The front axle is at `x_f = start_m + V t`, the
/// rear axle at `x_f − wheelbase`, so the rear tires see the front tires' road delayed by
/// wheelbase / V, interpolated in the profile (not rounded to any sample time).
/// Tires FL, FR, RL, RR run on tracks left, right, left, right.
///
/// ```
/// use vehicle_dyn::road::{SineRoad, WheelInputs, WheelRoad};
/// let w = WheelInputs::new(SineRoad::report(), 10.0, 3.3);
/// let (mut z, mut v) = ([0.0; 4], [0.0; 4]);
/// w.sample(3.25, &mut z, &mut v); // front axle at 32.5 m: the first crest
/// assert!((z[0] - 0.1).abs() < 1e-12 && z[2] == 0.0);
/// ```
#[derive(Debug, Clone)]
pub struct WheelInputs<R> {
    /// The road.
    pub profile: R,
    /// Vehicle speed, m/s.
    pub speed_mps: f64,
    /// Wheelbase, m.
    pub wheelbase_m: f64,
    /// Front-axle position at t = 0, m.
    pub start_m: f64,
}

impl<R: RoadProfile> WheelInputs<R> {
    /// Drive `profile` at `speed_mps` (m/s) with `wheelbase_m` (m), front axle at 0 at t = 0.
    pub fn new(profile: R, speed_mps: f64, wheelbase_m: f64) -> Self {
        Self {
            profile,
            speed_mps,
            wheelbase_m,
            start_m: 0.0,
        }
    }

    /// The same with the front axle at `start_m` (m) at t = 0.
    pub fn starting_at(mut self, start_m: f64) -> Self {
        self.start_m = start_m;
        self
    }

    /// Position of tire `i` (0 FL, 1 FR, 2 RL, 3 RR) along the road at `t_s`, m.
    #[inline]
    pub fn tire_position_m(&self, i: usize, t_s: f64) -> f64 {
        let xf = self.start_m + self.speed_mps * t_s;
        if i < 2 { xf } else { xf - self.wheelbase_m }
    }

    /// Road heights under the four tires (FL, FR, RL, RR) at `t_s`, m: one two-track lookup
    /// per axle, the same bits as the heights [`WheelRoad::sample`] gives the plant (so the
    /// preview a controller sees is the road the plant is driven over, to the bit).
    #[inline]
    pub fn heights_m(&self, t_s: f64) -> [f64; 4] {
        let (mut z, mut v) = ([0.0; 4], [0.0; 4]);
        self.sample(t_s, &mut z, &mut v);
        z
    }

    /// Preview: `out[k]` = road heights under the four tires at `t_s + k·dt_s`, for
    /// k = 0 … out.len() − 1 (the report's d(t … t+hd−1) with hd = out.len()). Allocates
    /// nothing.
    ///
    /// ```
    /// use vehicle_dyn::road::{SineRoad, WheelInputs};
    /// let w = WheelInputs::new(SineRoad::report(), 40.0 / 3.6, 3.3);
    /// let mut d = [[0.0; 4]; 8];
    /// w.preview(3.0, 0.01, &mut d);
    /// assert_eq!(d[3], w.heights_m(3.03));
    /// ```
    pub fn preview(&self, t_s: f64, dt_s: f64, out: &mut [[f64; 4]]) {
        for (k, row) in out.iter_mut().enumerate() {
            *row = self.heights_m(t_s + k as f64 * dt_s);
        }
    }
}

impl<R: RoadProfile> WheelRoad for WheelInputs<R> {
    #[inline]
    fn sample(&self, t_s: f64, height_m: &mut [f64], velocity_mps: &mut [f64]) {
        if let (Ok(z), Ok(v)) = (
            <&mut [f64; 4]>::try_from(&mut *height_m),
            <&mut [f64; 4]>::try_from(&mut *velocity_mps),
        ) {
            // A full car: both tires of an axle are at the same distance, so one two-track
            // lookup serves the axle.
            for axle in 0..2 {
                let (h, s) = self
                    .profile
                    .both_tracks(self.tire_position_m(2 * axle, t_s));
                for side in 0..2 {
                    z[2 * axle + side] = h[side];
                    v[2 * axle + side] = self.speed_mps * s[side];
                }
            }
            return;
        }
        for (i, (z, v)) in height_m
            .iter_mut()
            .zip(velocity_mps.iter_mut())
            .take(4)
            .enumerate()
        {
            let x = self.tire_position_m(i, t_s);
            let (h, s) = self.profile.height_and_slope(TRACKS[i], x);
            *z = h;
            *v = self.speed_mps * s;
        }
    }

    /// A full car's batch goes to the profile one axle at a time
    /// ([`RoadProfile::both_tracks_at`]), so a table lookup starts from the previous
    /// stage's segment; the same bits as [`Self::sample`] at each time.
    fn sample_times(
        &self,
        t_s: &[f64],
        n_tires: usize,
        height_m: &mut [f64],
        velocity_mps: &mut [f64],
    ) {
        if n_tires != 4 {
            return sample_each(self, t_s, n_tires, height_m, velocity_mps);
        }
        const CHUNK: usize = 32;
        let rows = t_s
            .len()
            .min(height_m.len() / 4)
            .min(velocity_mps.len() / 4);
        let mut start = 0;
        while start < rows {
            let m = (rows - start).min(CHUNK);
            for axle in 0..2 {
                let mut x = [0.0; CHUNK];
                for (xj, &t) in x.iter_mut().zip(&t_s[start..start + m]) {
                    *xj = self.tire_position_m(2 * axle, t);
                }
                let mut h = [[0.0; 2]; CHUNK];
                let mut s = [[0.0; 2]; CHUNK];
                self.profile
                    .both_tracks_at(&x[..m], &mut h[..m], &mut s[..m]);
                for j in 0..m {
                    let o = 4 * (start + j) + 2 * axle;
                    height_m[o..o + 2].copy_from_slice(&h[j]);
                    velocity_mps[o] = self.speed_mps * s[j][0];
                    velocity_mps[o + 1] = self.speed_mps * s[j][1];
                }
            }
            start += m;
        }
    }
}
