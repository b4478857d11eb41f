//! Shared fixtures of ridectl's cross-crate tests and benchmarks: seeded random plants and
//! noise-free simulations whose exact ARX / Markov parameters are known independently.
//!
//! Every random draw comes from a `ChaCha8Rng` seeded by the caller, so every fixture is
//! reproducible across platforms (rand's `StdRng` is not portable).

use faer::Mat;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};

/// A seeded generator for fixtures.
#[must_use]
pub fn rng(seed: u64) -> ChaCha8Rng {
    ChaCha8Rng::seed_from_u64(seed)
}

/// A matrix of independent standard normal draws.
pub fn gaussian(rng: &mut ChaCha8Rng, rows: usize, cols: usize) -> Mat<f64> {
    Mat::from_fn(rows, cols, |_, _| StandardNormal.sample(rng))
}

/// A discrete-time state-space plant `x⁺ = A x + B u + E d`, `y = C x + D u + F d`.
#[derive(Debug, Clone)]
pub struct StateSpace {
    /// State matrix, `n × n`.
    pub a: Mat<f64>,
    /// Control input matrix, `n × r_c`.
    pub b: Mat<f64>,
    /// Disturbance input matrix, `n × r_d`.
    pub e: Mat<f64>,
    /// Output matrix, `m × n`.
    pub c: Mat<f64>,
    /// Control feed-through, `m × r_c`.
    pub d: Mat<f64>,
    /// Disturbance feed-through, `m × r_d`.
    pub f: Mat<f64>,
}

impl StateSpace {
    /// A random stable plant: `A = Q diag-block Qᵀ`-like, built as a random matrix scaled
    /// to spectral radius at most `radius` (checked by power iteration on `AᵀA`, i.e. the
    /// spectral norm, which bounds the radius).
    pub fn random(
        rng: &mut ChaCha8Rng,
        n: usize,
        m: usize,
        rc: usize,
        rd: usize,
        radius: f64,
    ) -> Self {
        let mut a = gaussian(rng, n, n);
        let norm = spectral_norm(&a);
        a *= faer::Scale(radius / norm);
        Self {
            a,
            b: gaussian(rng, n, rc),
            e: gaussian(rng, n, rd),
            c: gaussian(rng, m, n),
            d: gaussian(rng, m, rc),
            f: gaussian(rng, m, rd),
        }
    }

    /// Simulates from `x(0) = 0`: returns `y`, `L × m`.
    #[must_use]
    pub fn simulate(&self, u: &Mat<f64>, d: &Mat<f64>) -> Mat<f64> {
        let len = u.nrows();
        let n = self.a.nrows();
        let mut x = Mat::<f64>::zeros(n, 1);
        let mut y = Mat::<f64>::zeros(len, self.c.nrows());
        for k in 0..len {
            let uk = u.as_ref().subrows(k, 1).transpose().to_owned();
            let dk = d.as_ref().subrows(k, 1).transpose().to_owned();
            let yk = &self.c * &x + &self.d * &uk + &self.f * &dk;
            for a in 0..yk.nrows() {
                y[(k, a)] = yk[(a, 0)];
            }
            x = &self.a * &x + &self.b * &uk + &self.e * &dk;
        }
        y
    }

    /// Markov parameters `h₀ = D`, `h_k = C A^{k−1} B` from `u`.
    #[must_use]
    pub fn markov(&self, count: usize) -> Vec<Mat<f64>> {
        let mut out = vec![self.d.clone()];
        let mut ak_b = self.b.clone();
        for _ in 1..count {
            out.push(&self.c * &ak_b);
            ak_b = &self.a * &ak_b;
        }
        out
    }
}

/// Spectral norm by power iteration on `AᵀA` (200 iterations: ample for n ≤ 16).
#[must_use]
pub fn spectral_norm(a: &Mat<f64>) -> f64 {
    let mut v = Mat::<f64>::from_fn(a.ncols(), 1, |i, _| 1.0 + i as f64 * 0.1);
    let mut s = 0.0;
    for _ in 0..200 {
        let w = a.transpose() * (a * &v);
        s = w.norm_l2();
        v = w * faer::Scale(1.0 / s);
    }
    s.sqrt()
}

/// A uniform draw from `[lo, hi)`.
pub fn draw_uniform(rng: &mut ChaCha8Rng, lo: f64, hi: f64) -> f64 {
    rng.random_range(lo..hi)
}

/// The regressor of `gpc.md` §2.2, built directly from its definition: one row per window
/// `k = p … L−1`, `[u(k); d(k); u(k−1); d(k−1); y(k−1); …; u(k−p); d(k−p); y(k−p)]`
/// (the current terms only when asked for). Returns `(Vᵀ, Y)` with `Y` the targets `y(k)`.
#[must_use]
pub fn regressor_matrix(
    u: &Mat<f64>,
    y: &Mat<f64>,
    d: Option<&Mat<f64>>,
    p: usize,
    direct_u: bool,
    direct_d: bool,
) -> (Mat<f64>, Mat<f64>) {
    let len = y.nrows();
    let mut rows: Vec<Vec<f64>> = Vec::new();
    for k in p..len {
        let mut row = Vec::new();
        if direct_u {
            row.extend((0..u.ncols()).map(|c| u[(k, c)]));
        }
        if let (true, Some(d)) = (direct_d, d) {
            row.extend((0..d.ncols()).map(|c| d[(k, c)]));
        }
        for i in 1..=p {
            row.extend((0..u.ncols()).map(|c| u[(k - i, c)]));
            if let Some(d) = d {
                row.extend((0..d.ncols()).map(|c| d[(k - i, c)]));
            }
            row.extend((0..y.ncols()).map(|c| y[(k - i, c)]));
        }
        rows.push(row);
    }
    let n = rows[0].len();
    let vt = Mat::from_fn(rows.len(), n, |i, j| rows[i][j]);
    let targets = Mat::from_fn(len - p, y.ncols(), |i, a| y[(i + p, a)]);
    (vt, targets)
}

/// The parameter matrix `P = [β₀ γ₀ | β₁ γ₁ α₁ | … | β_p γ_p α_p]` (`gpc.md` §2.2) of a
/// linear model, read through its public accessors, in the order of [`regressor_matrix`].
#[must_use]
pub fn parameter_matrix(model: &gpc_core::ArxModel, direct_u: bool, direct_d: bool) -> Mat<f64> {
    let m = model.n_outputs();
    let mut cols: Vec<Vec<f64>> = Vec::new();
    let mut push = |mat: faer::MatRef<'_, f64>| {
        for j in 0..mat.ncols() {
            cols.push((0..m).map(|a| mat[(a, j)]).collect());
        }
    };
    if direct_u {
        push(model.beta(0));
    }
    if direct_d && let Some(g) = model.gamma(0) {
        push(g);
    }
    for i in 1..=model.order() {
        push(model.beta(i));
        if let Some(g) = model.gamma(i) {
            push(g);
        }
        push(model.alpha(i));
    }
    Mat::from_fn(m, cols.len(), |a, j| cols[j][a])
}

/// Relative Frobenius difference `‖a − b‖ / ‖b‖`.
#[must_use]
pub fn rel_diff(a: &Mat<f64>, b: &Mat<f64>) -> f64 {
    (a - b).norm_l2() / b.norm_l2().max(f64::MIN_POSITIVE)
}
