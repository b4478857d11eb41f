//! MR fluid yield stress as a function of the flux density in the fluid gap.

use crate::error::{DamperError, non_negative, positive};

/// Vacuum permeability μ0 in H/m.
///
/// # Example
///
/// ```
/// assert!((mr_damper::MU_0 - 1.256_637e-6).abs() < 1e-12);
/// ```
pub const MU_0: f64 = 4.0e-7 * core::f64::consts::PI;

/// Number of intervals of the tabulated τ_y(B) curve.
const TABLE_INTERVALS: usize = 1024;
/// Field strength in A/m at which the table ends: tanh(6.33e-6·H) = 1 − 6e-6 there, so the
/// yield stress is saturated to within 6 ppm.
const TABLE_H_MAX_APM: f64 = 1.0e6;

/// Yield stress vs flux density of an MR fluid, from Carlson's fitted curves
/// (Carlson, *Int. J. Mod. Phys. B* 19:1463–1470, 2005; `docs/design.md` §10.5):
///
/// - τ_y(H) = C·271 700·φ^1.5239·tanh(6.33e−6·H) Pa, H in A/m;
/// - B(H) = 1.91·φ^1.133·[1 − exp(−10.97·μ0·H)] + μ0·H T.
///
/// φ is the iron volume fraction and C the carrier factor (1.0 hydrocarbon oil, 0.95
/// silicone, 1.16 water). The damper sees the flux density B in its gap, so the curve is used
/// as τ_y(B): H(B) is found by bisection at construction and τ_y(B) is tabulated on 1025
/// uniformly spaced B values from 0 to B(1e6 A/m) and interpolated linearly (monotone, and
/// exactly invertible by [`FluidCurve::flux_density_for_yield_stress`]). Beyond the table
/// the yield stress is held at its last value (saturated to within 6 ppm).
///
/// # Example
///
/// ```
/// use mr_damper::FluidCurve;
///
/// let f = FluidCurve::mrf_132dg();
/// // docs/design.md §10.5 table: 26.8 kPa at 0.52 T (H = 100 kA/m)
/// assert!((f.yield_stress_pa(0.52) / 26.8e3 - 1.0).abs() < 0.02);
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct FluidCurve {
    volume_fraction: f64,
    carrier_factor: f64,
    viscosity_pas: f64,
    b_step_t: f64,
    inv_b_step: f64,
    tau_table_pa: Vec<f64>,
}

impl FluidCurve {
    /// LORD MRF-132DG: φ = 0.32, hydrocarbon carrier (C = 1.0), η(40 °C) = 0.112 Pa·s
    /// (LORD datasheet \[M\], `docs/design.md` §10.5).
    ///
    /// # Example
    ///
    /// ```
    /// let f = mr_damper::FluidCurve::mrf_132dg();
    /// assert_eq!(f.volume_fraction(), 0.32);
    /// ```
    pub fn mrf_132dg() -> Self {
        // The table inverts the B–H curve at 1025 points (a few ms); every damper of every
        // run starts from this preset, so it is built once per process.
        static CURVE: std::sync::OnceLock<FluidCurve> = std::sync::OnceLock::new();
        CURVE.get_or_init(|| Self::build(0.32, 1.0, 0.112)).clone()
    }

    /// LORD MRF-140CG: φ = 0.40, hydrocarbon carrier, η = 0.280 Pa·s
    /// (\[M\], `docs/design.md` §10.5).
    ///
    /// # Example
    ///
    /// ```
    /// let f = mr_damper::FluidCurve::mrf_140cg();
    /// assert!(f.max_yield_stress_pa() > mr_damper::FluidCurve::mrf_132dg().max_yield_stress_pa());
    /// ```
    pub fn mrf_140cg() -> Self {
        static CURVE: std::sync::OnceLock<FluidCurve> = std::sync::OnceLock::new();
        CURVE.get_or_init(|| Self::build(0.40, 1.0, 0.280)).clone()
    }

    /// A fluid from its iron volume fraction φ (0 < φ < 1), carrier factor C (> 0) and
    /// viscosity η in Pa·s (≥ 0).
    ///
    /// # Example
    ///
    /// ```
    /// use mr_damper::FluidCurve;
    /// assert!(FluidCurve::new(0.32, 0.95, 0.1).is_ok());
    /// assert!(FluidCurve::new(1.5, 1.0, 0.1).is_err());
    /// ```
    pub fn new(
        volume_fraction: f64,
        carrier_factor: f64,
        viscosity_pas: f64,
    ) -> Result<Self, DamperError> {
        positive("volume_fraction", volume_fraction)?;
        if volume_fraction >= 1.0 {
            return Err(DamperError::InvalidParameter {
                name: "volume_fraction",
                value: volume_fraction,
                reason: "must be < 1",
            });
        }
        positive("carrier_factor", carrier_factor)?;
        non_negative("viscosity_pas", viscosity_pas)?;
        Ok(Self::build(volume_fraction, carrier_factor, viscosity_pas))
    }

    fn build(volume_fraction: f64, carrier_factor: f64, viscosity_pas: f64) -> Self {
        let mut curve = Self {
            volume_fraction,
            carrier_factor,
            viscosity_pas,
            b_step_t: 0.0,
            inv_b_step: 0.0,
            tau_table_pa: Vec::with_capacity(TABLE_INTERVALS + 1),
        };
        let b_max = curve.flux_density_t(TABLE_H_MAX_APM);
        curve.b_step_t = b_max / TABLE_INTERVALS as f64;
        curve.inv_b_step = 1.0 / curve.b_step_t;
        for k in 0..=TABLE_INTERVALS {
            let h = curve.field_strength_apm(k as f64 * curve.b_step_t);
            curve
                .tau_table_pa
                .push(curve.yield_stress_at_field_strength_pa(h));
        }
        curve
    }

    /// Iron volume fraction φ.
    ///
    /// # Example
    ///
    /// ```
    /// assert_eq!(mr_damper::FluidCurve::mrf_140cg().volume_fraction(), 0.40);
    /// ```
    pub fn volume_fraction(&self) -> f64 {
        self.volume_fraction
    }

    /// Carrier-fluid viscosity η in Pa·s.
    ///
    /// # Example
    ///
    /// ```
    /// assert_eq!(mr_damper::FluidCurve::mrf_132dg().viscosity_pas(), 0.112);
    /// ```
    pub fn viscosity_pas(&self) -> f64 {
        self.viscosity_pas
    }

    /// Carlson's yield stress τ_y(H) in Pa at field strength `h_apm` in A/m (uses |H|).
    ///
    /// # Example
    ///
    /// ```
    /// let f = mr_damper::FluidCurve::mrf_132dg();
    /// assert!((f.yield_stress_at_field_strength_pa(25e3) - 7.5e3).abs() < 50.0);
    /// ```
    pub fn yield_stress_at_field_strength_pa(&self, h_apm: f64) -> f64 {
        self.carrier_factor
            * 271_700.0
            * self.volume_fraction.powf(1.5239)
            * (6.33e-6 * h_apm.abs()).tanh()
    }

    /// Carlson's flux density B(H) in T at field strength `h_apm` in A/m (odd in H).
    ///
    /// # Example
    ///
    /// ```
    /// let f = mr_damper::FluidCurve::mrf_132dg();
    /// assert!((f.flux_density_t(100e3) - 0.52).abs() < 0.01);
    /// ```
    pub fn flux_density_t(&self, h_apm: f64) -> f64 {
        let m = h_apm.abs();
        let b =
            1.91 * self.volume_fraction.powf(1.133) * (1.0 - (-10.97 * MU_0 * m).exp()) + MU_0 * m;
        b.copysign(h_apm)
    }

    /// The field strength H in A/m that gives flux density `b_t` (inverse of
    /// [`FluidCurve::flux_density_t`], by bisection to 1e-12 relative; odd in B).
    ///
    /// # Example
    ///
    /// ```
    /// let f = mr_damper::FluidCurve::mrf_132dg();
    /// let h = f.field_strength_apm(f.flux_density_t(150e3));
    /// assert!((h - 150e3).abs() < 1e-3);
    /// ```
    pub fn field_strength_apm(&self, b_t: f64) -> f64 {
        let target = b_t.abs();
        if !target.is_finite() {
            return f64::NAN;
        }
        // B(H) ≥ μ0·H, so H ≤ B/μ0 brackets the root.
        let (mut lo, mut hi) = (0.0_f64, target / MU_0);
        for _ in 0..200 {
            let mid = 0.5 * (lo + hi);
            if self.flux_density_t(mid) < target {
                lo = mid;
            } else {
                hi = mid;
            }
            if hi - lo <= 1e-12 * hi {
                break;
            }
        }
        (0.5 * (lo + hi)).copysign(b_t)
    }

    /// Yield stress τ_y in Pa at flux density `b_t` in T (uses |B|; tabulated, see the type's
    /// documentation). Non-decreasing in |B|.
    ///
    /// # Example
    ///
    /// ```
    /// let f = mr_damper::FluidCurve::mrf_132dg();
    /// assert_eq!(f.yield_stress_pa(0.0), 0.0);
    /// assert_eq!(f.yield_stress_pa(-0.3), f.yield_stress_pa(0.3));
    /// ```
    #[inline]
    pub fn yield_stress_pa(&self, b_t: f64) -> f64 {
        let u = b_t.abs() * self.inv_b_step;
        if u.is_nan() {
            return f64::NAN;
        }
        if u >= TABLE_INTERVALS as f64 {
            return self.tau_table_pa[TABLE_INTERVALS];
        }
        let k = u as usize; // 0 ≤ u < TABLE_INTERVALS
        let t = u - k as f64;
        let a = self.tau_table_pa[k];
        let b = self.tau_table_pa[k + 1];
        a + t * (b - a)
    }

    /// The largest yield stress in Pa the curve reaches (at the end of its table).
    ///
    /// # Example
    ///
    /// ```
    /// let f = mr_damper::FluidCurve::mrf_132dg();
    /// assert!(f.max_yield_stress_pa() > 47e3 && f.max_yield_stress_pa() < 48e3);
    /// ```
    pub fn max_yield_stress_pa(&self) -> f64 {
        self.tau_table_pa[TABLE_INTERVALS]
    }

    /// The smallest |B| in T whose tabulated yield stress equals `tau_pa` (exact inverse of
    /// [`FluidCurve::yield_stress_pa`]); `tau_pa` is clamped to `[0, max_yield_stress_pa]`.
    ///
    /// # Example
    ///
    /// ```
    /// let f = mr_damper::FluidCurve::mrf_132dg();
    /// let b = f.flux_density_for_yield_stress(20e3);
    /// assert!((f.yield_stress_pa(b) - 20e3).abs() < 1e-6);
    /// ```
    pub fn flux_density_for_yield_stress(&self, tau_pa: f64) -> f64 {
        let tau = if tau_pa.is_nan() {
            0.0
        } else {
            tau_pa.max(0.0).min(self.max_yield_stress_pa())
        };
        // first index with table value ≥ tau
        let j = self.tau_table_pa.partition_point(|&t| t < tau);
        if j == 0 {
            return 0.0;
        }
        let (a, b) = (self.tau_table_pa[j - 1], self.tau_table_pa[j]);
        let t = if b > a { (tau - a) / (b - a) } else { 0.0 };
        ((j - 1) as f64 + t) * self.b_step_t
    }
}
