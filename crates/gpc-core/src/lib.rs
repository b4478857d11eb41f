//! gpc-core: identification of ARX / observer Markov parameter models and the building
//! blocks of generalized predictive control. Knows nothing of vehicles.
//!
//! Everything is in SI units as given by the caller; the library never rescales what it
//! returns. Samples are rows, channels are columns.
//!
//! All `unsafe` code is in [`kernels`] (the hand-written SIMD kernels), with a `SAFETY:`
//! comment on every block; the rest of the crate cannot hold any (`deny(unsafe_code)`).

#![deny(unsafe_code)]

pub mod control;
mod error;
pub mod ident;
#[allow(unsafe_code)]
pub mod kernels;
mod linalg;
mod model;
mod segment;

pub use error::{Channel, ControlError, DataArray, IdentificationError};
pub use ident::{ArxAccumulator, ArxSpec, LstsqMethod, Segment, SolverUsed, identify};
pub use model::{
    ArxCoefficients, ArxModel, FitReport, MODEL_FORMAT, MODEL_FORMAT_VERSION, ModelMetadata,
};
