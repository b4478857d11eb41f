//! Streaming identification: an accumulator of the extended Gram matrix.

use super::data::{Segment, channel_scale, fill_slot};
use super::solve::{self, Solution, cholesky, cholesky_solve, factor_condition, normal_equations};
use super::spec::{ArxSpec, Layout, SolverUsed};
use crate::error::IdentificationError;
use crate::model::ArxModel;
use crate::segment::check_experiment;
use faer::{Mat, MatRef, Side};

/// Relative eigenvalue tolerance of the streaming solver's rank decisions on a Gram
/// matrix: `100·n·ε`, i.e. singular values of `V` below `√(100·n·ε)·σ_max ≈ 1.5e-6·σ_max`
/// (at `n = 100`) count as zero. A Gram matrix carries no information below that level.
fn gram_rank_tol(n: usize) -> f64 {
    100.0 * n as f64 * f64::EPSILON
}

/// Largest `cond(V)` the streaming Cholesky solve accepts before it switches to the
/// truncated eigendecomposition: `cond(VVᵀ) ≤ 1e14`.
const STREAM_COND_LIMIT: f64 = 1e7;

/// Accumulates identification data one block at a time and gives the batch result
/// without storing `V`: memory is `O(n_ext²)` with `n_ext = (p+1)·n_c`.
///
/// With a forgetting factor `λ < 1` every earlier window's weight is multiplied by `λ` at
/// each new sample: the estimate is the exponentially weighted least-squares (recursive
/// least squares) estimate, solved afresh from the weighted information matrix on each
/// [`ArxAccumulator::estimate`] call, so it has no initialisation bias.
///
/// Accuracy is that of the normal equations, `cond(V)²·ε` (no data is kept to refine
/// against); use [`crate::identify`] when QR-grade coefficients are needed.
///
/// ```
/// use faer::Mat;
/// use gpc_core::{identify, ArxAccumulator, ArxSpec, Segment};
/// let u = Mat::from_fn(200, 1, |k, _| ((k * 7919) % 13) as f64 - 6.0);
/// let mut y = Mat::<f64>::zeros(200, 1);
/// for k in 1..200 { y[(k, 0)] = 0.8 * y[(k - 1, 0)] + u[(k - 1, 0)]; }
/// let spec = ArxSpec::new(1, 1, 1);
/// let mut acc = ArxAccumulator::new(spec.clone())?;
/// acc.push(&Segment::new(u.as_ref().subrows(0, 120), y.as_ref().subrows(0, 120)))?;
/// acc.push(&Segment::new(u.as_ref().subrows(120, 80), y.as_ref().subrows(120, 80)))?;
/// let streamed = acc.estimate()?;
/// assert!((streamed.alpha(1)[(0, 0)] - 0.8).abs() < 1e-10);
/// # Ok::<(), gpc_core::IdentificationError>(())
/// ```
#[derive(Debug, Clone)]
pub struct ArxAccumulator {
    spec: ArxSpec,
    layout: Layout,
    forgetting: f64,
    gram: Mat<f64>,
    sums: Vec<f64>,
    weight: f64,
    windows: usize,
    samples: usize,
    chan_sum: Vec<f64>,
    chan_sumsq: Vec<f64>,
    chan_weight: f64,
    history: Vec<f64>,
    filled: usize,
}

impl ArxAccumulator {
    /// An empty accumulator without forgetting.
    ///
    /// ```
    /// use gpc_core::{ArxAccumulator, ArxSpec};
    /// let acc = ArxAccumulator::new(ArxSpec::new(8, 3, 4).disturbances(4))?;
    /// assert_eq!(acc.windows(), 0);
    /// # Ok::<(), gpc_core::IdentificationError>(())
    /// ```
    ///
    /// # Errors
    /// An invalid spec.
    pub fn new(spec: ArxSpec) -> Result<Self, IdentificationError> {
        spec.validate()?;
        let layout = Layout::new(&spec);
        let n_ext = layout.n_ext();
        let nc = layout.nc;
        Ok(Self {
            spec,
            forgetting: 1.0,
            gram: Mat::zeros(n_ext, n_ext),
            sums: vec![0.0; n_ext],
            weight: 0.0,
            windows: 0,
            samples: 0,
            chan_sum: vec![0.0; nc],
            chan_sumsq: vec![0.0; nc],
            chan_weight: 0.0,
            history: vec![0.0; n_ext],
            filled: 0,
            layout,
        })
    }

    /// Sets the forgetting factor `λ ∈ (0, 1]` (1: no forgetting, the default). The
    /// memory is about `1/(1−λ)` samples.
    ///
    /// ```
    /// use gpc_core::{ArxAccumulator, ArxSpec};
    /// let acc = ArxAccumulator::new(ArxSpec::new(2, 1, 1))?.with_forgetting(0.995)?;
    /// # Ok::<(), gpc_core::IdentificationError>(())
    /// ```
    ///
    /// # Errors
    /// [`IdentificationError::InvalidSpec`] for `λ` outside `(0, 1]`.
    pub fn with_forgetting(mut self, lambda: f64) -> Result<Self, IdentificationError> {
        if !(lambda > 0.0 && lambda <= 1.0) {
            return Err(IdentificationError::InvalidSpec {
                field: "forgetting",
                reason: format!("must lie in (0, 1], got {lambda}"),
            });
        }
        self.forgetting = lambda;
        Ok(self)
    }

    /// The spec being identified.
    #[must_use]
    pub fn spec(&self) -> &ArxSpec {
        &self.spec
    }

    /// Regression windows accumulated so far.
    #[must_use]
    pub fn windows(&self) -> usize {
        self.windows
    }

    /// Samples pushed so far.
    #[must_use]
    pub fn samples(&self) -> usize {
        self.samples
    }

    /// Appends a block of samples to the current experiment (the block continues the
    /// previous one in time).
    ///
    /// # Errors
    /// Shape mismatch or a non-finite value; nothing of the block is taken then.
    pub fn push(&mut self, block: &Segment<'_>) -> Result<(), IdentificationError> {
        let s = &self.spec;
        check_experiment(0, block, s.n_outputs, s.n_controls, s.n_disturbances)?;
        let nc = self.layout.nc;
        let n_ext = self.layout.n_ext();
        let lambda = self.forgetting;
        for k in 0..block.len() {
            self.history.copy_within(nc.., 0);
            fill_slot(&self.layout, block, k, &mut self.history[n_ext - nc..]);
            let slot = &self.history[n_ext - nc..];
            for c in 0..nc {
                self.chan_sum[c] = lambda * self.chan_sum[c] + slot[c];
                self.chan_sumsq[c] = lambda * self.chan_sumsq[c] + slot[c] * slot[c];
            }
            self.chan_weight = lambda * self.chan_weight + 1.0;
            self.samples += 1;
            self.filled += 1;
            if self.filled <= self.layout.p {
                continue;
            }
            let x = &self.history;
            for j in 0..n_ext {
                let xj = x[j];
                let col = self.gram.col_mut(j);
                let col = col
                    .try_as_col_major_mut()
                    .expect("owned Mat columns are contiguous");
                let col = col.as_slice_mut();
                for i in j..n_ext {
                    col[i] = lambda * col[i] + x[i] * xj;
                }
            }
            for (s, v) in self.sums.iter_mut().zip(x) {
                *s = lambda * *s + v;
            }
            self.weight = lambda * self.weight + 1.0;
            self.windows += 1;
        }
        Ok(())
    }

    /// Ends the current experiment: the next block starts a new one, and no regression
    /// window straddles the two.
    ///
    /// ```
    /// use gpc_core::{ArxAccumulator, ArxSpec};
    /// let mut acc = ArxAccumulator::new(ArxSpec::new(2, 1, 1))?;
    /// acc.end_experiment();
    /// # Ok::<(), gpc_core::IdentificationError>(())
    /// ```
    pub fn end_experiment(&mut self) {
        self.filled = 0;
    }

    /// Forgets everything accumulated.
    ///
    /// ```
    /// use gpc_core::{ArxAccumulator, ArxSpec};
    /// let mut acc = ArxAccumulator::new(ArxSpec::new(2, 1, 1))?;
    /// acc.reset();
    /// assert_eq!(acc.samples(), 0);
    /// # Ok::<(), gpc_core::IdentificationError>(())
    /// ```
    pub fn reset(&mut self) {
        self.gram.fill(0.0);
        self.sums.iter_mut().for_each(|v| *v = 0.0);
        self.chan_sum.iter_mut().for_each(|v| *v = 0.0);
        self.chan_sumsq.iter_mut().for_each(|v| *v = 0.0);
        self.weight = 0.0;
        self.chan_weight = 0.0;
        self.windows = 0;
        self.samples = 0;
        self.filled = 0;
    }

    /// Solves the accumulated (weighted) normal equations.
    ///
    /// # Errors
    /// Too few windows, or inputs that are not persistently exciting.
    pub fn estimate(&self) -> Result<ArxModel, IdentificationError> {
        let spec = &self.spec;
        let layout = &self.layout;
        let needed = spec.n_regressors();
        if self.windows < needed {
            return Err(IdentificationError::TooFewSamples {
                samples: self.samples,
                experiments: 1,
                windows: self.windows,
                needed,
                needed_samples: needed + spec.order,
                order: spec.order,
            });
        }
        let nc = layout.nc;
        let n_ext = layout.n_ext();
        let scale: Vec<f64> = (0..nc)
            .map(|c| {
                let mean = if spec.remove_mean {
                    self.chan_sum[c] / self.chan_weight
                } else {
                    0.0
                };
                let var = self.chan_sumsq[c] / self.chan_weight - mean * mean;
                channel_scale(spec.scale_channels, var.max(0.0).sqrt())
            })
            .collect();
        let s = |e: usize| scale[e % nc];
        let gram = Mat::from_fn(n_ext, n_ext, |i, j| {
            let v = if i >= j {
                self.gram[(i, j)]
            } else {
                self.gram[(j, i)]
            };
            v / (s(i) * s(j))
        });
        let sums: Vec<f64> = (0..n_ext).map(|e| self.sums[e] / s(e)).collect();
        let ne = normal_equations(layout, gram.as_ref(), &sums, self.weight, spec.remove_mean);
        let shift = spec.ridge * self.weight;
        let n = layout.regressors.len();
        let m = layout.m;
        let chol = cholesky(ne.a_ref(), shift).and_then(|l| {
            let cond = factor_condition(MatRef::from_column_major_slice(&l, n, n));
            (cond.is_finite() && cond <= STREAM_COND_LIMIT).then_some((l, cond))
        });
        let (theta, rank, condition, solver) = if let Some((l, cond)) = chol {
            let mut theta = ne.b.clone();
            cholesky_solve(&l, theta.as_mut());
            (theta, n, cond, SolverUsed::StreamingCholesky)
        } else {
            self.check_excitation(&ne.a_ref().to_owned())?;
            let mut a = ne.a_ref().to_owned();
            for i in 0..n {
                a[(i, i)] += shift;
            }
            let evd =
                a.self_adjoint_eigen(Side::Lower)
                    .map_err(|_| IdentificationError::Numerical {
                        what: "eigendecomposition of the Gram matrix",
                    })?;
            let vals: Vec<f64> = evd.S().column_vector().iter().copied().collect();
            let vmax = vals.iter().copied().fold(0.0, f64::max);
            let tol = gram_rank_tol(n) * vmax;
            let u = evd.U();
            let keep: Vec<usize> = (0..n).filter(|&i| vals[i] > tol).collect();
            let vmin = keep.iter().map(|&i| vals[i]).fold(f64::INFINITY, f64::min);
            let mut theta = Mat::<f64>::zeros(n, m);
            for &i in &keep {
                for a in 0..m {
                    let proj: f64 = (0..n).map(|r| u[(r, i)] * ne.b[(r, a)]).sum::<f64>() / vals[i];
                    for r in 0..n {
                        theta[(r, a)] += u[(r, i)] * proj;
                    }
                }
            }
            (
                theta,
                keep.len(),
                (vmax / vmin).sqrt(),
                SolverUsed::StreamingEigen,
            )
        };
        let rss = (0..m)
            .map(|a| {
                let mut v = ne.yy[a];
                for i in 0..n {
                    v -= 2.0 * theta[(i, a)] * ne.b[(i, a)];
                    for j in 0..n {
                        v += theta[(i, a)] * ne.a_ref()[(i, j)] * theta[(j, a)];
                    }
                }
                v.max(0.0)
            })
            .collect();
        let sol = Solution {
            intercept: solve::intercept(&ne.tgt_mean, &ne.reg_mean, theta.as_ref()),
            theta,
            rss,
            tss: ne.tss,
            rank,
            condition,
            solver,
            windows: self.windows,
            weight: self.weight,
        };
        Ok(super::assemble(spec, layout, &sol, &scale, &vec![0.0; nc]))
    }

    /// Pivoted Cholesky of the input block of the Gram matrix: the columns left when the
    /// remaining diagonal falls below tolerance are the dependent inputs.
    fn check_excitation(&self, a: &Mat<f64>) -> Result<(), IdentificationError> {
        let layout = &self.layout;
        let cols: Vec<usize> = (0..layout.regressors.len())
            .filter(|&j| layout.is_input(layout.lag_channel(layout.regressors[j]).1))
            .collect();
        let k = cols.len();
        let mut g = Mat::from_fn(k, k, |i, j| a[(cols[i], cols[j])]);
        let mut order: Vec<usize> = (0..k).collect();
        let dmax = (0..k).map(|i| g[(i, i)]).fold(0.0, f64::max);
        let tol = gram_rank_tol(k) * dmax;
        let mut rank = 0;
        while rank < k {
            let (piv, dpiv) =
                (rank..k)
                    .map(|i| (i, g[(i, i)]))
                    .fold(
                        (rank, f64::NEG_INFINITY),
                        |b, c| if c.1 > b.1 { c } else { b },
                    );
            if dpiv.is_nan() || dpiv <= tol {
                break;
            }
            // Symmetric swap of rows/columns `rank` and `piv`.
            for j in 0..k {
                let t = g[(rank, j)];
                g[(rank, j)] = g[(piv, j)];
                g[(piv, j)] = t;
            }
            for i in 0..k {
                let t = g[(i, rank)];
                g[(i, rank)] = g[(i, piv)];
                g[(i, piv)] = t;
            }
            order.swap(rank, piv);
            let d = g[(rank, rank)].sqrt();
            for i in rank + 1..k {
                g[(i, rank)] /= d;
            }
            for j in rank + 1..k {
                for i in j..k {
                    let v = g[(i, rank)] * g[(j, rank)];
                    g[(i, j)] -= v;
                    g[(j, i)] = g[(i, j)];
                }
            }
            rank += 1;
        }
        if rank == k {
            return Ok(());
        }
        let mut channels = Vec::new();
        for &i in &order[rank..] {
            let ch = layout.channel(layout.lag_channel(layout.regressors[cols[i]]).1);
            if !channels.contains(&ch) {
                channels.push(ch);
            }
        }
        Err(IdentificationError::InsufficientExcitation {
            channels,
            rank,
            needed: k,
        })
    }
}
