//! Typed errors of gpc-core, one enum per concern.

use std::fmt;

/// A signal channel of an identification experiment, 0-based within its kind.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
pub enum Channel {
    /// Control command `u[i]`.
    Control(usize),
    /// Measured disturbance `d[i]`.
    Disturbance(usize),
    /// Measured output `y[i]`.
    Output(usize),
    /// Bilinear product `w = u[control] · y[output]`.
    Bilinear {
        /// Index of the control channel.
        control: usize,
        /// Index of the output channel (into all outputs, not the coupling list).
        output: usize,
    },
}

impl fmt::Display for Channel {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            Channel::Control(i) => write!(f, "u[{i}]"),
            Channel::Disturbance(i) => write!(f, "d[{i}]"),
            Channel::Output(i) => write!(f, "y[{i}]"),
            Channel::Bilinear { control, output } => write!(f, "u[{control}]*y[{output}]"),
        }
    }
}

/// Which data array a value or shape error refers to.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum DataArray {
    /// The control commands `u` (samples × controls).
    U,
    /// The measured outputs `y` (samples × outputs).
    Y,
    /// The measured disturbances `d` (samples × disturbances).
    D,
}

impl fmt::Display for DataArray {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            DataArray::U => "u",
            DataArray::Y => "y",
            DataArray::D => "d",
        })
    }
}

/// Errors of identification ([`crate::identify`], [`crate::ArxAccumulator`]) and of
/// evaluating an [`crate::ArxModel`] on data.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum IdentificationError {
    /// The ARX order must be at least 1.
    #[error("invalid ARX order p = {order}: the order must be at least 1")]
    InvalidOrder {
        /// The order that was asked for.
        order: usize,
    },
    /// A field of the identification spec is out of range.
    #[error("invalid identification spec: {field} {reason}")]
    InvalidSpec {
        /// The offending field.
        field: &'static str,
        /// What is wrong with it.
        reason: String,
    },
    /// No experiment was given.
    #[error("no experiment data was given")]
    NoData,
    /// An array has the wrong number of rows or columns.
    #[error(
        "shape mismatch in experiment {experiment}: {array} has {found} {dimension}, expected {expected}"
    )]
    ShapeMismatch {
        /// Index of the experiment (segment), 0-based.
        experiment: usize,
        /// The array with the wrong shape.
        array: DataArray,
        /// `"rows"` or `"columns"`.
        dimension: &'static str,
        /// What the spec or the other arrays require.
        expected: usize,
        /// What was given.
        found: usize,
    },
    /// Disturbance data is present when the spec has none, or missing when it has some.
    #[error("experiment {experiment}: {reason}")]
    DisturbanceMismatch {
        /// Index of the experiment, 0-based.
        experiment: usize,
        /// What is wrong.
        reason: &'static str,
    },
    /// Fewer regression windows than unknowns per output.
    #[error(
        "too few samples: {samples} samples in {experiments} experiment(s) give {windows} regression windows, \
         but order p = {order} has {needed} unknowns per output (need at least {needed_samples} samples in one experiment)"
    )]
    TooFewSamples {
        /// Total samples over all experiments.
        samples: usize,
        /// Number of experiments.
        experiments: usize,
        /// Regression windows available (each experiment gives `len − p`).
        windows: usize,
        /// Unknowns per output (rows of the regressor `V`).
        needed: usize,
        /// Samples one experiment would need on its own (`needed + p`).
        needed_samples: usize,
        /// The ARX order.
        order: usize,
    },
    /// NaN or ±inf in the data.
    #[error(
        "non-finite value {value} in {array} of experiment {experiment} at row {row}, column {column}"
    )]
    NonFinite {
        /// The array holding it.
        array: DataArray,
        /// Index of the experiment, 0-based.
        experiment: usize,
        /// Row (sample), 0-based.
        row: usize,
        /// Column (channel), 0-based.
        column: usize,
        /// The value found.
        value: f64,
    },
    /// The inputs (controls, disturbances, bilinear products and their lags) are linearly
    /// dependent: no ARX model can be told apart from the data.
    #[error(
        "inputs are not persistently exciting: the lagged inputs have rank {rank} but {needed} are needed; \
         dependent channels: {}",
        channel_list(.channels)
    )]
    InsufficientExcitation {
        /// The channels found dependent on the others.
        channels: Vec<Channel>,
        /// Numerical rank of the lagged-input block of `V`.
        rank: usize,
        /// Number of lagged-input rows of `V`.
        needed: usize,
    },
    /// A dense factorisation failed to converge (SVD); data is likely pathological.
    #[error("numerical failure in {what}")]
    Numerical {
        /// Which step failed.
        what: &'static str,
    },
}

fn channel_list(channels: &[Channel]) -> String {
    let names: Vec<String> = channels.iter().map(ToString::to_string).collect();
    names.join(", ")
}

/// Errors of controller design and of the runtime controllers.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ControlError {
    /// A design setting is out of range.
    #[error("invalid controller setting {field}: {reason}")]
    InvalidSettings {
        /// The offending setting.
        field: &'static str,
        /// What is wrong with it.
        reason: String,
    },
    /// A signal passed to `step` has the wrong length.
    #[error("{signal} has {found} entries, expected {expected}")]
    DimensionMismatch {
        /// Which signal.
        signal: &'static str,
        /// Entries the controller expects.
        expected: usize,
        /// Entries given.
        found: usize,
    },
    /// A signal passed to `step` holds NaN or ±inf.
    #[error("{signal}[{index}] is not finite ({value})")]
    NonFinite {
        /// Which signal.
        signal: &'static str,
        /// Index of the bad entry.
        index: usize,
        /// The value.
        value: f64,
    },
    /// The model does not fit the requested variant (for example preview without measured
    /// disturbances).
    #[error("model and variant do not fit: {reason}")]
    Incompatible {
        /// Why.
        reason: String,
    },
    /// A loaded gain file is malformed.
    #[error("invalid gain file: {reason}")]
    InvalidExport {
        /// What is wrong.
        reason: String,
    },
}
