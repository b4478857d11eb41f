//! The unconstrained GPC law: `u_f = K (B u_p + A y_p + G d_p + Γ d_f)` with
//! `K = −(TᵀQT + R)⁻¹ TᵀQ` (`docs/design.md` §7.1).

use super::prediction::BeyondControlHorizon;
use super::prediction::PredictionMatrices;
use super::settings::{FutureDisturbance, GpcSettings, Variant, weight_factor};
use crate::error::ControlError;
use crate::model::ArxModel;
use faer::Mat;
use faer::linalg::solvers::SolveLstsq;

/// The designed gains of a GPC controller in receding-horizon ARX form (`docs/design.md` §7.1):
///
/// `u(t) = α_c y_p + β_c u_p + γ_c d_p + δ_c d_f`
///
/// with the past vectors oldest first (`y_p = [y(t−p); …; y(t−1)]`) and
/// `d_f = [d(t); …; d(t+h_d−1)]`. For the implicit variant `γ_c` and `δ_c` are empty;
/// for the explicit variant `δ_c` is empty.
#[derive(Debug, Clone, PartialEq)]
pub struct GpcGains {
    /// Settings the gains were designed with.
    pub settings: GpcSettings,
    /// ARX order `p`.
    pub order: usize,
    /// Outputs `m`.
    pub n_outputs: usize,
    /// Controls `r_c`.
    pub n_controls: usize,
    /// Disturbances `r_d` used by the law (0 for the implicit variant).
    pub n_disturbances: usize,
    /// The prediction matrices.
    pub prediction: PredictionMatrices,
    /// Full-horizon gain `K = −(TᵀQT + R)⁻¹TᵀQ`, `h_c·r_c × h_p·m`.
    pub k: Mat<f64>,
    /// `H = TᵀQT + R`, `h_c·r_c × h_c·r_c` (the QP Hessian up to a factor 2).
    pub h: Mat<f64>,
    /// `Q = I ⊗ Q₁`, `h_p·m × h_p·m`.
    pub q: Mat<f64>,
    /// `R = I ⊗ R₁`, `h_c·r_c × h_c·r_c`.
    pub r: Mat<f64>,
    /// `α_c = K₁A`, `r_c × p·m`.
    pub alpha_c: Mat<f64>,
    /// `β_c = K₁B`, `r_c × p·r_c`.
    pub beta_c: Mat<f64>,
    /// `γ_c = K₁G`, `r_c × p·r_d`.
    pub gamma_c: Mat<f64>,
    /// `δ_c = K₁Γ`, `r_c × h_d·r_d` (preview only).
    pub delta_c: Mat<f64>,
    /// `Γ (1_{h_p} ⊗ I)`, `h_p·m × r_d`: the response to the last measured disturbance held
    /// over the horizon (explicit variant with [`FutureDisturbance::Hold`]; otherwise
    /// `h_p·m × 0`). Its gain `K₁ Γ (1 ⊗ I)` is folded into the newest block of `γ_c`.
    pub gamma_hold: Mat<f64>,
}

/// Block-diagonal `I_k ⊗ w`.
pub(crate) fn kron_eye(k: usize, w: &Mat<f64>) -> Mat<f64> {
    let n = w.nrows();
    let mut out = Mat::<f64>::zeros(k * n, k * n);
    for b in 0..k {
        out.as_mut().submatrix_mut(b * n, b * n, n, n).copy_from(w);
    }
    out
}

/// Block-diagonal `diag(w) ⊗ x` (or `diag(√w) ⊗ x` with `sqrt`).
fn scaled_kron(w: &[f64], x: &Mat<f64>, sqrt: bool) -> Mat<f64> {
    let n = x.nrows();
    let mut out = Mat::<f64>::zeros(w.len() * n, w.len() * n);
    for (b, &wb) in w.iter().enumerate() {
        let s = if sqrt { wb.sqrt() } else { wb };
        out.as_mut()
            .submatrix_mut(b * n, b * n, n, n)
            .copy_from(x * faer::Scale(s));
    }
    out
}

/// `T_full·S` for move blocking: move `c` is applied over `blocks[c]` samples, one after
/// the other; beyond their sum the commands are zero or hold the last move.
fn blocked_t(
    t_full: &Mat<f64>,
    rc: usize,
    blocks: &[usize],
    beyond: BeyondControlHorizon,
) -> Mat<f64> {
    let hp = t_full.ncols() / rc;
    let nb = blocks.len();
    let mut t = Mat::<f64>::zeros(t_full.nrows(), nb * rc);
    let mut step = 0;
    for (c, &len) in blocks.iter().enumerate() {
        let end = if c + 1 == nb && beyond == BeyondControlHorizon::Hold {
            hp
        } else {
            step + len
        };
        for s in step..end {
            let src = t_full.as_ref().subcols(s * rc, rc).to_owned();
            let mut dst = t.as_mut().subcols_mut(c * rc, rc);
            dst += &src;
        }
        step += len;
    }
    t
}

/// Checks the move blocks and the output constraints against the horizons and the model.
fn check_structure(settings: &GpcSettings, m: usize) -> Result<(), ControlError> {
    let bad = |field, reason: String| Err(ControlError::InvalidSettings { field, reason });
    let h = &settings.horizons;
    let b = &settings.move_blocks;
    if !b.is_empty() {
        if b.len() != h.control {
            return bad(
                "move_blocks",
                format!(
                    "give one length per move of h_c = {}, got {}",
                    h.control,
                    b.len()
                ),
            );
        }
        if b.contains(&0) {
            return bad(
                "move_blocks",
                "every block lasts at least one sample".into(),
            );
        }
        let sum: usize = b.iter().fold(0usize, |a, &v| a.saturating_add(v));
        if sum > h.prediction {
            return bad(
                "move_blocks",
                format!(
                    "the blocks last {sum} samples, more than h_p = {}",
                    h.prediction
                ),
            );
        }
    }
    for (i, c) in settings.output_constraints.iter().enumerate() {
        if c.output >= m {
            return bad(
                "output_constraints",
                format!(
                    "constraint {i} is on output {} but the model has {m}",
                    c.output
                ),
            );
        }
        if !c.max_abs.is_finite() {
            return bad(
                "output_constraints",
                format!("constraint {i}: max_abs must be finite, got {}", c.max_abs),
            );
        }
    }
    Ok(())
}

/// `K = −(TᵀQT + R)⁻¹TᵀQ` with `Q = I_{h_p} ⊗ Q₁`, `R = I_{h_c} ⊗ R₁`, from the QR
/// factorisation of the stacked least-squares matrix `[Q^½T; R^½]`.
pub(crate) fn gain_matrix(
    t: &Mat<f64>,
    q1: &Mat<f64>,
    r1: &Mat<f64>,
    hp: usize,
    hc: usize,
) -> Result<Mat<f64>, ControlError> {
    gain_matrix_weighted(t, q1, r1, hp, &vec![1.0; hc])
}

/// [`gain_matrix`] with move `c` weighted `w_c·R₁` (`R = diag(w) ⊗ R₁`).
pub(crate) fn gain_matrix_weighted(
    t: &Mat<f64>,
    q1: &Mat<f64>,
    r1: &Mat<f64>,
    hp: usize,
    move_weights: &[f64],
) -> Result<Mat<f64>, ControlError> {
    let fq = kron_eye(hp, &weight_factor(q1, "q1", false)?);
    let fr = scaled_kron(move_weights, &weight_factor(r1, "r1", true)?, true);
    let (rows, n) = (t.nrows(), t.ncols());
    let mut stacked = Mat::<f64>::zeros(rows + n, n);
    stacked.as_mut().subrows_mut(0, rows).copy_from(&fq * t);
    stacked.as_mut().subrows_mut(rows, n).copy_from(&fr);
    let mut rhs = Mat::<f64>::zeros(rows + n, rows);
    rhs.as_mut().subrows_mut(0, rows).copy_from(&fq);
    Ok(-stacked.qr().solve_lstsq(&rhs))
}

impl GpcGains {
    /// Designs the controller.
    ///
    /// `K` is computed from the QR factorisation of the stacked least-squares matrix
    /// `[Q^½T; R^½]`, not from `TᵀQT + R`: at the report's sizes `TᵀQT` has rank
    /// `≤ h_p·m = 24 < h_c·r_c = 32`, so only `R` (about 1e-7 with forces in N) keeps the
    /// problem regular, and forming `H` would square its condition number.
    ///
    /// ```
    /// use faer::mat;
    /// use gpc_core::{ArxCoefficients, ArxModel};
    /// use gpc_core::control::{GpcGains, GpcSettings, Variant, Weight};
    /// let model = ArxModel::from_coefficients(ArxCoefficients {
    ///     alpha: vec![mat![[1.5]], mat![[-0.7]]],
    ///     beta: vec![mat![[0.5]], mat![[1.0]], mat![[0.25]]],
    ///     gamma: vec![], eta: vec![], coupling: vec![], offset: vec![0.0],
    /// })?;
    /// let s = GpcSettings::default().variant(Variant::Implicit).horizons(3, 3, 0)
    ///     .q1(Weight::Scalar(1.0)).r1_scalar(0.1);
    /// let g = GpcGains::new(&model, &s)?;
    /// assert!((g.k[(0, 0)] + 0.332361).abs() < 1e-6); // docs/design.md §15.2
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    ///
    /// # Errors
    /// Invalid horizons or weights, or a variant that needs disturbances the model lacks.
    pub fn new(model: &ArxModel, settings: &GpcSettings) -> Result<Self, ControlError> {
        let mut horizons = settings.horizons;
        let (m, rc) = (model.n_outputs(), model.n_controls());
        let rd_model = model.n_disturbances();
        if settings.variant != Variant::Implicit && rd_model == 0 {
            return Err(ControlError::Incompatible {
                reason: format!(
                    "the {:?} variant needs a model with measured disturbances; this one has none",
                    settings.variant
                ),
            });
        }
        let hold = settings.variant == Variant::Explicit
            && settings.future_disturbance == FutureDisturbance::Hold;
        // Only the preview variant reads h_d; the others ignore what it is set to.
        horizons.preview = match settings.variant {
            Variant::Preview => horizons.preview,
            // Γ over the whole horizon, to be summed into Γ (1 ⊗ I) below.
            Variant::Explicit if hold => horizons.prediction,
            _ => 0,
        };
        horizons.validate()?;
        check_structure(settings, m)?;
        let blocked = !settings.move_blocks.is_empty();
        let mut build = horizons;
        if blocked {
            build.control = horizons.prediction;
        }
        let mut pm = PredictionMatrices::new(model, build)?;
        let (hp, hc) = (horizons.prediction, horizons.control);
        let move_weights: Vec<f64> = if blocked {
            pm.t = blocked_t(&pm.t, rc, &settings.move_blocks, horizons.beyond_control);
            pm.horizons.control = hc;
            // R weights each move by the samples it lasts, so Σ u(t)ᵀR₁u(t) over the
            // horizon is charged whatever the blocking.
            settings.move_blocks.iter().map(|&l| l as f64).collect()
        } else {
            vec![1.0; hc]
        };
        let gamma_hold = if hold {
            let mut gh = Mat::<f64>::zeros(hp * m, rd_model);
            for c in 0..hp {
                gh += pm.gamma.as_ref().subcols(c * rd_model, rd_model);
            }
            pm.gamma = Mat::zeros(hp * m, 0);
            pm.horizons.preview = 0;
            horizons.preview = 0;
            gh
        } else {
            Mat::zeros(hp * m, 0)
        };
        let q1 = settings.q1.to_matrix("q1", m)?;
        let r1 = settings.r1.to_matrix("r1", rc)?;
        let k = gain_matrix_weighted(&pm.t, &q1, &r1, hp, &move_weights)?;
        let q = kron_eye(hp, &q1);
        let r = scaled_kron(&move_weights, &r1, false);
        let h = pm.t.transpose() * &q * &pm.t + &r;
        let k1 = k.as_ref().subrows(0, rc);
        let alpha_c = k1 * &pm.a;
        let beta_c = k1 * &pm.b;
        let (rd, gamma_c, delta_c) = match settings.variant {
            Variant::Implicit => (0, Mat::zeros(rc, 0), Mat::zeros(rc, 0)),
            Variant::Explicit => {
                let mut g = k1 * &pm.g;
                if hold {
                    let p = model.order();
                    let mut newest = g.as_mut().subcols_mut((p - 1) * rd_model, rd_model);
                    newest += k1 * &gamma_hold;
                }
                (rd_model, g, Mat::zeros(rc, 0))
            }
            Variant::Preview => (rd_model, k1 * &pm.g, k1 * &pm.gamma),
        };
        let mut settings = settings.clone();
        settings.horizons = horizons;
        Ok(Self {
            settings,
            order: model.order(),
            n_outputs: m,
            n_controls: rc,
            n_disturbances: rd,
            prediction: pm,
            k,
            h,
            q,
            r,
            alpha_c,
            beta_c,
            gamma_c,
            delta_c,
            gamma_hold,
        })
    }

    /// Preview samples `h_d` the law uses (0 unless preview).
    #[must_use]
    pub fn preview(&self) -> usize {
        self.delta_c
            .ncols()
            .checked_div(self.n_disturbances)
            .unwrap_or(0)
    }

    /// The free response `f = B u_p + A y_p [+ G d_p + Γ d_f]` of the prediction for the
    /// given oldest-first past vectors (and future disturbances for preview).
    #[must_use]
    pub fn free_response(
        &self,
        u_p: &Mat<f64>,
        y_p: &Mat<f64>,
        d_p: &Mat<f64>,
        d_f: &Mat<f64>,
    ) -> Mat<f64> {
        let pm = &self.prediction;
        let mut f = &pm.b * u_p + &pm.a * y_p;
        if self.n_disturbances > 0 {
            f += &pm.g * d_p;
            if self.preview() > 0 {
                f += &pm.gamma * d_f;
            }
            let rd = self.n_disturbances;
            if self.gamma_hold.ncols() == rd && d_p.nrows() >= rd {
                f += &self.gamma_hold * d_p.as_ref().subrows(d_p.nrows() - rd, rd);
            }
        }
        f
    }
}
