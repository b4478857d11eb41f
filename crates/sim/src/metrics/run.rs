//! Every metric of one run (report eqs 27–32, `docs/design.md` §13.1) and the
//! closed-/open-loop normalisation.
//!
//! A run is 150 m at constant speed; its signals are sampled at the control rate fs = 1/Δt and
//! used whole (no lead-in is cut: the report averages "over the entire run time"). The three
//! objectives are the run averages J̄ = (1/N) Σ_k ℒ{·}(t_k) of a squared signal smoothed by
//! ℒ = causal 4th-order 1 Hz Butterworth from zero state ([`SosFilter`]). Because ℒ has DC
//! gain 1, J̄ is the plain mean square less a start-up deficit of about the filter's group
//! delay (≈ 0.42 s) over the run time.

use super::butterworth::SosFilter;
use super::weighting::{absorbed_power, wk_metrics};
use super::{MetricsError, check_finite};

/// The report's output weights Q1 = diag(50, 10, 1) for (CG vertical acceleration in g, pitch
/// in deg, roll in deg) (report Table 2, `docs/design.md` §8); the default `q1_diag`.
pub const REPORT_Q1_DIAG: [f64; 3] = [50.0, 10.0, 1.0];

/// Order of the objectives' smoothing filter ℒ ("fourth-order digital low-pass Butterworth").
pub const OBJECTIVE_LPF_ORDER: usize = 4;

/// Cutoff of the objectives' smoothing filter ℒ, Hz ("cutoff frequency of 1 Hz").
pub const OBJECTIVE_LPF_CUTOFF_HZ: f64 = 1.0;

/// The logged signals of one run, sampled every `dt_s` over the whole run; N (the number of
/// samples) is `body_accel_mps2.len()` and every other array must match it.
///
/// Matrices are row-major, one row per sample: element (k, i) is at `k * columns + i`. Borrowed
/// so the simulator's buffers are measured without copying.
#[derive(Debug, Clone, Copy)]
pub struct RunSignals<'a> {
    /// Sample period, s (the control period, normally 0.01 s).
    pub dt_s: f64,
    /// N × `n_outputs` controller sensor outputs y, in sensor units (default g, deg, deg); these
    /// feed J_y, so they must be the units Q1 was chosen for.
    pub outputs: &'a [f64],
    /// m, the number of sensor outputs per sample.
    pub n_outputs: usize,
    /// Diagonal of Q1 (length m, each ≥ 0), per squared sensor unit; normally
    /// [`REPORT_Q1_DIAG`].
    pub q1_diag: &'a [f64],
    /// N × `n_corners` actuator force per corner, N (the commanded or applied active force,
    /// whichever the study charges the controller for).
    pub forces_n: &'a [f64],
    /// N × `n_corners` actuator stroke velocity per corner, m/s (the v of F·v).
    pub stroke_velocity_mps: &'a [f64],
    /// Number of corners (actuators) nc.
    pub n_corners: usize,
    /// N vertical acceleration of the sprung mass at the CG, m/s² (SI, not g): the RMS and
    /// peak body acceleration and the `_cg` ride metrics beside the driver's.
    pub body_accel_mps2: &'a [f64],
    /// N vertical floor acceleration at the driver's point, m/s² ([`point_vertical_accel_mps2`];
    /// the CG acceleration on a quarter car). Drives a_w, VDV, absorbed power and the 2.5 g
    /// peak, for want of a seat model (`docs/design.md` §13.3, tag \[A\], and §13.4).
    pub driver_accel_mps2: &'a [f64],
    /// N × `n_corners` bump-/rebound-stop force per corner, N (0 off the stops).
    pub stop_force_n: &'a [f64],
    /// N × `n_corners` suspension stroke (deflection from static), m.
    pub travel_m: &'a [f64],
    /// N × `n_corners` dynamic tire force (deviation from the static load), N.
    pub tire_force_n: &'a [f64],
    /// `n_corners` static wheel loads, N (each > 0): the scale of the dynamic tire-load ratio,
    /// whose excursion below −1 means the wheel leaves the ground.
    pub static_wheel_load_n: &'a [f64],
}

/// All metrics of one run. Objectives are run averages of the smoothed squared signals;
/// RMS and peaks are of the raw samples over all corners and the whole run.
#[derive(Debug, Clone, PartialEq)]
pub struct RunMetrics {
    /// J̄_y = mean(ℒ{yᵀ Q1 y}), weighted squared sensor units (eq 27).
    pub j_y: f64,
    /// J̄_F = mean(ℒ{Σ_i F_i²}), N² (eq 28).
    pub j_f: f64,
    /// J̄_P = mean(ℒ{Σ_i (F_i v_i)²}), W² (eq 29).
    pub j_p: f64,
    /// √J̄_F, N: the force scale the report plots and E_F divides by.
    pub rms_force_n: f64,
    /// √J̄_P, W: the power scale the report plots ("< 200 W") and E_P divides by.
    pub rms_power_w: f64,
    /// max |F_i(t)| over corners and time, N: sizes the actuator.
    pub peak_force_n: f64,
    /// RMS of the CG vertical acceleration, m/s², unweighted.
    pub rms_body_accel_mps2: f64,
    /// max |CG vertical acceleration|, m/s²: compare with the 2.5 g obstacle limit.
    pub peak_body_accel_mps2: f64,
    /// RMS suspension travel over all corners, m.
    pub rms_travel_m: f64,
    /// max |suspension travel| over corners and time, m: compare with the bump-stop clearance.
    pub peak_travel_m: f64,
    /// RMS over corners of dynamic tire force / static wheel load (dimensionless): road holding.
    pub rms_dynamic_tire_load_ratio: f64,
    /// max |dynamic tire force / static wheel load| over corners and time; ≥ 1 means a wheel
    /// lifted off (if the excursion was negative).
    pub peak_dynamic_tire_load_ratio: f64,
    /// ISO 2631-1 Wk-weighted RMS of the driver-point vertical acceleration, m/s².
    pub iso_aw_mps2: f64,
    /// Vibration dose value of the Wk-weighted driver-point acceleration, m/s^1.75.
    pub vdv_mps175: f64,
    /// Vertical absorbed power of the driver-point acceleration, W (6 W ride limit).
    pub absorbed_power_w: f64,
    /// max |driver-point vertical acceleration|, m/s²: the NRMM obstacle criterion compares
    /// it with 2.5 g ([`super::OBSTACLE_ACCEL_LIMIT_MPS2`]).
    pub peak_driver_accel_mps2: f64,
    /// RMS of the driver-point vertical acceleration (unweighted), m/s²: the ride figure
    /// beside [`Self::rms_body_accel_mps2`] at the CG.
    pub rms_driver_accel_mps2: f64,
    /// [`Self::iso_aw_mps2`] of the CG acceleration, m/s².
    pub iso_aw_cg_mps2: f64,
    /// [`Self::vdv_mps175`] of the CG acceleration, m/s^1.75.
    pub vdv_cg_mps175: f64,
    /// [`Self::absorbed_power_w`] of the CG acceleration, W.
    pub absorbed_power_cg_w: f64,
    /// Contact metrics per corner (0 = FL, 1 = FR, 2 = RL, 3 = RR).
    pub corners: Vec<CornerContact>,
}

/// Bump-stop and tire contact of one corner over a run.
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize, serde::Deserialize)]
pub struct CornerContact {
    /// Fraction of the samples with the suspension on a bump or rebound stop (stop force ≠ 0),
    /// 0 … 1.
    pub stop_contact_fraction: f64,
    /// max |stop force| over the run, N.
    pub peak_stop_force_n: f64,
    /// Fraction of the samples with the tire lifted off (dynamic tire force at its bound
    /// −static load: zero contact force), 0 … 1.
    pub lift_off_fraction: f64,
}

impl RunMetrics {
    /// The largest stop-contact fraction over the corners.
    #[must_use]
    pub fn stop_contact_fraction(&self) -> f64 {
        self.corners
            .iter()
            .map(|c| c.stop_contact_fraction)
            .fold(0.0, f64::max)
    }
    /// The largest stop force over the corners, N.
    #[must_use]
    pub fn peak_stop_force_n(&self) -> f64 {
        self.corners
            .iter()
            .map(|c| c.peak_stop_force_n)
            .fold(0.0, f64::max)
    }
    /// The largest lift-off fraction over the corners.
    #[must_use]
    pub fn lift_off_fraction(&self) -> f64 {
        self.corners
            .iter()
            .map(|c| c.lift_off_fraction)
            .fold(0.0, f64::max)
    }
}

/// Vertical acceleration (m/s², + up) of the body point `x_m` ahead of and `y_m` left of the
/// CG for small angles: `z̈ − x·θ̈ + y·φ̈`, with θ + nose down and φ + left side up (the full
/// car's body point `z − x θ + y φ`, `vehicle_dyn::FullCar`).
#[inline]
#[must_use]
pub fn point_vertical_accel_mps2(
    heave_accel_mps2: f64,
    pitch_accel_radps2: f64,
    roll_accel_radps2: f64,
    x_m: f64,
    y_m: f64,
) -> f64 {
    heave_accel_mps2 - x_m * pitch_accel_radps2 + y_m * roll_accel_radps2
}

/// A closed-loop run measured against the open-loop (passive) run at the same speed and road.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Normalised {
    /// Ĵ_y = J̄_y,CL / J̄_y,OL (eq 30), dimensionless: below 1 means the controller helps.
    pub j_y_hat: f64,
    /// E_F = (1 − Ĵ_y) / √J̄_F,CL, per N (eq 31); `None` when the run used no force.
    pub e_force_per_n: Option<f64>,
    /// E_P = (1 − Ĵ_y) / √J̄_P,CL, per W (eq 32); `None` when the run used no power.
    pub e_power_per_w: Option<f64>,
}

/// Checks `data.len() == rows × columns`, naming the field otherwise.
fn check_len(
    signal: &'static str,
    data: &[f64],
    rows: usize,
    columns: usize,
) -> Result<(), MetricsError> {
    let expected = rows.saturating_mul(columns);
    if data.len() == expected {
        Ok(())
    } else {
        Err(MetricsError::LengthMismatch {
            signal,
            expected,
            found: data.len(),
        })
    }
}

/// The signals' time step, sizes, lengths and finiteness, and the weights' and static
/// loads' signs.
fn check_signals(s: &RunSignals<'_>) -> Result<(), MetricsError> {
    if !(s.dt_s.is_finite() && s.dt_s > 0.0) {
        return Err(MetricsError::InvalidTimeStep { dt_s: s.dt_s });
    }
    let (m, nc) = (s.n_outputs, s.n_corners);
    if m == 0 {
        return Err(MetricsError::InvalidDimension { name: "n_outputs" });
    }
    if nc == 0 {
        return Err(MetricsError::InvalidDimension { name: "n_corners" });
    }
    let n = s.body_accel_mps2.len();
    if n == 0 {
        return Err(MetricsError::Empty {
            signal: "body_accel_mps2",
        });
    }
    let shaped: [(&'static str, &[f64], usize, usize); 9] = [
        ("driver_accel_mps2", s.driver_accel_mps2, n, 1),
        ("stop_force_n", s.stop_force_n, n, nc),
        ("outputs", s.outputs, n, m),
        ("q1_diag", s.q1_diag, 1, m),
        ("forces_n", s.forces_n, n, nc),
        ("stroke_velocity_mps", s.stroke_velocity_mps, n, nc),
        ("travel_m", s.travel_m, n, nc),
        ("tire_force_n", s.tire_force_n, n, nc),
        ("static_wheel_load_n", s.static_wheel_load_n, 1, nc),
    ];
    for (name, data, rows, columns) in shaped {
        check_len(name, data, rows, columns)?;
    }
    check_finite("body_accel_mps2", s.body_accel_mps2, 1)?;
    for (name, data, rows, columns) in shaped {
        // One-row parameters report the offending element as the channel.
        check_finite(name, data, if rows == 1 { data.len() } else { columns })?;
    }
    if let Some(i) = s.q1_diag.iter().position(|&q| q < 0.0) {
        return Err(MetricsError::InvalidElement {
            name: "q1_diag",
            index: i,
            value: s.q1_diag[i],
            reason: "weights must be >= 0",
        });
    }
    if let Some(i) = s.static_wheel_load_n.iter().position(|&w| w <= 0.0) {
        return Err(MetricsError::InvalidElement {
            name: "static_wheel_load_n",
            index: i,
            value: s.static_wheel_load_n[i],
            reason: "must be > 0 (it scales the dynamic tire load)",
        });
    }
    Ok(())
}

/// Computes every metric of one run (`docs/design.md` §13.1) from its logged signals.
///
/// The three objectives share one pass with one ℒ per objective, each from zero state; a_w,
/// VDV and absorbed power filter `body_accel_mps2` at the same fs = 1/Δt (Wk without Hl at
/// 100 Hz, see [`super::iso2631_wk`]). Nothing is allocated beyond the filters' few sections.
///
/// # Errors
/// [`MetricsError::InvalidTimeStep`]; [`MetricsError::InvalidDimension`] for zero outputs or
/// corners; [`MetricsError::Empty`] for no samples; [`MetricsError::LengthMismatch`] naming
/// the field whose length disagrees with N and the dimensions; [`MetricsError::NonFinite`]
/// naming the field, sample and channel; [`MetricsError::InvalidElement`] for a negative Q1
/// weight or a non-positive static load; the filters' errors when 1/Δt is too low (≤ 25 Hz
/// for Wk).
pub fn run_metrics(s: &RunSignals<'_>) -> Result<RunMetrics, MetricsError> {
    check_signals(s)?;
    let fs = 1.0 / s.dt_s;
    let (m, nc) = (s.n_outputs, s.n_corners);
    let n = s.body_accel_mps2.len();

    let mut lpf_y = SosFilter::new(OBJECTIVE_LPF_ORDER, OBJECTIVE_LPF_CUTOFF_HZ, fs)?;
    let mut lpf_f = lpf_y.clone();
    let mut lpf_p = lpf_y.clone();
    let (mut sum_jy, mut sum_jf, mut sum_jp) = (0.0, 0.0, 0.0);
    let (mut sum_a2, mut peak_a) = (0.0_f64, 0.0_f64);
    let (mut sum_x2, mut peak_x) = (0.0_f64, 0.0_f64);
    let (mut sum_r2, mut peak_r) = (0.0_f64, 0.0_f64);
    let mut peak_f = 0.0_f64;
    let mut corners = vec![CornerContact::default(); nc];
    let (mut on_stop, mut lifted) = (vec![0_usize; nc], vec![0_usize; nc]);
    for k in 0..n {
        let y = &s.outputs[k * m..(k + 1) * m];
        let yqy: f64 = y.iter().zip(s.q1_diag).map(|(y, q)| q * y * y).sum();
        let (mut f2, mut p2) = (0.0, 0.0);
        for i in 0..nc {
            let j = k * nc + i;
            let f = s.forces_n[j];
            let p = f * s.stroke_velocity_mps[j];
            f2 += f * f;
            p2 += p * p;
            peak_f = peak_f.max(f.abs());
            let x = s.travel_m[j];
            sum_x2 += x * x;
            peak_x = peak_x.max(x.abs());
            let r = s.tire_force_n[j] / s.static_wheel_load_n[i];
            sum_r2 += r * r;
            peak_r = peak_r.max(r.abs());
            let f_stop = s.stop_force_n[j];
            on_stop[i] += usize::from(f_stop != 0.0);
            corners[i].peak_stop_force_n = corners[i].peak_stop_force_n.max(f_stop.abs());
            // The tire law clamps the dynamic force at exactly −static load when it lifts.
            lifted[i] += usize::from(s.tire_force_n[j] <= -s.static_wheel_load_n[i]);
        }
        sum_jy += lpf_y.process(yqy);
        sum_jf += lpf_f.process(f2);
        sum_jp += lpf_p.process(p2);
        let a = s.body_accel_mps2[k];
        sum_a2 += a * a;
        peak_a = peak_a.max(a.abs());
    }
    let (iso_aw_cg_mps2, vdv_cg_mps175) = wk_metrics(s.body_accel_mps2, fs, "body_accel_mps2")?;
    let absorbed_power_cg_w = absorbed_power(s.body_accel_mps2, fs, "body_accel_mps2")?;
    let (iso_aw_mps2, vdv_mps175) = wk_metrics(s.driver_accel_mps2, fs, "driver_accel_mps2")?;
    let absorbed_power_w = absorbed_power(s.driver_accel_mps2, fs, "driver_accel_mps2")?;
    let peak_driver_accel_mps2 = s
        .driver_accel_mps2
        .iter()
        .fold(0.0_f64, |p, a| p.max(a.abs()));
    let rms_driver_accel_mps2 = (s.driver_accel_mps2.iter().map(|a| a * a).sum::<f64>()
        / s.driver_accel_mps2.len().max(1) as f64)
        .sqrt();

    let nf = n as f64;
    for ((c, &st), &lo) in corners.iter_mut().zip(&on_stop).zip(&lifted) {
        c.stop_contact_fraction = st as f64 / nf;
        c.lift_off_fraction = lo as f64 / nf;
    }
    let ncf = (n * nc) as f64;
    let (j_y, j_f, j_p) = (sum_jy / nf, sum_jf / nf, sum_jp / nf);
    Ok(RunMetrics {
        j_y,
        j_f,
        j_p,
        // ℒ's step response is non-negative, so J̄ ≥ 0 up to rounding; clamp that rounding.
        rms_force_n: j_f.max(0.0).sqrt(),
        rms_power_w: j_p.max(0.0).sqrt(),
        peak_force_n: peak_f,
        rms_body_accel_mps2: (sum_a2 / nf).sqrt(),
        peak_body_accel_mps2: peak_a,
        rms_travel_m: (sum_x2 / ncf).sqrt(),
        peak_travel_m: peak_x,
        rms_dynamic_tire_load_ratio: (sum_r2 / ncf).sqrt(),
        peak_dynamic_tire_load_ratio: peak_r,
        iso_aw_mps2,
        vdv_mps175,
        absorbed_power_w,
        peak_driver_accel_mps2,
        rms_driver_accel_mps2,
        iso_aw_cg_mps2,
        vdv_cg_mps175,
        absorbed_power_cg_w,
        corners,
    })
}

/// Normalises a closed-loop run by the open-loop run at the same speed and road (eqs 30–32).
///
/// Ĵ_y is a ratio of run averages. E_F and E_P divide the fractional reduction 1 − Ĵ_y by the
/// **RMS** values √J̄_F and √J̄_P of the closed-loop run (`docs/design.md` §13.1, not the
/// mean squares J̄), so they come out per N and per W. Open loop has no
/// actuator force, so force and power are never normalised by it; a run with zero force or
/// power (the open loop itself) has no effectiveness (`None`), rather than an infinite or NaN
/// one.
///
/// # Errors
/// [`MetricsError::InvalidParameter`] (`open.j_y`) unless the open-loop response is finite
/// and > 0, (`closed.j_y`) unless the closed-loop one is finite and ≥ 0.
pub fn normalised(closed: &RunMetrics, open: &RunMetrics) -> Result<Normalised, MetricsError> {
    if !(open.j_y.is_finite() && open.j_y > 0.0) {
        return Err(MetricsError::InvalidParameter {
            name: "open.j_y",
            value: open.j_y,
            reason: "the open-loop response must be finite and > 0 to normalise by it",
        });
    }
    if !(closed.j_y.is_finite() && closed.j_y >= 0.0) {
        return Err(MetricsError::InvalidParameter {
            name: "closed.j_y",
            value: closed.j_y,
            reason: "the closed-loop response must be finite and >= 0",
        });
    }
    let j_y_hat = closed.j_y / open.j_y;
    let per = |rms: f64| (rms.is_finite() && rms > 0.0).then(|| (1.0 - j_y_hat) / rms);
    Ok(Normalised {
        j_y_hat,
        e_force_per_n: per(closed.rms_force_n),
        e_power_per_w: per(closed.rms_power_w),
    })
}

#[cfg(test)]
mod tests {
    use super::super::{Complex, absorbed_power_w, vdv, weighted_rms};
    use super::*;
    use std::f64::consts::PI;

    /// Owns a run's arrays; `signals()` borrows them as [`RunSignals`].
    struct Fixture {
        dt: f64,
        outputs: Vec<f64>,
        m: usize,
        q1: Vec<f64>,
        forces: Vec<f64>,
        stroke: Vec<f64>,
        nc: usize,
        body: Vec<f64>,
        /// Empty: the driver signal is `body`.
        driver: Vec<f64>,
        stop: Vec<f64>,
        travel: Vec<f64>,
        tire: Vec<f64>,
        static_load: Vec<f64>,
    }

    impl Fixture {
        fn zeros(n: usize, m: usize, nc: usize) -> Self {
            Self {
                dt: 0.01,
                outputs: vec![0.0; n * m],
                m,
                q1: vec![1.0; m],
                forces: vec![0.0; n * nc],
                stroke: vec![0.0; n * nc],
                nc,
                body: vec![0.0; n],
                driver: Vec::new(),
                stop: vec![0.0; n * nc],
                travel: vec![0.0; n * nc],
                tire: vec![0.0; n * nc],
                static_load: vec![1.0; nc],
            }
        }

        fn signals(&self) -> RunSignals<'_> {
            RunSignals {
                dt_s: self.dt,
                outputs: &self.outputs,
                n_outputs: self.m,
                q1_diag: &self.q1,
                forces_n: &self.forces,
                stroke_velocity_mps: &self.stroke,
                n_corners: self.nc,
                body_accel_mps2: &self.body,
                driver_accel_mps2: if self.driver.is_empty() {
                    &self.body
                } else {
                    &self.driver
                },
                stop_force_n: &self.stop,
                travel_m: &self.travel,
                tire_force_n: &self.tire,
                static_wheel_load_n: &self.static_load,
            }
        }

        fn metrics(&self) -> RunMetrics {
            run_metrics(&self.signals()).unwrap()
        }
    }

    fn cpow(mut z: Complex, mut e: usize) -> Complex {
        let mut r = Complex::new(1.0, 0.0);
        while e > 0 {
            if e & 1 == 1 {
                r = r * z;
            }
            z = z * z;
            e >>= 1;
        }
        r
    }

    /// (1/N) Σ_{n<N} S(n), S the unit-step response of the 4th-order Butterworth at fc from
    /// zero state, in closed form — no filtering. Digital poles p_k = (1 + Ωσ_k)/(1 − Ωσ_k)
    /// with Ω = tan(πfc/fs) and σ_k the analog prototype poles; H(z) = g(1 + z⁻¹)⁴/Π(1 − p_k z⁻¹)
    /// with g fixed by H(1) = 1. Partial fractions of H(z)/(1 − z⁻¹):
    /// S(n) = 1 + Σ_k C_k p_kⁿ, C_k = g(1 + 1/p_k)⁴ / ((1 − 1/p_k) Π_{j≠k}(1 − p_j/p_k)).
    fn step_mean(fc: f64, fs: f64, n: usize) -> f64 {
        let om = (PI * fc / fs).tan();
        let one = Complex::new(1.0, 0.0);
        let p: Vec<Complex> = (1..=4)
            .map(|k| {
                let s = Complex::cis(PI / 2.0 + (2 * k - 1) as f64 * PI / 8.0) * om;
                (one + s) / (one - s)
            })
            .collect();
        let g = p.iter().fold(one, |acc, &pk| acc * (one - pk)) * (1.0 / 16.0);
        let mut sum = Complex::new(0.0, 0.0);
        for k in 0..4 {
            let inv = one / p[k];
            let mut den = one - inv;
            for j in 0..4 {
                if j != k {
                    den = den * (one - p[j] * inv);
                }
            }
            let c = g * cpow(one + inv, 4) / den;
            sum = sum + c * ((one - cpow(p[k], n)) / (one - p[k]));
        }
        1.0 + sum.re / n as f64
    }

    #[test]
    fn constant_signals_give_the_exact_step_response_mean() {
        for n in [50, 1000, 15_000] {
            let mut fx = Fixture::zeros(n, 3, 4);
            fx.forces.fill(250.0);
            fx.stroke.fill(0.2);
            let expect = step_mean(1.0, 100.0, n);
            let r = fx.metrics();
            let jf = 4.0 * 250.0 * 250.0 * expect;
            let jp = 4.0 * 50.0 * 50.0 * expect;
            assert!((r.j_f / jf - 1.0).abs() < 1e-10, "n={n}: {} vs {jf}", r.j_f);
            assert!((r.j_p / jp - 1.0).abs() < 1e-10);
            assert!((r.rms_force_n - jf.sqrt()).abs() < 1e-9 * jf.sqrt());
            assert_eq!(r.peak_force_n, 250.0);
        }
    }

    #[test]
    fn constant_signal_deficit_is_below_settling_over_run_time() {
        // 150 m at 20 km/h at 100 Hz.
        let n = (150.0 / (20.0 / 3.6) / 0.01_f64).round() as usize;
        let mut fx = Fixture::zeros(n, 3, 4);
        fx.forces.fill(1.0);
        let t = n as f64 * fx.dt;
        let deficit = 1.0 - fx.metrics().j_f / 4.0;
        assert!(deficit > 0.0 && deficit < 1.0 / t, "{deficit}");
        // DC group delay of the 4th-order Butterworth: 2.613 / (2π fc) ≈ 0.416 s.
        assert!((deficit * t - 0.416).abs() < 0.01, "{}", deficit * t);
    }

    #[test]
    fn sinusoidal_force_tends_to_half_the_squared_amplitude() {
        let n = 10_000;
        let (amp, f, v) = (800.0, 3.0, 0.5);
        let mut fx = Fixture::zeros(n, 1, 4);
        for k in 0..n {
            fx.forces[k * 4 + 2] = amp * (2.0 * PI * f * k as f64 * 0.01).sin();
            fx.stroke[k * 4 + 2] = v;
        }
        let r = fx.metrics();
        let t = n as f64 * 0.01;
        let ms = amp * amp / 2.0;
        assert!((r.j_f / ms - 1.0).abs() < 1.0 / t, "{}", r.j_f / ms);
        assert!((r.j_p / (ms * v * v) - 1.0).abs() < 1.0 / t);
        assert!((r.peak_force_n - amp).abs() < 1e-6 * amp);
        assert!((r.rms_power_w / (r.rms_force_n * v) - 1.0).abs() < 1e-12);
    }

    #[test]
    fn q1_weights_the_response_objective() {
        let n = 500;
        let mut fx = Fixture::zeros(n, 3, 1);
        fx.q1 = REPORT_Q1_DIAG.to_vec();
        for row in fx.outputs.chunks_exact_mut(3) {
            row.copy_from_slice(&[1.0, 2.0, -3.0]);
        }
        fx.forces.fill(1.0);
        let r = fx.metrics();
        // 50·1 + 10·4 + 1·9 = 99 times the same step-response mean as a unit force.
        assert!(
            (r.j_y / r.j_f - 99.0).abs() < 1e-9 * 99.0,
            "{}",
            r.j_y / r.j_f
        );
        fx.q1 = vec![0.0, 0.0, 1.0];
        assert!((fx.metrics().j_y / r.j_f - 9.0).abs() < 1e-9);
    }

    #[test]
    fn rms_and_peaks_by_hand() {
        let mut fx = Fixture::zeros(4, 1, 2);
        fx.forces = vec![1.0, -3.0, 2.0, 0.0, 0.0, 0.0, 0.0, 1.0];
        fx.body = vec![1.0, -2.0, 0.5, 0.0];
        fx.travel = vec![0.01, -0.02, 0.0, 0.0, 0.03, 0.0, 0.0, -0.01];
        fx.static_load = vec![2000.0, 4000.0];
        fx.tire = vec![200.0, -800.0, 0.0, 0.0, 0.0, 4400.0, -100.0, 0.0];
        let r = fx.metrics();
        assert_eq!(r.peak_force_n, 3.0);
        assert!((r.rms_body_accel_mps2 - (5.25_f64 / 4.0).sqrt()).abs() < 1e-15);
        assert_eq!(r.peak_body_accel_mps2, 2.0);
        assert!((r.rms_travel_m - (0.0015_f64 / 8.0).sqrt()).abs() < 1e-15);
        assert_eq!(r.peak_travel_m, 0.03);
        // Ratios 0.1, −0.2, 1.1, −0.05.
        let r2 = 0.01 + 0.04 + 1.21 + 0.0025;
        assert!((r.rms_dynamic_tire_load_ratio - (r2 / 8.0_f64).sqrt()).abs() < 1e-15);
        assert!((r.peak_dynamic_tire_load_ratio - 1.1).abs() < 1e-15);
        assert_eq!(r.iso_aw_mps2, weighted_rms(&fx.body, 100.0).unwrap());
        assert_eq!(r.vdv_mps175, vdv(&fx.body, 100.0).unwrap());
        assert_eq!(
            r.absorbed_power_w,
            absorbed_power_w(&fx.body, 100.0).unwrap()
        );
        assert_eq!(r.j_y, 0.0);
    }

    #[test]
    fn driver_point_of_a_pure_pitch_motion_is_minus_x_theta_ddot() {
        // θ = A sin ωt with no heave or roll: θ̈ = −A ω² sin ωt, so a_z = −x θ̈ = x A ω² sin ωt
        // (nose down pitches a point ahead of the CG down first, then up).
        let (a, w, x, y) = (0.02, 2.0 * PI * 1.5, 0.8, 0.5);
        let n = 400;
        let mut fx = Fixture::zeros(n, 1, 1);
        fx.driver = (0..n)
            .map(|k| {
                let t = k as f64 * fx.dt;
                let theta_ddot = -a * w * w * (w * t).sin();
                point_vertical_accel_mps2(0.0, theta_ddot, 0.0, x, y)
            })
            .collect();
        for (k, &az) in fx.driver.iter().enumerate() {
            let t = k as f64 * fx.dt;
            let hand = x * a * w * w * (w * t).sin();
            assert!(
                (az - hand).abs() <= 1e-12 * (1.0 + hand.abs()),
                "{k}: {az} {hand}"
            );
        }
        // Roll and heave add with their signs: a point on the left rises with φ̈ > 0.
        assert_eq!(
            point_vertical_accel_mps2(1.0, 2.0, 3.0, 0.8, 0.5),
            1.0 - 1.6 + 1.5
        );
        assert_eq!(point_vertical_accel_mps2(1.0, 2.0, 3.0, 0.0, 0.0), 1.0);
        // The ride metrics follow the driver signal, the `_cg` ones the CG (here at rest).
        let r = fx.metrics();
        assert_eq!(r.absorbed_power_cg_w, 0.0);
        assert_eq!(r.iso_aw_cg_mps2, 0.0);
        assert_eq!(r.peak_body_accel_mps2, 0.0);
        assert_eq!(
            r.absorbed_power_w,
            absorbed_power_w(&fx.driver, 100.0).unwrap()
        );
        assert_eq!(r.iso_aw_mps2, weighted_rms(&fx.driver, 100.0).unwrap());
        assert_eq!(r.vdv_mps175, vdv(&fx.driver, 100.0).unwrap());
        let peak = fx.driver.iter().fold(0.0_f64, |p, v| p.max(v.abs()));
        assert_eq!(r.peak_driver_accel_mps2, peak);
        // 400 samples at 100 Hz hold exactly 6 periods of 1.5 Hz: mean sin² = ½.
        let rms = x * a * w * w / 2f64.sqrt();
        assert!(
            (r.rms_driver_accel_mps2 - rms).abs() <= 1e-12 * rms,
            "{}",
            r.rms_driver_accel_mps2
        );
        assert!(r.absorbed_power_w > 0.0 && (peak - x * a * w * w).abs() < 0.01 * peak);
    }

    #[test]
    fn contact_fractions_and_stop_force_by_hand() {
        let mut fx = Fixture::zeros(4, 1, 2);
        fx.static_load = vec![2000.0, 4000.0];
        // Corner 0 on a stop at 2 of 4 samples, corner 1 at 1.
        fx.stop = vec![0.0, 0.0, 1500.0, 0.0, -300.0, 0.0, 0.0, 2500.0];
        // Corner 1 lifted off (force at −4000 N) at samples 1 and 3; −1999 N is still contact.
        fx.tire = vec![0.0, 0.0, -1999.0, -4000.0, 0.0, 0.0, 0.0, -4000.0];
        let r = fx.metrics();
        let c = &r.corners;
        assert_eq!(c.len(), 2);
        assert_eq!(c[0].stop_contact_fraction, 0.5);
        assert_eq!(c[1].stop_contact_fraction, 0.25);
        assert_eq!(c[0].peak_stop_force_n, 1500.0);
        assert_eq!(c[1].peak_stop_force_n, 2500.0);
        assert_eq!(c[0].lift_off_fraction, 0.0);
        assert_eq!(c[1].lift_off_fraction, 0.5);
        assert_eq!(r.stop_contact_fraction(), 0.5);
        assert_eq!(r.peak_stop_force_n(), 2500.0);
        assert_eq!(r.lift_off_fraction(), 0.5);
    }

    #[test]
    fn bad_shapes_and_values_name_the_field() {
        let good = Fixture::zeros(10, 3, 2);
        let err = |f: &dyn Fn(&mut Fixture)| {
            let mut fx = Fixture::zeros(10, 3, 2);
            f(&mut fx);
            run_metrics(&fx.signals()).unwrap_err()
        };
        assert!(run_metrics(&good.signals()).is_ok());
        assert_eq!(
            err(&|fx| {
                fx.forces.pop();
            }),
            MetricsError::LengthMismatch {
                signal: "forces_n",
                expected: 20,
                found: 19
            }
        );
        for (name, f) in [
            (
                "outputs",
                (|fx: &mut Fixture| fx.outputs.push(0.0)) as fn(&mut Fixture),
            ),
            ("q1_diag", |fx| fx.q1.truncate(2)),
            ("stroke_velocity_mps", |fx| fx.stroke.push(0.0)),
            ("travel_m", |fx| fx.travel.clear()),
            ("tire_force_n", |fx| fx.tire.push(0.0)),
            ("static_wheel_load_n", |fx| fx.static_load.push(1.0)),
            ("driver_accel_mps2", |fx| fx.driver = vec![0.0; 9]),
            ("stop_force_n", |fx| fx.stop.push(0.0)),
        ] {
            assert!(
                matches!(err(&f), MetricsError::LengthMismatch { signal, .. } if signal == name),
                "{name}"
            );
        }
        assert!(matches!(
            err(&|fx| fx.travel[5] = f64::NAN),
            MetricsError::NonFinite {
                signal: "travel_m",
                sample: 2,
                channel: 1,
                ..
            }
        ));
        assert!(matches!(
            err(&|fx| fx.body[9] = f64::INFINITY),
            MetricsError::NonFinite {
                signal: "body_accel_mps2",
                sample: 9,
                ..
            }
        ));
        assert!(matches!(
            err(&|fx| fx.q1[1] = f64::NAN),
            MetricsError::NonFinite {
                signal: "q1_diag",
                sample: 0,
                channel: 1,
                ..
            }
        ));
        assert!(matches!(
            err(&|fx| fx.q1[2] = -1.0),
            MetricsError::InvalidElement {
                name: "q1_diag",
                index: 2,
                ..
            }
        ));
        assert!(matches!(
            err(&|fx| fx.static_load[1] = 0.0),
            MetricsError::InvalidElement {
                name: "static_wheel_load_n",
                index: 1,
                ..
            }
        ));
        for dt in [0.0, -0.01, f64::NAN] {
            assert!(matches!(
                err(&|fx| fx.dt = dt),
                MetricsError::InvalidTimeStep { .. }
            ));
        }
        assert!(matches!(
            err(&|fx| fx.dt = 0.1),
            MetricsError::SampleRateTooLow { .. }
        ));
        assert_eq!(
            err(&|fx| fx.nc = 0),
            MetricsError::InvalidDimension { name: "n_corners" }
        );
        assert_eq!(
            err(&|fx| fx.m = 0),
            MetricsError::InvalidDimension { name: "n_outputs" }
        );
        let empty = Fixture::zeros(0, 3, 2);
        assert_eq!(
            run_metrics(&empty.signals()).unwrap_err(),
            MetricsError::Empty {
                signal: "body_accel_mps2"
            }
        );
    }

    #[test]
    fn normalisation_and_effectiveness() {
        let n = 2000;
        let mut open = Fixture::zeros(n, 1, 1);
        open.outputs.fill(2.0);
        let ol = open.metrics();
        let mut closed = Fixture::zeros(n, 1, 1);
        closed.outputs.fill(1.0);
        closed.forces.fill(100.0);
        closed.stroke.fill(0.1);
        let cl = closed.metrics();
        let nz = normalised(&cl, &ol).unwrap();
        assert!((nz.j_y_hat - 0.25).abs() < 1e-12);
        let e_f = nz.e_force_per_n.unwrap();
        assert!((e_f - 0.75 / cl.rms_force_n).abs() < 1e-15);
        assert!((e_f * cl.rms_force_n - 0.75).abs() < 1e-12);
        let e_p = nz.e_power_per_w.unwrap();
        assert!((e_p - 0.75 / cl.rms_power_w).abs() < 1e-15);
        // The open loop against itself: Ĵ_y = 1 and no force, so no effectiveness.
        let self_nz = normalised(&ol, &ol).unwrap();
        assert_eq!(self_nz.j_y_hat, 1.0);
        assert_eq!(self_nz.e_force_per_n, None);
        assert_eq!(self_nz.e_power_per_w, None);
        // Force but no stroke velocity: E_F exists, E_P does not.
        closed.stroke.fill(0.0);
        let nz2 = normalised(&closed.metrics(), &ol).unwrap();
        assert!(nz2.e_force_per_n.is_some() && nz2.e_power_per_w.is_none());
        let mut zero = ol.clone();
        zero.j_y = 0.0;
        assert!(matches!(
            normalised(&cl, &zero),
            Err(MetricsError::InvalidParameter {
                name: "open.j_y",
                ..
            })
        ));
        let mut nan = cl.clone();
        nan.j_y = f64::NAN;
        assert!(matches!(
            normalised(&nan, &ol),
            Err(MetricsError::InvalidParameter {
                name: "closed.j_y",
                ..
            })
        ));
    }
}
