//! Experiment data and its preparation into the interleaved, scaled channel buffer.

use super::spec::{ArxSpec, Layout};
use crate::error::{DataArray, IdentificationError};
use faer::MatRef;

/// One identification experiment (a segment): samples in rows, channels in columns.
///
/// Several experiments can be fitted at once; each contributes only its own regression
/// windows, so no window straddles two experiments.
///
/// ```
/// use faer::Mat;
/// use gpc_core::Experiment;
/// let u = Mat::<f64>::zeros(100, 2);
/// let y = Mat::<f64>::zeros(100, 1);
/// let exp = Experiment::new(u.as_ref(), y.as_ref());
/// assert_eq!(exp.len(), 100);
/// ```
#[derive(Debug, Clone, Copy)]
pub struct Experiment<'a> {
    /// Control commands, `L × r_c`.
    pub u: MatRef<'a, f64>,
    /// Measured outputs, `L × m`.
    pub y: MatRef<'a, f64>,
    /// Measured disturbances, `L × r_d`, if the model has any.
    pub d: Option<MatRef<'a, f64>>,
}

impl<'a> Experiment<'a> {
    /// An experiment without measured disturbances.
    #[must_use]
    pub fn new(u: MatRef<'a, f64>, y: MatRef<'a, f64>) -> Self {
        Self { u, y, d: None }
    }

    /// Adds measured disturbances.
    ///
    /// ```
    /// use faer::Mat;
    /// use gpc_core::Experiment;
    /// let (u, y, d) = (Mat::<f64>::zeros(10, 1), Mat::<f64>::zeros(10, 1), Mat::<f64>::zeros(10, 2));
    /// let exp = Experiment::new(u.as_ref(), y.as_ref()).with_disturbances(d.as_ref());
    /// assert!(exp.d.is_some());
    /// ```
    #[must_use]
    pub fn with_disturbances(mut self, d: MatRef<'a, f64>) -> Self {
        self.d = Some(d);
        self
    }

    /// Number of samples `L` (rows of `y`).
    ///
    /// ```
    /// use faer::Mat;
    /// use gpc_core::Experiment;
    /// let (u, y) = (Mat::<f64>::zeros(7, 1), Mat::<f64>::zeros(7, 1));
    /// assert_eq!(Experiment::new(u.as_ref(), y.as_ref()).len(), 7);
    /// ```
    #[must_use]
    pub fn len(&self) -> usize {
        self.y.nrows()
    }

    /// Whether the experiment has no samples.
    ///
    /// ```
    /// use faer::Mat;
    /// use gpc_core::Experiment;
    /// let (u, y) = (Mat::<f64>::zeros(0, 1), Mat::<f64>::zeros(0, 1));
    /// assert!(Experiment::new(u.as_ref(), y.as_ref()).is_empty());
    /// ```
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

/// Checks shapes and finiteness of one experiment against a spec's dimensions.
pub(crate) fn check_experiment(
    index: usize,
    exp: &Experiment<'_>,
    m: usize,
    rc: usize,
    rd: usize,
) -> Result<(), IdentificationError> {
    check_shapes(index, exp, m, rc, rd)?;
    check_finite(index, exp)
}

/// Shapes only: rows agree, columns match the spec, disturbances present iff expected.
pub(crate) fn check_shapes(
    index: usize,
    exp: &Experiment<'_>,
    m: usize,
    rc: usize,
    rd: usize,
) -> Result<(), IdentificationError> {
    let len = exp.y.nrows();
    let shape = |array, dimension, expected, found| {
        if expected == found {
            Ok(())
        } else {
            Err(IdentificationError::ShapeMismatch {
                experiment: index,
                array,
                dimension,
                expected,
                found,
            })
        }
    };
    shape(DataArray::Y, "columns", m, exp.y.ncols())?;
    shape(DataArray::U, "columns", rc, exp.u.ncols())?;
    shape(DataArray::U, "rows", len, exp.u.nrows())?;
    match (exp.d, rd) {
        (None, 0) => {}
        (None, _) => {
            return Err(IdentificationError::DisturbanceMismatch {
                experiment: index,
                reason: "the model has measured disturbances but no d was given",
            });
        }
        (Some(d), _) => {
            if rd == 0 && d.ncols() > 0 {
                return Err(IdentificationError::DisturbanceMismatch {
                    experiment: index,
                    reason: "d was given but the model has no measured disturbances",
                });
            }
            shape(DataArray::D, "columns", rd, d.ncols())?;
            shape(DataArray::D, "rows", len, d.nrows())?;
        }
    }
    Ok(())
}

/// The first NaN or ±inf, by array (u, y, d), then column, then row.
pub(crate) fn check_finite(index: usize, exp: &Experiment<'_>) -> Result<(), IdentificationError> {
    let arrays = [
        (DataArray::U, Some(exp.u)),
        (DataArray::Y, Some(exp.y)),
        (DataArray::D, exp.d),
    ];
    for (array, mat) in arrays {
        let Some(mat) = mat else { continue };
        for column in 0..mat.ncols() {
            for row in 0..mat.nrows() {
                let value = mat[(row, column)];
                if !value.is_finite() {
                    return Err(IdentificationError::NonFinite {
                        array,
                        experiment: index,
                        row,
                        column,
                        value,
                    });
                }
            }
        }
    }
    Ok(())
}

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
pub(crate) fn fill_slot(layout: &Layout, exp: &Experiment<'_>, k: usize, slot: &mut [f64]) {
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
    let mc = layout.coupling.len();
    let w0 = rc + rd + m;
    for j in 0..rc {
        for (q, &o) in layout.coupling.iter().enumerate() {
            slot[w0 + j * mc + q] = exp.u[(k, j)] * exp.y[(k, o)];
        }
    }
}

/// Validates the experiments and builds the interleaved, centred, scaled buffer.
pub(crate) fn prepare(
    spec: &ArxSpec,
    layout: &Layout,
    experiments: &[Experiment<'_>],
) -> Result<Prepared, IdentificationError> {
    spec.validate()?;
    if experiments.is_empty() {
        return Err(IdentificationError::NoData);
    }
    for (i, exp) in experiments.iter().enumerate() {
        check_shapes(i, exp, spec.n_outputs, spec.n_controls, spec.n_disturbances)?;
    }
    let p = spec.order;
    let samples: usize = experiments.iter().map(Experiment::len).sum();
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
    let nc = layout.nc;
    let mut z = vec![0.0; samples * nc];
    let mut segments = Vec::with_capacity(experiments.len());
    let mut start = 0;
    for (i, exp) in experiments.iter().enumerate() {
        // Column by column (each source column is read in order, whatever its stride),
        // checking finiteness on the way; the exact location is found only on error.
        let seg = &mut z[start * nc..(start + exp.len()) * nc];
        let mut finite = true;
        let (rc, rd, m) = (layout.rc, layout.rd, layout.m);
        let mut copy = |col: faer::ColRef<'_, f64>, c: usize| {
            for (k, &v) in col.iter().enumerate() {
                finite &= v.is_finite();
                seg[k * nc + c] = v;
            }
        };
        for c in 0..rc {
            copy(exp.u.col(c), c);
        }
        if let Some(d) = exp.d {
            for c in 0..rd {
                copy(d.col(c), rc + c);
            }
        }
        for a in 0..m {
            copy(exp.y.col(a), rc + rd + a);
        }
        if !finite {
            check_finite(i, exp)?;
        }
        let mc = layout.coupling.len();
        if mc > 0 {
            let w0 = rc + rd + m;
            for slot in seg.chunks_exact_mut(nc) {
                for j in 0..rc {
                    for (q, &o) in layout.coupling.iter().enumerate() {
                        slot[w0 + j * mc + q] = slot[j] * slot[rc + rd + o];
                    }
                }
            }
        }
        segments.push((start, exp.len()));
        start += exp.len();
    }
    let mut mean = vec![0.0; nc];
    if spec.remove_mean {
        for row in z.chunks_exact(nc) {
            for (mu, v) in mean.iter_mut().zip(row) {
                *mu += v;
            }
        }
        for mu in &mut mean {
            *mu /= samples as f64;
        }
    }
    let mut scale = vec![0.0; nc];
    for row in z.chunks_exact(nc) {
        for ((s, v), mu) in scale.iter_mut().zip(row).zip(&mean) {
            *s += (v - mu) * (v - mu);
        }
    }
    for s in &mut scale {
        let rms = (*s / samples as f64).sqrt();
        // An all-zero channel keeps scale 1; the excitation check names it if it matters.
        *s = if spec.scale_channels && rms > 0.0 {
            rms
        } else {
            1.0
        };
    }
    for row in z.chunks_exact_mut(nc) {
        for ((v, mu), s) in row.iter_mut().zip(&mean).zip(&scale) {
            *v = (*v - mu) / s;
        }
    }
    Ok(Prepared {
        z,
        segments,
        scale,
        mean,
    })
}
