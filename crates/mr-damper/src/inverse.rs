//! Inverse models: the current for a wanted force, and the achievable force interval.

use crate::DamperModel;
use crate::bidirectional_pm::{BidirectionalPmDamper, PmState};
use crate::error::{DamperError, finite_input};
use crate::tanh::TanhDamper;

/// A closed force interval [min, max] in N (signed, the crate's convention).
///
/// # Example
///
/// ```
/// use mr_damper::ForceInterval;
/// let r = ForceInterval { min_n: -900.0, max_n: -100.0 };
/// assert_eq!(r.clip(0.0), -100.0);
/// assert!(r.contains(-500.0));
/// ```
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct ForceInterval {
    /// Lower end in N.
    pub min_n: f64,
    /// Upper end in N.
    pub max_n: f64,
}

impl ForceInterval {
    /// The interval spanned by two forces, in either order.
    ///
    /// # Example
    ///
    /// ```
    /// let r = mr_damper::ForceInterval::spanning(3.0, -1.0);
    /// assert_eq!((r.min_n, r.max_n), (-1.0, 3.0));
    /// ```
    pub fn spanning(a_n: f64, b_n: f64) -> Self {
        if a_n <= b_n {
            Self {
                min_n: a_n,
                max_n: b_n,
            }
        } else {
            Self {
                min_n: b_n,
                max_n: a_n,
            }
        }
    }

    /// The force in the interval closest to `force_n` (NaN stays NaN).
    ///
    /// # Example
    ///
    /// ```
    /// let r = mr_damper::ForceInterval { min_n: -2.0, max_n: -1.0 };
    /// assert_eq!(r.clip(-5.0), -2.0);
    /// ```
    pub fn clip(&self, force_n: f64) -> f64 {
        force_n.max(self.min_n).min(self.max_n)
    }

    /// Whether `force_n` lies in the interval.
    ///
    /// # Example
    ///
    /// ```
    /// assert!(!mr_damper::ForceInterval { min_n: -2.0, max_n: -1.0 }.contains(0.0));
    /// ```
    pub fn contains(&self, force_n: f64) -> bool {
        self.min_n <= force_n && force_n <= self.max_n
    }
}

/// A damper model that can be inverted: for the present state, stroke and stroke velocity,
/// the force interval reachable with currents in [`DamperModel::current_limits`], and the
/// current whose force is closest to a wanted force.
///
/// # Example
///
/// Implemented by [`crate::BidirectionalPmDamper`] (exact table inverse),
/// [`crate::TanhDamper`] (closed form, affine in current) and [`crate::SpencerBoucWen`]
/// (quadratic in the command).
///
/// ```
/// use mr_damper::{presets, DamperModel, InverseModel};
///
/// let d = presets::hmmwv_bidirectional();
/// let s = d.initial_state();
/// let v = 0.3;
/// let bounds = d.force_bounds(&s, 0.0, v);
/// let wanted = 0.5 * (bounds.min_n + bounds.max_n);
/// let i = d.current_for_force(&s, 0.0, v, wanted).unwrap();
/// assert!((d.force(&s, 0.0, v, i) - wanted).abs() < 1e-6 * wanted.abs());
/// ```
pub trait InverseModel: DamperModel {
    /// The achievable force interval [F_min(v), F_max(v)] in N.
    ///
    /// # Example
    ///
    /// ```
    /// use mr_damper::{presets, InverseModel};
    /// let r = presets::rd_8040_1_tanh().force_bounds(&(), 0.0, 0.2);
    /// assert!(r.max_n < 0.0); // passive: only forces opposing the extension
    /// ```
    fn force_bounds(
        &self,
        state: &Self::State,
        stroke_m: f64,
        stroke_velocity_mps: f64,
    ) -> ForceInterval;

    /// The current in A, within the current limits, whose force comes closest to
    /// `wanted_force_n`. Where every current gives the same force (e.g. at zero velocity),
    /// the current of lowest field is returned. Non-finite inputs are an error.
    ///
    /// # Example
    ///
    /// ```
    /// use mr_damper::{presets, InverseModel};
    /// let d = presets::rd_8040_1_tanh();
    /// // an active force (same sign as v) is out of reach: the softest current is closest
    /// assert_eq!(d.current_for_force(&(), 0.0, 0.2, 500.0).unwrap(), 0.0);
    /// ```
    fn current_for_force(
        &self,
        state: &Self::State,
        stroke_m: f64,
        stroke_velocity_mps: f64,
        wanted_force_n: f64,
    ) -> Result<f64, DamperError>;
}

impl BidirectionalPmDamper {
    /// The range [F_y,min, F_y,max] of the yield force in N over the current limits.
    ///
    /// # Example
    ///
    /// ```
    /// let d = mr_damper::presets::hmmwv_bidirectional();
    /// let (lo, hi) = d.yield_force_range_n();
    /// assert_eq!(lo, 0.0); // the cancelling current is in range
    /// assert_eq!(hi, d.yield_force_n(1.5));
    /// ```
    pub fn yield_force_range_n(&self) -> (f64, f64) {
        let p = self.params();
        let a_lo = p.magnet_field_t + p.coil_gain_tpa * p.current_min_a;
        let a_hi = p.magnet_field_t + p.coil_gain_tpa * p.current_max_a;
        let min_abs = if a_lo <= 0.0 && a_hi >= 0.0 {
            0.0
        } else {
            a_lo.abs().min(a_hi.abs())
        };
        let max_abs = a_lo.abs().max(a_hi.abs());
        (
            self.yield_force_at_unsaturated_field_n(min_abs),
            self.yield_force_at_unsaturated_field_n(max_abs),
        )
    }

    /// The current in A (within limits) whose yield force is closest to `yield_force_n`,
    /// preferring the branch at or above the cancelling current.
    ///
    /// # Example
    ///
    /// ```
    /// let d = mr_damper::presets::hmmwv_bidirectional();
    /// let i = d.current_for_yield_force(d.yield_force_n(0.7));
    /// assert!((i - 0.7).abs() < 1e-6);
    /// ```
    pub fn current_for_yield_force(&self, yield_force_n: f64) -> f64 {
        let p = self.params();
        let (i_min, i_max) = (p.current_min_a, p.current_max_a);
        let i_c = self.cancelling_current_a().max(i_min).min(i_max);
        if p.yield_area_m2 <= 0.0 || yield_force_n.is_nan() {
            return i_c;
        }
        let (lo, hi) = self.yield_force_range_n();
        let fy = yield_force_n.max(lo).min(hi);
        let a = self.unsaturated_field_for_yield_force_t(fy);
        let span = 1e-9 * (i_max - i_min);
        let i_plus = (a - p.magnet_field_t) / p.coil_gain_tpa;
        if i_plus >= i_min - span && i_plus <= i_max + span {
            return i_plus.max(i_min).min(i_max);
        }
        let i_minus = (-a - p.magnet_field_t) / p.coil_gain_tpa;
        i_minus.max(i_min).min(i_max)
    }
}

impl InverseModel for BidirectionalPmDamper {
    fn force_bounds(&self, state: &PmState, _stroke_m: f64, v: f64) -> ForceInterval {
        let (lo, hi) = self.yield_force_range_n();
        let d = self.yield_direction(state, v);
        let fv = self.viscous_force_n(v);
        ForceInterval::spanning(fv - lo * d, fv - hi * d)
    }

    fn current_for_force(
        &self,
        state: &PmState,
        stroke_m: f64,
        v: f64,
        wanted: f64,
    ) -> Result<f64, DamperError> {
        finite_input("stroke_m", stroke_m)?;
        finite_input("stroke_velocity_mps", v)?;
        finite_input("wanted_force_n", wanted)?;
        let d = self.yield_direction(state, v);
        if d == 0.0 {
            let (i_min, i_max) = self.current_limits();
            return Ok(self.cancelling_current_a().max(i_min).min(i_max));
        }
        // F = F_visc − F_y·d  ⇒  F_y = (F_visc − F)/d
        Ok(self.current_for_yield_force((self.viscous_force_n(v) - wanted) / d))
    }
}

impl InverseModel for TanhDamper {
    fn force_bounds(&self, _state: &(), stroke_m: f64, v: f64) -> ForceInterval {
        let (i_min, i_max) = self.current_limits();
        let (a, b) = self.affine_in_current(stroke_m, v);
        ForceInterval::spanning(a + b * i_min, a + b * i_max)
    }

    fn current_for_force(
        &self,
        _state: &(),
        stroke_m: f64,
        v: f64,
        wanted: f64,
    ) -> Result<f64, DamperError> {
        finite_input("stroke_m", stroke_m)?;
        finite_input("stroke_velocity_mps", v)?;
        finite_input("wanted_force_n", wanted)?;
        let (i_min, i_max) = self.current_limits();
        let (a, b) = self.affine_in_current(stroke_m, v);
        if b == 0.0 {
            return Ok(i_min);
        }
        Ok(((wanted - a) / b).max(i_min).min(i_max))
    }
}

/// Real roots of c2·u² + c1·u + c0 = 0 (linear when c2 is negligible), numerically stable.
fn quadratic_roots(c2: f64, c1: f64, c0: f64) -> [Option<f64>; 2] {
    let scale = c2.abs().max(c1.abs()).max(c0.abs());
    if scale == 0.0 || !scale.is_finite() {
        return [None, None];
    }
    if c2.abs() <= 1e-14 * scale {
        return if c1 != 0.0 {
            [Some(-c0 / c1), None]
        } else {
            [None, None]
        };
    }
    let disc = c1 * c1 - 4.0 * c2 * c0;
    if disc < 0.0 {
        return [None, None];
    }
    let q = -0.5 * (c1 + disc.sqrt().copysign(c1));
    let r1 = q / c2;
    let r2 = if q != 0.0 { c0 / q } else { r1 };
    [Some(r1), Some(r2)]
}

impl crate::bouc_wen::SpencerBoucWen {
    /// The resisting force F_lit(u) = P(u)/D(u) + K split into its polynomial pieces for the
    /// present state: returns ([p0, p1], [q0, q1], [d0, d1], K) with P = (p0 + p1 u)(q0 + q1 u)
    /// and D = d0 + d1 u.
    fn force_pieces(
        &self,
        s: &crate::BoucWenState,
        x: f64,
        v: f64,
    ) -> ([f64; 2], [f64; 2], [f64; 2], f64) {
        let p = self.params();
        let d = x - s.y_m;
        (
            [p.c1a_nspm, p.c1b_nspmpv],
            [
                p.alpha_a_npm * s.z_m + p.c0a_nspm * v + p.k0_npm * d,
                p.alpha_b_npmpv * s.z_m + p.c0b_nspmpv * v,
            ],
            [p.c0a_nspm + p.c1a_nspm, p.c0b_nspmpv + p.c1b_nspmpv],
            p.k1_npm * (x - p.x0_m),
        )
    }

    /// Commands in [u_min, u_max] where the force can be extreme: the ends and the stationary
    /// points of P/D.
    fn extreme_candidates(&self, s: &crate::BoucWenState, x: f64, v: f64) -> [Option<f64>; 4] {
        let (lo, hi) = self.current_limits();
        let ([p0, p1], [q0, q1], [d0, d1], _) = self.force_pieces(s, x, v);
        let r = quadratic_roots(
            p1 * q1 * d1,
            2.0 * p1 * q1 * d0,
            (p1 * q0 + p0 * q1) * d0 - p0 * q0 * d1,
        );
        let inside = |u: Option<f64>| u.filter(|u| *u > lo && *u < hi);
        [Some(lo), Some(hi), inside(r[0]), inside(r[1])]
    }
}

/// The Spencer model's force is rational in the command u (through ẏ): F_lit(u) =
/// c1(u)·[α(u) z + c0(u) ẋ + k0 (x − y)]/(c0(u) + c1(u)) + k1 (x − x0). Bounds come from the
/// ends and the stationary points; the inverse solves the quadratic P(u) − (F_lit − K)·D(u) = 0
/// and takes the lowest root in range (one Newton polish), or the candidate nearest in force.
///
/// # Example
///
/// ```
/// use mr_damper::{presets, BoucWenState, DamperModel, InverseModel};
/// let d = presets::spencer_1997();
/// let s = BoucWenState { z_m: 5e-3, y_m: 0.0 };
/// let f = d.force(&s, 0.01, 0.2, 1.2);
/// let u = d.current_for_force(&s, 0.01, 0.2, f).unwrap();
/// assert!((d.force(&s, 0.01, 0.2, u) - f).abs() < 1e-6 * f.abs());
/// ```
impl InverseModel for crate::bouc_wen::SpencerBoucWen {
    fn force_bounds(&self, state: &crate::BoucWenState, stroke_m: f64, v: f64) -> ForceInterval {
        let mut r = ForceInterval {
            min_n: f64::INFINITY,
            max_n: f64::NEG_INFINITY,
        };
        for u in self
            .extreme_candidates(state, stroke_m, v)
            .into_iter()
            .flatten()
        {
            let f = self.force(state, stroke_m, v, u);
            r.min_n = r.min_n.min(f);
            r.max_n = r.max_n.max(f);
        }
        r
    }

    fn current_for_force(
        &self,
        state: &crate::BoucWenState,
        stroke_m: f64,
        v: f64,
        wanted: f64,
    ) -> Result<f64, DamperError> {
        finite_input("stroke_m", stroke_m)?;
        finite_input("stroke_velocity_mps", v)?;
        finite_input("wanted_force_n", wanted)?;
        finite_input("state.z_m", state.z_m)?;
        finite_input("state.y_m", state.y_m)?;
        let (lo, hi) = self.current_limits();
        let ([p0, p1], [q0, q1], [d0, d1], k) = self.force_pieces(state, stroke_m, v);
        let g = -wanted - k; // wanted P/D
        let roots = quadratic_roots(p1 * q1, p0 * q1 + p1 * q0 - g * d1, p0 * q0 - g * d0);
        let span = 1e-9 * (hi - lo);
        let mut best: Option<f64> = None;
        for u in roots.into_iter().flatten() {
            if u >= lo - span && u <= hi + span {
                let u = u.max(lo).min(hi);
                best = Some(best.map_or(u, |b: f64| b.min(u)));
            }
        }
        if let Some(mut u) = best {
            // one Newton step on h(u) = P(u) − g·D(u)
            let h = (p0 + p1 * u) * (q0 + q1 * u) - g * (d0 + d1 * u);
            let dh = p1 * (q0 + q1 * u) + q1 * (p0 + p1 * u) - g * d1;
            if dh != 0.0 && dh.is_finite() {
                let un = u - h / dh;
                if un.is_finite() && (un - u).abs() <= 1e-6 * (hi - lo) {
                    u = un.max(lo).min(hi);
                }
            }
            return Ok(u);
        }
        // out of reach: the candidate whose force is nearest
        let mut out = lo;
        let mut err = f64::INFINITY;
        for u in self
            .extreme_candidates(state, stroke_m, v)
            .into_iter()
            .flatten()
        {
            let e = (self.force(state, stroke_m, v, u) - wanted).abs();
            if e < err {
                err = e;
                out = u;
            }
        }
        Ok(out)
    }
}
