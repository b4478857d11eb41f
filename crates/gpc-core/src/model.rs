//! The identified ARX model: coefficients, predictions and its versioned file format.

use crate::Segment;
use crate::error::IdentificationError;
use crate::segment::check_experiment;
use faer::{Mat, MatMut, MatRef};
use serde::{Deserialize, Serialize};

/// The solver that actually produced a result.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum SolverUsed {
    /// Cholesky of the block-Hankel Gram matrix plus iterative refinement on the data.
    GramCholesky,
    /// Cholesky of an accumulated Gram matrix without access to the data (streaming).
    StreamingCholesky,
    /// Truncated symmetric eigendecomposition of an accumulated, rank-deficient Gram matrix.
    StreamingEigen,
    /// Householder QR with column pivoting, full rank.
    ColPivQr,
    /// Column-pivoted QR followed by a complete orthogonal decomposition: the
    /// minimum-norm solution of a rank-deficient problem.
    CompleteOrthogonal,
}

/// How well an identified model fits its own data.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FitReport {
    /// Regression windows used (`Σ (L_s − p)` over experiments).
    pub windows: usize,
    /// Unknowns per output, `n_V`.
    pub n_regressors: usize,
    /// Numerical rank of `V` found by the solver (`n_V` when full rank).
    pub rank: usize,
    /// Estimated 2-norm condition number of the internally scaled `V` (of its rank-`r` part
    /// when rank-deficient): on the Gram path by incremental condition estimation on the
    /// Cholesky factor (a lower bound, close to it), on the QR paths from a 1-norm estimate
    /// of the triangular factor.
    pub condition_estimate: f64,
    /// The solver that produced the coefficients.
    pub solver: SolverUsed,
    /// One-step residual RMS per output, in the output's units.
    pub residual_rms: Vec<f64>,
    /// Normalised fit per output, `1 − ‖y − ŷ‖ / ‖y − ȳ‖` (1 is perfect, as MATLAB's
    /// `compare` fit divided by 100).
    pub fit: Vec<f64>,
    /// The ridge weight that was used.
    pub ridge: f64,
}

impl FitReport {
    /// Whether the regressor matrix was rank-deficient (a minimum-norm solution was taken).
    ///
    /// ```
    /// # use gpc_core::{FitReport, SolverUsed};
    /// let r = FitReport { windows: 100, n_regressors: 10, rank: 8, condition_estimate: 10.0,
    ///     solver: SolverUsed::CompleteOrthogonal, residual_rms: vec![0.0], fit: vec![1.0], ridge: 0.0 };
    /// assert!(r.rank_deficient());
    /// ```
    #[must_use]
    pub fn rank_deficient(&self) -> bool {
        self.rank < self.n_regressors
    }
}

/// Descriptive metadata carried with a model: channel names and the sample period. Empty
/// lists mean unnamed channels.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ModelMetadata {
    /// One name per output (or none).
    #[serde(default)]
    pub output_names: Vec<String>,
    /// One name per control (or none).
    #[serde(default)]
    pub control_names: Vec<String>,
    /// One name per disturbance (or none).
    #[serde(default)]
    pub disturbance_names: Vec<String>,
    /// Sample period of the data the model describes (s), if known.
    #[serde(default)]
    pub sample_time_s: Option<f64>,
}

/// Coefficients of an ARX model, one matrix per lag (the input to
/// [`ArxModel::from_coefficients`]).
#[derive(Debug, Clone, PartialEq)]
pub struct ArxCoefficients {
    /// `α₁ … α_p`, each `m × m`.
    pub alpha: Vec<Mat<f64>>,
    /// `β₀ … β_p`, each `m × r_c` (`β₀ = 0` when there is no direct feed-through).
    pub beta: Vec<Mat<f64>>,
    /// `γ₀ … γ_p`, each `m × r_d`; empty for an implicit-disturbance model.
    pub gamma: Vec<Mat<f64>>,
    /// `η₁ … η_p`, each `m × (r_c·m_c)`; empty for a linear model.
    pub eta: Vec<Mat<f64>>,
    /// Coupling outputs `y_c` of the bilinear terms; empty for a linear model.
    pub coupling: Vec<usize>,
    /// Constant term per output (intercept from mean removal), length `m`; zeros if none.
    pub offset: Vec<f64>,
}

/// An ARX model (`docs/design.md` §5.1, §5.4):
/// `y(t) = c + Σᵢ₌₁..ₚ αᵢ y(t−i) + Σᵢ₌₀..ₚ βᵢ u(t−i) + Σᵢ₌₀..ₚ γᵢ d(t−i) + Σᵢ₌₁..ₚ ηᵢ w(t−i)`,
/// `w = u ⊗ y_c`.
#[derive(Debug, Clone, PartialEq)]
pub struct ArxModel {
    pub(crate) alpha: LagBlocks,
    pub(crate) beta: LagBlocks,
    pub(crate) gamma: LagBlocks,
    pub(crate) eta: LagBlocks,
    pub(crate) coupling: Vec<usize>,
    pub(crate) offset: Vec<f64>,
    pub(crate) fit: Option<FitReport>,
    pub(crate) metadata: ModelMetadata,
}

/// One coefficient family (`α`, `β`, `γ` or `η`): its per-lag `rows × width` blocks side
/// by side in one matrix, block `i` in columns `i·width .. (i + 1)·width`. One allocation
/// per family instead of one per lag: a report-size fit builds 26 blocks, and their
/// aligned allocations and frees were 2–3 µs of it.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct LagBlocks {
    all: Mat<f64>,
    width: usize,
    lags: usize,
}

impl LagBlocks {
    /// `lags` zero blocks of `rows × width`.
    pub(crate) fn zeros(rows: usize, width: usize, lags: usize) -> Self {
        Self {
            all: Mat::zeros(rows, width * lags),
            width,
            lags,
        }
    }

    /// The blocks of `mats`, all `rows × width` (checked by the caller).
    fn from_blocks(mats: &[Mat<f64>], rows: usize, width: usize) -> Self {
        let mut out = Self::zeros(rows, width, mats.len());
        for (i, m) in mats.iter().enumerate() {
            out.block_mut(i).copy_from(m);
        }
        out
    }

    /// Number of lags (blocks); 0 for an absent family.
    pub(crate) fn len(&self) -> usize {
        self.lags
    }

    /// Whether the family is absent (no blocks).
    pub(crate) fn is_empty(&self) -> bool {
        self.lags == 0
    }

    /// Columns of each block.
    pub(crate) fn width(&self) -> usize {
        self.width
    }

    /// Block `i`, if there is one.
    pub(crate) fn get(&self, i: usize) -> Option<MatRef<'_, f64>> {
        (i < self.lags).then(|| self.all.as_ref().subcols(i * self.width, self.width))
    }

    /// Block `i`.
    ///
    /// # Panics
    /// If `i ≥ len()`.
    pub(crate) fn block(&self, i: usize) -> MatRef<'_, f64> {
        self.get(i).expect("lag block index in range")
    }

    /// Block `i`, writable.
    pub(crate) fn block_mut(&mut self, i: usize) -> MatMut<'_, f64> {
        assert!(i < self.lags, "lag block index in range");
        self.all.as_mut().subcols_mut(i * self.width, self.width)
    }

    /// The blocks in lag order.
    pub(crate) fn iter(&self) -> impl Iterator<Item = MatRef<'_, f64>> {
        (0..self.lags).map(|i| self.block(i))
    }
}

fn coef_error(reason: String) -> IdentificationError {
    IdentificationError::InvalidSpec {
        field: "coefficients",
        reason,
    }
}

impl ArxModel {
    /// Builds a model from its coefficients, checking every shape.
    ///
    /// ```
    /// use faer::mat;
    /// use gpc_core::{ArxCoefficients, ArxModel};
    /// // The scalar oracle of docs/design.md §15.1.
    /// let model = ArxModel::from_coefficients(ArxCoefficients {
    ///     alpha: vec![mat![[1.5]], mat![[-0.7]]],
    ///     beta: vec![mat![[0.5]], mat![[1.0]], mat![[0.25]]],
    ///     gamma: vec![], eta: vec![], coupling: vec![], offset: vec![0.0],
    /// })?;
    /// assert_eq!(model.order(), 2);
    /// # Ok::<(), gpc_core::IdentificationError>(())
    /// ```
    ///
    /// # Errors
    /// [`IdentificationError::InvalidOrder`] for no `α`, otherwise
    /// [`IdentificationError::InvalidSpec`] naming the mismatched matrix.
    pub fn from_coefficients(c: ArxCoefficients) -> Result<Self, IdentificationError> {
        let p = c.alpha.len();
        if p == 0 {
            return Err(IdentificationError::InvalidOrder { order: 0 });
        }
        let m = c.alpha[0].nrows();
        if m == 0 {
            return Err(coef_error("α has no rows".into()));
        }
        if c.beta.len() != p + 1 {
            return Err(coef_error(format!(
                "{} β matrices given, order {p} needs {}",
                c.beta.len(),
                p + 1
            )));
        }
        let rc = c.beta[0].ncols();
        let rd = c.gamma.first().map_or(0, Mat::ncols);
        if !c.gamma.is_empty() && c.gamma.len() != p + 1 {
            return Err(coef_error(format!(
                "{} γ matrices given, order {p} needs {}",
                c.gamma.len(),
                p + 1
            )));
        }
        if let Some(&o) = c.coupling.iter().find(|&&o| o >= m) {
            return Err(coef_error(format!("coupling output {o} ≥ m = {m}")));
        }
        let nw = rc * c.coupling.len();
        if (c.coupling.is_empty() && !c.eta.is_empty())
            || (!c.coupling.is_empty() && c.eta.len() != p)
        {
            return Err(coef_error(format!(
                "{} η matrices for {} coupling outputs at order {p}",
                c.eta.len(),
                c.coupling.len()
            )));
        }
        let check = |name: &str, mats: &[Mat<f64>], cols: usize| {
            for (i, mat) in mats.iter().enumerate() {
                if mat.nrows() != m || mat.ncols() != cols {
                    return Err(coef_error(format!(
                        "{name}[{i}] is {}×{}, expected {m}×{cols}",
                        mat.nrows(),
                        mat.ncols()
                    )));
                }
                if let Some(v) = mat
                    .col_iter()
                    .flat_map(|col| col.iter().copied())
                    .find(|v| !v.is_finite())
                {
                    return Err(coef_error(format!(
                        "{name}[{i}] holds the non-finite value {v}"
                    )));
                }
            }
            Ok(())
        };
        check("alpha", &c.alpha, m)?;
        check("beta", &c.beta, rc)?;
        check("gamma", &c.gamma, rd)?;
        check("eta", &c.eta, nw)?;
        if c.offset.len() != m || c.offset.iter().any(|v| !v.is_finite()) {
            return Err(coef_error(format!("offset must hold {m} finite values")));
        }
        Ok(Self {
            alpha: LagBlocks::from_blocks(&c.alpha, m, m),
            beta: LagBlocks::from_blocks(&c.beta, m, rc),
            gamma: LagBlocks::from_blocks(&c.gamma, m, rd),
            eta: LagBlocks::from_blocks(&c.eta, m, nw),
            coupling: c.coupling,
            offset: c.offset,
            fit: None,
            metadata: ModelMetadata::default(),
        })
    }

    /// Attaches channel names and the sample period.
    ///
    /// ```
    /// use faer::mat;
    /// use gpc_core::{ArxCoefficients, ArxModel, ModelMetadata};
    /// let model = ArxModel::from_coefficients(ArxCoefficients {
    ///     alpha: vec![mat![[0.5]]], beta: vec![mat![[0.0]], mat![[1.0]]],
    ///     gamma: vec![], eta: vec![], coupling: vec![], offset: vec![0.0],
    /// })?
    /// .with_metadata(ModelMetadata { output_names: vec!["accel_mps2".into()], sample_time_s: Some(0.01), ..Default::default() })?;
    /// assert_eq!(model.metadata().sample_time_s, Some(0.01));
    /// # Ok::<(), gpc_core::IdentificationError>(())
    /// ```
    ///
    /// # Errors
    /// A name list whose length is neither 0 nor the channel count, or a sample period
    /// that is not finite and positive.
    pub fn with_metadata(mut self, metadata: ModelMetadata) -> Result<Self, IdentificationError> {
        for (what, names, n) in [
            ("output_names", &metadata.output_names, self.n_outputs()),
            ("control_names", &metadata.control_names, self.n_controls()),
            (
                "disturbance_names",
                &metadata.disturbance_names,
                self.n_disturbances(),
            ),
        ] {
            if !names.is_empty() && names.len() != n {
                return Err(coef_error(format!(
                    "{what} has {} names for {n} channels",
                    names.len()
                )));
            }
        }
        if let Some(dt) = metadata.sample_time_s
            && !(dt.is_finite() && dt > 0.0)
        {
            return Err(coef_error(format!(
                "sample_time_s must be finite and > 0, got {dt}"
            )));
        }
        self.metadata = metadata;
        Ok(self)
    }

    /// Channel names and sample period.
    #[must_use]
    pub fn metadata(&self) -> &ModelMetadata {
        &self.metadata
    }

    /// ARX order `p`.
    #[must_use]
    pub fn order(&self) -> usize {
        self.alpha.len()
    }

    /// Number of outputs `m`.
    #[must_use]
    pub fn n_outputs(&self) -> usize {
        self.offset.len()
    }

    /// Number of controls `r_c`.
    #[must_use]
    pub fn n_controls(&self) -> usize {
        self.beta.width()
    }

    /// Number of measured disturbances `r_d` (0 for an implicit-disturbance model).
    #[must_use]
    pub fn n_disturbances(&self) -> usize {
        if self.gamma.is_empty() {
            0
        } else {
            self.gamma.width()
        }
    }

    /// Coupling outputs of the bilinear terms (empty for a linear model).
    #[must_use]
    pub fn coupling(&self) -> &[usize] {
        &self.coupling
    }

    /// Whether the model has bilinear terms.
    #[must_use]
    pub fn is_bilinear(&self) -> bool {
        !self.coupling.is_empty()
    }

    /// `αᵢ` (`m × m`), `i ∈ 1..=p`.
    ///
    /// # Panics
    /// If `i` is outside `1..=p`.
    #[must_use]
    pub fn alpha(&self, i: usize) -> MatRef<'_, f64> {
        assert!(
            (1..=self.order()).contains(&i),
            "α index {i} outside 1..={}",
            self.order()
        );
        self.alpha.block(i - 1)
    }

    /// `βᵢ` (`m × r_c`), `i ∈ 0..=p`.
    ///
    /// # Panics
    /// If `i > p`.
    #[must_use]
    pub fn beta(&self, i: usize) -> MatRef<'_, f64> {
        self.beta.block(i)
    }

    /// `γᵢ` (`m × r_d`), `i ∈ 0..=p`; `None` for an implicit-disturbance model.
    ///
    /// # Panics
    /// If `i > p`.
    #[must_use]
    pub fn gamma(&self, i: usize) -> Option<MatRef<'_, f64>> {
        assert!(
            i <= self.order(),
            "γ index {i} outside 0..={}",
            self.order()
        );
        self.gamma.get(i)
    }

    /// `ηᵢ` (`m × r_c·m_c`), `i ∈ 1..=p`; `None` for a linear model.
    ///
    /// # Panics
    /// If `i` is outside `1..=p`.
    #[must_use]
    pub fn eta(&self, i: usize) -> Option<MatRef<'_, f64>> {
        assert!(
            (1..=self.order()).contains(&i),
            "η index {i} outside 1..={}",
            self.order()
        );
        self.eta.get(i - 1)
    }

    /// Constant term per output (zero unless identified with mean removal).
    #[must_use]
    pub fn offset(&self) -> &[f64] {
        &self.offset
    }

    /// The fit report, for an identified model.
    #[must_use]
    pub fn fit_report(&self) -> Option<&FitReport> {
        self.fit.as_ref()
    }

    /// System Markov parameters from `u` to `y` (the impulse response `h₀ = β₀`,
    /// `h_k = β_k + Σᵢ αᵢ h_{k−i}`): for a plant `x⁺ = Ax + Bu, y = Cx + Du`, `h₀ = D`,
    /// `h_k = C A^{k−1} B`. Bilinear terms vanish at the origin and are not included.
    ///
    /// ```
    /// use faer::mat;
    /// use gpc_core::{ArxCoefficients, ArxModel};
    /// let model = ArxModel::from_coefficients(ArxCoefficients {
    ///     alpha: vec![mat![[0.5]]], beta: vec![mat![[0.0]], mat![[1.0]]],
    ///     gamma: vec![], eta: vec![], coupling: vec![], offset: vec![0.0],
    /// })?;
    /// let h = model.markov_parameters(4);
    /// assert_eq!(h[3][(0, 0)], 0.25); // C A² B with A = 0.5
    /// # Ok::<(), gpc_core::IdentificationError>(())
    /// ```
    #[must_use]
    pub fn markov_parameters(&self, count: usize) -> Vec<Mat<f64>> {
        impulse_response(&self.alpha, &self.beta, count)
    }

    /// Markov parameters from `d` to `y`, as [`ArxModel::markov_parameters`]; empty for an
    /// implicit-disturbance model.
    ///
    /// ```
    /// use faer::mat;
    /// use gpc_core::{ArxCoefficients, ArxModel};
    /// let model = ArxModel::from_coefficients(ArxCoefficients {
    ///     alpha: vec![mat![[0.5]]], beta: vec![mat![[0.0]], mat![[1.0]]],
    ///     gamma: vec![mat![[2.0]], mat![[0.0]]], eta: vec![], coupling: vec![], offset: vec![0.0],
    /// })?;
    /// assert_eq!(model.disturbance_markov_parameters(2)[1][(0, 0)], 1.0);
    /// # Ok::<(), gpc_core::IdentificationError>(())
    /// ```
    #[must_use]
    pub fn disturbance_markov_parameters(&self, count: usize) -> Vec<Mat<f64>> {
        if self.gamma.is_empty() {
            return Vec::new();
        }
        impulse_response(&self.alpha, &self.gamma, count)
    }

    /// One-step-ahead prediction on new data: row `k ≥ p` is `ŷ(k)` from measured
    /// `y(k−p … k−1)`, `u(k−p … k)` and `d(k−p … k)`; rows `k < p` repeat the measured `y`
    /// (there is no history to predict from).
    ///
    /// # Errors
    /// Shape mismatch or non-finite data, as for identification.
    pub fn predict(&self, data: &Segment<'_>) -> Result<Mat<f64>, IdentificationError> {
        self.evaluate(data, false)
    }

    /// Free-run (multi-step) simulation on new data: rows `k < p` are the measured `y`
    /// (initial conditions); from `k = p` on the model feeds back its own outputs, so only
    /// `u` and `d` drive it.
    ///
    /// ```
    /// use faer::{mat, Mat};
    /// use gpc_core::{ArxCoefficients, ArxModel, Segment};
    /// let model = ArxModel::from_coefficients(ArxCoefficients {
    ///     alpha: vec![mat![[0.5]]], beta: vec![mat![[0.0]], mat![[1.0]]],
    ///     gamma: vec![], eta: vec![], coupling: vec![], offset: vec![0.0],
    /// })?;
    /// let u = Mat::from_fn(4, 1, |k, _| if k == 0 { 1.0 } else { 0.0 });
    /// let y0 = Mat::<f64>::zeros(4, 1);
    /// let y = model.simulate(&Segment::new(u.as_ref(), y0.as_ref()))?;
    /// assert_eq!(y[(3, 0)], 0.25);
    /// # Ok::<(), gpc_core::IdentificationError>(())
    /// ```
    ///
    /// # Errors
    /// Shape mismatch or non-finite data.
    pub fn simulate(&self, data: &Segment<'_>) -> Result<Mat<f64>, IdentificationError> {
        self.evaluate(data, true)
    }

    fn evaluate(
        &self,
        data: &Segment<'_>,
        free_run: bool,
    ) -> Result<Mat<f64>, IdentificationError> {
        let (m, rc, rd) = (self.n_outputs(), self.n_controls(), self.n_disturbances());
        check_experiment(0, data, m, rc, rd)?;
        let p = self.order();
        let len = data.len();
        let mut out = Mat::<f64>::zeros(len, m);
        for k in 0..len.min(p) {
            for a in 0..m {
                out[(k, a)] = data.y[(k, a)];
            }
        }
        let mc = self.coupling.len();
        for k in p..len {
            for a in 0..m {
                let mut acc = self.offset[a];
                for i in 0..=p {
                    let t = k - i;
                    let beta_i = self.beta.block(i);
                    for c in 0..rc {
                        acc += beta_i[(a, c)] * data.u[(t, c)];
                    }
                    if let (Some(d), Some(g)) = (data.d, self.gamma.get(i)) {
                        for c in 0..rd {
                            acc += g[(a, c)] * d[(t, c)];
                        }
                    }
                    if i == 0 {
                        continue;
                    }
                    let past = |b: usize| {
                        if free_run {
                            out[(t, b)]
                        } else {
                            data.y[(t, b)]
                        }
                    };
                    let alpha_i = self.alpha.block(i - 1);
                    for b in 0..m {
                        acc += alpha_i[(a, b)] * past(b);
                    }
                    if let Some(eta) = self.eta.get(i - 1) {
                        for j in 0..rc {
                            for (q, &o) in self.coupling.iter().enumerate() {
                                acc += eta[(a, j * mc + q)] * data.u[(t, j)] * past(o);
                            }
                        }
                    }
                }
                out[(k, a)] = acc;
            }
        }
        Ok(out)
    }
}

fn impulse_response(alpha: &LagBlocks, input: &LagBlocks, count: usize) -> Vec<Mat<f64>> {
    let p = alpha.len();
    let rows = alpha.block(0).nrows();
    let mut h: Vec<Mat<f64>> = Vec::with_capacity(count);
    for k in 0..count {
        let mut hk = input
            .get(k)
            .map(|b| b.to_owned())
            .unwrap_or_else(|| Mat::zeros(rows, input.width()));
        for i in 1..=p.min(k) {
            hk += alpha.block(i - 1) * &h[k - i];
        }
        h.push(hk);
    }
    h
}

/// Format name written into model files.
pub const MODEL_FORMAT: &str = "ridectl.arx-model";
/// Version of the model file format this build writes and reads.
pub const MODEL_FORMAT_VERSION: u32 = 1;

fn to_rows(m: MatRef<'_, f64>) -> Vec<Vec<f64>> {
    (0..m.nrows())
        .map(|i| (0..m.ncols()).map(|j| m[(i, j)]).collect())
        .collect()
}

fn from_rows(name: &str, i: usize, rows: &[Vec<f64>], ncols: usize) -> Result<Mat<f64>, String> {
    if let Some(r) = rows.iter().position(|r| r.len() != ncols) {
        return Err(format!(
            "{name}[{i}] row {r} has {} entries, expected {ncols}",
            rows[r].len()
        ));
    }
    Ok(Mat::from_fn(rows.len(), ncols, |a, b| rows[a][b]))
}

/// The versioned on-disk form of [`ArxModel`]: matrices as row lists.
#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct ArxModelFile {
    format: String,
    version: u32,
    order: usize,
    n_outputs: usize,
    n_controls: usize,
    n_disturbances: usize,
    coupling: Vec<usize>,
    alpha: Vec<Vec<Vec<f64>>>,
    beta: Vec<Vec<Vec<f64>>>,
    gamma: Vec<Vec<Vec<f64>>>,
    eta: Vec<Vec<Vec<f64>>>,
    offset: Vec<f64>,
    fit: Option<FitReport>,
    #[serde(default)]
    metadata: ModelMetadata,
}

impl Serialize for ArxModel {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        ArxModelFile {
            format: MODEL_FORMAT.into(),
            version: MODEL_FORMAT_VERSION,
            order: self.order(),
            n_outputs: self.n_outputs(),
            n_controls: self.n_controls(),
            n_disturbances: self.n_disturbances(),
            coupling: self.coupling.clone(),
            alpha: self.alpha.iter().map(to_rows).collect(),
            beta: self.beta.iter().map(to_rows).collect(),
            gamma: self.gamma.iter().map(to_rows).collect(),
            eta: self.eta.iter().map(to_rows).collect(),
            offset: self.offset.clone(),
            fit: self.fit.clone(),
            metadata: self.metadata.clone(),
        }
        .serialize(s)
    }
}

impl<'de> Deserialize<'de> for ArxModel {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        use serde::de::Error;
        let f = ArxModelFile::deserialize(d)?;
        if f.format != MODEL_FORMAT {
            return Err(D::Error::custom(format!(
                "format is {:?}, expected {MODEL_FORMAT:?}",
                f.format
            )));
        }
        if f.version != MODEL_FORMAT_VERSION {
            return Err(D::Error::custom(format!(
                "model file version {} is not supported (this build reads version {MODEL_FORMAT_VERSION})",
                f.version
            )));
        }
        let (m, rc, rd) = (f.n_outputs, f.n_controls, f.n_disturbances);
        let nw = rc * f.coupling.len();
        let conv = |name: &str, list: &[Vec<Vec<f64>>], cols: usize| {
            list.iter()
                .enumerate()
                .map(|(i, rows)| from_rows(name, i, rows, cols))
                .collect::<Result<Vec<_>, _>>()
                .map_err(D::Error::custom)
        };
        let coefficients = ArxCoefficients {
            alpha: conv("alpha", &f.alpha, m)?,
            beta: conv("beta", &f.beta, rc)?,
            gamma: conv("gamma", &f.gamma, rd)?,
            eta: conv("eta", &f.eta, nw)?,
            coupling: f.coupling,
            offset: f.offset,
        };
        let mut model = ArxModel::from_coefficients(coefficients).map_err(D::Error::custom)?;
        if model.order() != f.order
            || model.n_outputs() != m
            || model.n_controls() != rc
            || model.n_disturbances() != rd
        {
            return Err(D::Error::custom(format!(
                "header says order {} with {m} outputs, {rc} controls, {rd} disturbances; \
                 the matrices give order {} with {} outputs, {} controls, {} disturbances",
                f.order,
                model.order(),
                model.n_outputs(),
                model.n_controls(),
                model.n_disturbances()
            )));
        }
        model.fit = f.fit;
        model.with_metadata(f.metadata).map_err(D::Error::custom)
    }
}
