//! The bidirectional fail-safe permanent-magnet MR damper (`docs/design.md` §10.7).

use crate::error::{DamperError, finite, non_negative, positive};
use crate::fluid::FluidCurve;
use crate::{DamperModel, DamperState};

/// How the yield part of the force follows the stroke velocity.
///
/// # Example
///
/// ```
/// use mr_damper::Hysteresis;
/// let h = Hysteresis::Dahl { pre_yield_stroke_m: 1e-3 };
/// assert_ne!(h, Hysteresis::None);
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Hysteresis {
    /// Memoryless: yield part = F_y·s(v) with the smooth sign s(v) = v/√(v² + v_s²),
    /// v_s = [`BidirectionalPmParams::smoothing_velocity_mps`].
    None,
    /// Dahl pre-yield hysteresis: yield part = F_y·z with ż = (v − |v|·z)/x_h, where x_h is
    /// the pre-yield stroke in m (the stroke over which the yield force builds up after a
    /// reversal, 1 − e⁻¹ of it within x_h). z stays in [−1, 1]; the model is passive
    /// (the Dahl element dissipates energy on every closed cycle).
    Dahl {
        /// Pre-yield stroke x_h in m (> 0).
        pre_yield_stroke_m: f64,
    },
}

/// Parameters of [`BidirectionalPmDamper`].
///
/// Model (`docs/design.md` §10.7, with a smooth sign):
///
/// - gap field B(i) = B_s·tanh((B_pm + k_i·i)/B_s) T (signed; magnet and coil in series,
///   saturating at B_s);
/// - yield stress τ_y(|B|) from the fluid curve ([`FluidCurve`]);
/// - yield force F_y(i) = K_y·τ_y(|B(i)|), with K_y = c·A_p·L_a/h the yield area in m²
///   (parallel-plate flow mode, `docs/design.md` §10.2: flow coefficient c ≈ 2–3, piston area
///   A_p, active pole length L_a, gap h);
/// - force F = −(c_visc·v + F_y(i)·s(v)) N (sign convention of the crate: positive when
///   extending, so a passive damper gives F·v ≤ 0), with s(v) the smooth sign or the Dahl
///   variable ([`Hysteresis`]).
///
/// The cancelling current is i_c = −B_pm/k_i (B = 0 there, so only the viscous part is
/// left); zero current leaves the permanent magnet's fail-safe field B_s·tanh(B_pm/B_s).
///
/// # Example
///
/// ```
/// use mr_damper::BidirectionalPmDamper;
///
/// let p = mr_damper::presets::hmmwv_bidirectional_params();
/// assert_eq!(p.magnet_field_t, 0.30);
/// assert!(BidirectionalPmDamper::new(p).is_ok());
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct BidirectionalPmParams {
    /// Field-off viscous coefficient c_visc in N·s/m (≥ 0).
    pub viscous_coefficient_nspm: f64,
    /// Yield area K_y = c·A_p·L_a/h in m²: yield force per unit yield stress (≥ 0).
    pub yield_area_m2: f64,
    /// Permanent-magnet gap field B_pm in T before saturation (finite).
    pub magnet_field_t: f64,
    /// Coil gain k_i in T/A before saturation (> 0).
    pub coil_gain_tpa: f64,
    /// Saturation flux density B_s in T (> 0).
    pub saturation_field_t: f64,
    /// Lowest admissible current i_min in A.
    pub current_min_a: f64,
    /// Highest admissible current i_max in A (> i_min).
    pub current_max_a: f64,
    /// Velocity scale v_s in m/s of the smooth sign s(v) = v/√(v² + v_s²) (> 0). Below
    /// |v| ≈ v_s the yield part fades linearly to zero (a pre-yield viscous slope
    /// F_y/v_s); at |v| = 10·v_s it has reached 99.5 % of F_y.
    pub smoothing_velocity_mps: f64,
    /// Memoryless smooth sign or Dahl hysteresis.
    pub hysteresis: Hysteresis,
    /// The MR fluid.
    pub fluid: FluidCurve,
}

/// The internal state of [`BidirectionalPmDamper`]: the Dahl hysteresis variable z ∈ [−1, 1]
/// (dimensionless; constant 0 and unused with [`Hysteresis::None`]).
///
/// # Example
///
/// ```
/// use mr_damper::{DamperState, PmState};
/// let s = PmState { z: 0.5 }.add_scaled(&PmState { z: 1.0 }, 0.25);
/// assert_eq!(s.z, 0.75);
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct PmState {
    /// Dahl variable z (dimensionless).
    pub z: f64,
}

impl DamperState for PmState {
    #[inline]
    fn add_scaled(&self, derivative: &Self, h: f64) -> Self {
        Self {
            z: self.z + h * derivative.z,
        }
    }
}

/// The bidirectional fail-safe permanent-magnet MR damper: magnets and coils alternate in
/// the inner cylinder, so zero current leaves a fail-safe field, positive current
/// strengthens it and negative current cancels it (`docs/design.md` §10.7).
/// The model is described at [`BidirectionalPmParams`].
///
/// # Example
///
/// ```
/// use mr_damper::{presets, DamperModel};
///
/// let d = presets::hmmwv_bidirectional();
/// let s = d.initial_state();
/// let v = 0.5;
/// let f_cancel = d.force(&s, 0.0, v, d.cancelling_current_a());
/// let f_zero = d.force(&s, 0.0, v, 0.0);
/// let f_max = d.force(&s, 0.0, v, 1.5);
/// assert!(f_max < f_zero && f_zero < f_cancel && f_cancel < 0.0);
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct BidirectionalPmDamper {
    p: BidirectionalPmParams,
    /// 1 / (step of |a| in the yield-force table), a = B_pm + k_i·i in T.
    inv_a_step: f64,
    /// Step of |a| in T.
    a_step: f64,
    /// F_y at |a| = k·a_step, k = 0 … YIELD_TABLE_INTERVALS.
    fy_table: Vec<f64>,
}

/// Intervals of the yield-force table over |a| ∈ [0, a_max].
const YIELD_TABLE_INTERVALS: usize = 1024;

impl BidirectionalPmDamper {
    /// Validates the parameters and builds the model.
    ///
    /// # Example
    ///
    /// ```
    /// use mr_damper::{BidirectionalPmDamper, DamperError};
    /// let mut p = mr_damper::presets::hmmwv_bidirectional_params();
    /// p.current_max_a = -2.0; // below i_min
    /// assert!(matches!(BidirectionalPmDamper::new(p), Err(DamperError::InvalidParameter { .. })));
    /// ```
    pub fn new(p: BidirectionalPmParams) -> Result<Self, DamperError> {
        non_negative("viscous_coefficient_nspm", p.viscous_coefficient_nspm)?;
        non_negative("yield_area_m2", p.yield_area_m2)?;
        finite("magnet_field_t", p.magnet_field_t)?;
        positive("coil_gain_tpa", p.coil_gain_tpa)?;
        positive("saturation_field_t", p.saturation_field_t)?;
        finite("current_min_a", p.current_min_a)?;
        finite("current_max_a", p.current_max_a)?;
        if p.current_max_a <= p.current_min_a {
            return Err(DamperError::InvalidParameter {
                name: "current_max_a",
                value: p.current_max_a,
                reason: "must be > current_min_a",
            });
        }
        positive("smoothing_velocity_mps", p.smoothing_velocity_mps)?;
        if let Hysteresis::Dahl { pre_yield_stroke_m } = p.hysteresis {
            positive("pre_yield_stroke_m", pre_yield_stroke_m)?;
        }
        let a_max = (p.magnet_field_t + p.coil_gain_tpa * p.current_min_a)
            .abs()
            .max((p.magnet_field_t + p.coil_gain_tpa * p.current_max_a).abs());
        if !a_max.is_finite() {
            return Err(DamperError::InvalidParameter {
                name: "coil_gain_tpa",
                value: p.coil_gain_tpa,
                reason: "B_pm + k_i·i must stay finite over the current range",
            });
        }
        let a_step = if a_max > 0.0 {
            a_max / YIELD_TABLE_INTERVALS as f64
        } else {
            1.0
        };
        let mut d = Self {
            p,
            inv_a_step: 1.0 / a_step,
            a_step,
            fy_table: Vec::new(),
        };
        d.fy_table = (0..=YIELD_TABLE_INTERVALS)
            .map(|k| d.yield_force_direct_n(k as f64 * a_step))
            .collect();
        Ok(d)
    }

    /// F_y = K_y·τ_y(|B_s·tanh(a/B_s)|) in N, evaluated directly, a in T.
    fn yield_force_direct_n(&self, a_t: f64) -> f64 {
        let bs = self.p.saturation_field_t;
        self.yield_force_at_field_n(bs * crate::tanh(a_t / bs))
    }

    /// Yield force in N as a function of the unsaturated field a = B_pm + k_i·i in T:
    /// interpolated linearly in a table of 1025 points over the current range (so one force
    /// evaluation needs no transcendental function), evaluated directly outside it.
    #[inline]
    pub(crate) fn yield_force_at_unsaturated_field_n(&self, a_t: f64) -> f64 {
        let u = a_t.abs() * self.inv_a_step;
        if u < YIELD_TABLE_INTERVALS as f64 {
            let k = u as usize;
            let t = u - k as f64;
            let (lo, hi) = (self.fy_table[k], self.fy_table[k + 1]);
            lo + t * (hi - lo)
        } else {
            self.yield_force_direct_n(a_t.abs())
        }
    }

    /// The smallest |a| in T (a = B_pm + k_i·i) whose tabulated yield force is
    /// `yield_force_n`, clamped to the table (exact inverse of the interpolation).
    pub(crate) fn unsaturated_field_for_yield_force_t(&self, yield_force_n: f64) -> f64 {
        let last = self.fy_table[YIELD_TABLE_INTERVALS];
        let fy = yield_force_n.max(0.0).min(last);
        let j = self.fy_table.partition_point(|&f| f < fy);
        if j == 0 {
            return 0.0;
        }
        let (a, b) = (self.fy_table[j - 1], self.fy_table[j]);
        let t = if b > a { (fy - a) / (b - a) } else { 0.0 };
        ((j - 1) as f64 + t) * self.a_step
    }

    /// The parameters.
    ///
    /// # Example
    ///
    /// ```
    /// let d = mr_damper::presets::hmmwv_bidirectional();
    /// assert_eq!(d.params().coil_gain_tpa, 0.30);
    /// ```
    pub fn params(&self) -> &BidirectionalPmParams {
        &self.p
    }

    /// The same damper with another hysteresis option (validated).
    ///
    /// # Example
    ///
    /// ```
    /// use mr_damper::{presets, Hysteresis};
    /// let d = presets::hmmwv_bidirectional()
    ///     .with_hysteresis(Hysteresis::Dahl { pre_yield_stroke_m: 1e-3 })
    ///     .unwrap();
    /// assert!(matches!(d.params().hysteresis, Hysteresis::Dahl { .. }));
    /// ```
    pub fn with_hysteresis(&self, hysteresis: Hysteresis) -> Result<Self, DamperError> {
        let mut p = self.p.clone();
        p.hysteresis = hysteresis;
        Self::new(p)
    }

    /// Signed gap flux density B(i) = B_s·tanh((B_pm + k_i·i)/B_s) in T at coil current
    /// `current_a` in A.
    ///
    /// # Example
    ///
    /// ```
    /// let d = mr_damper::presets::hmmwv_bidirectional();
    /// assert!((d.gap_field_t(0.0) - 0.8 * (0.375_f64).tanh()).abs() < 1e-15);
    /// assert_eq!(d.gap_field_t(d.cancelling_current_a()), 0.0);
    /// ```
    #[inline]
    pub fn gap_field_t(&self, current_a: f64) -> f64 {
        let bs = self.p.saturation_field_t;
        bs * crate::tanh((self.p.magnet_field_t + self.p.coil_gain_tpa * current_a) / bs)
    }

    /// The cancelling current i_c = −B_pm/k_i in A, at which the gap field is zero.
    ///
    /// # Example
    ///
    /// ```
    /// assert_eq!(mr_damper::presets::hmmwv_bidirectional().cancelling_current_a(), -1.0);
    /// ```
    pub fn cancelling_current_a(&self) -> f64 {
        -self.p.magnet_field_t / self.p.coil_gain_tpa
    }

    /// Yield force F_y = K_y·τ_y(|B|) in N at gap flux density `b_t` in T (non-decreasing in |B|).
    ///
    /// # Example
    ///
    /// ```
    /// let d = mr_damper::presets::hmmwv_bidirectional();
    /// assert!(d.yield_force_at_field_n(0.5) > d.yield_force_at_field_n(-0.3));
    /// ```
    #[inline]
    pub fn yield_force_at_field_n(&self, b_t: f64) -> f64 {
        self.p.yield_area_m2 * self.p.fluid.yield_stress_pa(b_t)
    }

    /// Yield force F_y(i) = K_y·τ_y(|B(i)|) in N at coil current `current_a` in A
    /// (tabulated over the current range, see [`BidirectionalPmDamper::yield_force_at_field_n`]
    /// for the direct form; the two agree to ≈ 1e-5 relative).
    ///
    /// # Example
    ///
    /// ```
    /// let d = mr_damper::presets::hmmwv_bidirectional();
    /// assert_eq!(d.yield_force_n(d.cancelling_current_a()), 0.0);
    /// ```
    #[inline]
    pub fn yield_force_n(&self, current_a: f64) -> f64 {
        self.yield_force_at_unsaturated_field_n(
            self.p.magnet_field_t + self.p.coil_gain_tpa * current_a,
        )
    }

    /// The field-off viscous part −c_visc·v in N at stroke velocity `v` in m/s.
    ///
    /// # Example
    ///
    /// ```
    /// let d = mr_damper::presets::hmmwv_bidirectional();
    /// assert_eq!(d.viscous_force_n(0.5), -0.5 * d.params().viscous_coefficient_nspm);
    /// ```
    #[inline]
    pub fn viscous_force_n(&self, stroke_velocity_mps: f64) -> f64 {
        -self.p.viscous_coefficient_nspm * stroke_velocity_mps
    }

    /// The multiplier of the yield force at this state and velocity: the smooth sign
    /// s(v) = v/√(v² + v_s²) without hysteresis, the Dahl variable z with it.
    ///
    /// # Example
    ///
    /// ```
    /// use mr_damper::{presets, PmState};
    /// let d = presets::hmmwv_bidirectional();
    /// let vs = d.params().smoothing_velocity_mps;
    /// assert!((d.yield_direction(&PmState::default(), vs) - 0.5_f64.sqrt()).abs() < 1e-15);
    /// ```
    #[inline]
    pub fn yield_direction(&self, state: &PmState, stroke_velocity_mps: f64) -> f64 {
        match self.p.hysteresis {
            Hysteresis::None => {
                let v = stroke_velocity_mps;
                let vs = self.p.smoothing_velocity_mps;
                v / (v * v + vs * vs).sqrt()
            }
            Hysteresis::Dahl { .. } => state.z,
        }
    }

    /// The steepest slope |dF/dv| in N·s/m over the current range: c_visc + F_y,max/v_s
    /// without hysteresis (reached at v = 0); c_visc with Dahl hysteresis, whose yield part
    /// acts instead as a pre-yield stiffness F_y,max/x_h in N/m. It bounds the stiffness the
    /// damper adds to a plant: an explicit RK4 substep must stay below ≈ 2.8·m/slope for a
    /// mass m on it.
    ///
    /// # Example
    ///
    /// ```
    /// let d = mr_damper::presets::hmmwv_bidirectional();
    /// let s = d.max_damping_slope_nspm();
    /// assert!(s > 7e5 && s < 9e5);
    /// ```
    pub fn max_damping_slope_nspm(&self) -> f64 {
        let (_, fy_max) = self.yield_force_range_n();
        match self.p.hysteresis {
            Hysteresis::None => {
                self.p.viscous_coefficient_nspm + fy_max / self.p.smoothing_velocity_mps
            }
            Hysteresis::Dahl { .. } => self.p.viscous_coefficient_nspm,
        }
    }

    /// The state reached after sliding steadily at velocity `v` (z = sgn v with Dahl
    /// hysteresis, 0 otherwise); use it for steady force-velocity evaluations.
    ///
    /// # Example
    ///
    /// ```
    /// let d = mr_damper::presets::hmmwv_bidirectional();
    /// assert_eq!(d.sliding_state(-0.2).z, 0.0); // no hysteresis in the preset
    /// ```
    pub fn sliding_state(&self, stroke_velocity_mps: f64) -> PmState {
        match self.p.hysteresis {
            Hysteresis::None => PmState::default(),
            Hysteresis::Dahl { .. } => PmState {
                z: if stroke_velocity_mps > 0.0 {
                    1.0
                } else if stroke_velocity_mps < 0.0 {
                    -1.0
                } else {
                    0.0
                },
            },
        }
    }
}

impl DamperModel for BidirectionalPmDamper {
    type State = PmState;

    fn initial_state(&self) -> PmState {
        PmState::default()
    }

    #[inline]
    fn force(
        &self,
        state: &PmState,
        _stroke_m: f64,
        stroke_velocity_mps: f64,
        current_a: f64,
    ) -> f64 {
        self.viscous_force_n(stroke_velocity_mps)
            - self.yield_force_n(current_a) * self.yield_direction(state, stroke_velocity_mps)
    }

    #[inline]
    fn state_derivative(
        &self,
        state: &PmState,
        _stroke_m: f64,
        stroke_velocity_mps: f64,
        _current_a: f64,
    ) -> PmState {
        match self.p.hysteresis {
            Hysteresis::None => PmState { z: 0.0 },
            Hysteresis::Dahl { pre_yield_stroke_m } => {
                let v = stroke_velocity_mps;
                PmState {
                    z: (v - v.abs() * state.z) / pre_yield_stroke_m,
                }
            }
        }
    }

    fn current_limits(&self) -> (f64, f64) {
        (self.p.current_min_a, self.p.current_max_a)
    }
}
