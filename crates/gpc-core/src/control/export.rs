//! Exported gains: what a Simulink or dSPACE rig model needs to run the receding-horizon
//! law, as versioned JSON plus one CSV file per matrix.

use super::design::GpcGains;
use super::settings::{GpcSettings, WarmUp};
use crate::error::ControlError;
use faer::Mat;
use serde::{Deserialize, Serialize};

/// Format name written into gain files.
pub const GAINS_FORMAT: &str = "ridectl.gpc-gains";
/// Version of the gain file format.
pub const GAINS_FORMAT_VERSION: u32 = 1;

/// The receding-horizon law in ARX form with everything needed to run it:
///
/// `u(t) = alpha_c·y_p + beta_c·u_p + gamma_c·d_p + delta_c·d_f`, with
/// `y_p = [y(t−p); …; y(t−1)]` (oldest first, each sample's channels in order), `u_p`,
/// `d_p` alike, and `d_f = [d(t); …; d(t+h_d−1)]`. Matrices are row lists, one row per
/// command. Units are those of the identification data (for example N for forces).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GainExport {
    /// Always [`GAINS_FORMAT`].
    pub format: String,
    /// Always [`GAINS_FORMAT_VERSION`].
    pub version: u32,
    /// How `y_p`, `u_p`, `d_p`, `d_f` are stacked (for a reader without this documentation).
    pub layout: String,
    /// ARX order `p`.
    pub order: usize,
    /// Outputs `m`.
    pub n_outputs: usize,
    /// Commands `r_c`.
    pub n_controls: usize,
    /// Disturbances `r_d` the law uses.
    pub n_disturbances: usize,
    /// Preview samples `h_d` the law uses.
    pub preview: usize,
    /// The design settings (horizons, weights, variant, warm-up).
    pub settings: GpcSettings,
    /// `r_c × p·m`.
    pub alpha_c: Vec<Vec<f64>>,
    /// `r_c × p·r_c`.
    pub beta_c: Vec<Vec<f64>>,
    /// `r_c × p·r_d`.
    pub gamma_c: Vec<Vec<f64>>,
    /// `r_c × h_d·r_d`.
    pub delta_c: Vec<Vec<f64>>,
}

fn rows(m: &Mat<f64>) -> Vec<Vec<f64>> {
    (0..m.nrows())
        .map(|i| (0..m.ncols()).map(|j| m[(i, j)]).collect())
        .collect()
}

fn csv(m: &[Vec<f64>]) -> String {
    let mut s = String::new();
    for row in m {
        let cells: Vec<String> = row.iter().map(|v| format!("{v:e}")).collect();
        s.push_str(&cells.join(","));
        s.push('\n');
    }
    s
}

impl GainExport {
    /// The export of designed gains.
    ///
    /// ```
    /// use faer::mat;
    /// use gpc_core::{ArxCoefficients, ArxModel};
    /// use gpc_core::control::{GainExport, GpcController, GpcGains, GpcSettings, Variant, Weight};
    /// let model = ArxModel::from_coefficients(ArxCoefficients {
    ///     alpha: vec![mat![[0.5]]], beta: vec![mat![[1.0]], mat![[0.5]]],
    ///     gamma: vec![], eta: vec![], coupling: vec![], offset: vec![0.0],
    /// })?;
    /// let s = GpcSettings::default().variant(Variant::Implicit).horizons(2, 2, 0)
    ///     .q1(Weight::Scalar(1.0)).r1_scalar(0.1);
    /// let export = GainExport::new(&GpcGains::new(&model, &s)?);
    /// let rebuilt = GpcController::from_export(&export)?;
    /// assert_eq!(rebuilt.preview_len(), 0);
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    #[must_use]
    pub fn new(g: &GpcGains) -> Self {
        Self {
            format: GAINS_FORMAT.into(),
            version: GAINS_FORMAT_VERSION,
            layout: "u(t) = alpha_c*[y(t-p);...;y(t-1)] + beta_c*[u(t-p);...;u(t-1)] + gamma_c*[d(t-p);...;d(t-1)] \
                     + delta_c*[d(t);...;d(t+hd-1)]; each bracket stacks samples oldest first, channels in order"
                .into(),
            order: g.order,
            n_outputs: g.n_outputs,
            n_controls: g.n_controls,
            n_disturbances: g.n_disturbances,
            preview: g.preview(),
            settings: g.settings.clone(),
            alpha_c: rows(&g.alpha_c),
            beta_c: rows(&g.beta_c),
            gamma_c: rows(&g.gamma_c),
            delta_c: rows(&g.delta_c),
        }
    }

    /// The four gain matrices as CSV texts (no header, full precision), named
    /// `alpha_c.csv`, `beta_c.csv`, `gamma_c.csv`, `delta_c.csv`.
    #[must_use]
    pub fn csv_files(&self) -> Vec<(&'static str, String)> {
        vec![
            ("alpha_c.csv", csv(&self.alpha_c)),
            ("beta_c.csv", csv(&self.beta_c)),
            ("gamma_c.csv", csv(&self.gamma_c)),
            ("delta_c.csv", csv(&self.delta_c)),
        ]
    }

    /// Checks the header and every matrix shape; returns the gain matrices.
    pub(crate) fn matrices(&self) -> Result<[Mat<f64>; 4], ControlError> {
        let bad = |reason: String| Err(ControlError::InvalidExport { reason });
        if self.format != GAINS_FORMAT {
            return bad(format!(
                "format is {:?}, expected {GAINS_FORMAT:?}",
                self.format
            ));
        }
        if self.version != GAINS_FORMAT_VERSION {
            return bad(format!(
                "version {} is not supported (this build reads {GAINS_FORMAT_VERSION})",
                self.version
            ));
        }
        let (p, m, rc, rd, hd) = (
            self.order,
            self.n_outputs,
            self.n_controls,
            self.n_disturbances,
            self.preview,
        );
        if p == 0 || m == 0 || rc == 0 {
            return bad("order, n_outputs and n_controls must be at least 1".into());
        }
        let conv = |name: &str, r: &[Vec<f64>], cols: usize| -> Result<Mat<f64>, ControlError> {
            if r.len() != rc || r.iter().any(|row| row.len() != cols) {
                return Err(ControlError::InvalidExport {
                    reason: format!("{name} must be {rc}×{cols}"),
                });
            }
            if r.iter().flatten().any(|v| !v.is_finite()) {
                return Err(ControlError::InvalidExport {
                    reason: format!("{name} holds a non-finite value"),
                });
            }
            Ok(Mat::from_fn(rc, cols, |i, j| r[i][j]))
        };
        Ok([
            conv("alpha_c", &self.alpha_c, p * m)?,
            conv("beta_c", &self.beta_c, p * rc)?,
            conv("gamma_c", &self.gamma_c, p * rd)?,
            conv("delta_c", &self.delta_c, hd * rd)?,
        ])
    }

    /// The warm-up behaviour of the exported law.
    pub(crate) fn warm_up(&self) -> WarmUp {
        self.settings.warm_up
    }
}
