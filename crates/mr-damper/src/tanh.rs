//! The hyperbolic-tangent MR damper model (`docs/design.md` §10.4).

use crate::DamperModel;
use crate::error::{DamperError, finite, non_negative, positive};

/// Parameters of [`TanhDamper`] (coefficients linear in current).
///
/// Model (Kwok, Ha, Nguyen, Li & Samali, *Sensors & Actuators A* 132:441–451, 2006 \[M\]),
/// resisting force F_lit = c(i)·v + k·x + α(i)·tanh(β·v + δ·sgn x) + f_0 with
/// c(i) = c_0 + c_1·i and α(i) = α_0 + α_1·i; the crate's force is F = −F_lit.
///
/// # Example
///
/// ```
/// let p = mr_damper::TanhParams::rd_8040_1();
/// assert_eq!(p.beta_spm, 60.0);
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TanhParams {
    /// Viscous coefficient at zero current c_0 in N·s/m.
    pub c0_nspm: f64,
    /// Viscous coefficient slope c_1 in N·s/(m·A).
    pub c1_nspmpa: f64,
    /// Hysteretic force at zero current α_0 in N.
    pub alpha0_n: f64,
    /// Hysteretic force slope α_1 in N/A.
    pub alpha1_npa: f64,
    /// Velocity gain β in s/m (> 0).
    pub beta_spm: f64,
    /// Displacement-sign shift δ (dimensionless; 0 gives a memoryless, passive model).
    pub delta: f64,
    /// Stiffness k in N/m.
    pub k_npm: f64,
    /// Offset force f_0 in N.
    pub f0_n: f64,
    /// Lowest current in A.
    pub current_min_a: f64,
    /// Highest current in A (> lowest).
    pub current_max_a: f64,
}

impl TanhParams {
    /// The assumed set of `docs/design.md` §10.4 sized to LORD RD-8040-1 datasheet figures \[M\]
    /// (>2447 N peak-to-peak at 5 cm/s and 1 A; <667 N at 20 cm/s and 0 A): c(i) = 800 +
    /// 1500·i N·s/m \[A\], α(i) = 150 + 1050·i N \[A\], β = 60 s/m \[A\], δ = k = f_0 = 0 \[A\],
    /// current 0 … 1 A (RD-8040-1 continuous rating \[M\]).
    ///
    /// # Example
    ///
    /// ```
    /// let p = mr_damper::TanhParams::rd_8040_1();
    /// assert_eq!((p.current_min_a, p.current_max_a), (0.0, 1.0));
    /// ```
    pub fn rd_8040_1() -> Self {
        Self {
            c0_nspm: 800.0,
            c1_nspmpa: 1500.0,
            alpha0_n: 150.0,
            alpha1_npa: 1050.0,
            beta_spm: 60.0,
            delta: 0.0,
            k_npm: 0.0,
            f0_n: 0.0,
            current_min_a: 0.0,
            current_max_a: 1.0,
        }
    }
}

/// The hyperbolic-tangent MR damper (memoryless: `State = ()`). See [`TanhParams`].
///
/// # Example
///
/// ```
/// use mr_damper::{DamperModel, TanhDamper, TanhParams};
///
/// let d = TanhDamper::new(TanhParams::rd_8040_1()).unwrap();
/// // 5 cm/s, 1 A: F_lit = 2300·0.05 + 1200·tanh(3) = 1309.07 N
/// assert!((d.force(&(), 0.0, 0.05, 1.0) + 1309.07).abs() < 0.01);
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TanhDamper {
    p: TanhParams,
}

impl TanhDamper {
    /// Validates the parameters and builds the model. The viscous coefficient and the
    /// hysteretic force must be ≥ 0 over the whole current range.
    ///
    /// # Example
    ///
    /// ```
    /// use mr_damper::{TanhDamper, TanhParams};
    /// let mut p = TanhParams::rd_8040_1();
    /// p.current_min_a = -1.0; // α(−1) = −900 N < 0
    /// assert!(TanhDamper::new(p).is_err());
    /// ```
    pub fn new(p: TanhParams) -> Result<Self, DamperError> {
        finite("c0_nspm", p.c0_nspm)?;
        finite("c1_nspmpa", p.c1_nspmpa)?;
        finite("alpha0_n", p.alpha0_n)?;
        finite("alpha1_npa", p.alpha1_npa)?;
        positive("beta_spm", p.beta_spm)?;
        finite("delta", p.delta)?;
        finite("k_npm", p.k_npm)?;
        finite("f0_n", p.f0_n)?;
        finite("current_min_a", p.current_min_a)?;
        finite("current_max_a", p.current_max_a)?;
        if p.current_max_a <= p.current_min_a {
            return Err(DamperError::InvalidParameter {
                name: "current_max_a",
                value: p.current_max_a,
                reason: "must be > current_min_a",
            });
        }
        for i in [p.current_min_a, p.current_max_a] {
            non_negative("c(i) = c0_nspm + c1_nspmpa·i", p.c0_nspm + p.c1_nspmpa * i)?;
            non_negative(
                "α(i) = alpha0_n + alpha1_npa·i",
                p.alpha0_n + p.alpha1_npa * i,
            )?;
        }
        Ok(Self { p })
    }

    /// The parameters.
    ///
    /// # Example
    ///
    /// ```
    /// assert_eq!(mr_damper::presets::rd_8040_1_tanh().params().alpha1_npa, 1050.0);
    /// ```
    pub fn params(&self) -> &TanhParams {
        &self.p
    }

    /// The force split as F = F_a + i·F_b (the model is affine in current): returns
    /// (F_a, F_b) in N and N/A.
    ///
    /// # Example
    ///
    /// ```
    /// use mr_damper::{presets, DamperModel};
    /// let d = presets::rd_8040_1_tanh();
    /// let (a, b) = d.affine_in_current(0.0, 0.1);
    /// assert!((a + 0.7 * b - d.force(&(), 0.0, 0.1, 0.7)).abs() < 1e-9);
    /// ```
    #[inline]
    pub fn affine_in_current(&self, stroke_m: f64, stroke_velocity_mps: f64) -> (f64, f64) {
        let p = &self.p;
        let sgn_x = if stroke_m > 0.0 {
            1.0
        } else if stroke_m < 0.0 {
            -1.0
        } else {
            0.0
        };
        let t = crate::tanh(p.beta_spm * stroke_velocity_mps + p.delta * sgn_x);
        let a = -(p.c0_nspm * stroke_velocity_mps + p.k_npm * stroke_m + p.alpha0_n * t + p.f0_n);
        let b = -(p.c1_nspmpa * stroke_velocity_mps + p.alpha1_npa * t);
        (a, b)
    }
}

impl DamperModel for TanhDamper {
    type State = ();

    fn initial_state(&self) {}

    #[inline]
    fn force(&self, _state: &(), stroke_m: f64, stroke_velocity_mps: f64, current_a: f64) -> f64 {
        let (a, b) = self.affine_in_current(stroke_m, stroke_velocity_mps);
        a + b * current_a
    }

    #[inline]
    fn state_derivative(&self, _state: &(), _x: f64, _v: f64, _i: f64) {}

    fn current_limits(&self) -> (f64, f64) {
        (self.p.current_min_a, self.p.current_max_a)
    }
}
