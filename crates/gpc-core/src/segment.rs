//! One identification experiment's data, a [`Segment`] (samples in rows, channels in
//! columns), and its shape and finiteness checks, shared by the identification and the
//! model's prediction. (The experiment *file* of a study is `ridectl_sim::Experiment`.)

use crate::error::{DataArray, IdentificationError};
use faer::MatRef;

/// One identification experiment (a segment): samples in rows, channels in columns.
///
/// Several experiments can be fitted at once; each contributes only its own regression
/// windows, so no window straddles two experiments.
///
/// ```
/// use faer::Mat;
/// use gpc_core::Segment;
/// let u = Mat::<f64>::zeros(100, 2);
/// let y = Mat::<f64>::zeros(100, 1);
/// let exp = Segment::new(u.as_ref(), y.as_ref());
/// assert_eq!(exp.len(), 100);
/// ```
#[derive(Debug, Clone, Copy)]
pub struct Segment<'a> {
    /// Control commands, `L × r_c`.
    pub u: MatRef<'a, f64>,
    /// Measured outputs, `L × m`.
    pub y: MatRef<'a, f64>,
    /// Measured disturbances, `L × r_d`, if the model has any.
    pub d: Option<MatRef<'a, f64>>,
}

impl<'a> Segment<'a> {
    /// An experiment without measured disturbances.
    #[must_use]
    pub fn new(u: MatRef<'a, f64>, y: MatRef<'a, f64>) -> Self {
        Self { u, y, d: None }
    }

    /// Adds measured disturbances.
    ///
    /// ```
    /// use faer::Mat;
    /// use gpc_core::Segment;
    /// let (u, y, d) = (Mat::<f64>::zeros(10, 1), Mat::<f64>::zeros(10, 1), Mat::<f64>::zeros(10, 2));
    /// let exp = Segment::new(u.as_ref(), y.as_ref()).with_disturbances(d.as_ref());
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
    /// use gpc_core::Segment;
    /// let (u, y) = (Mat::<f64>::zeros(7, 1), Mat::<f64>::zeros(7, 1));
    /// assert_eq!(Segment::new(u.as_ref(), y.as_ref()).len(), 7);
    /// ```
    #[must_use]
    pub fn len(&self) -> usize {
        self.y.nrows()
    }

    /// Whether the experiment has no samples.
    ///
    /// ```
    /// use faer::Mat;
    /// use gpc_core::Segment;
    /// let (u, y) = (Mat::<f64>::zeros(0, 1), Mat::<f64>::zeros(0, 1));
    /// assert!(Segment::new(u.as_ref(), y.as_ref()).is_empty());
    /// ```
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

/// Checks shapes and finiteness of one experiment against a spec's dimensions.
pub(crate) fn check_experiment(
    index: usize,
    exp: &Segment<'_>,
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
    exp: &Segment<'_>,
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
pub(crate) fn check_finite(index: usize, exp: &Segment<'_>) -> Result<(), IdentificationError> {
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
