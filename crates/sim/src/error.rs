//! Errors of the simulation layer: one enum per concern, each naming the file, field or
//! run it is about, so a user can fix the input without reading the source.

use std::path::PathBuf;

/// A problem in an experiment file or its values (exit code 2 at the CLI).
#[derive(Debug, thiserror::Error)]
pub enum ConfigError {
    /// The TOML did not parse or has an unknown key; `message` carries toml's line/column.
    #[error("{file}: {message}")]
    Parse {
        /// The file (or `<embedded default>`).
        file: String,
        /// toml's message, with line and column.
        message: String,
    },
    /// A field has a value outside its domain.
    #[error("{file}: field `{field}`: {reason}")]
    Invalid {
        /// The file (or `<embedded default>`).
        file: String,
        /// Dotted field path, e.g. `sweep.speeds_kmh[3]`.
        field: String,
        /// What is wrong and what is allowed.
        reason: String,
    },
    /// A file the experiment refers to could not be read.
    #[error("{file}: cannot read {path}: {source}")]
    Io {
        /// The experiment file.
        file: String,
        /// The referenced path.
        path: PathBuf,
        /// The OS error.
        #[source]
        source: std::io::Error,
    },
    /// A road the experiment refers to is invalid.
    #[error("{file}: road `{road}`: {source}")]
    Road {
        /// The experiment file.
        file: String,
        /// The road's name.
        road: String,
        /// What vehicle-dyn found.
        #[source]
        source: vehicle_dyn::RoadError,
    },
    /// Vehicle parameters are invalid.
    #[error("{file}: vehicle: {source}")]
    Vehicle {
        /// The experiment file.
        file: String,
        /// What vehicle-dyn found (boxed: it can carry a whole TOML parse error).
        #[source]
        source: Box<vehicle_dyn::ParamError>,
    },
}

/// A failure while running a simulation (exit code 1 at the CLI).
#[derive(Debug, thiserror::Error)]
pub enum SimError {
    /// Bad configuration.
    #[error(transparent)]
    Config(#[from] ConfigError),
    /// The identification experiment or fit failed.
    #[error("identification for {what}: {source}")]
    Identification {
        /// Which model (vehicle configuration and variant).
        what: String,
        /// What gpc-core found.
        #[source]
        source: gpc_core::IdentificationError,
    },
    /// A controller could not be designed or stepped.
    #[error("controller {controller}: {source}")]
    Control {
        /// The controller's name.
        controller: String,
        /// What gpc-core found.
        #[source]
        source: gpc_core::ControlError,
    },
    /// The plant could not be built or stepped.
    #[error("plant at t = {time_s:.3} s ({run}): {source}")]
    Step {
        /// The run, e.g. `sine 50 km/h gpc-preview`.
        run: String,
        /// Simulation time, s.
        time_s: f64,
        /// What vehicle-dyn found.
        #[source]
        source: vehicle_dyn::StepError,
    },
    /// A sensor channel is not available on the plant.
    #[error("sensors: {0}")]
    Sensor(#[from] vehicle_dyn::SensorError),
    /// The MR damper model rejected its input.
    #[error("MR damper ({run}): {source}")]
    Damper {
        /// The run.
        run: String,
        /// What mr-damper found.
        #[source]
        source: mr_damper::DamperError,
    },
    /// The run diverged (a state became non-finite or absurdly large).
    #[error("{run} diverged at t = {time_s:.3} s: {what}")]
    Diverged {
        /// The run.
        run: String,
        /// Simulation time, s.
        time_s: f64,
        /// Which signal.
        what: String,
    },
    /// Metrics could not be computed.
    #[error("metrics ({run}): {message}")]
    Metrics {
        /// The run.
        run: String,
        /// What went wrong.
        message: String,
    },
    /// Reading or writing an output file failed.
    #[error("{path}: {message}")]
    Output {
        /// The file.
        path: PathBuf,
        /// What went wrong.
        message: String,
    },
    /// An output path that cannot be written as given (a directory, device node, FIFO or
    /// socket where a file goes): the user's input, refused before writing.
    #[error("{path}: {message}")]
    OutputPath {
        /// The path as given.
        path: PathBuf,
        /// Why it cannot be written.
        message: String,
    },
}

impl SimError {
    /// Whether the error is the user's input (CLI exit code 2) rather than a failure while
    /// running (exit code 1).
    #[must_use]
    pub fn is_input_error(&self) -> bool {
        matches!(self, SimError::Config(_) | SimError::OutputPath { .. })
    }
}
