//! Typed errors of the crate.

/// Everything that can go wrong when building or querying a damper model.
///
/// Constructors validate their parameters and return this error instead of panicking;
/// run-time queries (inverse, characterisation) return it for non-finite inputs.
///
/// # Example
///
/// ```
/// use mr_damper::{DamperError, TanhDamper, TanhParams};
///
/// let mut p = TanhParams::rd_8040_1();
/// p.beta_spm = -1.0;
/// assert!(matches!(TanhDamper::new(p), Err(DamperError::InvalidParameter { name: "beta_spm", .. })));
/// ```
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum DamperError {
    /// A model parameter is out of its valid range (or not finite).
    #[error("invalid parameter `{name}` = {value}: {reason}")]
    InvalidParameter {
        /// Parameter name, as spelled in the parameter struct.
        name: &'static str,
        /// The offending value.
        value: f64,
        /// What the parameter must satisfy.
        reason: &'static str,
    },
    /// A run-time input (force, velocity, current, stroke, time step) is NaN or infinite.
    #[error("input `{name}` = {value} is not finite")]
    NonFiniteInput {
        /// Input name.
        name: &'static str,
        /// The offending value.
        value: f64,
    },
    /// A characterisation request is invalid (e.g. zero samples per cycle).
    #[error("invalid test set-up: {0}")]
    InvalidTest(&'static str),
}

/// A preset damper that cannot be built by name ([`crate::presets::by_name`]).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PresetError {
    /// No preset has this name.
    #[error("unknown MR damper preset {name:?} (known: {})", crate::presets::NAMES.join(", "))]
    Unknown {
        /// The name given.
        name: String,
    },
    /// The force scale of the Spencer model is not finite and > 0.
    #[error("force_scale must be finite and > 0, got {value}")]
    ForceScale {
        /// The ratio given.
        value: f64,
    },
    /// An option given for a preset it does not apply to.
    #[error("{option} applies to the {preset} preset only")]
    NotApplicable {
        /// The option, e.g. `pre_yield_stroke_m`.
        option: &'static str,
        /// The preset it applies to.
        preset: &'static str,
    },
    /// The model rejected the resulting parameters.
    #[error(transparent)]
    Damper(#[from] DamperError),
}

/// Checks that `value` is finite and strictly positive.
pub(crate) fn positive(name: &'static str, value: f64) -> Result<f64, DamperError> {
    if value.is_finite() && value > 0.0 {
        Ok(value)
    } else {
        Err(DamperError::InvalidParameter {
            name,
            value,
            reason: "must be finite and > 0",
        })
    }
}

/// Checks that `value` is finite and non-negative.
pub(crate) fn non_negative(name: &'static str, value: f64) -> Result<f64, DamperError> {
    if value.is_finite() && value >= 0.0 {
        Ok(value)
    } else {
        Err(DamperError::InvalidParameter {
            name,
            value,
            reason: "must be finite and >= 0",
        })
    }
}

/// Checks that `value` is finite.
pub(crate) fn finite(name: &'static str, value: f64) -> Result<f64, DamperError> {
    if value.is_finite() {
        Ok(value)
    } else {
        Err(DamperError::InvalidParameter {
            name,
            value,
            reason: "must be finite",
        })
    }
}

/// Checks that a run-time input is finite.
pub(crate) fn finite_input(name: &'static str, value: f64) -> Result<f64, DamperError> {
    if value.is_finite() {
        Ok(value)
    } else {
        Err(DamperError::NonFiniteInput { name, value })
    }
}
