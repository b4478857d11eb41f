//! Spencer, Dyke, Sain & Carlson (1997) modified Bouc–Wen MR damper model (`docs/design.md` §10.3).

use crate::error::{DamperError, finite, non_negative, positive};
use crate::{DamperModel, DamperState};

/// Parameters of [`SpencerBoucWen`], in SI units. Coefficients that depend on the command
/// are affine in Spencer's filtered voltage u (V): α = α_a + α_b·u, c_0 = c_0a + c_0b·u,
/// c_1 = c_1a + c_1b·u.
///
/// # Example
///
/// ```
/// let p = mr_damper::SpencerParams::spencer_1997();
/// assert_eq!(p.c0a_nspm, 2100.0);
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SpencerParams {
    /// c_0a in N·s/m.
    pub c0a_nspm: f64,
    /// c_0b in N·s/(m·V).
    pub c0b_nspmpv: f64,
    /// Accumulator-side stiffness k_0 in N/m.
    pub k0_npm: f64,
    /// c_1a in N·s/m.
    pub c1a_nspm: f64,
    /// c_1b in N·s/(m·V).
    pub c1b_nspmpv: f64,
    /// Accumulator stiffness k_1 in N/m.
    pub k1_npm: f64,
    /// Initial displacement of the spring k_1, x_0 in m.
    pub x0_m: f64,
    /// α_a in N/m.
    pub alpha_a_npm: f64,
    /// α_b in N/(m·V).
    pub alpha_b_npmpv: f64,
    /// γ in m⁻² (for n = 2; in general m⁻ⁿ).
    pub gamma: f64,
    /// β in m⁻² (for n = 2; in general m⁻ⁿ).
    pub beta: f64,
    /// A (dimensionless).
    pub a: f64,
    /// Exponent n (≥ 1).
    pub n: f64,
    /// Input-filter rate η in s⁻¹ of u̇ = −η(u − v); used by
    /// [`SpencerBoucWen::input_filter`], not inside the model.
    pub eta_per_s: f64,
    /// Lowest command voltage in V.
    pub voltage_min_v: f64,
    /// Highest command voltage in V (> lowest).
    pub voltage_max_v: f64,
}

impl SpencerParams {
    /// The published parameter set (Spencer et al., *ASCE J. Eng. Mech.* 123(3):230–238,
    /// 1997, Table 1 \[M\], as listed in `docs/design.md` §10.3), converted from cm to m:
    /// c_0a 21.0 N·s/cm, c_0b 3.50 N·s/(cm·V), k_0 46.9 N/cm, c_1a 283 N·s/cm,
    /// c_1b 2.95 N·s/(cm·V), k_1 5.00 N/cm, x_0 14.3 cm, α_a 140 N/cm, α_b 695 N/(cm·V),
    /// γ = β = 363 cm⁻², A = 301, n = 2, η = 190 s⁻¹; command 0–2.25 V \[M\].
    ///
    /// # Example
    ///
    /// ```
    /// let p = mr_damper::SpencerParams::spencer_1997();
    /// assert_eq!(p.gamma, 3.63e6);
    /// ```
    pub fn spencer_1997() -> Self {
        Self {
            c0a_nspm: 2100.0,
            c0b_nspmpv: 350.0,
            k0_npm: 4690.0,
            c1a_nspm: 28_300.0,
            c1b_nspmpv: 295.0,
            k1_npm: 500.0,
            x0_m: 0.143,
            alpha_a_npm: 14_000.0,
            alpha_b_npmpv: 69_500.0,
            gamma: 3.63e6,
            beta: 3.63e6,
            a: 301.0,
            n: 2.0,
            eta_per_s: 190.0,
            voltage_min_v: 0.0,
            voltage_max_v: 2.25,
        }
    }

    /// The same device with its forces scaled by `ratio` (α, c_0, c_1 multiplied by it,
    /// `docs/design.md` §10.3 \[A\]); the hysteresis shape (γ, β, A, n) and k_0 are kept.
    ///
    /// # Example
    ///
    /// ```
    /// let p = mr_damper::SpencerParams::spencer_1997().scaled_forces(5.0);
    /// assert_eq!(p.alpha_b_npmpv, 5.0 * 69_500.0);
    /// ```
    pub fn scaled_forces(mut self, ratio: f64) -> Self {
        self.c0a_nspm *= ratio;
        self.c0b_nspmpv *= ratio;
        self.c1a_nspm *= ratio;
        self.c1b_nspmpv *= ratio;
        self.alpha_a_npm *= ratio;
        self.alpha_b_npmpv *= ratio;
        self
    }
}

/// The internal state of [`SpencerBoucWen`].
///
/// # Example
///
/// ```
/// use mr_damper::{BoucWenState, DamperState};
/// let s = BoucWenState { z_m: 1e-3, y_m: 0.0 };
/// assert_eq!(s.add_scaled(&s, 1.0).z_m, 2e-3);
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct BoucWenState {
    /// Evolutionary (hysteretic) variable z in m.
    pub z_m: f64,
    /// Internal displacement y in m (the point between the k_0 spring and the dashpots).
    pub y_m: f64,
}

impl DamperState for BoucWenState {
    #[inline]
    fn add_scaled(&self, d: &Self, h: f64) -> Self {
        Self {
            z_m: self.z_m + h * d.z_m,
            y_m: self.y_m + h * d.y_m,
        }
    }
}

/// Spencer et al. (1997) modified Bouc–Wen model. With x the stroke, u the filtered command
/// voltage (passed as `current_a`, in V):
///
/// ```text
/// F_lit = c1·ẏ + k1·(x − x0)
/// ż     = −γ|ẋ−ẏ| z|z|^(n−1) − β(ẋ−ẏ)|z|^n + A(ẋ−ẏ)
/// ẏ     = [α z + c0 ẋ + k0 (x − y)] / (c0 + c1)
/// ```
///
/// The crate's force is F = −F_lit. The command filter u̇ = −η(u − v) is not part of the
/// state: it is [`SpencerBoucWen::input_filter`], a [`crate::CoilDriver`] whose output plays
/// the role of u. The ODE is stiff (|∂ż/∂z| ≈ 2(γ+β)|z||ẋ−ẏ| ≈ 2e4 s⁻¹ near yield at
/// 0.2 m/s): explicit RK4 needs a step of order 1e-4 s or less (see `docs/mr-damper.md`).
///
/// # Example
///
/// ```
/// use mr_damper::{DamperModel, SpencerBoucWen, SpencerParams};
/// let d = SpencerBoucWen::new(SpencerParams::spencer_1997()).unwrap();
/// assert_eq!(d.current_limits(), (0.0, 2.25));
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SpencerBoucWen {
    p: SpencerParams,
}

impl SpencerBoucWen {
    /// Validates the parameters and builds the model.
    ///
    /// # Example
    ///
    /// ```
    /// use mr_damper::{SpencerBoucWen, SpencerParams};
    /// let mut p = SpencerParams::spencer_1997();
    /// p.n = 0.5;
    /// assert!(SpencerBoucWen::new(p).is_err());
    /// ```
    pub fn new(p: SpencerParams) -> Result<Self, DamperError> {
        finite("c0a_nspm", p.c0a_nspm)?;
        finite("c0b_nspmpv", p.c0b_nspmpv)?;
        non_negative("k0_npm", p.k0_npm)?;
        finite("c1a_nspm", p.c1a_nspm)?;
        finite("c1b_nspmpv", p.c1b_nspmpv)?;
        non_negative("k1_npm", p.k1_npm)?;
        finite("x0_m", p.x0_m)?;
        finite("alpha_a_npm", p.alpha_a_npm)?;
        finite("alpha_b_npmpv", p.alpha_b_npmpv)?;
        finite("gamma", p.gamma)?;
        finite("beta", p.beta)?;
        positive("a", p.a)?;
        if !(p.n.is_finite() && p.n >= 1.0) {
            return Err(DamperError::InvalidParameter {
                name: "n",
                value: p.n,
                reason: "must be finite and >= 1",
            });
        }
        positive("eta_per_s", p.eta_per_s)?;
        finite("voltage_min_v", p.voltage_min_v)?;
        finite("voltage_max_v", p.voltage_max_v)?;
        if p.voltage_max_v <= p.voltage_min_v {
            return Err(DamperError::InvalidParameter {
                name: "voltage_max_v",
                value: p.voltage_max_v,
                reason: "must be > voltage_min_v",
            });
        }
        if p.gamma + p.beta <= 0.0 {
            return Err(DamperError::InvalidParameter {
                name: "beta",
                value: p.beta,
                reason: "gamma + beta must be > 0 (bounded hysteresis)",
            });
        }
        for u in [p.voltage_min_v, p.voltage_max_v] {
            positive("c0(u) = c0a + c0b·u", p.c0a_nspm + p.c0b_nspmpv * u)?;
            non_negative("c1(u) = c1a + c1b·u", p.c1a_nspm + p.c1b_nspmpv * u)?;
            non_negative(
                "α(u) = alpha_a + alpha_b·u",
                p.alpha_a_npm + p.alpha_b_npmpv * u,
            )?;
        }
        Ok(Self { p })
    }

    /// The parameters.
    ///
    /// # Example
    ///
    /// ```
    /// assert_eq!(mr_damper::presets::spencer_1997().params().a, 301.0);
    /// ```
    pub fn params(&self) -> &SpencerParams {
        &self.p
    }

    /// Spencer's command filter u̇ = −η(u − v) as a [`crate::CoilDriver`] with driver time
    /// constant 1/η (5.3 ms) and no voltage limit: feed it the command voltage v as a
    /// set-point; its "current" is u.
    ///
    /// # Example
    ///
    /// ```
    /// let f = mr_damper::presets::spencer_1997().input_filter();
    /// assert!((f.params().driver_time_constant_s - 1.0 / 190.0).abs() < 1e-15);
    /// ```
    pub fn input_filter(&self) -> crate::CoilDriver {
        crate::CoilDriver::first_order_unchecked(1.0 / self.p.eta_per_s)
    }

    /// The bound |z| ≤ z_max = (A/(γ+β))^(1/n) in m of the evolutionary variable
    /// (6.44 mm for the 1997 set).
    ///
    /// # Example
    ///
    /// ```
    /// let z = mr_damper::presets::spencer_1997().z_max_m();
    /// assert!((z - (301.0_f64 / 7.26e6).sqrt()).abs() < 1e-15);
    /// ```
    pub fn z_max_m(&self) -> f64 {
        (self.p.a / (self.p.gamma + self.p.beta)).powf(1.0 / self.p.n)
    }

    /// An estimate in s⁻¹ of the largest decay rate of the state equations at stroke
    /// velocities up to `max_stroke_velocity_mps` and command `u_v`:
    /// λ ≈ n(γ+β)·z_max^(n−1)·|v|max + A·α(u)/(c_0(u)+c_1(u)), the first term from ∂ż/∂z at
    /// yield, the second from the coupling of ż to z through ẏ.
    ///
    /// # Example
    ///
    /// ```
    /// let d = mr_damper::presets::spencer_1997();
    /// let l = d.stiffness_estimate_per_s(0.25, 2.25);
    /// assert!(l > 2e4 && l < 3e4);
    /// ```
    pub fn stiffness_estimate_per_s(&self, max_stroke_velocity_mps: f64, u_v: f64) -> f64 {
        let p = &self.p;
        let alpha = p.alpha_a_npm + p.alpha_b_npmpv * u_v;
        let c0 = p.c0a_nspm + p.c0b_nspmpv * u_v;
        let c1 = p.c1a_nspm + p.c1b_nspmpv * u_v;
        p.n * (p.gamma + p.beta).abs()
            * self.z_max_m().powf(p.n - 1.0)
            * max_stroke_velocity_mps.abs()
            + p.a * alpha.abs() / (c0 + c1)
    }

    /// A safe explicit RK4 step in s for stroke velocities up to `max_stroke_velocity_mps`:
    /// 1/λ with λ from [`SpencerBoucWen::stiffness_estimate_per_s`] at the highest command
    /// (RK4's stability limit on the real axis is 2.785/λ; the factor 2.8 margin keeps the
    /// loop accurate, see `docs/mr-damper.md`).
    ///
    /// # Example
    ///
    /// ```
    /// let d = mr_damper::presets::spencer_1997();
    /// assert!(d.rk4_step_limit_s(0.25) < 1e-4);
    /// ```
    pub fn rk4_step_limit_s(&self, max_stroke_velocity_mps: f64) -> f64 {
        1.0 / self.stiffness_estimate_per_s(max_stroke_velocity_mps, self.p.voltage_max_v)
    }

    /// The internal velocity ẏ in m/s.
    #[inline]
    fn y_dot(&self, s: &BoucWenState, x: f64, v: f64, u: f64) -> (f64, f64) {
        let p = &self.p;
        let alpha = p.alpha_a_npm + p.alpha_b_npmpv * u;
        let c0 = p.c0a_nspm + p.c0b_nspmpv * u;
        let c1 = p.c1a_nspm + p.c1b_nspmpv * u;
        (
            (alpha * s.z_m + c0 * v + p.k0_npm * (x - s.y_m)) / (c0 + c1),
            c1,
        )
    }
}

impl DamperModel for SpencerBoucWen {
    type State = BoucWenState;

    fn initial_state(&self) -> BoucWenState {
        BoucWenState::default()
    }

    #[inline]
    fn force(
        &self,
        s: &BoucWenState,
        stroke_m: f64,
        stroke_velocity_mps: f64,
        current_a: f64,
    ) -> f64 {
        let (yd, c1) = self.y_dot(s, stroke_m, stroke_velocity_mps, current_a);
        -(c1 * yd + self.p.k1_npm * (stroke_m - self.p.x0_m))
    }

    #[inline]
    fn state_derivative(
        &self,
        s: &BoucWenState,
        stroke_m: f64,
        stroke_velocity_mps: f64,
        current_a: f64,
    ) -> BoucWenState {
        let p = &self.p;
        let (yd, _) = self.y_dot(s, stroke_m, stroke_velocity_mps, current_a);
        let r = stroke_velocity_mps - yd;
        let z = s.z_m;
        let (zn1, zn) = if p.n == 2.0 {
            (z * z.abs(), z * z)
        } else {
            let az = z.abs();
            (z * az.powf(p.n - 1.0), az.powf(p.n))
        };
        BoucWenState {
            z_m: -p.gamma * r.abs() * zn1 - p.beta * r * zn + p.a * r,
            y_m: yd,
        }
    }

    fn current_limits(&self) -> (f64, f64) {
        (self.p.voltage_min_v, self.p.voltage_max_v)
    }
}
