//! Fixed-step classical RK4 with N substeps per control period.

use crate::error::ParamError;
use crate::params::positive;
use nalgebra::SVector;

/// Integration settings: the control period (inputs held over it) and the number of RK4
/// substeps per period. Defaults: 0.01 s and 10 substeps (1 ms).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Integrator {
    control_period_s: f64,
    substeps: usize,
}

impl Default for Integrator {
    fn default() -> Self {
        Self {
            control_period_s: 0.01,
            substeps: 10,
        }
    }
}

impl Integrator {
    /// A control period (s, > 0) split into `substeps` (≥ 1) RK4 steps.
    ///
    /// ```
    /// let i = vehicle_dyn::Integrator::new(0.01, 10).unwrap();
    /// assert!((i.substep_s() - 1e-3).abs() < 1e-15);
    /// assert!(vehicle_dyn::Integrator::new(0.0, 10).is_err());
    /// ```
    pub fn new(control_period_s: f64, substeps: usize) -> Result<Self, ParamError> {
        positive("control_period_s", control_period_s)?;
        if substeps == 0 {
            return Err(ParamError::Invalid {
                field: "substeps",
                value: 0.0,
                reason: "must be >= 1",
            });
        }
        Ok(Self {
            control_period_s,
            substeps,
        })
    }
    /// Control period, s.
    pub fn control_period_s(&self) -> f64 {
        self.control_period_s
    }
    /// Number of RK4 substeps per control period.
    pub fn substeps(&self) -> usize {
        self.substeps
    }
    /// Substep length, s.
    pub fn substep_s(&self) -> f64 {
        self.control_period_s / self.substeps as f64
    }
}

/// One classical RK4 step of `x' = f(t, x)` from `t` with step `h`; allocation-free.
///
/// ```
/// use nalgebra::SVector;
/// // x' = -x from 1: one step of h = 0.1 equals the 4th-order Taylor polynomial of e^-0.1.
/// let x = vehicle_dyn::integrate::rk4_step(|_t, x: &SVector<f64, 1>| -x, 0.0, &SVector::from([1.0]), 0.1);
/// let h: f64 = 0.1;
/// assert!((x[0] - (1.0 - h + h * h / 2.0 - h.powi(3) / 6.0 + h.powi(4) / 24.0)).abs() < 1e-15);
/// ```
#[inline]
pub fn rk4_step<const N: usize>(
    mut f: impl FnMut(f64, &SVector<f64, N>) -> SVector<f64, N>,
    t: f64,
    x: &SVector<f64, N>,
    h: f64,
) -> SVector<f64, N> {
    let k1 = f(t, x);
    let k2 = f(t + 0.5 * h, &(x + k1 * (0.5 * h)));
    let k3 = f(t + 0.5 * h, &(x + k2 * (0.5 * h)));
    let k4 = f(t + h, &(x + k3 * h));
    x + (k1 + (k2 + k3) * 2.0 + k4) * (h / 6.0)
}

/// One classical RK4 step of `x' = f(t, x)` from `t0` to `t1` (h = t1 − t0), evaluating `f`
/// at exactly `t0`, the midpoint and `t1`, so that consecutive substeps share their end
/// times bit for bit (callers may cache time-dependent inputs); allocation-free.
#[inline]
pub fn rk4_step_between<const N: usize>(
    mut f: impl FnMut(f64, &SVector<f64, N>) -> SVector<f64, N>,
    t0: f64,
    t1: f64,
    x: &SVector<f64, N>,
) -> SVector<f64, N> {
    let h = t1 - t0;
    let [_, tm, _] = stage_times(t0, t1);
    let k1 = f(t0, x);
    let k2 = f(tm, &(x + k1 * (0.5 * h)));
    let k3 = f(tm, &(x + k2 * (0.5 * h)));
    let k4 = f(t1, &(x + k3 * h));
    x + (k1 + (k2 + k3) * 2.0 + k4) * (h / 6.0)
}

/// The times `[t0, midpoint, t1]` at which [`rk4_step_between`] evaluates `f`, bit for bit,
/// for callers that look time-dependent inputs up before the stages.
#[inline]
pub fn stage_times(t0: f64, t1: f64) -> [f64; 3] {
    [t0, t0 + 0.5 * (t1 - t0), t1]
}

/// Substeps per control period that keep RK4 stable, with a factor-2 margin, on a damping
/// of `slope_ns_per_m` (N·s/m, the steepest `dF/dv` of a force element at the wheel) acting
/// on a mass of `mass_kg` (the lightest unsprung mass): the mode `λ = −c/m` needs
/// `h·|λ| ≤ 2.785` (RK4's stability limit on the negative real axis), so `h ≤ 1.39·m/c`.
/// At least `min_substeps`.
///
/// ```
/// use vehicle_dyn::integrate::stable_substeps;
/// // The MR damper's 8.14e5 N·s/m strut slope at a 0.49 motion ratio, 100 kg unsprung.
/// assert_eq!(stable_substeps(0.01, 0.49 * 0.49 * 8.14e5, 100.0, 10), 15);
/// assert_eq!(stable_substeps(0.01, 0.0, 100.0, 10), 10);
/// ```
pub fn stable_substeps(
    control_period_s: f64,
    slope_ns_per_m: f64,
    mass_kg: f64,
    min_substeps: usize,
) -> usize {
    if !(slope_ns_per_m > 0.0 && mass_kg > 0.0 && control_period_s > 0.0) {
        return min_substeps;
    }
    let h_max = 0.5 * 2.785 * mass_kg / slope_ns_per_m;
    let n = (control_period_s / h_max).ceil();
    if n.is_finite() && n < 1e6 {
        min_substeps.max(n as usize)
    } else {
        min_substeps
    }
}
