//! What to identify: the ARX structure and the least-squares options.

use crate::error::{Channel, IdentificationError};
use serde::{Deserialize, Serialize};

/// How the least-squares problem `Y = Θ V` is solved.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum LstsqMethod {
    /// Gram (normal-equation) fast path with iterative refinement when the condition
    /// estimate shows it meets the QR-grade bound, otherwise column-pivoted QR
    /// (`docs/design.md` §5.3).
    #[default]
    Auto,
    /// Always column-pivoted QR (with a complete orthogonal decomposition when rank-deficient).
    Qr,
}

pub use crate::model::SolverUsed;

/// The ARX structure to identify and the numerical options.
///
/// The model is (`docs/design.md` §5.1, §5.4)
///
/// `y(t) = Σᵢ₌₁..ₚ αᵢ y(t−i) + Σᵢ₌₀..ₚ βᵢ u(t−i) + Σᵢ₌₀..ₚ γᵢ d(t−i) + Σᵢ₌₁..ₚ ηᵢ w(t−i)`,
/// with `w = u ⊗ y_c` (numpy.kron order: `[u₀·y_c; u₁·y_c; …]`) over the coupling outputs
/// `y_c`. `β₀` and `γ₀` can be switched off.
///
/// Build it with [`ArxSpec::new`] and the chained setters; every default is documented on
/// its setter.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ArxSpec {
    /// ARX order `p` (number of past samples), ≥ 1.
    pub order: usize,
    /// Number of measured outputs `m`.
    pub n_outputs: usize,
    /// Number of control commands `r_c`.
    pub n_controls: usize,
    /// Number of measured disturbances `r_d` (0: implicit-disturbance model).
    pub n_disturbances: usize,
    /// Whether `β₀` (direct feed-through of `u(t)` to `y(t)`) is estimated. Default `true`.
    pub direct_control: bool,
    /// Whether `γ₀` (direct feed-through of `d(t)` to `y(t)`) is estimated. Default `true`
    /// (`docs/design.md` §5.1).
    pub direct_disturbance: bool,
    /// Outputs coupled with the controls in the bilinear terms `w = u ⊗ y_c`; empty for a
    /// linear model. Default empty.
    pub bilinear_outputs: Vec<usize>,
    /// Ridge weight `λ ≥ 0`, dimensionless: the solved problem is
    /// `min ‖Y − ΘV‖² + λ·N·‖Θ̃‖²` on the internally scaled channels, with `N` the number
    /// of regression windows. Default `0` (`docs/design.md` §5.3: never a silent default).
    pub ridge: f64,
    /// Fit an intercept by centring every regressor and target over the regression windows.
    /// The intercept is kept as the model's `offset`. Default `false` (the report's signals
    /// are deviations from static equilibrium).
    pub remove_mean: bool,
    /// Scale every channel to unit RMS before solving, rounded to the nearest power of two
    /// so that the scaling is exact in floating point: coefficients are returned unscaled,
    /// predictions do not change. Default `true`.
    pub scale_channels: bool,
    /// Least-squares method. Default [`LstsqMethod::Auto`].
    pub method: LstsqMethod,
    /// Relative rank tolerance: a pivot `|R_kk| ≤ rank_rtol·|R_00|` of the column-pivoted
    /// QR of the scaled `Vᵀ` counts as zero. Default `1e-11`: well below `1/cond` of the
    /// ill-conditioned but full-rank data a user may have (up to 1e10), well above the
    /// `≈ 1e-15` left by rounding in exactly dependent lagged outputs.
    pub rank_rtol: f64,
    /// Largest estimated `cond(V)` for which the Gram fast path is used. Default `3e4`:
    /// one refinement step leaves about `(cond(V)²·ε)²` of the normal-equation error,
    /// within the QR-grade bound `10·cond(V)·ε·‖Θ‖` up to a true `cond(V)` of about
    /// `3e5`, so the result is QR grade even when the estimate (a lower bound) falls
    /// short by a factor 10.
    pub gram_cond_limit: f64,
}

impl ArxSpec {
    /// A linear ARX spec of order `p` with `n_outputs` outputs, `n_controls` controls, no
    /// disturbances and every default.
    ///
    /// ```
    /// use gpc_core::ArxSpec;
    /// let spec = ArxSpec::new(8, 3, 4).disturbances(4);
    /// assert_eq!(spec.n_regressors(), 96); // the report's explicit model (docs/design.md §5.2)
    /// ```
    #[must_use]
    pub fn new(order: usize, n_outputs: usize, n_controls: usize) -> Self {
        Self {
            order,
            n_outputs,
            n_controls,
            n_disturbances: 0,
            direct_control: true,
            direct_disturbance: true,
            bilinear_outputs: Vec::new(),
            ridge: 0.0,
            remove_mean: false,
            scale_channels: true,
            method: LstsqMethod::Auto,
            rank_rtol: 1e-11,
            gram_cond_limit: 3e4,
        }
    }

    /// Sets the number of measured disturbances.
    #[must_use]
    pub fn disturbances(mut self, n: usize) -> Self {
        self.n_disturbances = n;
        self
    }

    /// Sets whether `β₀` is estimated.
    #[must_use]
    pub fn direct_control(mut self, on: bool) -> Self {
        self.direct_control = on;
        self
    }

    /// Sets whether `γ₀` is estimated.
    #[must_use]
    pub fn direct_disturbance(mut self, on: bool) -> Self {
        self.direct_disturbance = on;
        self
    }

    /// Makes the model bilinear with the given coupling outputs (`S_c` of `docs/design.md` §5.4).
    #[must_use]
    pub fn bilinear(mut self, coupling_outputs: Vec<usize>) -> Self {
        self.bilinear_outputs = coupling_outputs;
        self
    }

    /// Sets the ridge weight (see [`ArxSpec::ridge`]).
    #[must_use]
    pub fn ridge(mut self, lambda: f64) -> Self {
        self.ridge = lambda;
        self
    }

    /// Sets mean removal (see [`ArxSpec::remove_mean`]).
    #[must_use]
    pub fn remove_mean(mut self, on: bool) -> Self {
        self.remove_mean = on;
        self
    }

    /// Sets channel scaling (see [`ArxSpec::scale_channels`]).
    #[must_use]
    pub fn scale_channels(mut self, on: bool) -> Self {
        self.scale_channels = on;
        self
    }

    /// Sets the least-squares method.
    #[must_use]
    pub fn method(mut self, method: LstsqMethod) -> Self {
        self.method = method;
        self
    }

    /// Sets the relative rank tolerance (see [`ArxSpec::rank_rtol`]).
    #[must_use]
    pub fn rank_rtol(mut self, rtol: f64) -> Self {
        self.rank_rtol = rtol;
        self
    }

    /// Number of bilinear product channels `r_c · m_c`.
    #[must_use]
    pub fn n_bilinear(&self) -> usize {
        self.n_controls * self.bilinear_outputs.len()
    }

    /// Number of signal channels in one time slot: `r_c + r_d + m + r_c·m_c`.
    #[must_use]
    pub fn n_channels(&self) -> usize {
        self.n_controls + self.n_disturbances + self.n_outputs + self.n_bilinear()
    }

    /// Number of regressors `n_V` (rows of `V`, unknowns per output).
    #[must_use]
    pub fn n_regressors(&self) -> usize {
        let direct = if self.direct_control {
            self.n_controls
        } else {
            0
        } + if self.direct_disturbance {
            self.n_disturbances
        } else {
            0
        };
        direct + self.order * self.n_channels()
    }

    /// Checks every field.
    ///
    /// # Errors
    /// [`IdentificationError::InvalidOrder`] for `p = 0`, otherwise
    /// [`IdentificationError::InvalidSpec`] naming the field.
    pub fn validate(&self) -> Result<(), IdentificationError> {
        let bad = |field, reason: &str| {
            Err(IdentificationError::InvalidSpec {
                field,
                reason: reason.to_owned(),
            })
        };
        if self.order == 0 {
            return Err(IdentificationError::InvalidOrder { order: self.order });
        }
        if self.n_outputs == 0 {
            return bad("n_outputs", "must be at least 1");
        }
        if self.n_controls == 0 {
            return bad("n_controls", "must be at least 1");
        }
        if let Some(&o) = self.bilinear_outputs.iter().find(|&&o| o >= self.n_outputs) {
            return Err(IdentificationError::InvalidSpec {
                field: "bilinear_outputs",
                reason: format!(
                    "names output {o}, but there are only {} outputs",
                    self.n_outputs
                ),
            });
        }
        let mut sorted = self.bilinear_outputs.clone();
        sorted.sort_unstable();
        sorted.dedup();
        if sorted.len() != self.bilinear_outputs.len() {
            return bad("bilinear_outputs", "lists an output twice");
        }
        if !(self.ridge.is_finite() && self.ridge >= 0.0) {
            return bad("ridge", "must be finite and ≥ 0");
        }
        if !(self.rank_rtol.is_finite() && self.rank_rtol > 0.0 && self.rank_rtol < 1.0) {
            return bad("rank_rtol", "must lie in (0, 1)");
        }
        if !(self.gram_cond_limit.is_finite() && self.gram_cond_limit >= 1.0) {
            return bad("gram_cond_limit", "must be finite and ≥ 1");
        }
        Ok(())
    }
}

/// Where each slot of the extended regressor lives. Internal layout:
///
/// channels in one time slot are `[u (r_c), d (r_d), y (m), w (r_c·m_c)]`; the extended
/// vector of window `k` is `[z(k−p); …; z(k−1); z(k)]`, oldest first, so that it is a
/// strided view of the interleaved data; regressors are every channel at lags 1..p plus
/// `u(k)` (if `β₀`) and `d(k)` (if `γ₀`); targets are `y(k)`.
#[derive(Debug, Clone)]
pub(crate) struct Layout {
    pub p: usize,
    pub m: usize,
    pub rc: usize,
    pub rd: usize,
    pub coupling: Vec<usize>,
    /// channels per time slot
    pub nc: usize,
    /// extended index of every regressor, in the order of `V`'s rows (docs/design.md §5.2)
    pub regressors: Vec<usize>,
    /// extended index of every target (y(k))
    pub targets: Vec<usize>,
    /// `regressors` as runs `(first extended index, length)` of consecutive indices, so
    /// that gathers from the extended Gram are slice copies
    pub regressor_runs: Vec<(usize, usize)>,
    /// Positions in `regressors`, ordered by extended index: the order the Gram path
    /// factors in (see [`Layout::gram_regressors`])
    pub gram_order: Vec<usize>,
    /// [`Layout::gram_regressors`] as runs, like `regressor_runs`
    pub gram_runs: Vec<(usize, usize)>,
}

impl Layout {
    pub fn new(spec: &ArxSpec) -> Self {
        let (p, m, rc, rd) = (
            spec.order,
            spec.n_outputs,
            spec.n_controls,
            spec.n_disturbances,
        );
        let nc = spec.n_channels();
        let ext = |lag: usize, c: usize| (p - lag) * nc + c;
        let mut regressors = Vec::with_capacity(spec.n_regressors());
        if spec.direct_control {
            regressors.extend((0..rc).map(|c| ext(0, c)));
        }
        if spec.direct_disturbance {
            regressors.extend((0..rd).map(|c| ext(0, rc + c)));
        }
        for lag in 1..=p {
            regressors.extend((0..nc).map(|c| ext(lag, c)));
        }
        let targets = (0..m).map(|a| ext(0, rc + rd + a)).collect();
        let regressor_runs = runs(regressors.iter().copied());
        // The regressors are the newest block's (n₀ of them) and then one block of n_c per
        // lag 1..p, each block in ascending extended index: ascending overall is the
        // blocks in reverse (no sort, which cost about a microsecond a fit).
        let n0 = regressors.len() - p * nc;
        let gram_order: Vec<usize> = (1..=p)
            .rev()
            .flat_map(|lag| n0 + (lag - 1) * nc..n0 + lag * nc)
            .chain(0..n0)
            .collect();
        debug_assert!(
            gram_order
                .windows(2)
                .all(|w| regressors[w[0]] < regressors[w[1]])
        );
        let gram_runs = runs(gram_order.iter().map(|&j| regressors[j]));
        Self {
            p,
            m,
            rc,
            rd,
            coupling: spec.bilinear_outputs.clone(),
            nc,
            regressors,
            targets,
            regressor_runs,
            gram_order,
            gram_runs,
        }
    }

    /// Extended index of every regressor in the Gram path's order, ascending.
    ///
    /// In that order the regressor Gram's lower triangle lies in the extended Gram's lower
    /// block triangle, the part [`crate::kernels::gram::accumulate`] writes, and the targets
    /// (`y(k)`, the newest block) come after every regressor. With the default spec
    /// (`β₀`, `γ₀`, no bilinear terms) the regressors are exactly the extended indices
    /// `0..n_V` and the targets `n_V..n_ext`: the extended Gram's first `n_V` columns are
    /// then the regressor Gram with the targets' cross products as extra rows, factored
    /// where they are (see [`Layout::gram_in_place`]).
    pub fn gram_regressors(&self) -> impl ExactSizeIterator<Item = usize> + '_ {
        self.gram_order.iter().map(|&j| self.regressors[j])
    }

    /// Whether the Gram path can factor the extended Gram in place (see
    /// [`Layout::gram_regressors`]).
    pub fn gram_in_place(&self) -> bool {
        let n = self.regressors.len();
        self.gram_regressors().eq(0..n) && self.targets.iter().copied().eq(n..self.n_ext())
    }

    /// Number of entries of the extended vector.
    pub fn n_ext(&self) -> usize {
        self.nc * (self.p + 1)
    }

    /// (lag, channel-in-slot) of an extended index.
    pub fn lag_channel(&self, ext: usize) -> (usize, usize) {
        (self.p - ext / self.nc, ext % self.nc)
    }

    /// The user-facing channel of a channel-in-slot index.
    pub fn channel(&self, c: usize) -> Channel {
        let (rc, rd, m) = (self.rc, self.rd, self.m);
        if c < rc {
            Channel::Control(c)
        } else if c < rc + rd {
            Channel::Disturbance(c - rc)
        } else if c < rc + rd + m {
            Channel::Output(c - rc - rd)
        } else {
            let k = c - rc - rd - m;
            let mc = self.coupling.len();
            Channel::Bilinear {
                control: k / mc,
                output: self.coupling[k % mc],
            }
        }
    }

    /// Whether a channel-in-slot index is an input (u, d, w) rather than an output.
    pub fn is_input(&self, c: usize) -> bool {
        let y0 = self.rc + self.rd;
        !(y0..y0 + self.m).contains(&c)
    }
}

/// Consecutive indices as runs `(first, length)`.
fn runs(indices: impl Iterator<Item = usize>) -> Vec<(usize, usize)> {
    let mut runs: Vec<(usize, usize)> = Vec::new();
    for e in indices {
        match runs.last_mut() {
            Some((start, len)) if *start + *len == e => *len += 1,
            _ => runs.push((e, 1)),
        }
    }
    runs
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `gram::accumulate` writes only the extended Gram's lower block triangle. The
    /// regressor Gram's lower triangle (in the Gram path's order) and the targets' cross
    /// products come from there only if that order never puts a regressor in an older
    /// block than one before it and the targets are in the newest block. The default
    /// spec, and only it here, is factored in place.
    #[test]
    fn gram_order_is_ascending_and_in_place_only_for_the_contiguous_layout() {
        for (direct_u, direct_d, rd, bilinear, in_place) in [
            (true, true, 2, vec![], true),
            (true, true, 0, vec![], true),
            (false, true, 2, vec![0], false),
            (true, false, 1, vec![1, 0], false),
            (true, true, 1, vec![1], false),
            (false, false, 0, vec![], false),
        ] {
            let spec = ArxSpec::new(3, 2, 2)
                .disturbances(rd)
                .direct_control(direct_u)
                .direct_disturbance(direct_d)
                .bilinear(bilinear);
            let layout = Layout::new(&spec);
            let order: Vec<usize> = layout.gram_regressors().collect();
            assert!(order.windows(2).all(|w| w[0] < w[1]), "{order:?}");
            let mut sorted = layout.regressors.clone();
            sorted.sort_unstable();
            assert_eq!(order, sorted);
            let block = |e: usize| e / layout.nc;
            assert!(layout.targets.iter().all(|&t| block(t) == layout.p));
            assert_eq!(layout.gram_in_place(), in_place, "{order:?}");
        }
    }
}
