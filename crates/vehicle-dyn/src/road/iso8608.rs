//! ISO 8608 random roads: seeded two-track sinusoid superposition with isotropic
//! left/right coherence (docs/design.md §11.2–§11.3).

use super::TabulatedRoad;
use crate::error::RoadError;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::f64::consts::PI;

/// Spatial reference frequency n0 of ISO 8608, cycles/m.
pub const N0_CYCLES_PER_M: f64 = 0.1;

/// ISO 8608 road class, A (smoothest) to H.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RoadClass {
    /// Gd(n0) = 16e-6 m³.
    A,
    /// 64e-6 m³.
    B,
    /// 256e-6 m³.
    C,
    /// 1024e-6 m³.
    D,
    /// 4096e-6 m³.
    E,
    /// 16 384e-6 m³.
    F,
    /// 65 536e-6 m³.
    G,
    /// 262 144e-6 m³.
    H,
}

impl RoadClass {
    /// Geometric-mean displacement PSD at n0 = 0.1 cycle/m, m³ (16e-6 × 4^k, k = 0 for A).
    ///
    /// ```
    /// use vehicle_dyn::road::RoadClass;
    /// assert!((RoadClass::C.gd_n0_m3() - 256e-6).abs() < 1e-18);
    /// ```
    pub fn gd_n0_m3(self) -> f64 {
        16e-6 * 4f64.powi(self as i32)
    }

    /// The class named by its letter, `"A"` … `"H"` (case-insensitive, surrounding
    /// whitespace ignored).
    ///
    /// ```
    /// use vehicle_dyn::road::RoadClass;
    /// assert_eq!(RoadClass::from_letter(" e"), Some(RoadClass::E));
    /// assert_eq!(RoadClass::from_letter("Z"), None);
    /// ```
    pub fn from_letter(s: &str) -> Option<Self> {
        const ALL: [RoadClass; 8] = [
            RoadClass::A,
            RoadClass::B,
            RoadClass::C,
            RoadClass::D,
            RoadClass::E,
            RoadClass::F,
            RoadClass::G,
            RoadClass::H,
        ];
        match s.trim().as_bytes() {
            [c] if c.is_ascii_alphabetic() => {
                let k = c.to_ascii_uppercase().checked_sub(b'A')?;
                ALL.get(usize::from(k)).copied()
            }
            _ => None,
        }
    }
}

/// Settings of an ISO 8608 two-track road.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Iso8608Params {
    /// Displacement PSD at n0 = 0.1 cycle/m, m³.
    pub gd_n0_m3: f64,
    /// Waviness w of Gd(n) = Gd(n0) (n/n0)^−w (ISO 8608: 2).
    pub waviness: f64,
    /// Lowest spatial frequency, cycles/m.
    pub n_min_cycles_per_m: f64,
    /// Highest spatial frequency, cycles/m (below 1 / (2 dx)).
    pub n_max_cycles_per_m: f64,
    /// Road length, m; the frequency spacing is 1 / length.
    pub length_m: f64,
    /// Sample spacing of the generated table, m.
    pub dx_m: f64,
    /// Distance between the left and right tracks for the isotropic coherence, m.
    pub track_width_m: f64,
    /// Length of a raised-cosine fade-in from a flat start, m (0 = none).
    pub fade_in_m: f64,
    /// Seed of the ChaCha8 phase generator.
    pub seed: u64,
}

impl Iso8608Params {
    /// A class road of `length_m` with the docs/design.md §11.2 band 0.011–2.83 cycle/m, 0.05 m
    /// spacing, the HMMWV track 1.82 m and no fade-in.
    pub fn class(class: RoadClass, length_m: f64, seed: u64) -> Self {
        Self {
            gd_n0_m3: class.gd_n0_m3(),
            waviness: 2.0,
            n_min_cycles_per_m: 0.011,
            n_max_cycles_per_m: 2.83,
            length_m,
            dx_m: 0.05,
            track_width_m: 1.82,
            fade_in_m: 0.0,
            seed,
        }
    }

    /// Target displacement PSD Gd(n), m³ (one-sided, per cycle/m).
    pub fn psd_m3(&self, n_cycles_per_m: f64) -> f64 {
        self.gd_n0_m3 * (n_cycles_per_m / N0_CYCLES_PER_M).powf(-self.waviness)
    }

    /// Number of sinusoids and their spacing Δn = 1 / length, cycles/m.
    pub fn components(&self) -> (usize, f64) {
        let dn = 1.0 / self.length_m;
        let k = ((self.n_max_cycles_per_m - self.n_min_cycles_per_m) / dn)
            .ceil()
            .max(1.0) as usize;
        (k, dn)
    }

    fn validate(&self) -> Result<(), RoadError> {
        let bad = |field, value, reason| {
            Err(RoadError::Invalid {
                field,
                value,
                reason,
            })
        };
        let pos = |v: f64| v.is_finite() && v > 0.0;
        if !pos(self.gd_n0_m3) {
            return bad("gd_n0_m3", self.gd_n0_m3, "must be finite and > 0");
        }
        if !self.waviness.is_finite() {
            return bad("waviness", self.waviness, "must be finite");
        }
        if !pos(self.length_m) {
            return bad("length_m", self.length_m, "must be finite and > 0");
        }
        if !pos(self.dx_m) || self.length_m / self.dx_m > 1e8 {
            return bad(
                "dx_m",
                self.dx_m,
                "must be > 0 and give at most 1e8 samples",
            );
        }
        if !pos(self.n_min_cycles_per_m) {
            return bad(
                "n_min_cycles_per_m",
                self.n_min_cycles_per_m,
                "must be finite and > 0",
            );
        }
        if !(self.n_max_cycles_per_m.is_finite()
            && self.n_max_cycles_per_m > self.n_min_cycles_per_m
            && self.n_max_cycles_per_m <= 0.5 / self.dx_m)
        {
            return bad(
                "n_max_cycles_per_m",
                self.n_max_cycles_per_m,
                "must exceed n_min and be <= 1/(2 dx)",
            );
        }
        if (self.n_max_cycles_per_m - self.n_min_cycles_per_m) * self.length_m > 1e6 {
            return bad("length_m", self.length_m, "gives more than 1e6 sinusoids");
        }
        if !(self.track_width_m.is_finite() && self.track_width_m >= 0.0) {
            return bad(
                "track_width_m",
                self.track_width_m,
                "must be finite and >= 0",
            );
        }
        if !(self.fade_in_m.is_finite() && self.fade_in_m >= 0.0) {
            return bad("fade_in_m", self.fade_in_m, "must be finite and >= 0");
        }
        Ok(())
    }

    /// Generate the two tracks from 0 to `length_m` (inclusive) at `dx_m`:
    /// `z_L = Σ A_k cos(2π n_k x + φ_k)`, `z_R = Σ A_k [γ_k cos(2π n_k x + φ_k) +
    /// √(1 − γ_k²) cos(2π n_k x + ψ_k)]`, `A_k = √(2 Gd(n_k) Δn)`, `n_k = n_min + (k + ½) Δn`,
    /// φ, ψ uniform in [0, 2π) from ChaCha8(seed), γ_k the isotropic coherence.
    /// Deterministic for a given seed.
    pub fn generate(&self) -> Result<TabulatedRoad, RoadError> {
        self.validate()?;
        let (k, dn) = self.components();
        let n_pts = (self.length_m / self.dx_m).round() as usize + 1;
        let mut rng = ChaCha8Rng::seed_from_u64(self.seed);
        let mut left = vec![0.0; n_pts];
        let mut right = vec![0.0; n_pts];
        for i in 0..k {
            let n = self.n_min_cycles_per_m + (i as f64 + 0.5) * dn;
            let a = (2.0 * self.psd_m3(n) * dn).sqrt();
            let phi = 2.0 * PI * rng.random::<f64>();
            let psi = 2.0 * PI * rng.random::<f64>();
            let g = isotropic_coherence(n, self.track_width_m);
            let (ga, gb) = (a * g, a * (1.0 - g * g).max(0.0).sqrt());
            let d = 2.0 * PI * n * self.dx_m;
            let (sd, cd) = d.sin_cos();
            let (mut s1, mut c1) = phi.sin_cos();
            let (mut s2, mut c2) = psi.sin_cos();
            for j in 0..n_pts {
                if j % 1024 == 0 {
                    // Re-anchor the rotation recurrence to keep rounding from accumulating.
                    let th = 2.0 * PI * n * (j as f64 * self.dx_m);
                    (s1, c1) = (th + phi).sin_cos();
                    (s2, c2) = (th + psi).sin_cos();
                }
                left[j] += a * c1;
                right[j] += ga * c1 + gb * c2;
                (c1, s1) = (c1 * cd - s1 * sd, s1 * cd + c1 * sd);
                (c2, s2) = (c2 * cd - s2 * sd, s2 * cd + c2 * sd);
            }
        }
        let x: Vec<f64> = (0..n_pts).map(|j| j as f64 * self.dx_m).collect();
        if self.fade_in_m > 0.0 {
            for j in 0..n_pts {
                if x[j] < self.fade_in_m {
                    let w = 0.5 * (1.0 - (PI * x[j] / self.fade_in_m).cos());
                    left[j] *= w;
                    right[j] *= w;
                }
            }
        }
        TabulatedRoad::new(x, left, right)
    }
}

/// Coherence of the left and right tracks of an isotropic w = 2 surface at spatial
/// frequency `n` (cycles/m) and track distance `b` (m): γ = (2πnB) K₁(2πnB)
/// (docs/design.md §11.3; 1 at n = 0).
///
/// ```
/// let g = vehicle_dyn::road::isotropic_coherence(0.1, 1.82);
/// assert!((g - 0.54).abs() < 0.005);
/// ```
pub fn isotropic_coherence(n: f64, b: f64) -> f64 {
    let x = 2.0 * PI * n.abs() * b;
    if x == 0.0 {
        1.0
    } else {
        (x * bessel_k1(x)).clamp(0.0, 1.0)
    }
}

/// Modified Bessel function K₁(x), x > 0 (Abramowitz & Stegun 9.8.3, 9.8.7, 9.8.8; relative
/// error below about 1e-7).
fn bessel_k1(x: f64) -> f64 {
    if x <= 2.0 {
        let t = x / 3.75;
        let t2 = t * t;
        let i1 = x
            * (0.5
                + t2 * (0.878_905_94
                    + t2 * (0.514_988_69
                        + t2 * (0.150_849_34
                            + t2 * (0.026_587_33 + t2 * (0.003_015_32 + t2 * 0.000_324_11))))));
        let y = x * x / 4.0;
        let p = 1.0
            + y * (0.154_431_44
                + y * (-0.672_785_79
                    + y * (-0.181_568_97
                        + y * (-0.019_194_02 + y * (-0.001_104_04 + y * (-0.000_046_86))))));
        ((x / 2.0).ln() * i1 * x + p) / x
    } else {
        let y = 2.0 / x;
        let p = 1.253_314_14
            + y * (0.234_986_19
                + y * (-0.036_556_20
                    + y * (0.015_042_68
                        + y * (-0.007_803_53 + y * (0.003_256_14 + y * (-0.000_682_45))))));
        p * (-x).exp() / x.sqrt()
    }
}
