//! gpc-core: identification of ARX / observer Markov parameter models and the building
//! blocks of generalized predictive control. Knows nothing of vehicles.
//!
//! Everything is in SI units as given by the caller; the library never rescales what it
//! returns. Samples are rows, channels are columns.

#[cfg(target_arch = "x86_64")]
mod avx512;
pub mod control;
mod error;
pub mod ident;
mod linalg;
mod model;
mod spd;

pub use error::{Channel, ControlError, DataArray, IdentificationError};
pub use ident::{ArxAccumulator, ArxSpec, Experiment, LstsqMethod, SolverUsed, identify};
pub use model::{
    ArxCoefficients, ArxModel, FitReport, MODEL_FORMAT, MODEL_FORMAT_VERSION, ModelMetadata,
};
