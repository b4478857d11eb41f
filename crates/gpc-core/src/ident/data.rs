//! The preparation of experiment data ([`Segment`]) into the interleaved, scaled
//! channel buffer.

use super::spec::{ArxSpec, Layout};
use crate::error::IdentificationError;
use crate::kernels::data::{interleave, sum_and_sum_of_squares, tree_sum};
pub use crate::segment::Segment;
use crate::segment::{check_finite, check_shapes};

/// The experiments as one interleaved buffer `z` (sample-major: the `n_c` channels of a
/// sample are contiguous), centred and scaled per channel.
pub(crate) struct Prepared {
    /// Interleaved samples of all experiments, back to back.
    pub z: Vec<f64>,
    /// (first sample, number of samples) of each experiment in `z`.
    pub segments: Vec<(usize, usize)>,
    /// Divisor applied to each channel (1 when scaling is off or the channel is all zero).
    pub scale: Vec<f64>,
    /// Mean subtracted from each channel before scaling (0 unless mean removal).
    pub mean: Vec<f64>,
}

impl Prepared {
    /// Number of regression windows over all experiments.
    pub fn windows(&self, p: usize) -> usize {
        self.segments
            .iter()
            .map(|&(_, len)| len.saturating_sub(p))
            .sum()
    }
}

/// Fills one time slot `[u, d, y, w]` of the interleaved buffer from row `k` of `exp`.
pub(crate) fn fill_slot(layout: &Layout, exp: &Segment<'_>, k: usize, slot: &mut [f64]) {
    let (rc, rd, m) = (layout.rc, layout.rd, layout.m);
    for c in 0..rc {
        slot[c] = exp.u[(k, c)];
    }
    if let Some(d) = exp.d {
        for c in 0..rd {
            slot[rc + c] = d[(k, c)];
        }
    }
    for a in 0..m {
        slot[rc + rd + a] = exp.y[(k, a)];
    }
    for (c, w) in couplings(layout, exp, k) {
        slot[c] = w;
    }
}

/// The bilinear products `w = u ⊗ y_c` of sample `k` as (channel in the slot, value).
fn couplings<'a>(
    layout: &'a Layout,
    exp: &'a Segment<'_>,
    k: usize,
) -> impl Iterator<Item = (usize, f64)> + 'a {
    let (mc, w0) = (layout.coupling.len(), layout.rc + layout.rd + layout.m);
    let (u, y) = (exp.u, exp.y);
    (0..layout.rc).flat_map(move |j| {
        layout
            .coupling
            .iter()
            .enumerate()
            .map(move |(q, &o)| (w0 + j * mc + q, u[(k, j)] * y[(k, o)]))
    })
}

/// The divisor of a channel whose RMS is `rms`: the power of two nearest to it, so that the
/// scaling is exact in floating point (no rounding in `v / s` or in unscaling the
/// coefficients) while still bringing every channel within a factor √2 of unit RMS, which
/// is all the conditioning of the Gram needs. An all-zero channel keeps scale 1: the
/// excitation check names it if it matters.
pub(crate) fn channel_scale(enabled: bool, rms: f64) -> f64 {
    if !(enabled && rms > 0.0 && rms.is_finite()) {
        return 1.0;
    }
    let k = (rms.log2().round() as i64).clamp(-1022, 1023);
    f64::from_bits(((k + 1023) as u64) << 52)
}

/// The measured columns of one experiment in slot order `[u, d, y]` (the bilinear products
/// `w` are formed from them).
fn source_columns<'e>(
    layout: &Layout,
    exp: &Segment<'e>,
) -> impl Iterator<Item = faer::ColRef<'e, f64>> + 'e {
    let (u, y, d) = (exp.u, exp.y, exp.d);
    let rd = if d.is_some() { layout.rd } else { 0 };
    (0..layout.rc)
        .map(move |c| u.col(c))
        .chain((0..rd).map(move |c| d.map_or(u.col(0), |d| d.col(c))))
        .chain((0..layout.m).map(move |a| y.col(a)))
}

/// `Σ (v − μ)²`, with eight partial sums as in [`sum_and_sum_of_squares`].
fn centred_sum_of_squares(v: &[f64], mu: f64) -> f64 {
    let mut acc = [0.0; 8];
    let mut chunks = v.chunks_exact(8);
    for q in &mut chunks {
        for i in 0..8 {
            acc[i] += (q[i] - mu) * (q[i] - mu);
        }
    }
    let tail: f64 = chunks.remainder().iter().map(|x| (x - mu) * (x - mu)).sum();
    tree_sum(&acc) + tail
}

/// The spec and the experiments' shapes, and enough regression windows; returns the
/// samples in all.
fn check_experiments(
    spec: &ArxSpec,
    experiments: &[Segment<'_>],
) -> Result<usize, IdentificationError> {
    spec.validate()?;
    if experiments.is_empty() {
        return Err(IdentificationError::NoData);
    }
    for (i, exp) in experiments.iter().enumerate() {
        check_shapes(i, exp, spec.n_outputs, spec.n_controls, spec.n_disturbances)?;
    }
    let p = spec.order;
    let samples: usize = experiments.iter().map(Segment::len).sum();
    let windows: usize = experiments.iter().map(|e| e.len().saturating_sub(p)).sum();
    let needed = spec.n_regressors();
    if windows < needed {
        return Err(IdentificationError::TooFewSamples {
            samples,
            experiments: experiments.len(),
            windows,
            needed,
            needed_samples: needed + p,
            order: p,
        });
    }
    Ok(samples)
}

/// Validates the experiments and builds the interleaved, centred, scaled buffer.
pub(crate) fn prepare(
    spec: &ArxSpec,
    layout: &Layout,
    experiments: &[Segment<'_>],
) -> Result<Prepared, IdentificationError> {
    let samples = check_experiments(spec, experiments)?;
    let nc = layout.nc;
    let mc = layout.coupling.len();
    // Per-channel statistics first, from the source columns (contiguous reads), so that the
    // interleaved buffer is written once, already centred and scaled: at L = 1e5 the buffer
    // is ~9 MB and every extra pass over it costs more than the arithmetic.
    let mut sum = vec![0.0; nc];
    let mut sum_sq = vec![0.0; nc];
    for (i, exp) in experiments.iter().enumerate() {
        // A NaN or infinity anywhere makes a sum non-finite, so the samples themselves are
        // only inspected (for the error's row and column) when a sum is; a per-sample
        // test in this loop cost more than the sums.
        let mut finite = true;
        for (c, col) in source_columns(layout, exp).enumerate() {
            let (s1, s2) = match col.try_as_col_major() {
                Some(c) => sum_and_sum_of_squares(c.as_slice()),
                None => col
                    .iter()
                    .fold((0.0, 0.0), |(s1, s2), v| (s1 + v, s2 + v * v)),
            };
            finite &= s1.is_finite() && s2.is_finite();
            sum[c] += s1;
            sum_sq[c] += s2;
        }
        if !finite {
            check_finite(i, exp)?;
        }
        if mc > 0 {
            for k in 0..exp.len() {
                for (c, v) in couplings(layout, exp, k) {
                    sum[c] += v;
                    sum_sq[c] += v * v;
                }
            }
        }
    }
    let mut mean = vec![0.0; nc];
    let mut scale = sum_sq;
    if spec.remove_mean {
        for (mu, s1) in mean.iter_mut().zip(&sum) {
            *mu = s1 / samples as f64;
        }
        // Sums of squares about the mean from a second pass: Σv² − Lμ² cancels when the
        // mean dominates.
        scale.fill(0.0);
        for exp in experiments {
            for (c, col) in source_columns(layout, exp).enumerate() {
                let mu = mean[c];
                scale[c] += match col.try_as_col_major() {
                    Some(col) => centred_sum_of_squares(col.as_slice(), mu),
                    None => col.iter().map(|v| (v - mu) * (v - mu)).sum::<f64>(),
                };
            }
            for k in 0..exp.len() {
                for (c, v) in couplings(layout, exp, k) {
                    scale[c] += (v - mean[c]) * (v - mean[c]);
                }
            }
        }
    }
    for s in &mut scale {
        *s = channel_scale(spec.scale_channels, (*s / samples as f64).sqrt());
    }
    let mut z = super::scratch::take(samples * nc);
    let mut segments = Vec::with_capacity(experiments.len());
    let mut start = 0;
    // Blocks of rows, so that each source column is read in order while the block of the
    // interleaved buffer being written stays in L1.
    const BLOCK: usize = 256;
    // Powers of two: multiplying by the inverse is exact.
    let inv: Vec<f64> = scale.iter().map(|s| 1.0 / s).collect();
    for exp in experiments {
        let seg = &mut z[start * nc..(start + exp.len()) * nc];
        // Contiguous source columns (the usual case) go to the interleave kernel, eight
        // channels and eight samples at a time by a register transpose where AVX-512 is
        // present; strided ones to the loop below.
        let contiguous: Option<Vec<&[f64]>> = source_columns(layout, exp)
            .map(|col| col.try_as_col_major().map(|c| c.as_slice()))
            .collect();
        for (b, chunk) in seg.chunks_mut(BLOCK * nc).enumerate() {
            let k0 = b * BLOCK;
            let done = if let Some(cols) = contiguous.as_deref() {
                interleave(cols, &mean, &inv, k0, nc, chunk);
                true
            } else {
                false
            };
            if !done {
                for (c, col) in source_columns(layout, exp).enumerate() {
                    let (mu, s) = (mean[c], inv[c]);
                    let col = col.subrows(k0, chunk.len() / nc);
                    let slots = chunk.chunks_exact_mut(nc);
                    match col.try_as_col_major() {
                        Some(col) => slots
                            .zip(col.as_slice())
                            .for_each(|(slot, v)| slot[c] = (v - mu) * s),
                        None => slots
                            .zip(col.iter())
                            .for_each(|(slot, v)| slot[c] = (v - mu) * s),
                    }
                }
            }
            if mc > 0 {
                write_couplings(layout, exp, &mean, &scale, k0, nc, chunk);
            }
        }
        segments.push((start, exp.len()));
        start += exp.len();
    }
    Ok(Prepared {
        z,
        segments,
        scale,
        mean,
    })
}

/// The bilinear coupling channels of the samples `k0..` in `chunk`, centred and scaled.
fn write_couplings(
    layout: &Layout,
    exp: &Segment<'_>,
    mean: &[f64],
    scale: &[f64],
    k0: usize,
    nc: usize,
    chunk: &mut [f64],
) {
    for (i, slot) in chunk.chunks_exact_mut(nc).enumerate() {
        for (c, v) in couplings(layout, exp, k0 + i) {
            slot[c] = (v - mean[c]) / scale[c];
        }
    }
}

#[cfg(test)]
mod tests {
    use super::channel_scale;
    use super::{Segment, prepare};

    use crate::ident::spec::{ArxSpec, Layout};
    use faer::{Mat, MatRef};

    /// The interleaved buffer is the same bit for bit whether the source columns are
    /// contiguous (the AVX-512 transpose where present) or strided (the scalar loop), for
    /// channel counts across a group of eight and lengths off multiples of eight.
    #[test]
    fn interleave_is_the_same_for_contiguous_and_strided_columns() {
        for (m, rc, rd, len) in [(1, 1, 0, 13), (3, 4, 4, 403), (2, 3, 6, 70), (5, 6, 6, 69)] {
            let val = |k: usize, c: usize| ((k * 37 + c * 101 + 11) % 97) as f64 * 0.37 - 9.0;
            let u = Mat::from_fn(len, rc, val);
            let y = Mat::from_fn(len, m, |k, c| val(k, c + 20));
            let d = Mat::from_fn(len, rd, |k, c| val(k, c + 40));
            // The same values row-major: row stride ≠ 1.
            let rows = |a: &Mat<f64>| -> Vec<f64> {
                (0..a.nrows())
                    .flat_map(|k| (0..a.ncols()).map(move |c| a[(k, c)]))
                    .collect()
            };
            let (ur, yr, dr) = (rows(&u), rows(&y), rows(&d));
            let spec = ArxSpec::new(2, m, rc).disturbances(rd);
            let layout = Layout::new(&spec);
            let mut contiguous = Segment::new(u.as_ref(), y.as_ref());
            let mut strided = Segment::new(
                MatRef::from_row_major_slice(&ur, len, rc),
                MatRef::from_row_major_slice(&yr, len, m),
            );
            if rd > 0 {
                contiguous = contiguous.with_disturbances(d.as_ref());
                strided = strided.with_disturbances(MatRef::from_row_major_slice(&dr, len, rd));
            }
            let a = prepare(&spec, &layout, &[contiguous]).unwrap();
            let b = prepare(&spec, &layout, &[strided]).unwrap();
            assert_eq!(a.z.len(), b.z.len());
            for (i, (x, y)) in a.z.iter().zip(&b.z).enumerate() {
                assert_eq!(
                    x.to_bits(),
                    y.to_bits(),
                    "m {m} rc {rc} rd {rd} L {len}: z[{i}]"
                );
            }
        }
    }

    #[test]
    fn channel_scale_is_the_nearest_power_of_two() {
        for rms in [1e-300, 3.1e-7, 0.7, 1.0, 1.41, 1.42, 3.0, 2.5e4, 1e300] {
            let s = channel_scale(true, rms);
            // A power of two has an all-zero mantissa and divides exactly.
            assert_eq!(s.to_bits() & ((1u64 << 52) - 1), 0, "{rms}");
            let ratio = rms / s;
            assert!(
                (std::f64::consts::FRAC_1_SQRT_2..=std::f64::consts::SQRT_2).contains(&ratio),
                "{rms}: {s}"
            );
            assert_eq!((rms / s) * s, rms);
        }
        assert_eq!(channel_scale(true, 0.0), 1.0);
        assert_eq!(channel_scale(false, 3.0), 1.0);
        assert_eq!(channel_scale(true, f64::NAN), 1.0);
    }
}
