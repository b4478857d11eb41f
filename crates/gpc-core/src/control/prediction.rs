//! Multistep prediction matrices of an ARX model (`docs/design.md` §6).

use crate::error::ControlError;
use crate::model::ArxModel;
use faer::Mat;
use serde::{Deserialize, Serialize};

/// What the future commands do beyond the control horizon `h_c` (`docs/design.md` §6.3).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum BeyondControlHorizon {
    /// `u(t+j) = 0` for `j ≥ h_c` (the Juang convention; the default).
    #[default]
    Zero,
    /// `u(t+j) = u(t+h_c−1)` for `j ≥ h_c` (Clarke-style move blocking).
    Hold,
}

/// Horizons of a predictor: prediction `h_p`, control `h_c ≤ h_p`, preview `h_d ≤ h_p`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct Horizons {
    /// Prediction horizon `h_p` (samples), ≥ 1.
    pub prediction: usize,
    /// Control horizon `h_c` (samples), `1 ≤ h_c ≤ h_p`.
    pub control: usize,
    /// Preview horizon `h_d` (current and future disturbance samples), `0 ≤ h_d ≤ h_p`.
    pub preview: usize,
    /// Future commands beyond `h_c`.
    pub beyond_control: BeyondControlHorizon,
}

impl Horizons {
    /// Checks `1 ≤ h_c ≤ h_p` and `h_d ≤ h_p`.
    ///
    /// ```
    /// use gpc_core::control::{Horizons, BeyondControlHorizon};
    /// let h = Horizons { prediction: 8, control: 8, preview: 8, beyond_control: BeyondControlHorizon::Zero };
    /// assert!(h.validate().is_ok());
    /// ```
    ///
    /// # Errors
    /// [`ControlError::InvalidSettings`] naming the horizon.
    pub fn validate(&self) -> Result<(), ControlError> {
        let bad = |field, reason: String| Err(ControlError::InvalidSettings { field, reason });
        if self.prediction == 0 {
            return bad("hp", "the prediction horizon must be at least 1".into());
        }
        if self.control == 0 || self.control > self.prediction {
            return bad(
                "hc",
                format!(
                    "must lie in 1..=hp = {}, got {}",
                    self.prediction, self.control
                ),
            );
        }
        if self.preview > self.prediction {
            return bad(
                "hd",
                format!(
                    "must lie in 0..=hp = {}, got {}",
                    self.prediction, self.preview
                ),
            );
        }
        Ok(())
    }
}

/// The prediction `y_f = T u_f + T_w w_f + Γ d_f + B u_p + A y_p + G d_p + B_w w_p` with
/// every stacked vector oldest first (`docs/design.md` §2.2): `y_f = [y(t); …; y(t+h_p−1)]`,
/// `u_f = [u(t); …; u(t+h_c−1)]`, `d_f = [d(t); …; d(t+h_d−1)]`,
/// `u_p = [u(t−p); …; u(t−1)]` and alike for `y_p`, `d_p`, `w_p`; `w_f` spans `h_p` samples.
#[derive(Debug, Clone, PartialEq)]
pub struct PredictionMatrices {
    /// The horizons these matrices were built for.
    pub horizons: Horizons,
    /// `T`, `h_p·m × h_c·r_c` (block lower-triangular Toeplitz of the system Markov
    /// parameters; with [`BeyondControlHorizon::Hold`], `T_full·S`).
    pub t: Mat<f64>,
    /// `B`, `h_p·m × p·r_c`.
    pub b: Mat<f64>,
    /// `A`, `h_p·m × p·m`.
    pub a: Mat<f64>,
    /// `G` (past disturbances), `h_p·m × p·r_d`.
    pub g: Mat<f64>,
    /// `Γ` (current and future disturbances), `h_p·m × h_d·r_d`.
    pub gamma: Mat<f64>,
    /// `T_w` (future bilinear products), `h_p·m × h_p·n_w`, strictly block lower-triangular.
    pub tw: Mat<f64>,
    /// `B_w` (past bilinear products), `h_p·m × p·n_w`.
    pub bw: Mat<f64>,
}

impl PredictionMatrices {
    /// Builds the matrices by the recursion of `docs/design.md` §6.1: for `j ≥ 1`,
    /// `Xᵢ^(j) = α₁^(j−1) Xᵢ + X_{i+1}^(j−1)` for every coefficient family `X ∈ {α, β, γ, η}`,
    /// with `α₁^(j−1)` multiplying from the left.
    ///
    /// ```
    /// use faer::mat;
    /// use gpc_core::{ArxCoefficients, ArxModel};
    /// use gpc_core::control::{BeyondControlHorizon, Horizons, PredictionMatrices};
    /// let model = ArxModel::from_coefficients(ArxCoefficients {
    ///     alpha: vec![mat![[1.5]], mat![[-0.7]]],
    ///     beta: vec![mat![[0.5]], mat![[1.0]], mat![[0.25]]],
    ///     gamma: vec![mat![[0.2]], mat![[0.1]], mat![[0.05]]],
    ///     eta: vec![], coupling: vec![], offset: vec![0.0],
    /// })?;
    /// let h = Horizons { prediction: 3, control: 3, preview: 3, beyond_control: BeyondControlHorizon::Zero };
    /// let pm = PredictionMatrices::new(&model, h)?;
    /// assert!((pm.t[(2, 0)] - 2.525).abs() < 1e-12); // docs/design.md §15.1
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    ///
    /// # Errors
    /// Invalid horizons.
    pub fn new(model: &ArxModel, horizons: Horizons) -> Result<Self, ControlError> {
        horizons.validate()?;
        let Horizons {
            prediction: hp,
            control: hc,
            preview: hd,
            ..
        } = horizons;
        let p = model.order();
        let (m, rc, rd) = (
            model.n_outputs(),
            model.n_controls(),
            model.n_disturbances(),
        );
        let nw = rc * model.coupling().len();
        // Families indexed 0..=p (α₀ = η₀ = 0 placeholders), each m × cols.
        let family = |get: &dyn Fn(usize) -> Option<Mat<f64>>, cols: usize| -> Vec<Mat<f64>> {
            (0..=p)
                .map(|i| get(i).unwrap_or_else(|| Mat::zeros(m, cols)))
                .collect()
        };
        let alpha0 = family(&|i| (i > 0).then(|| model.alpha(i).to_owned()), m);
        let beta0 = family(&|i| Some(model.beta(i).to_owned()), rc);
        let gamma0 = family(&|i| model.gamma(i).map(|g| g.to_owned()), rd);
        let eta0 = family(
            &|i| {
                if i > 0 {
                    model.eta(i).map(|e| e.to_owned())
                } else {
                    None
                }
            },
            nw,
        );
        // cur[j][i]: coefficient family at step j.
        let mut alpha = vec![alpha0.clone()];
        let mut beta = vec![beta0.clone()];
        let mut gamma = vec![gamma0.clone()];
        let mut eta = vec![eta0.clone()];
        let step =
            |prev: &[Mat<f64>], base: &[Mat<f64>], a1: &Mat<f64>, cols: usize, from: usize| {
                (0..=p)
                    .map(|i| {
                        if i < from {
                            return Mat::zeros(m, cols);
                        }
                        let mut x = a1 * &base[i];
                        if i < p {
                            x += &prev[i + 1];
                        }
                        x
                    })
                    .collect::<Vec<_>>()
            };
        for j in 1..hp {
            let a1 = alpha[j - 1][1].clone();
            alpha.push(step(&alpha[j - 1], &alpha0, &a1, m, 1));
            beta.push(step(&beta[j - 1], &beta0, &a1, rc, 0));
            gamma.push(step(&gamma[j - 1], &gamma0, &a1, rd, 0));
            eta.push(step(&eta[j - 1], &eta0, &a1, nw, 0));
        }
        let put = |dst: &mut Mat<f64>, bi: usize, bj: usize, src: &Mat<f64>| {
            let (r, c) = (src.nrows(), src.ncols());
            dst.as_mut()
                .submatrix_mut(bi * r, bj * c, r, c)
                .copy_from(src);
        };
        let mut t_full = Mat::<f64>::zeros(hp * m, hp * rc);
        let mut gam = Mat::<f64>::zeros(hp * m, hd * rd);
        let mut tw = Mat::<f64>::zeros(hp * m, hp * nw);
        let mut b = Mat::<f64>::zeros(hp * m, p * rc);
        let mut a = Mat::<f64>::zeros(hp * m, p * m);
        let mut g = Mat::<f64>::zeros(hp * m, p * rd);
        let mut bw = Mat::<f64>::zeros(hp * m, p * nw);
        for j in 0..hp {
            for c in 0..=j {
                put(&mut t_full, j, c, &beta[j - c][0]);
                if c < hd {
                    put(&mut gam, j, c, &gamma[j - c][0]);
                }
                put(&mut tw, j, c, &eta[j - c][0]);
            }
            for i in 1..=p {
                // Column block p−i holds lag i (oldest first).
                put(&mut b, j, p - i, &beta[j][i]);
                put(&mut a, j, p - i, &alpha[j][i]);
                put(&mut g, j, p - i, &gamma[j][i]);
                put(&mut bw, j, p - i, &eta[j][i]);
            }
        }
        let mut t = t_full.as_ref().subcols(0, hc * rc).to_owned();
        if horizons.beyond_control == BeyondControlHorizon::Hold {
            let last = (hc - 1) * rc;
            for c in hc..hp {
                let src = t_full.as_ref().subcols(c * rc, rc).to_owned();
                let mut dst = t.as_mut().subcols_mut(last, rc);
                dst += &src;
            }
        }
        Ok(Self {
            horizons,
            t,
            b,
            a,
            g,
            gamma: gam,
            tw,
            bw,
        })
    }
}
