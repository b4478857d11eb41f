//! Identification of ARX / observer Markov parameter models by least squares
//! (`docs/design.md` §5, in particular §5.1 and §5.3).

pub(crate) mod data;
mod scratch;
pub(crate) mod solve;
pub(crate) mod spec;
mod stream;

pub use data::Segment;
pub use spec::{ArxSpec, LstsqMethod, SolverUsed};
pub use stream::ArxAccumulator;

use crate::error::IdentificationError;
use crate::model::{ArxModel, FitReport, LagBlocks};
use spec::Layout;

/// Identifies an ARX model from one or more experiments.
///
/// Every experiment contributes its own regression windows `k = p … L−1`. The
/// least-squares problem is solved by the Gram fast path when its condition estimate
/// allows (iterative refinement on the data makes it QR-grade), otherwise by
/// column-pivoted QR; rank-deficient regressors (an order above what noise-free data
/// needs) give the minimum-norm solution with the rank in the fit report.
///
/// ```
/// use faer::Mat;
/// use gpc_core::{identify, ArxSpec, Segment};
/// // The identification oracle of docs/design.md §15.1.
/// let u = Mat::from_fn(7, 1, |k, _| [1.0, -1.0, 2.0, 0.0, 1.0, -2.0, 1.0][k]);
/// let y = Mat::from_fn(7, 1, |k, _| [0.5, 1.25, 1.775, 3.5375, 5.06375, 5.119375, 2.8844375][k]);
/// let model = identify(&ArxSpec::new(2, 1, 1), &[Segment::new(u.as_ref(), y.as_ref())])?;
/// assert!((model.alpha(1)[(0, 0)] - 1.5).abs() < 1e-12);
/// assert!((model.beta(2)[(0, 0)] - 0.25).abs() < 1e-12);
/// # Ok::<(), gpc_core::IdentificationError>(())
/// ```
///
/// # Errors
/// An invalid spec, a shape mismatch, too few samples, a non-finite value (naming the
/// array, experiment, row and column) or inputs that are not persistently exciting.
pub fn identify(
    spec: &ArxSpec,
    experiments: &[Segment<'_>],
) -> Result<ArxModel, IdentificationError> {
    let layout = Layout::new(spec);
    let prep = data::prepare(spec, &layout, experiments)?;
    let sol = solve::solve(spec, &layout, &prep);
    scratch::give(prep.z);
    let sol = sol?;
    Ok(assemble(spec, &layout, &sol, &prep.scale, &prep.mean))
}

/// Turns a solution in scaled coordinates into an [`ArxModel`] in the data's units.
pub(crate) fn assemble(
    spec: &ArxSpec,
    layout: &Layout,
    sol: &solve::Solution,
    scale: &[f64],
    mean: &[f64],
) -> ArxModel {
    let (p, m, rc, rd) = (layout.p, layout.m, layout.rc, layout.rd);
    let nw = spec.n_bilinear();
    let y0 = rc + rd;
    let mut alpha = LagBlocks::zeros(m, m, p);
    let mut beta = LagBlocks::zeros(m, rc, p + 1);
    let mut gamma = LagBlocks::zeros(m, rd, if rd > 0 { p + 1 } else { 0 });
    let mut eta = LagBlocks::zeros(m, nw, if nw > 0 { p } else { 0 });
    // Regressor by regressor, its (lag, channel) found once (an integer division) and its
    // scale's inverse once: a power of two, so the product equals the quotient exactly.
    let mut off: Vec<f64> = (0..m)
        .map(|a| mean[y0 + a] + scale[y0 + a] * sol.intercept[a])
        .collect();
    for (j, &e) in layout.regressors.iter().enumerate() {
        let (lag, c) = layout.lag_channel(e);
        let inv_scale = 1.0 / scale[c];
        for a in 0..m {
            let coef = scale[y0 + a] * sol.theta[(j, a)] * inv_scale;
            off[a] -= coef * mean[c];
            if c < rc {
                beta.block_mut(lag)[(a, c)] = coef;
            } else if c < y0 {
                gamma.block_mut(lag)[(a, c - rc)] = coef;
            } else if c < y0 + m {
                alpha.block_mut(lag - 1)[(a, c - y0)] = coef;
            } else {
                eta.block_mut(lag - 1)[(a, c - y0 - m)] = coef;
            }
        }
    }
    let offset = if spec.remove_mean { off } else { vec![0.0; m] };
    let weight = sol.weight;
    let residual_rms = (0..m)
        .map(|a| scale[y0 + a] * (sol.rss[a] / weight).sqrt())
        .collect();
    let fit = (0..m)
        .map(|a| {
            if sol.tss[a] > 0.0 {
                1.0 - (sol.rss[a] / sol.tss[a]).sqrt()
            } else if sol.rss[a] == 0.0 {
                1.0
            } else {
                // A constant output that is not fitted exactly: no variance to explain.
                0.0
            }
        })
        .collect();
    ArxModel {
        alpha,
        beta,
        gamma,
        eta,
        coupling: spec.bilinear_outputs.clone(),
        offset,
        fit: Some(FitReport {
            windows: sol.windows,
            n_regressors: layout.regressors.len(),
            rank: sol.rank,
            condition_estimate: sol.condition,
            solver: sol.solver,
            residual_rms,
            fit,
            ridge: spec.ridge,
        }),
        metadata: crate::model::ModelMetadata::default(),
    }
}
