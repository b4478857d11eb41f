//! Incremental condition estimation of a triangular factor (Bischof 1990): the portable
//! pass and, where the processor has AVX-512, both extremes in the two lanes of one
//! register (module `ice_pair`).

use faer::MatRef;

/// Incremental estimate of `σ_max(L) / σ_min(L)` for an `n × n` lower-triangular `L`
/// (Bischof, "Incremental condition estimation", SIAM J. Matrix Anal. Appl. 11, 1990; the
/// estimator LAPACK's `xLAIC1` implements). For the Cholesky factor `L Lᵀ = VVᵀ` this is
/// `cond₂(V)`: the singular values of `L` are those of `V`.
///
/// It grows the trailing blocks `L[k.., k..]` one column at a time, `k = n−1 … 0`, and keeps
/// for each end of the spectrum a unit vector `x` with `‖xᵀ L[k+1.., k+1..]‖ = σ̃`. The
/// new block is `[γ 0; w L']`, so `x̂ = (c, s·x)` gives
/// `‖x̂ᵀ L̂‖² = (cγ + sα)² + s²σ̃²` with `α = xᵀw`, a quadratic form in the unit `(c, s)`
/// whose extreme eigenvalues are the new squared estimates. Both estimates are attained by
/// actual unit vectors, so `σ̃_max ≤ σ_max` and `σ̃_min ≥ σ_min`: the result never
/// exceeds the true condition number (up to rounding) and is, like every estimator, a
/// lower bound that is in practice within a small factor of it.
///
/// It costs one pass of two dot products over `L`'s contiguous columns and no solves: for
/// the report-size Gram ~6 µs against ~14 µs for the Hager–Higham estimate, whose solves
/// are dominated by their call overhead at this size. `x_max` and `x_min` are
/// scratch of length `n`; the result is `∞` for a singular factor.
pub(crate) fn triangular_condition_ice(l: MatRef<'_, f64>, work: &mut [f64]) -> f64 {
    let n = l.nrows();
    if n == 0 {
        return 1.0;
    }
    let Some(l) = l.try_as_col_major() else {
        // Strided rows: copy into contiguous columns once (never the case here).
        return triangular_condition_ice(l.to_owned().as_ref(), work);
    };
    let work = &mut work[..2 * n];
    // The squares of the entries are formed unscaled (no division on the step's critical
    // path); only if they overflow or underflow is the pass repeated on `L / max|L|`,
    // which has the same condition number.
    ice_pass(l, 1.0, work).unwrap_or_else(|| {
        let big = (0..n)
            .map(|j| l.col(j).subrows(j, n - j).norm_max())
            .fold(0.0, f64::max);
        if !(big.is_finite() && big > 0.0) {
            return f64::INFINITY;
        }
        ice_pass(l, 1.0 / big, work).unwrap_or(f64::INFINITY)
    })
}

/// One pass of [`triangular_condition_ice`] on `scale·L`; `None` when a square left the
/// range of `f64`. `work` holds `2n` entries.
fn ice_pass(
    l: MatRef<'_, f64, usize, usize, faer::ContiguousFwd>,
    scale: f64,
    work: &mut [f64],
) -> Option<f64> {
    #[cfg(target_arch = "x86_64")]
    if super::avx512() {
        // SAFETY: the processor has AVX-512F.
        return unsafe { ice_pair::ice_pass(l, scale, work) };
    }
    let (x_max, x_min) = work.split_at_mut(l.nrows());
    ice_pass_scalar(l, scale, x_max, x_min)
}

/// The pass one extreme after the other, in scalar arithmetic.
fn ice_pass_scalar(
    l: MatRef<'_, f64, usize, usize, faer::ContiguousFwd>,
    scale: f64,
    x_max: &mut [f64],
    x_min: &mut [f64],
) -> Option<f64> {
    let n = l.nrows();
    // Each vector is kept as `μ·x̃`: the step `x̂ = (c, s·x)` then only scales `μ` and
    // stores `c/μ'`, instead of rescaling all of `x` (two thirds of the passes otherwise).
    let g0 = scale * l[(n - 1, n - 1)];
    let mut est = [
        Extreme::new(x_max, g0, true),
        Extreme::new(x_min, g0, false),
    ];
    for k in (0..n - 1).rev() {
        let gamma = scale * l[(k, k)];
        let w = &l.col(k).as_slice()[k + 1..];
        let [e_max, e_min] = &mut est;
        // The entries before the newest were all known a step earlier, so their sum runs
        // ahead while the previous step finishes; only the newest product waits for it.
        let (o_max, o_min) = dot2(&w[1..], &e_max.x[k + 2..], &e_min.x[k + 2..]);
        let w0 = scale * w[0];
        e_max.grow(k, scale * o_max, w0, gamma);
        e_min.grow(k, scale * o_min, w0, gamma);
    }
    condition_from_squares(est[0].sigma2, est[1].sigma2)
}

/// `σ_max / σ_min` from the pass's squared estimates; `None` when a square is out of
/// range: overflowed (then it stays non-finite), or σ_max² underflowed below where σ_min²
/// still has room.
fn condition_from_squares(s2_max: f64, s2_min: f64) -> Option<f64> {
    if !(s2_max.is_finite() && s2_min.is_finite() && s2_max >= 1e-250) {
        return None;
    }
    Some(if s2_min > 0.0 {
        (s2_max / s2_min).sqrt()
    } else {
        f64::INFINITY
    })
}

/// One end of the spectrum in [`triangular_condition_ice`]: the squared estimate `σ̃²` and
/// its unit vector `μ·x̃` over the entries `k..n` grown so far.
struct Extreme<'a> {
    x: &'a mut [f64],
    mu: f64,
    /// The newest entry of the unit vector, `μ·x̃` at the last grown index.
    newest: f64,
    sigma2: f64,
    largest: bool,
}

impl<'a> Extreme<'a> {
    fn new(x: &'a mut [f64], gamma: f64, largest: bool) -> Self {
        let n = x.len();
        x[n - 1] = 1.0;
        Self {
            x,
            mu: 1.0,
            newest: 1.0,
            sigma2: gamma * gamma,
            largest,
        }
    }

    /// Grows the vector by entry `k`, given `w = L[k+1.., k]` as its first entry `w₀` and
    /// the sum of the rest against `x̃` (so still to be multiplied by `μ`): `α = xᵀw`.
    #[inline(always)]
    fn grow(&mut self, k: usize, older_tilde: f64, w0: f64, gamma: f64) {
        let alpha = self.mu * older_tilde + w0 * self.newest;
        let (c, s, sigma2) = ice_extreme(self.sigma2, alpha, gamma, self.largest);
        self.sigma2 = sigma2;
        self.newest = c;
        let mu = self.mu * s;
        if mu.abs() < 1e-150 {
            // The old part has all but vanished (s ≈ 0): fold μ into x̃ before it
            // underflows, and restart from e_k when it is exactly 0.
            let tail = &mut self.x[k + 1..];
            if mu == 0.0 {
                tail.fill(0.0);
            } else {
                tail.iter_mut().for_each(|v| *v *= mu);
            }
            self.x[k] = c;
            self.mu = 1.0;
        } else {
            // Off the critical path: the next step uses `newest`, later ones `x̃`.
            self.x[k] = c / mu;
            self.mu = mu;
        }
    }
}

/// `(w·a, w·b)` with four partial sums each, so that the loop vectorises.
#[inline]
fn dot2(w: &[f64], a: &[f64], b: &[f64]) -> (f64, f64) {
    let (mut sa, mut sb) = ([0.0; 4], [0.0; 4]);
    let (wc, ac, bc) = (w.chunks_exact(4), a.chunks_exact(4), b.chunks_exact(4));
    let (wr, ar, br) = (wc.remainder(), ac.remainder(), bc.remainder());
    for ((w, a), b) in wc.zip(ac).zip(bc) {
        for i in 0..4 {
            sa[i] += w[i] * a[i];
            sb[i] += w[i] * b[i];
        }
    }
    let (mut ta, mut tb) = (
        (sa[0] + sa[1]) + (sa[2] + sa[3]),
        (sb[0] + sb[1]) + (sb[2] + sb[3]),
    );
    for ((w, a), b) in wr.iter().zip(ar).zip(br) {
        ta += w * a;
        tb += w * b;
    }
    (ta, tb)
}

/// One ICE step: the unit `(c, s)` that maximises (`largest`) or minimises
/// `(cγ + sα)² + s²σ²` and that extreme, the larger or smaller eigenvalue of the 2 × 2 form
/// `[[γ², αγ], [αγ, α² + σ²]]`, given `σ²`. The smaller eigenvalue comes as
/// `det / λ_max = γ²σ² / λ_max`, free of the cancellation of `(tr − √disc) / 2`, and each
/// eigenvector from the difference that does not cancel. Out-of-range squares show as a
/// non-finite or vanishing `σ²` at the end of the pass (see [`ice_pass`]).
#[inline(always)]
fn ice_extreme(sigma2: f64, alpha: f64, gamma: f64, largest: bool) -> (f64, f64, f64) {
    let a = gamma * gamma;
    let d = alpha * alpha + sigma2;
    let b = alpha * gamma;
    let half = 0.5 * (a - d);
    let root = (half * half + b * b).sqrt();
    let l_max = 0.5 * (a + d) + root;
    // Eigenvector of λ_max: (λ_max − d, b) when a ≥ d, else (b, λ_max − a); both
    // differences are `±half + root ≥ 0` without cancellation in the branch taken.
    let (mut c, mut s) = if half >= 0.0 {
        (half + root, b)
    } else {
        (b, root - half)
    };
    let norm2 = c * c + s * s;
    if norm2 > 0.0 && norm2.is_finite() {
        let inv = 1.0 / norm2.sqrt();
        c *= inv;
        s *= inv;
    } else {
        // a = d and b = 0 (every direction is an eigenvector), or out of range (the pass
        // is repeated scaled).
        (c, s) = (1.0, 0.0);
    }
    if largest {
        (c, s, l_max)
    } else {
        let l_min = if l_max > 0.0 {
            (a * sigma2) / l_max
        } else {
            0.0
        };
        (-s, c, l_min)
    }
}

#[cfg(target_arch = "x86_64")]
mod ice_pair {
    //! [`super::ice_pass`] with both extremes in the two lanes of one register, for
    //! processors with AVX-512.
    //!
    //! Each step's recurrence (two square roots and a division) is a chain of ~100 cycles
    //! that no arithmetic can shorten. Run as two scalar chains, their instructions and the
    //! two dot products crowded the out-of-order window: 4.5 µs at n = 96, against 3.2 µs
    //! for one chain alone. In lock step the two chains are one chain of two-lane
    //! instructions, and the dot products of both vectors are one pass over `w`, four
    //! entries per AVX-512 register: the vectors are stored interleaved, `[x_max(i),
    //! x_min(i)]`. The arithmetic is the scalar pass's, lane by lane; only the dot
    //! products sum in another order.

    use crate::kernels::avx512_blocks::mask;
    use std::arch::x86_64::{
        __m128d, _mm_add_pd, _mm_and_pd, _mm_blend_pd, _mm_blendv_pd, _mm_cmpge_pd, _mm_cmpgt_pd,
        _mm_cmplt_pd, _mm_cvtsd_f64, _mm_div_pd, _mm_loadu_pd, _mm_mul_pd, _mm_set1_pd,
        _mm_setzero_pd, _mm_sqrt_pd, _mm_storeu_pd, _mm_sub_pd, _mm_unpackhi_pd, _mm256_add_pd,
        _mm256_castpd256_pd128, _mm256_extractf128_pd, _mm512_add_pd, _mm512_castpd512_pd256,
        _mm512_extractf64x4_pd, _mm512_fmadd_pd, _mm512_loadu_pd, _mm512_maskz_loadu_pd,
        _mm512_permutexvar_pd, _mm512_set_epi64, _mm512_setzero_pd,
    };

    /// Lane 0: the largest singular value's estimate; lane 1: the smallest's.
    #[target_feature(enable = "avx512f")]
    pub(super) unsafe fn ice_pass(
        l: faer::MatRef<'_, f64, usize, usize, faer::ContiguousFwd>,
        scale: f64,
        x: &mut [f64],
    ) -> Option<f64> {
        let n = l.nrows();
        assert!(x.len() >= 2 * n);
        let zero = _mm_setzero_pd();
        let one = _mm_set1_pd(1.0);
        let half_ = _mm_set1_pd(0.5);
        let inf = _mm_set1_pd(f64::INFINITY);
        let g0 = scale * l[(n - 1, n - 1)];
        x[2 * (n - 1)] = 1.0;
        x[2 * (n - 1) + 1] = 1.0;
        let (mut mu, mut newest) = (one, one);
        let mut sigma2 = _mm_set1_pd(g0 * g0);
        for k in (0..n - 1).rev() {
            let gamma = scale * l[(k, k)];
            let w = &l.col(k).as_slice()[k + 1..];
            // SAFETY: AVX-512F is enabled here; the pairs k + 2 .. n are inside `x`.
            let older = unsafe { dot_pairs(&w[1..], &x[2 * (k + 2)..2 * n]) };
            let w0 = _mm_set1_pd(scale * w[0]);
            let g = _mm_set1_pd(gamma);
            let alpha = _mm_add_pd(
                _mm_mul_pd(mu, _mm_mul_pd(_mm_set1_pd(scale), older)),
                _mm_mul_pd(w0, newest),
            );
            // ice_extreme, both lanes.
            let a = _mm_mul_pd(g, g);
            let d = _mm_add_pd(_mm_mul_pd(alpha, alpha), sigma2);
            let b = _mm_mul_pd(alpha, g);
            let half = _mm_mul_pd(half_, _mm_sub_pd(a, d));
            let root = _mm_sqrt_pd(_mm_add_pd(_mm_mul_pd(half, half), _mm_mul_pd(b, b)));
            let l_max = _mm_add_pd(_mm_mul_pd(half_, _mm_add_pd(a, d)), root);
            let pos = _mm_cmpge_pd(half, zero);
            let mut c = _mm_blendv_pd(b, _mm_add_pd(half, root), pos);
            let mut s = _mm_blendv_pd(_mm_sub_pd(root, half), b, pos);
            let norm2 = _mm_add_pd(_mm_mul_pd(c, c), _mm_mul_pd(s, s));
            let valid = _mm_and_pd(_mm_cmpgt_pd(norm2, zero), _mm_cmplt_pd(norm2, inf));
            let inv = _mm_div_pd(one, _mm_sqrt_pd(norm2));
            c = _mm_blendv_pd(one, _mm_mul_pd(c, inv), valid);
            s = _mm_blendv_pd(zero, _mm_mul_pd(s, inv), valid);
            // Lane 1 takes the perpendicular (−s, c) and the smaller eigenvalue.
            let c_out = _mm_blend_pd::<0b10>(c, _mm_sub_pd(zero, s));
            let s_out = _mm_blend_pd::<0b10>(s, c);
            let l_min = _mm_blendv_pd(
                zero,
                _mm_div_pd(_mm_mul_pd(a, sigma2), l_max),
                _mm_cmpgt_pd(l_max, zero),
            );
            sigma2 = _mm_blend_pd::<0b10>(l_max, l_min);
            newest = c_out;
            let mu_new = _mm_mul_pd(mu, s_out);
            let m = [
                _mm_cvtsd_f64(mu_new),
                _mm_cvtsd_f64(_mm_unpackhi_pd(mu_new, mu_new)),
            ];
            if m[0].abs() < 1e-150 || m[1].abs() < 1e-150 {
                // Rare: fold μ into the lane's x̃ before it underflows (as the scalar pass).
                let mut c_lanes = [0.0; 2];
                // SAFETY: two f64 into a two-entry array.
                unsafe { _mm_storeu_pd(c_lanes.as_mut_ptr(), c_out) };
                let mut mu_lanes = m;
                for lane in 0..2 {
                    if m[lane].abs() < 1e-150 {
                        for v in x[2 * (k + 1)..2 * n].iter_mut().skip(lane).step_by(2) {
                            *v = if m[lane] == 0.0 { 0.0 } else { *v * m[lane] };
                        }
                        x[2 * k + lane] = c_lanes[lane];
                        mu_lanes[lane] = 1.0;
                    } else {
                        x[2 * k + lane] = c_lanes[lane] / m[lane];
                    }
                }
                // SAFETY: two f64 from a two-entry array.
                mu = unsafe { _mm_loadu_pd(mu_lanes.as_ptr()) };
            } else {
                // SAFETY: pair k is inside `x`.
                unsafe { _mm_storeu_pd(x.as_mut_ptr().add(2 * k), _mm_div_pd(c_out, mu_new)) };
                mu = mu_new;
            }
        }
        super::condition_from_squares(
            _mm_cvtsd_f64(sigma2),
            _mm_cvtsd_f64(_mm_unpackhi_pd(sigma2, sigma2)),
        )
    }

    /// `[Σ w_i x_max(i), Σ w_i x_min(i)]` over `x = [x_max(0), x_min(0), x_max(1), …]`.
    ///
    /// Eight entries of `w` a step, into two named accumulators: an array of two indexed
    /// by the step's parity was kept on the stack, a store-forwarding wait in every FMA's
    /// chain (~100 cycles a dot product at n = 96, each ICE step's dominant part).
    #[inline]
    #[target_feature(enable = "avx512f")]
    unsafe fn dot_pairs(w: &[f64], x: &[f64]) -> __m128d {
        let n = w.len().min(x.len() / 2);
        // Entries 0, 0, 1, 1, 2, 2, 3, 3 and 4, 4, …, 7, 7 of an eight-entry load.
        let lo = _mm512_set_epi64(3, 3, 2, 2, 1, 1, 0, 0);
        let hi = _mm512_set_epi64(7, 7, 6, 6, 5, 5, 4, 4);
        let (mut a0, mut a1) = (_mm512_setzero_pd(), _mm512_setzero_pd());
        let (wp, xp) = (w.as_ptr(), x.as_ptr());
        let mut i = 0;
        // SAFETY: (loads) entries i .. i + 8 of `w` and pairs i .. i + 8 of `x` exist in
        // the loop; in the tail, lanes past the entries left are masked.
        while i + 8 <= n {
            // SAFETY: entries i .. i + 8 of `w` and pairs i .. i + 8 of `x` exist (i + 8 ≤ n).
            unsafe {
                let wv = _mm512_loadu_pd(wp.add(i));
                a0 = _mm512_fmadd_pd(
                    _mm512_permutexvar_pd(lo, wv),
                    _mm512_loadu_pd(xp.add(2 * i)),
                    a0,
                );
                a1 = _mm512_fmadd_pd(
                    _mm512_permutexvar_pd(hi, wv),
                    _mm512_loadu_pd(xp.add(2 * i + 8)),
                    a1,
                );
            }
            i += 8;
        }
        if i < n {
            let cnt = n - i;
            // SAFETY: the tail's lanes past the cnt = n − i entries left are masked off.
            unsafe {
                let wv = _mm512_maskz_loadu_pd(mask(cnt), wp.add(i));
                let x0 = _mm512_maskz_loadu_pd(mask(2 * cnt), xp.add(2 * i));
                a0 = _mm512_fmadd_pd(_mm512_permutexvar_pd(lo, wv), x0, a0);
                if cnt > 4 {
                    let x1 = _mm512_maskz_loadu_pd(mask(2 * cnt - 8), xp.add(2 * i + 8));
                    a1 = _mm512_fmadd_pd(_mm512_permutexvar_pd(hi, wv), x1, a1);
                }
            }
        }
        let v = _mm512_add_pd(a0, a1);
        let h = _mm256_add_pd(_mm512_castpd512_pd256(v), _mm512_extractf64x4_pd::<1>(v));
        _mm_add_pd(_mm256_castpd256_pd128(h), _mm256_extractf128_pd::<1>(h))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use faer::Mat;

    /// cond₂ of a lower-triangular matrix from its singular values (faer's SVD).
    fn exact_condition(l: MatRef<'_, f64>) -> f64 {
        let sv = l.singular_values().unwrap();
        sv[0] / sv[sv.len() - 1]
    }

    /// Cholesky factor of `X Xᵀ` for an `n × (n + extra)` matrix `X`.
    fn factor_of_gram(x: &Mat<f64>) -> Mat<f64> {
        let g = x * x.transpose();
        let llt = g.llt(faer::Side::Lower).unwrap();
        llt.L().to_owned()
    }

    #[test]
    fn ice_is_exact_on_diagonal_factors_and_a_lower_bound_close_to_cond2() {
        use rand::{Rng, SeedableRng};
        use rand_chacha::ChaCha8Rng;
        let mut work = vec![0.0; 256];
        // Diagonal: the estimate is max|d| / min|d| exactly, in any order.
        let d = [3.0, -0.5, 7.0, 1e-3, 2.0];
        let l = Mat::<f64>::from_fn(5, 5, |i, j| if i == j { d[i] } else { 0.0 });
        let est = triangular_condition_ice(l.as_ref(), &mut work);
        assert!((est - 7e3).abs() <= 1e-9 * 7e3, "{est}");
        // Scale invariant across the range of f64: the pass on huge or tiny entries is
        // repeated on L / max|L|.
        let x = Mat::<f64>::from_fn(12, 15, |i, j| {
            ((i * 7 + j * 3) % 11) as f64 - 5.0 + (i == j) as u8 as f64
        });
        let lr = factor_of_gram(&x);
        let base = triangular_condition_ice(lr.as_ref(), &mut work);
        for scale in [1e200, 1e-200, 1e300, 1e-300] {
            let ls = Mat::<f64>::from_fn(12, 12, |i, j| scale * lr[(i, j)]);
            let e = triangular_condition_ice(ls.as_ref(), &mut work);
            assert!(
                (e - base).abs() <= 1e-12 * base,
                "scale {scale:e}: {e} vs {base}"
            );
        }
        // Singular: infinite.
        let mut ls = l.clone();
        ls[(2, 2)] = 0.0;
        assert_eq!(
            triangular_condition_ice(ls.as_ref(), &mut work),
            f64::INFINITY
        );
        // Random Gram factors, well to badly conditioned (columns of X graded over up to
        // eight decades), and the Hilbert matrix's factor.
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        let mut worst: f64 = 1.0;
        for trial in 0..60 {
            let n = 2 + trial % 40 + (trial / 40) * 60;
            let decades = (trial % 5) as f64 * 2.0;
            let x = Mat::<f64>::from_fn(n, n + 10, |i, _| {
                let scale = 10f64.powf(-decades * i as f64 / n as f64);
                scale * (rng.random::<f64>() - 0.5)
            });
            let l = factor_of_gram(&x);
            let (est, exact) = (
                triangular_condition_ice(l.as_ref(), &mut work),
                exact_condition(l.as_ref()),
            );
            assert!(
                est <= exact * (1.0 + 1e-9),
                "n {n}: estimate {est} > cond {exact}"
            );
            worst = worst.max(exact / est);
        }
        let h = Mat::<f64>::from_fn(8, 8, |i, j| 1.0 / (i + j + 1) as f64);
        let l = h.llt(faer::Side::Lower).unwrap().L().to_owned();
        let (est, exact) = (
            triangular_condition_ice(l.as_ref(), &mut work),
            exact_condition(l.as_ref()),
        );
        assert!(est <= exact * (1.0 + 1e-6), "Hilbert: {est} > {exact}");
        worst = worst.max(exact / est);
        println!("ICE: worst underestimate of cond2 over 61 factors: factor {worst:.3}");
        assert!(worst < 10.0, "ICE underestimates cond2 by {worst}");
    }

    /// The AVX-512 pass (where it runs) and the portable pass give the same estimate up to
    /// the rounding of their differently ordered sums.
    #[test]
    fn ice_passes_agree() {
        for n in [1, 2, 7, 8, 9, 33, 96, 101] {
            let x = Mat::<f64>::from_fn(n, n + 5, |i, j| {
                ((i * 31 + j * 17 + 7) % 23) as f64 - 11.0 + (i == j) as u8 as f64 * 3.0
            });
            let l = factor_of_gram(&x);
            let lc = l.as_ref().try_as_col_major().unwrap();
            let mut work = vec![0.0; 2 * n];
            let fast = ice_pass(lc, 1.0, &mut work).unwrap();
            let (x_max, x_min) = work.split_at_mut(n);
            let portable = ice_pass_scalar(lc, 1.0, x_max, x_min).unwrap();
            assert!(
                (fast - portable).abs() <= 1e-10 * portable,
                "n {n}: {fast} vs {portable}"
            );
        }
    }
}
