//! A damper dyno in software: sinusoidal stroke tests, loops, energy per cycle, force ratios.
//!
//! Every result is a plain struct with `serde::Serialize` and `csv_header`/`csv_row`
//! helpers, ready for CSV files and plots.

use crate::error::{DamperError, finite_input};
use crate::{DamperModel, rk4_step};

/// One sinusoidal stroke test: x(t) = A·sin(2πft), v(t) = 2πfA·cos(2πft), constant current.
///
/// # Example
///
/// ```
/// let t = mr_damper::characterize::SineTest::new(0.015, 2.5, 1.5);
/// assert_eq!(t.samples_per_cycle, 400);
/// ```
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct SineTest {
    /// Stroke amplitude A in m (> 0).
    pub amplitude_m: f64,
    /// Frequency f in Hz (> 0).
    pub frequency_hz: f64,
    /// Constant coil current in A (Spencer model: filtered voltage in V).
    pub current_a: f64,
    /// Whole cycles run before the recorded one (so hysteretic states settle).
    pub warmup_cycles: usize,
    /// Samples recorded over the last cycle (≥ 4).
    pub samples_per_cycle: usize,
    /// Largest integration step in s of the model's state (RK4); the energy integral uses
    /// the same steps (trapezoidal rule on −F·v).
    pub max_step_s: f64,
}

impl SineTest {
    /// A test with 2 warm-up cycles, 400 samples per cycle and steps of at most 2e-5 s (fine
    /// enough for the Spencer model, see `docs/mr-damper.md`).
    ///
    /// # Example
    ///
    /// ```
    /// let t = mr_damper::characterize::SineTest::new(0.02, 1.0, 0.0);
    /// assert_eq!(t.warmup_cycles, 2);
    /// ```
    pub fn new(amplitude_m: f64, frequency_hz: f64, current_a: f64) -> Self {
        Self {
            amplitude_m,
            frequency_hz,
            current_a,
            warmup_cycles: 2,
            samples_per_cycle: 400,
            max_step_s: 2e-5,
        }
    }
}

/// One sample of a force–displacement / force–velocity loop.
///
/// # Example
///
/// ```
/// let s = mr_damper::characterize::LoopSample { time_s: 0.0, stroke_m: 0.0, stroke_velocity_mps: 0.1, force_n: -10.0 };
/// assert_eq!(s.csv_row(), "0,0,0.1,-10");
/// ```
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct LoopSample {
    /// Time in s from the start of the recorded cycle.
    pub time_s: f64,
    /// Stroke x in m.
    pub stroke_m: f64,
    /// Stroke velocity v in m/s.
    pub stroke_velocity_mps: f64,
    /// Force F in N (positive extending).
    pub force_n: f64,
}

impl LoopSample {
    /// CSV header matching [`LoopSample::csv_row`].
    ///
    /// # Example
    ///
    /// ```
    /// assert!(mr_damper::characterize::LoopSample::csv_header().starts_with("time_s,"));
    /// ```
    pub fn csv_header() -> &'static str {
        "time_s,stroke_m,stroke_velocity_mps,force_n"
    }

    /// This sample as a CSV row.
    ///
    /// # Example
    ///
    /// ```
    /// let s = mr_damper::characterize::LoopSample { time_s: 1.0, stroke_m: 2.0, stroke_velocity_mps: 3.0, force_n: 4.0 };
    /// assert_eq!(s.csv_row(), "1,2,3,4");
    /// ```
    pub fn csv_row(&self) -> String {
        format!(
            "{},{},{},{}",
            self.time_s, self.stroke_m, self.stroke_velocity_mps, self.force_n
        )
    }
}

/// The result of one [`SineTest`]: the recorded loop and its summary.
///
/// # Example
///
/// ```
/// use mr_damper::{characterize::{run_sine, SineTest}, presets};
/// let r = run_sine(&presets::rd_8040_1_tanh(), &SineTest::new(0.01, 2.0, 0.5)).unwrap();
/// assert!(r.energy_dissipated_j > 0.0);
/// ```
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct CycleResult {
    /// The test.
    pub test: SineTest,
    /// Largest |F| in N over the recorded cycle.
    pub peak_force_n: f64,
    /// Smallest (most negative) F in N.
    pub min_force_n: f64,
    /// Largest F in N.
    pub max_force_n: f64,
    /// Energy dissipated over the recorded cycle, −∮F dx = −∫F·v dt, in J (≥ 0 for a passive
    /// damper).
    pub energy_dissipated_j: f64,
    /// The recorded loop (force–displacement and force–velocity).
    pub samples: Vec<LoopSample>,
}

impl CycleResult {
    /// CSV header matching [`CycleResult::csv_summary_row`].
    ///
    /// # Example
    ///
    /// ```
    /// assert!(mr_damper::characterize::CycleResult::csv_summary_header().contains("energy_dissipated_j"));
    /// ```
    pub fn csv_summary_header() -> &'static str {
        "amplitude_m,frequency_hz,current_a,peak_force_n,min_force_n,max_force_n,energy_dissipated_j"
    }

    /// The summary (no samples) as a CSV row.
    ///
    /// # Example
    ///
    /// ```
    /// use mr_damper::{characterize::{run_sine, SineTest}, presets};
    /// let r = run_sine(&presets::rd_8040_1_tanh(), &SineTest::new(0.01, 2.0, 0.5)).unwrap();
    /// assert_eq!(r.csv_summary_row().split(',').count(), 7);
    /// ```
    pub fn csv_summary_row(&self) -> String {
        format!(
            "{},{},{},{},{},{},{}",
            self.test.amplitude_m,
            self.test.frequency_hz,
            self.test.current_a,
            self.peak_force_n,
            self.min_force_n,
            self.max_force_n,
            self.energy_dissipated_j
        )
    }
}

/// Runs one sinusoidal stroke test from the model's initial state.
///
/// # Example
///
/// ```
/// use mr_damper::{characterize::{run_sine, SineTest}, presets};
/// let d = presets::hmmwv_bidirectional();
/// let r = run_sine(&d, &SineTest::new(0.02, 2.0, 1.5)).unwrap();
/// assert_eq!(r.samples.len(), 401);
/// assert!(r.peak_force_n > 5e3);
/// ```
pub fn run_sine<M: DamperModel + ?Sized>(
    model: &M,
    test: &SineTest,
) -> Result<CycleResult, DamperError> {
    let a = finite_input("amplitude_m", test.amplitude_m)?;
    let f = finite_input("frequency_hz", test.frequency_hz)?;
    let i = finite_input("current_a", test.current_a)?;
    let max_step = finite_input("max_step_s", test.max_step_s)?;
    if a <= 0.0 || f <= 0.0 || max_step <= 0.0 {
        return Err(DamperError::InvalidTest(
            "amplitude, frequency and max_step_s must be > 0",
        ));
    }
    if test.samples_per_cycle < 4 {
        return Err(DamperError::InvalidTest("samples_per_cycle must be >= 4"));
    }
    let period = 1.0 / f;
    let n_samples = test.samples_per_cycle;
    let sub = ((period / n_samples as f64) / max_step).ceil();
    if !(sub.is_finite() && sub * (n_samples as f64) * (test.warmup_cycles as f64 + 1.0) <= 1e9) {
        return Err(DamperError::InvalidTest("more than 1e9 integration steps"));
    }
    let sub = sub.max(1.0) as usize;
    let h = period / (n_samples * sub) as f64;
    let w = 2.0 * core::f64::consts::PI * f;
    let motion = |t: f64| {
        let (s, c) = (w * t).sin_cos();
        (a * s, a * w * c)
    };
    let mut state = model.initial_state();
    let steps_per_cycle = n_samples * sub;
    // warm-up
    for k in 0..test.warmup_cycles * steps_per_cycle {
        let t = (k % steps_per_cycle) as f64 * h;
        state = rk4_step(
            model,
            &state,
            h,
            [motion(t), motion(t + 0.5 * h), motion(t + h)],
            i,
        );
    }
    let mut samples = Vec::with_capacity(n_samples + 1);
    let mut energy = 0.0;
    let (x0, v0) = motion(0.0);
    let f_start = model.force(&state, x0, v0, i);
    let mut p_prev = -f_start * v0;
    samples.push(LoopSample {
        time_s: 0.0,
        stroke_m: x0,
        stroke_velocity_mps: v0,
        force_n: f_start,
    });
    let (mut f_min, mut f_max) = (f_start, f_start);
    for k in 0..steps_per_cycle {
        let t = k as f64 * h;
        state = rk4_step(
            model,
            &state,
            h,
            [motion(t), motion(t + 0.5 * h), motion(t + h)],
            i,
        );
        let t1 = (k + 1) as f64 * h;
        let (x, v) = motion(t1);
        let force = model.force(&state, x, v, i);
        let p = -force * v;
        energy += 0.5 * h * (p + p_prev);
        p_prev = p;
        f_min = f_min.min(force);
        f_max = f_max.max(force);
        if (k + 1) % sub == 0 {
            samples.push(LoopSample {
                time_s: t1,
                stroke_m: x,
                stroke_velocity_mps: v,
                force_n: force,
            });
        }
    }
    Ok(CycleResult {
        test: *test,
        peak_force_n: f_min.abs().max(f_max.abs()),
        min_force_n: f_min,
        max_force_n: f_max,
        energy_dissipated_j: energy,
        samples,
    })
}

/// Runs [`run_sine`] over every combination of amplitudes, frequencies and currents (in that
/// nesting order), with the other settings taken from `base`.
///
/// # Example
///
/// ```
/// use mr_damper::{characterize::{sweep, SineTest}, presets};
/// let d = presets::rd_8040_1_tanh();
/// let r = sweep(&d, &[0.01, 0.02], &[1.0], &[0.0, 1.0], &SineTest::new(0.01, 1.0, 0.0)).unwrap();
/// assert_eq!(r.len(), 4);
/// ```
pub fn sweep<M: DamperModel + ?Sized>(
    model: &M,
    amplitudes_m: &[f64],
    frequencies_hz: &[f64],
    currents_a: &[f64],
    base: &SineTest,
) -> Result<Vec<CycleResult>, DamperError> {
    let mut out = Vec::with_capacity(
        amplitudes_m
            .len()
            .saturating_mul(frequencies_hz.len())
            .saturating_mul(currents_a.len())
            .min(1 << 16),
    );
    for &a in amplitudes_m {
        for &f in frequencies_hz {
            for &i in currents_a {
                let t = SineTest {
                    amplitude_m: a,
                    frequency_hz: f,
                    current_a: i,
                    ..*base
                };
                out.push(run_sine(model, &t)?);
            }
        }
    }
    Ok(out)
}

/// Force levels at one velocity and the ratios that characterise a bidirectional damper:
/// dynamic range D = F(i_max)/F(i_cancel) and fail-safe ratio F(0)/F(i_cancel).
///
/// # Example
///
/// ```
/// use mr_damper::{characterize::force_ratios, presets};
/// let d = presets::hmmwv_bidirectional();
/// let r = force_ratios(&d, &d.sliding_state(0.5), 0.0, 0.5, 1.5, -1.0).unwrap();
/// assert!(r.dynamic_range > r.fail_safe_ratio && r.fail_safe_ratio > 1.0);
/// ```
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct ForceRatios {
    /// Stroke velocity in m/s.
    pub stroke_velocity_mps: f64,
    /// Force in N at i_max.
    pub force_max_current_n: f64,
    /// Force in N at zero current (fail-safe).
    pub force_zero_current_n: f64,
    /// Force in N at the cancelling current.
    pub force_cancel_current_n: f64,
    /// F(i_max)/F(i_cancel).
    pub dynamic_range: f64,
    /// F(0)/F(i_cancel).
    pub fail_safe_ratio: f64,
}

impl ForceRatios {
    /// CSV header matching [`ForceRatios::csv_row`].
    ///
    /// # Example
    ///
    /// ```
    /// assert!(mr_damper::characterize::ForceRatios::csv_header().ends_with("fail_safe_ratio"));
    /// ```
    pub fn csv_header() -> &'static str {
        "stroke_velocity_mps,force_max_current_n,force_zero_current_n,force_cancel_current_n,dynamic_range,fail_safe_ratio"
    }

    /// As a CSV row.
    ///
    /// # Example
    ///
    /// ```
    /// use mr_damper::{characterize::force_ratios, presets};
    /// let d = presets::hmmwv_bidirectional();
    /// let r = force_ratios(&d, &d.sliding_state(0.5), 0.0, 0.5, 1.5, -1.0).unwrap();
    /// assert_eq!(r.csv_row().split(',').count(), 6);
    /// ```
    pub fn csv_row(&self) -> String {
        format!(
            "{},{},{},{},{},{}",
            self.stroke_velocity_mps,
            self.force_max_current_n,
            self.force_zero_current_n,
            self.force_cancel_current_n,
            self.dynamic_range,
            self.fail_safe_ratio
        )
    }
}

/// Evaluates [`ForceRatios`] at one state, stroke and velocity (use a steady state, e.g.
/// [`crate::BidirectionalPmDamper::sliding_state`], for hysteretic models).
///
/// # Example
///
/// ```
/// use mr_damper::{characterize::force_ratios, presets};
/// let d = presets::hmmwv_bidirectional();
/// let r = force_ratios(&d, &d.sliding_state(0.5), 0.0, 0.5, 1.5, d.cancelling_current_a()).unwrap();
/// assert!(r.dynamic_range > 5.0);
/// ```
pub fn force_ratios<M: DamperModel + ?Sized>(
    model: &M,
    state: &M::State,
    stroke_m: f64,
    stroke_velocity_mps: f64,
    current_max_a: f64,
    current_cancel_a: f64,
) -> Result<ForceRatios, DamperError> {
    finite_input("stroke_m", stroke_m)?;
    finite_input("stroke_velocity_mps", stroke_velocity_mps)?;
    finite_input("current_max_a", current_max_a)?;
    finite_input("current_cancel_a", current_cancel_a)?;
    let f = |i: f64| model.force(state, stroke_m, stroke_velocity_mps, i);
    let (fm, f0, fc) = (f(current_max_a), f(0.0), f(current_cancel_a));
    Ok(ForceRatios {
        stroke_velocity_mps,
        force_max_current_n: fm,
        force_zero_current_n: f0,
        force_cancel_current_n: fc,
        dynamic_range: fm / fc,
        fail_safe_ratio: f0 / fc,
    })
}
