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

/// The regressor of `docs/design.md` §5.2, built directly from its definition: one row per window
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

/// The parameter matrix `P = [β₀ γ₀ | β₁ γ₁ α₁ | … | β_p γ_p α_p]` (`docs/design.md` §5.2) of a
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

/// A linear quarter car (`docs/design.md` §9.3, tire damping 0) sampled with a zero-order hold
/// on the actuator force `u` (N, in parallel with the spring, pushing the bodies apart)
/// and the road elevation `d` (m): the continuous model integrated over one period `dt`
/// by `substeps` RK4 steps (a linear map, so the discrete plant is exact for RK4).
/// State `[z_s, ż_s, z_u, ż_u]`; outputs `[z̈_s (m/s²), z_s − z_u (m)]`.
#[must_use]
pub fn quarter_car(
    ms: f64,
    mu: f64,
    ks: f64,
    cs: f64,
    kt: f64,
    dt: f64,
    substeps: usize,
) -> StateSpace {
    // ẋ = Ac x + Bc [u; d]
    let ac = faer::mat![
        [0.0, 1.0, 0.0, 0.0],
        [-ks / ms, -cs / ms, ks / ms, cs / ms],
        [0.0, 0.0, 0.0, 1.0],
        [ks / mu, cs / mu, -(ks + kt) / mu, -cs / mu],
    ];
    let bc = faer::mat![
        [0.0, 0.0],
        [1.0 / ms, 0.0],
        [0.0, 0.0],
        [-1.0 / mu, kt / mu]
    ];
    let h = dt / substeps as f64;
    // One RK4 step of ẋ = Ac x + Bc w with w held: x⁺ = R x + S w.
    let eye = Mat::<f64>::identity(4, 4);
    let ah = &ac * faer::Scale(h);
    let ah2 = &ah * &ah;
    let ah3 = &ah2 * &ah;
    let ah4 = &ah3 * &ah;
    let r1 = &eye
        + &ah
        + &ah2 * faer::Scale(0.5)
        + &ah3 * faer::Scale(1.0 / 6.0)
        + &ah4 * faer::Scale(1.0 / 24.0);
    let s1 = (&eye
        + &ah * faer::Scale(0.5)
        + &ah2 * faer::Scale(1.0 / 6.0)
        + &ah3 * faer::Scale(1.0 / 24.0))
        * faer::Scale(h)
        * &bc;
    let mut r = eye.clone();
    let mut s = Mat::<f64>::zeros(4, 2);
    for _ in 0..substeps {
        s = &r1 * &s + &s1;
        r = &r1 * &r;
    }
    let c = faer::mat![
        [-ks / ms, -cs / ms, ks / ms, cs / ms],
        [1.0, 0.0, -1.0, 0.0]
    ];
    StateSpace {
        a: r,
        b: s.as_ref().subcols(0, 1).to_owned(),
        e: s.as_ref().subcols(1, 1).to_owned(),
        c,
        d: faer::mat![[1.0 / ms], [0.0]],
        f: faer::mat![[0.0], [0.0]],
    }
}

/// The HMMWV modified front corner of `docs/design.md` §9.3 at 0.01 s, 10 substeps.
#[must_use]
pub fn hmmwv_front_quarter_car() -> StateSpace {
    quarter_car(1250.0, 100.0, 60_000.0, 3_600.0, 500_000.0, 0.01, 10)
}

impl StateSpace {
    /// One step: returns `y(k)` for state `x(k)` and inputs, advancing `x` to `x(k+1)`.
    pub fn step(&self, x: &mut Mat<f64>, u: &[f64], d: &[f64]) -> Vec<f64> {
        let uk = Mat::from_fn(u.len(), 1, |i, _| u[i]);
        let dk = Mat::from_fn(d.len(), 1, |i, _| d[i]);
        let y = &self.c * &*x + &self.d * &uk + &self.f * &dk;
        *x = &self.a * &*x + &self.b * &uk + &self.e * &dk;
        (0..y.nrows()).map(|i| y[(i, 0)]).collect()
    }

    /// Keeps only the listed outputs.
    #[must_use]
    pub fn select_outputs(&self, rows: &[usize]) -> Self {
        let pick = |m: &Mat<f64>| Mat::from_fn(rows.len(), m.ncols(), |i, j| m[(rows[i], j)]);
        Self {
            a: self.a.clone(),
            b: self.b.clone(),
            e: self.e.clone(),
            c: pick(&self.c),
            d: pick(&self.d),
            f: pick(&self.f),
        }
    }
}

/// A seeded random stable ARX model of the report's dimensions (`m = 3`, `r_c = 4`,
/// `p = 8`; `r_d = 4` unless bilinear) with force-like command scaling (β ~ 1e-4 per N, so
/// R = 1e-7 is in its intended range); bilinear models couple all three outputs
/// (η ~ 2e-5 per N) and have no disturbances.
#[must_use]
pub fn report_size_model(bilinear: bool) -> gpc_core::ArxModel {
    let mut r = rng(1);
    let (p, m, rc, rd) = (8, 3, 4, if bilinear { 0 } else { 4 });
    gpc_core::ArxModel::from_coefficients(gpc_core::ArxCoefficients {
        alpha: (0..p)
            .map(|i| gaussian(&mut r, m, m) * faer::Scale(0.4 / (1 + i) as f64))
            .collect(),
        beta: (0..=p)
            .map(|_| gaussian(&mut r, m, rc) * faer::Scale(1e-4))
            .collect(),
        gamma: if rd > 0 {
            (0..=p).map(|_| gaussian(&mut r, m, rd)).collect()
        } else {
            vec![]
        },
        eta: if bilinear {
            (0..p)
                .map(|_| gaussian(&mut r, m, rc * m) * faer::Scale(2e-5))
                .collect()
        } else {
            vec![]
        },
        coupling: if bilinear { vec![0, 1, 2] } else { vec![] },
        offset: vec![0.0; m],
    })
    .expect("fixture coefficients are well formed")
}

/// A seeded random stable ARX model of order `p` with `m` outputs, `rc` force-like inputs
/// (β ~ 1e-4 per N) and `rd` measured disturbances, for benchmarks of a given size.
///
/// # Panics
/// Never for `p, m, rc ≥ 1`: the coefficients are well formed.
#[must_use]
pub fn random_model(p: usize, m: usize, rc: usize, rd: usize, seed: u64) -> gpc_core::ArxModel {
    let mut r = rng(seed);
    gpc_core::ArxModel::from_coefficients(gpc_core::ArxCoefficients {
        alpha: (0..p)
            .map(|i| {
                gaussian(&mut r, m, m)
                    * faer::Scale(0.4 / ((1 + i) as f64 * (m as f64 / 3.0).sqrt()))
            })
            .collect(),
        beta: (0..=p)
            .map(|_| gaussian(&mut r, m, rc) * faer::Scale(1e-4))
            .collect(),
        gamma: (0..=p).map(|_| gaussian(&mut r, m, rd)).collect(),
        eta: vec![],
        coupling: vec![],
        offset: vec![0.0; m],
    })
    .expect("fixture coefficients are well formed")
}

/// A coefficient-form bGPC law on a seeded random stable ARX model with `m` outputs (the
/// last 4 the coupling outputs), 4 force inputs, 4 road heights, order 8, preview, and the
/// HMMWV damper's bounds at the wheel (c_off 480 N·s/m, 8 kN controllable): the size and
/// bounds of the benches and the allocation test.
///
/// # Panics
/// For sizes the design refuses (`m ≤ 4`, `hp` of fewer samples than `blocks`).
#[must_use]
pub fn coefficient_law(
    m: usize,
    hp: usize,
    blocks: Vec<usize>,
    seed: u64,
) -> gpc_core::control::CoefficientGpc {
    let model = random_model(8, m, 4, 4, seed);
    let s = gpc_core::control::GpcSettings::default()
        .variant(gpc_core::control::Variant::Preview)
        .horizons(hp, hp, hp)
        .q1(gpc_core::control::Weight::Diagonal(
            (0..m).map(|o| if o < m - 4 { 1.0 } else { 0.0 }).collect(),
        ))
        .r1_scalar(1e-7)
        .warm_up(gpc_core::control::WarmUp::ZeroHistory);
    gpc_core::control::CoefficientGpc::new(
        gpc_core::control::GpcGains::new(&model, &s).unwrap(),
        gpc_core::control::CoefficientSettings {
            coupling: (m - 4..m).collect(),
            move_blocks: blocks,
            bounds: gpc_core::control::Passivity {
                c_off: 480.0,
                f_controllable: 8000.0,
                v_epsilon: 1e-3,
                mode: gpc_core::control::PassivityMode::FirstMove,
            },
            ..gpc_core::control::CoefficientSettings::default()
        },
    )
    .unwrap()
}
