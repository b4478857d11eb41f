//! Error types, one enum per concern.

use std::path::PathBuf;

/// An invalid vehicle or integrator parameter, or a parameter file that cannot be read.
#[derive(Debug, thiserror::Error)]
pub enum ParamError {
    /// A parameter is out of its valid range or not finite.
    #[error("invalid parameter {field} = {value}: {reason}")]
    Invalid {
        /// Name of the field, as in the TOML file.
        field: &'static str,
        /// The offending value.
        value: f64,
        /// What the value must satisfy.
        reason: &'static str,
    },
    /// A TOML parameter file does not parse or does not match the schema.
    #[error("cannot read parameter file {name}: {source}")]
    Toml {
        /// File name, or a label of the embedded preset.
        name: String,
        /// The TOML error (carries line and column).
        #[source]
        source: toml::de::Error,
    },
    /// A parameter file cannot be opened.
    #[error("cannot open parameter file {path}: {source}")]
    Io {
        /// The path given.
        path: PathBuf,
        /// The I/O error.
        #[source]
        source: std::io::Error,
    },
}

/// A road profile that cannot be read or built.
#[derive(Debug, thiserror::Error)]
pub enum RoadError {
    /// A CSV road file cannot be opened or read.
    #[error("{file}: cannot read: {message}")]
    Io {
        /// File name.
        file: String,
        /// What went wrong.
        message: String,
    },
    /// A CSV road file is malformed; `line` is 1-based.
    #[error("{file}:{line}: {message}")]
    Csv {
        /// File name.
        file: String,
        /// 1-based line number of the offending row (0 when the file itself is at fault).
        line: u64,
        /// What is wrong with that line.
        message: String,
    },
    /// A road generator parameter is invalid.
    #[error("invalid road parameter {field} = {value}: {reason}")]
    Invalid {
        /// Name of the parameter.
        field: &'static str,
        /// The offending value.
        value: f64,
        /// What the value must satisfy.
        reason: &'static str,
    },
    /// A road parameter (a length or height, m) is NaN or infinite.
    #[error("{field} must be finite, got {value}")]
    NotFinite {
        /// Name of the parameter.
        field: &'static str,
        /// The offending value.
        value: f64,
    },
    /// A road parameter is not finite or outside its bound.
    #[error("{field} must be finite and {bound}, got {value}")]
    OutOfBound {
        /// Name of the parameter.
        field: &'static str,
        /// The offending value.
        value: f64,
        /// The bound it must satisfy, e.g. `> 0`.
        bound: &'static str,
    },
    /// A curb that ends before it starts.
    #[error("end_m ({end_m}) must not be before start_m ({start_m})")]
    CurbEnds {
        /// Start of the curb, m.
        start_m: f64,
        /// End of the curb, m.
        end_m: f64,
    },
    /// A track name that is neither left nor right.
    #[error("track must be \"left\" or \"right\", got {name:?}")]
    UnknownTrack {
        /// The name given.
        name: String,
    },
    /// An analytic road cannot be sampled over this length and spacing.
    #[error("length_m ({length_m}) and dx_m ({dx_m}) must be > 0 and give at most 1e7 points")]
    Sampling {
        /// Length to sample, m.
        length_m: f64,
        /// Sample spacing, m.
        dx_m: f64,
    },
}

pub use crate::quantity_names::UnknownQuantity;

/// A sensor channel list that cannot be built from names.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SensorSpecError {
    /// Channel `index` (0-based) has a NaN or infinite scale.
    #[error("sensors[{index}]: scale must be finite")]
    Scale {
        /// The channel's index in the list.
        index: usize,
    },
    /// A channel names an unknown quantity.
    #[error(transparent)]
    Quantity(#[from] UnknownQuantity),
    /// The list is empty.
    #[error("sensors must list at least one channel")]
    Empty,
}

/// A plant step that cannot be taken.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum StepError {
    /// A slice argument has the wrong length.
    #[error("{what}: expected {expected} entries, got {got}")]
    Length {
        /// Which argument.
        what: &'static str,
        /// Required length.
        expected: usize,
        /// Given length.
        got: usize,
    },
    /// An actuator force is NaN or infinite.
    #[error("actuator force at corner {corner} is not finite ({value})")]
    NonFiniteInput {
        /// Corner index.
        corner: usize,
        /// The value given.
        value: f64,
    },
    /// The state became NaN or infinite (an unstable element or input); the plant keeps
    /// the last finite state.
    #[error("state diverged (not finite) during the step starting at t = {t_s} s")]
    Diverged {
        /// Start time of the failed step, s.
        t_s: f64,
    },
}

/// A sensor channel the plant cannot provide, or a wrong output length.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum SensorError {
    /// The plant has no such quantity (e.g. roll on a quarter car, or a corner out of range).
    #[error("the plant does not provide the quantity {0:?}")]
    Unsupported(crate::quantity::Quantity),
    /// The output slice has the wrong length.
    #[error("sensor output: expected {expected} entries, got {got}")]
    Length {
        /// Number of channels.
        expected: usize,
        /// Given length.
        got: usize,
    },
}
