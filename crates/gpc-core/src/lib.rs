//! gpc-core: identification of ARX / observer Markov parameter models and the building
//! blocks of generalized predictive control. Knows nothing of vehicles.
//!
//! Everything is in SI units as given by the caller; the library never rescales what it
//! returns. Samples are rows, channels are columns.

/// Defines `fn $name(args)` that runs `$body(args)` (an `#[inline(always)]` function
/// returning nothing) compiled for AVX-512 where the processor has it, and as built
/// elsewhere: the plain loops of `$body` then vectorise 8 wide without a hand-written
/// kernel.
macro_rules! with_avx512 {
    ($(#[$meta:meta])* $vis:vis fn $name:ident($($arg:ident: $ty:ty),* $(,)?) => $body:ident) => {
        $(#[$meta])*
        $vis fn $name($($arg: $ty),*) {
            #[cfg(target_arch = "x86_64")]
            if $crate::avx512::available() {
                #[target_feature(enable = "avx512f")]
                unsafe fn fast($($arg: $ty),*) {
                    $body($($arg),*)
                }
                // SAFETY: the processor has AVX-512F.
                return unsafe { fast($($arg),*) };
            }
            $body($($arg),*)
        }
    };
}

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
