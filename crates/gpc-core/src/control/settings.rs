//! Design settings of the GPC controllers, defaulting to the report's Table 2.

use super::prediction::{BeyondControlHorizon, Horizons};
use crate::error::ControlError;
use faer::{Mat, Side};
use serde::{Deserialize, Serialize};

/// Which disturbance information the controller uses (`docs/design.md` §6.2, §7.2).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Variant {
    /// GPC with implicit disturbance: the road is not measured (`y_f = T u_f + B u_p + A y_p`).
    Implicit,
    /// GPC with explicit disturbance: past measured `d` only; the current and future `d`
    /// are taken as the last measured value held over the prediction horizon
    /// ([`FutureDisturbance::Hold`], the default) or as zero ([`FutureDisturbance::Zero`]).
    Explicit,
    /// GPC with preview: past and current-to-future `d(t … t+h_d−1)` measured ahead.
    #[default]
    Preview,
}

/// A weight matrix given as `s·I`, a diagonal, or a full symmetric matrix (row lists).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Weight {
    /// `s·I` of whatever size is needed.
    Scalar(f64),
    /// A diagonal matrix.
    Diagonal(Vec<f64>),
    /// A full symmetric matrix, as rows.
    Full(Vec<Vec<f64>>),
}

impl Weight {
    /// The weight as an `n × n` matrix.
    ///
    /// ```
    /// use gpc_core::control::Weight;
    /// let q = Weight::Diagonal(vec![50.0, 10.0, 1.0]).to_matrix("q1", 3)?;
    /// assert_eq!(q[(0, 0)], 50.0);
    /// # Ok::<(), gpc_core::ControlError>(())
    /// ```
    ///
    /// # Errors
    /// A size mismatch, a non-finite entry or an asymmetric full matrix.
    pub fn to_matrix(&self, field: &'static str, n: usize) -> Result<Mat<f64>, ControlError> {
        let bad = |reason: String| ControlError::InvalidSettings { field, reason };
        let m = match self {
            Weight::Scalar(s) => Mat::from_fn(n, n, |i, j| if i == j { *s } else { 0.0 }),
            Weight::Diagonal(d) => {
                if d.len() != n {
                    return Err(bad(format!(
                        "has {} diagonal entries, the model needs {n}",
                        d.len()
                    )));
                }
                Mat::from_fn(n, n, |i, j| if i == j { d[i] } else { 0.0 })
            }
            Weight::Full(rows) => {
                if rows.len() != n || rows.iter().any(|r| r.len() != n) {
                    return Err(bad(format!("must be {n}×{n}")));
                }
                Mat::from_fn(n, n, |i, j| rows[i][j])
            }
        };
        for i in 0..n {
            for j in 0..n {
                if !m[(i, j)].is_finite() {
                    return Err(bad(format!("entry ({i}, {j}) is not finite")));
                }
                if (m[(i, j)] - m[(j, i)]).abs() > 1e-12 * (m[(i, j)].abs() + m[(j, i)].abs()) {
                    return Err(bad("must be symmetric".into()));
                }
            }
        }
        Ok(m)
    }
}

/// A factor `F` with `Fᵀ F = W` for a symmetric positive semi-definite `W`
/// (`Λ^½ Vᵀ` from its eigendecomposition), or an error if `W` has a negative eigenvalue
/// (or, with `strict`, a non-positive one).
pub(crate) fn weight_factor(
    w: &Mat<f64>,
    field: &'static str,
    strict: bool,
) -> Result<Mat<f64>, ControlError> {
    let n = w.nrows();
    let evd = w
        .self_adjoint_eigen(Side::Lower)
        .map_err(|_| ControlError::InvalidSettings {
            field,
            reason: "eigendecomposition failed".into(),
        })?;
    let vals: Vec<f64> = evd.S().column_vector().iter().copied().collect();
    let vmax = vals.iter().copied().fold(0.0, f64::max);
    for &v in &vals {
        let negative = v < -1e-12 * vmax.max(f64::MIN_POSITIVE);
        if negative || (strict && v <= 0.0) {
            return Err(ControlError::InvalidSettings {
                field,
                reason: format!(
                    "must be positive {}definite (eigenvalue {v:e})",
                    if strict { "" } else { "semi-" }
                ),
            });
        }
    }
    let u = evd.U();
    Ok(Mat::from_fn(n, n, |i, j| {
        vals[i].max(0.0).sqrt() * u[(j, i)]
    }))
}

/// What the explicit variant assumes for the current and future disturbances
/// `d(t … t+h_p−1)`, which it does not measure.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum FutureDisturbance {
    /// The last measured disturbance `d(t−1)` held over the whole prediction horizon: what
    /// MATLAB's MPC Toolbox assumes for a measured disturbance without preview. The default:
    /// with `Zero` the law predicts a spurious step whenever the road does not return to
    /// zero within the horizon.
    #[default]
    Hold,
    /// Zero (the `Γ d_f` term dropped), the convention of earlier ridectl versions.
    Zero,
}

/// A bound on one model output over the prediction horizon, `|y_o(t+j)| ≤ max_abs` for
/// `j = 0 … h_p−1` (in the output's unit, e.g. m for a suspension travel). The constrained
/// law imposes it softly (with a slack variable per constrained output); the unconstrained
/// laws ignore it.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OutputConstraint {
    /// Index of the model output.
    pub output: usize,
    /// Largest allowed magnitude, in the output's unit. A value ≤ 0 cannot be met; the
    /// slack then absorbs it (the law still returns a move).
    pub max_abs: f64,
}

/// What the runtime controller commands before it has `p` samples of history.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum WarmUp {
    /// Zero command until `p` measured samples exist (the default).
    #[default]
    ZeroCommand,
    /// Act from the first step on, with the missing history taken as zero (the system
    /// starts at rest at its equilibrium).
    ZeroHistory,
}

/// The ARX order p of the report's Table 2 (the identified model's order, which the
/// prediction matrices take from the model).
pub const TABLE2_ORDER: usize = 8;

/// The report's Table 2 output weights Q1 on (body acceleration g, pitch deg, roll deg).
pub const TABLE2_Q1: [f64; 3] = [50.0, 10.0, 1.0];

/// The report's Table 2 control weight R1 = r1·I, per N² (report §6.2).
pub const TABLE2_R1: f64 = 1e-7;

/// Design settings of a GPC controller. Defaults are the report's Table 2: `h_p = h_c =
/// h_d = 8`, `Q₁ = diag(50, 10, 1)`, `R₁ = 1e-7·I`, preview variant (the ARX order `p = 8`
/// belongs to the identification, [`crate::ArxSpec`]).
///
/// ```
/// use gpc_core::control::{GpcSettings, Variant};
/// let s = GpcSettings::default().variant(Variant::Explicit).r1_scalar(1e-6);
/// assert_eq!(s.horizons.prediction, 8);
/// ```
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GpcSettings {
    /// Horizons and the convention beyond `h_c`.
    pub horizons: Horizons,
    /// Per-step output weight `Q₁` (`m × m`, positive semi-definite); `Q = I_{h_p} ⊗ Q₁`.
    pub q1: Weight,
    /// Per-step command weight `R₁` (`r_c × r_c`, positive definite); `R = I_{h_c} ⊗ R₁`.
    pub r1: Weight,
    /// Disturbance information used.
    pub variant: Variant,
    /// Behaviour before `p` samples of history exist.
    pub warm_up: WarmUp,
    /// Current and future disturbances assumed by the explicit variant (default hold).
    #[serde(default)]
    pub future_disturbance: FutureDisturbance,
    /// Move blocking: the length in samples of each of the `h_c` future moves (empty: every
    /// move lasts one sample, the report's convention). Their sum must not exceed `h_p`;
    /// beyond it the commands follow `horizons.beyond_control`. With a long prediction
    /// horizon this keeps the number of decision variables, and so the QP, small.
    #[serde(default)]
    pub move_blocks: Vec<usize>,
    /// Output bounds over the prediction horizon (used by the constrained law only).
    #[serde(default)]
    pub output_constraints: Vec<OutputConstraint>,
}

impl Default for GpcSettings {
    fn default() -> Self {
        Self {
            horizons: Horizons {
                prediction: 8,
                control: 8,
                preview: 8,
                beyond_control: BeyondControlHorizon::Zero,
            },
            q1: Weight::Diagonal(TABLE2_Q1.to_vec()),
            r1: Weight::Scalar(TABLE2_R1),
            variant: Variant::Preview,
            warm_up: WarmUp::ZeroCommand,
            future_disturbance: FutureDisturbance::Hold,
            move_blocks: Vec::new(),
            output_constraints: Vec::new(),
        }
    }
}

impl GpcSettings {
    /// Sets the variant.
    #[must_use]
    pub fn variant(mut self, v: Variant) -> Self {
        self.variant = v;
        self
    }

    /// Sets `h_p`, `h_c` and `h_d`.
    #[must_use]
    pub fn horizons(mut self, hp: usize, hc: usize, hd: usize) -> Self {
        self.horizons.prediction = hp;
        self.horizons.control = hc;
        self.horizons.preview = hd;
        self
    }

    /// Sets the convention beyond `h_c`.
    #[must_use]
    pub fn beyond_control(mut self, b: BeyondControlHorizon) -> Self {
        self.horizons.beyond_control = b;
        self
    }

    /// Sets `Q₁`.
    #[must_use]
    pub fn q1(mut self, q1: Weight) -> Self {
        self.q1 = q1;
        self
    }

    /// Sets `R₁ = r·I`.
    #[must_use]
    pub fn r1_scalar(mut self, r: f64) -> Self {
        self.r1 = Weight::Scalar(r);
        self
    }

    /// Sets `R₁`.
    #[must_use]
    pub fn r1(mut self, r1: Weight) -> Self {
        self.r1 = r1;
        self
    }

    /// Sets what the explicit variant assumes for the unmeasured current and future
    /// disturbances.
    #[must_use]
    pub fn future_disturbance(mut self, f: FutureDisturbance) -> Self {
        self.future_disturbance = f;
        self
    }

    /// Sets the move-blocking lengths (one per move of the control horizon).
    #[must_use]
    pub fn move_blocks(mut self, blocks: Vec<usize>) -> Self {
        self.move_blocks = blocks;
        self
    }

    /// Sets the output bounds.
    #[must_use]
    pub fn output_constraints(mut self, c: Vec<OutputConstraint>) -> Self {
        self.output_constraints = c;
        self
    }

    /// Sets the warm-up behaviour.
    #[must_use]
    pub fn warm_up(mut self, w: WarmUp) -> Self {
        self.warm_up = w;
        self
    }
}
