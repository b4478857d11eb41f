//! Ride and control metrics of one simulated run (`docs/design.md` §13).
//!
//! - [`butterworth`]: the 4th-order 1 Hz Butterworth low-pass that smooths the report's squared
//!   objectives, designed and applied like scipy's `butter(..., output='sos')` + `sosfilt`, so
//!   a run's numbers can be checked against a Python notebook.
//! - [`weighting`]: ISO 2631-1 Wk and the vertical absorbed-power filter, discretised by Tustin
//!   at the sample rate the signal comes in (normally the 100 Hz control rate), with the
//!   one-number metrics a_w, VDV and absorbed power.
//! - [`run`]: every metric of one 150 m run (report eqs 27–32 and the ride metrics beside them)
//!   and the closed-/open-loop normalisation.
//! - [`ride_limit`]: the speed at which absorbed power reaches 6 W over a speed sweep, and
//!   the speed at which the driver's peak vertical acceleration reaches 2.5 g.
//!
//! Everything validates its input and returns [`MetricsError`] instead of panicking; the
//! sample-by-sample filter calls ([`SosFilter::process`]) do not validate, because they sit in
//! hot loops and NaN in gives NaN out.

pub mod butterworth;
pub mod ride_limit;
pub mod run;
pub mod weighting;

pub use butterworth::{Sos, SosFilter};
pub use ride_limit::{
    ABSORBED_POWER_LIMIT_W, OBSTACLE_ACCEL_LIMIT_MPS2, RideLimit, obstacle_limited_speed,
    ride_limited_speed,
};
pub use run::{
    CornerContact, Normalised, OBJECTIVE_LPF_CUTOFF_HZ, OBJECTIVE_LPF_ORDER, REPORT_Q1_DIAG,
    RunMetrics, RunSignals, normalised, point_vertical_accel_mps2, run_metrics,
};
pub use weighting::{
    Cascade, FT_PER_M, STANDARD_GRAVITY_MPS2, absorbed_power_vertical, absorbed_power_w,
    iso2631_wk, vdv, weighted_rms,
};

use std::ops::{Add, Div, Mul, Neg, Sub};

/// Everything that can be wrong with the input of a metric; each variant names the signal or
/// parameter so the caller can report which run and field is at fault.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum MetricsError {
    /// A filter was asked for at a sample rate that is zero, negative or not finite.
    #[error("sample rate {sample_rate_hz} Hz must be finite and > 0")]
    InvalidSampleRate {
        /// The offending sample rate, Hz.
        sample_rate_hz: f64,
    },
    /// A run's time step is zero, negative or not finite.
    #[error("time step dt_s = {dt_s} s must be finite and > 0")]
    InvalidTimeStep {
        /// The offending time step, s.
        dt_s: f64,
    },
    /// The Butterworth design supports even orders only (cascades of full second-order
    /// sections), up to 32.
    #[error("Butterworth order {order} must be even and between 2 and 32")]
    InvalidOrder {
        /// The requested order.
        order: usize,
    },
    /// A low-pass cutoff that is not strictly between 0 and the Nyquist frequency.
    #[error(
        "cutoff {cutoff_hz} Hz must be finite, > 0 and below the Nyquist frequency {nyquist_hz} Hz"
    )]
    InvalidCutoff {
        /// The requested cutoff, Hz.
        cutoff_hz: f64,
        /// Half the sample rate, Hz.
        nyquist_hz: f64,
    },
    /// A weighting filter has a section whose characteristic frequency is at or above Nyquist,
    /// so the filter cannot be represented at this sample rate.
    #[error("{filter} needs a sample rate above {min_hz} Hz, got {sample_rate_hz} Hz")]
    SampleRateTooLow {
        /// Which filter.
        filter: &'static str,
        /// The smallest usable sample rate (exclusive), Hz.
        min_hz: f64,
        /// The sample rate given, Hz.
        sample_rate_hz: f64,
    },
    /// An array's length does not match the run's shape.
    #[error("`{signal}` has {found} values, expected {expected}")]
    LengthMismatch {
        /// The field or argument name.
        signal: &'static str,
        /// The length the other inputs imply.
        expected: usize,
        /// The length given.
        found: usize,
    },
    /// An array that must hold at least one sample is empty.
    #[error("`{signal}` is empty")]
    Empty {
        /// The field or argument name.
        signal: &'static str,
    },
    /// A sample is NaN or infinite.
    #[error("`{signal}` is not finite ({value}) at sample {sample}, channel {channel}")]
    NonFinite {
        /// The field or argument name.
        signal: &'static str,
        /// Time index (row) of the sample.
        sample: usize,
        /// Column of the sample (0 for one-column signals).
        channel: usize,
        /// The offending value.
        value: f64,
    },
    /// A dimension (number of outputs or corners) is zero.
    #[error("`{name}` must be >= 1")]
    InvalidDimension {
        /// The field name.
        name: &'static str,
    },
    /// A scalar parameter is outside its domain.
    #[error("`{name}` = {value}: {reason}")]
    InvalidParameter {
        /// The parameter name.
        name: &'static str,
        /// The offending value.
        value: f64,
        /// What the parameter must satisfy.
        reason: &'static str,
    },
    /// One element of an array is outside its domain.
    #[error("`{name}`[{index}] = {value}: {reason}")]
    InvalidElement {
        /// The field or argument name.
        name: &'static str,
        /// Index into the array.
        index: usize,
        /// The offending value.
        value: f64,
        /// What the element must satisfy.
        reason: &'static str,
    },
}

/// Checks a sample rate is finite and positive and returns it.
fn check_sample_rate(sample_rate_hz: f64) -> Result<f64, MetricsError> {
    if sample_rate_hz.is_finite() && sample_rate_hz > 0.0 {
        Ok(sample_rate_hz)
    } else {
        Err(MetricsError::InvalidSampleRate { sample_rate_hz })
    }
}

/// Checks a row-major signal with `channels` columns for NaN and infinities, naming the first
/// offending sample.
fn check_finite(signal: &'static str, data: &[f64], channels: usize) -> Result<(), MetricsError> {
    match data.iter().position(|v| !v.is_finite()) {
        None => Ok(()),
        Some(i) => Err(MetricsError::NonFinite {
            signal,
            sample: i / channels.max(1),
            channel: i % channels.max(1),
            value: data[i],
        }),
    }
}

/// Checks a one-column signal is non-empty and finite.
fn check_signal(signal: &'static str, data: &[f64]) -> Result<(), MetricsError> {
    if data.is_empty() {
        return Err(MetricsError::Empty { signal });
    }
    check_finite(signal, data, 1)
}

/// Minimal complex number for filter design and frequency responses (keeps the module free of
/// a num-complex dependency).
#[derive(Debug, Clone, Copy, PartialEq)]
struct Complex {
    re: f64,
    im: f64,
}

impl Complex {
    const fn new(re: f64, im: f64) -> Self {
        Self { re, im }
    }

    /// e^{jθ}.
    fn cis(theta: f64) -> Self {
        let (s, c) = theta.sin_cos();
        Self::new(c, s)
    }

    fn norm_sqr(self) -> f64 {
        self.re * self.re + self.im * self.im
    }

    fn norm(self) -> f64 {
        self.re.hypot(self.im)
    }
}

impl Add for Complex {
    type Output = Self;
    fn add(self, o: Self) -> Self {
        Self::new(self.re + o.re, self.im + o.im)
    }
}

impl Sub for Complex {
    type Output = Self;
    fn sub(self, o: Self) -> Self {
        Self::new(self.re - o.re, self.im - o.im)
    }
}

impl Mul for Complex {
    type Output = Self;
    fn mul(self, o: Self) -> Self {
        Self::new(
            self.re * o.re - self.im * o.im,
            self.re * o.im + self.im * o.re,
        )
    }
}

impl Mul<f64> for Complex {
    type Output = Self;
    fn mul(self, k: f64) -> Self {
        Self::new(self.re * k, self.im * k)
    }
}

impl Div for Complex {
    type Output = Self;
    fn div(self, o: Self) -> Self {
        let d = o.norm_sqr();
        Self::new(
            (self.re * o.re + self.im * o.im) / d,
            (self.im * o.re - self.re * o.im) / d,
        )
    }
}

impl Neg for Complex {
    type Output = Self;
    fn neg(self) -> Self {
        Self::new(-self.re, -self.im)
    }
}
