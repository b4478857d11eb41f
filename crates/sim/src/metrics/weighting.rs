//! Human-response weightings: ISO 2631-1 Wk (vertical) and the vertical absorbed-power filter
//! (Army 6 W criterion), from `docs/design.md` §13.2–§13.3.
//!
//! Both are continuous-time filters. We discretise them by Tustin (bilinear) at whatever rate
//! the acceleration is sampled — normally the 100 Hz control rate, because that is what the
//! simulator logs — as cascades of biquads, one per factor of the analog transfer function.
//! Each factor is pre-warped at its own characteristic frequency, so the frequency where that
//! factor shapes the response is mapped exactly; at 100 Hz this keeps Wk within 0.5 % and
//! absorbed power within 3 % of the analog filters up to 10 Hz (see the tests for the exact
//! figures).

use std::f64::consts::{PI, SQRT_2};

use super::{MetricsError, Sos, SosFilter, check_sample_rate, check_signal};

/// A causal cascade of biquads with state; the weighting filters share the Butterworth's type.
pub type Cascade = SosFilter;

/// Feet per metre (1 / 0.3048): the absorbed-power filter's coefficients were fitted for
/// accelerations in ft/s², so SI accelerations are scaled by this before filtering.
pub const FT_PER_M: f64 = 3.280_839_895;

/// Standard gravity, m/s², for quoting accelerations in g (the absorbed-power table's unit).
pub const STANDARD_GRAVITY_MPS2: f64 = 9.806_65;

/// ISO 2631-1 Wk, Annex A (`docs/design.md` §13.2): high-pass corner f1, Hz.
const WK_F1: f64 = 0.4;
/// Band-limiting low-pass corner f2, Hz.
const WK_F2: f64 = 100.0;
/// Acceleration–velocity transition zero f3, Hz.
const WK_F3: f64 = 12.5;
/// Acceleration–velocity transition pole f4, Hz, with quality factor Q4.
const WK_F4: f64 = 12.5;
const WK_Q4: f64 = 0.63;
/// Upward-step zero f5, Hz, and pole f6, Hz, with their quality factors.
const WK_F5: f64 = 2.37;
const WK_Q5: f64 = 0.91;
const WK_F6: f64 = 3.35;
const WK_Q6: f64 = 0.91;

/// Absorbed power (`docs/design.md` §13.3):
/// H_AP(s) = 14.5·s·(s + 44) / ((s + 63)(s² + 24 s + 750)).
const AP_GAIN: f64 = 14.5;
const AP_ZERO_RAD_S: f64 = 44.0;
const AP_POLE_RAD_S: f64 = 63.0;
const AP_DEN1: f64 = 24.0;
const AP_DEN0: f64 = 750.0;

/// An analog factor `(n2 s² + n1 s + n0) / (d2 s² + d1 s + d0)` (coefficients `[s², s, 1]`)
/// and the frequency, Hz, at which Tustin pre-warps it.
struct AnalogSection {
    num: [f64; 3],
    den: [f64; 3],
    prewarp_hz: f64,
}

/// Tustin with pre-warping: s = K (1 − z⁻¹)/(1 + z⁻¹), K = ω_p / tan(ω_p / (2 fs)).
///
/// First-order factors (n2 = d2 = 0) are multiplied through by (1 + z⁻¹) only, not (1 + z⁻¹)²,
/// so no pole–zero pair cancels at z = −1. Callers keep `prewarp_hz` below Nyquist.
fn tustin(sec: &AnalogSection, fs: f64) -> Sos {
    let wp = 2.0 * PI * sec.prewarp_hz;
    let k = wp / (wp / (2.0 * fs)).tan();
    let [n2, n1, n0] = sec.num;
    let [d2, d1, d0] = sec.den;
    if n2 == 0.0 && d2 == 0.0 {
        let a0 = d1 * k + d0;
        Sos {
            b0: (n1 * k + n0) / a0,
            b1: (n0 - n1 * k) / a0,
            b2: 0.0,
            a1: (d0 - d1 * k) / a0,
            a2: 0.0,
        }
    } else {
        let k2 = k * k;
        let a0 = d2 * k2 + d1 * k + d0;
        Sos {
            b0: (n2 * k2 + n1 * k + n0) / a0,
            b1: 2.0 * (n0 - n2 * k2) / a0,
            b2: (n2 * k2 - n1 * k + n0) / a0,
            a1: 2.0 * (d0 - d2 * k2) / a0,
            a2: (d2 * k2 - d1 * k + d0) / a0,
        }
    }
}

fn discretise(
    sections: &[AnalogSection],
    fs: f64,
    filter: &'static str,
) -> Result<Cascade, MetricsError> {
    // Every pre-warp frequency must lie below Nyquist; the highest one sets the minimum rate.
    let min_hz = 2.0 * sections.iter().map(|s| s.prewarp_hz).fold(0.0, f64::max);
    if fs <= min_hz {
        return Err(MetricsError::SampleRateTooLow {
            filter,
            min_hz,
            sample_rate_hz: fs,
        });
    }
    SosFilter::from_sections(sections.iter().map(|s| tustin(s, fs)).collect(), fs)
}

/// ISO 2631-1 Wk frequency weighting for vertical whole-body vibration, input and output in
/// m/s², as a biquad cascade for `sample_rate_hz`.
///
/// Factors Hh (0.4 Hz high-pass), Hl (100 Hz low-pass), Ht (12.5 Hz acceleration–velocity
/// transition) and Hs (2.37→3.35 Hz upward step) per `docs/design.md` §13.2, pre-warped at 0.4 Hz,
/// 100 Hz, 12.5 Hz and √(2.37·3.35) ≈ 2.82 Hz (the centre of the step) respectively.
///
/// At `sample_rate_hz ≤ 200` Hz (2·f2) Hl lies at or above Nyquist and cannot be represented,
/// so it is dropped, as `docs/design.md` §13.2 allows ("dropped \[A\]"): it only band-limits
/// above the range a 100 Hz simulation resolves (|Hl| > 0.9999 up to 10 Hz).
///
/// # Errors
/// [`MetricsError::InvalidSampleRate`]; [`MetricsError::SampleRateTooLow`] at or below 25 Hz,
/// where Ht's 12.5 Hz corner reaches Nyquist.
pub fn iso2631_wk(sample_rate_hz: f64) -> Result<Cascade, MetricsError> {
    let fs = check_sample_rate(sample_rate_hz)?;
    let w = |f: f64| 2.0 * PI * f;
    let (w1, w2, w3, w4, w5, w6) = (w(WK_F1), w(WK_F2), w(WK_F3), w(WK_F4), w(WK_F5), w(WK_F6));
    let mut sections = vec![AnalogSection {
        num: [1.0, 0.0, 0.0],
        den: [1.0, SQRT_2 * w1, w1 * w1],
        prewarp_hz: WK_F1,
    }];
    if fs > 2.0 * WK_F2 {
        sections.push(AnalogSection {
            num: [0.0, 0.0, w2 * w2],
            den: [1.0, SQRT_2 * w2, w2 * w2],
            prewarp_hz: WK_F2,
        });
    }
    sections.push(AnalogSection {
        num: [0.0, 1.0 / w3, 1.0],
        den: [1.0 / (w4 * w4), 1.0 / (WK_Q4 * w4), 1.0],
        prewarp_hz: WK_F4,
    });
    sections.push(AnalogSection {
        num: [1.0, w5 / WK_Q5, w5 * w5],
        den: [1.0, w6 / WK_Q6, w6 * w6],
        prewarp_hz: (WK_F5 * WK_F6).sqrt(),
    });
    discretise(&sections, fs, "ISO 2631-1 Wk")
}

/// Vertical absorbed-power filter H_AP(s) = 14.5·s·(s + 44) / ((s + 63)(s² + 24 s + 750)) as a
/// biquad cascade for `sample_rate_hz`. **Input in ft/s²** (scale m/s² by [`FT_PER_M`]); the
/// mean square of the output is the absorbed power in W, as in Chrono's
/// `ChAbsorbed_Power_Vertical`.
///
/// Factored as 14.5·s(s + 44)/(s² + 24 s + 750), pre-warped at the pole pair's natural
/// frequency √750 rad/s ≈ 4.36 Hz (the criterion's peak, where 6 W is most sensitive), and
/// 1/(s + 63), pre-warped at its 63 rad/s ≈ 10.0 Hz corner. Tustin puts that factor's
/// roll-off zero at Nyquist, so at 100 Hz |H|² is about 3 % low at 10 Hz and 11 % low at 16 Hz
/// (within ±1.3 % from 1 to 8 Hz); at 2000 Hz it is exact to the table's rounding.
///
/// # Errors
/// [`MetricsError::InvalidSampleRate`]; [`MetricsError::SampleRateTooLow`] at or below
/// 2·63/(2π) ≈ 20.05 Hz.
pub fn absorbed_power_vertical(sample_rate_hz: f64) -> Result<Cascade, MetricsError> {
    let fs = check_sample_rate(sample_rate_hz)?;
    let sections = [
        AnalogSection {
            num: [AP_GAIN, AP_GAIN * AP_ZERO_RAD_S, 0.0],
            den: [1.0, AP_DEN1, AP_DEN0],
            prewarp_hz: AP_DEN0.sqrt() / (2.0 * PI),
        },
        AnalogSection {
            num: [0.0, 0.0, 1.0],
            den: [0.0, 1.0, AP_POLE_RAD_S],
            prewarp_hz: AP_POLE_RAD_S / (2.0 * PI),
        },
    ];
    discretise(&sections, fs, "absorbed-power filter")
}

/// ISO 2631-1 a_w and VDV of one signal in a single pass: (a_w in m/s², VDV in m/s^1.75).
pub(super) fn wk_metrics(
    signal_mps2: &[f64],
    sample_rate_hz: f64,
    name: &'static str,
) -> Result<(f64, f64), MetricsError> {
    let mut wk = iso2631_wk(sample_rate_hz)?;
    check_signal(name, signal_mps2)?;
    let (mut s2, mut s4) = (0.0, 0.0);
    for &x in signal_mps2 {
        let y = wk.process(x);
        let y2 = y * y;
        s2 += y2;
        s4 += y2 * y2;
    }
    let a_w = (s2 / signal_mps2.len() as f64).sqrt();
    let vdv = (s4 / sample_rate_hz).sqrt().sqrt();
    Ok((a_w, vdv))
}

/// Vertical absorbed power, W, of an SI acceleration signal.
pub(super) fn absorbed_power(
    accel_mps2: &[f64],
    sample_rate_hz: f64,
    name: &'static str,
) -> Result<f64, MetricsError> {
    let mut ap = absorbed_power_vertical(sample_rate_hz)?;
    check_signal(name, accel_mps2)?;
    let s2: f64 = accel_mps2
        .iter()
        .map(|&a| {
            let y = ap.process(a * FT_PER_M);
            y * y
        })
        .sum();
    Ok(s2 / accel_mps2.len() as f64)
}

/// ISO 2631-1 frequency-weighted RMS acceleration a_w, m/s², of a vertical acceleration in
/// m/s² sampled at `sample_rate_hz`: the comfort number of ISO 2631's bands (0.315 m/s² "not
/// uncomfortable" …). Filtered from rest over the whole signal, start-up transient included.
///
/// # Errors
/// Those of [`iso2631_wk`]; [`MetricsError::Empty`] / [`MetricsError::NonFinite`] (signal
/// `signal`) for an empty or non-finite signal.
pub fn weighted_rms(signal_mps2: &[f64], sample_rate_hz: f64) -> Result<f64, MetricsError> {
    Ok(wk_metrics(signal_mps2, sample_rate_hz, "signal")?.0)
}

/// Vibration dose value VDV = (Σ a_w(t)⁴ Δt)^¼, m/s^1.75, of a vertical acceleration in m/s²:
/// the fourth power makes it count shocks that an RMS averages away, and it grows with
/// exposure time.
///
/// # Errors
/// As [`weighted_rms`].
pub fn vdv(signal_mps2: &[f64], sample_rate_hz: f64) -> Result<f64, MetricsError> {
    Ok(wk_metrics(signal_mps2, sample_rate_hz, "signal")?.1)
}

/// Vertical absorbed power P = mean(y²), W, of a vertical acceleration in **m/s²** (converted
/// to ft/s² internally) through [`absorbed_power_vertical`]: the quantity of the Army's 6 W
/// ride limit. Filtered from rest over the whole signal.
///
/// # Errors
/// Those of [`absorbed_power_vertical`]; [`MetricsError::Empty`] / [`MetricsError::NonFinite`]
/// (signal `accel_mps2`).
pub fn absorbed_power_w(accel_mps2: &[f64], sample_rate_hz: f64) -> Result<f64, MetricsError> {
    absorbed_power(accel_mps2, sample_rate_hz, "accel_mps2")
}

#[cfg(test)]
mod tests {
    use super::super::Complex;
    use super::*;

    const WK_FREQS: [f64; 10] = [0.5, 1.0, 2.0, 4.0, 5.0, 6.3, 8.0, 10.0, 16.0, 31.5];
    const WK_CHECK: [f64; 10] = [
        0.418, 0.482, 0.531, 0.967, 1.039, 1.054, 1.036, 0.988, 0.769, 0.405,
    ];
    const AP_FREQS: [f64; 8] = [1.0, 2.0, 3.0, 4.5, 6.3, 8.0, 10.0, 16.0];
    const AP_TABLE: [f64; 8] = [0.0078, 0.038, 0.110, 0.208, 0.133, 0.079, 0.049, 0.020];

    fn js(f: f64) -> Complex {
        Complex::new(0.0, 2.0 * PI * f)
    }

    /// Analog Wk including Hl, straight from the formulas of `docs/design.md` §13.2.
    fn wk_analog(f: f64) -> f64 {
        let s = js(f);
        let one = Complex::new(1.0, 0.0);
        let c = |x: f64| Complex::new(x, 0.0);
        let w = |f: f64| 2.0 * PI * f;
        let (w1, w2, w3, w4, w5, w6) = (w(0.4), w(100.0), w(12.5), w(12.5), w(2.37), w(3.35));
        let hh = s * s / (s * s + s * (SQRT_2 * w1) + c(w1 * w1));
        let hl = c(w2 * w2) / (s * s + s * (SQRT_2 * w2) + c(w2 * w2));
        let ht =
            (one + s * (1.0 / w3)) / (one + s * (1.0 / (0.63 * w4)) + s * s * (1.0 / (w4 * w4)));
        let hs = (s * s + s * (w5 / 0.91) + c(w5 * w5)) / (s * s + s * (w6 / 0.91) + c(w6 * w6));
        (hh * hl * ht * hs).norm()
    }

    fn ap_analog_sq(f: f64) -> f64 {
        let s = js(f);
        let c = |x: f64| Complex::new(x, 0.0);
        let h = s * (s + c(44.0)) * 14.5 / ((s + c(63.0)) * (s * s + s * 24.0 + c(750.0)));
        h.norm_sqr()
    }

    fn sine(amplitude: f64, f: f64, fs: f64, seconds: f64) -> Vec<f64> {
        let n = (seconds * fs).round() as usize;
        (0..n)
            .map(|k| amplitude * (2.0 * PI * f * k as f64 / fs).sin())
            .collect()
    }

    #[test]
    fn tustin_is_exact_at_the_prewarp_frequency_and_dc() {
        let sec = AnalogSection {
            num: [0.0, 2.0, 3.0],
            den: [0.5, 1.5, 7.0],
            prewarp_hz: 3.0,
        };
        let fs = 40.0;
        let f = SosFilter::from_sections(vec![tustin(&sec, fs)], fs).unwrap();
        let analog = |fr: f64| {
            let s = js(fr);
            let c = |x: f64| Complex::new(x, 0.0);
            ((s * 2.0 + c(3.0)) / (s * s * 0.5 + s * 1.5 + c(7.0))).norm()
        };
        assert!((f.magnitude(3.0) - analog(3.0)).abs() < 1e-12);
        assert!((f.magnitude(0.0) - 3.0 / 7.0).abs() < 1e-12);
        // First-order factor: exact at its pre-warp frequency, no pole at z = −1.
        let first = AnalogSection {
            num: [0.0, 0.0, 1.0],
            den: [0.0, 1.0, 63.0],
            prewarp_hz: 63.0 / (2.0 * PI),
        };
        let s1 = tustin(&first, 100.0);
        assert_eq!((s1.b2, s1.a2), (0.0, 0.0));
        let f1 = SosFilter::from_sections(vec![s1], 100.0).unwrap();
        let target = 1.0 / (63.0 * SQRT_2);
        assert!((f1.magnitude(63.0 / (2.0 * PI)) - target).abs() < 1e-14);
    }

    #[test]
    fn wk_analog_reference_reproduces_the_spec_check_values() {
        for (f, v) in WK_FREQS.iter().zip(WK_CHECK) {
            assert!((wk_analog(*f) - v).abs() <= 0.000_5 + 1e-9, "{f} Hz");
        }
    }

    #[test]
    fn wk_at_2000_hz_matches_the_spec_check_values() {
        let wk = iso2631_wk(2000.0).unwrap();
        assert_eq!(wk.sections().len(), 4, "Hl is kept above 200 Hz");
        for (f, v) in WK_FREQS.iter().zip(WK_CHECK) {
            let m = wk.magnitude(*f);
            assert!((m / v - 1.0).abs() < 0.01, "{f} Hz: {m} vs {v}");
        }
    }

    /// At the 100 Hz control rate (Hl dropped) the discrete Wk stays within 0.43 % of the full
    /// analog Wk (Hl included) from 0.1 to 10 Hz, worst near 10 Hz; asserted with margin.
    #[test]
    fn wk_at_100_hz_error_up_to_10_hz() {
        let wk = iso2631_wk(100.0).unwrap();
        assert_eq!(wk.sections().len(), 3, "Hl is dropped at 100 Hz");
        let worst = (10..=1000)
            .map(|i| i as f64 * 0.01)
            .map(|f| (wk.magnitude(f) / wk_analog(f) - 1.0).abs())
            .fold(0.0, f64::max);
        assert!(worst < 0.005, "worst relative error {worst}");
        for (f, v) in WK_FREQS.iter().zip(WK_CHECK).take(8) {
            assert!((wk.magnitude(*f) / v - 1.0).abs() < 0.006, "{f} Hz");
        }
    }

    #[test]
    fn wk_drops_hl_at_and_below_200_hz_and_rejects_low_rates() {
        assert_eq!(iso2631_wk(200.0).unwrap().sections().len(), 3);
        assert_eq!(iso2631_wk(200.5).unwrap().sections().len(), 4);
        assert!(matches!(
            iso2631_wk(25.0),
            Err(MetricsError::SampleRateTooLow { .. })
        ));
        assert!(iso2631_wk(25.5).is_ok());
        assert!(matches!(
            iso2631_wk(-1.0),
            Err(MetricsError::InvalidSampleRate { .. })
        ));
    }

    #[test]
    fn absorbed_power_at_2000_hz_matches_the_table() {
        let ap = absorbed_power_vertical(2000.0).unwrap();
        for (f, v) in AP_FREQS.iter().zip(AP_TABLE) {
            let h2 = ap.magnitude(*f).powi(2);
            // Half a unit of the table's last digit. The table's 16 Hz entry ".020" is itself
            // a rounding slip: the analog value is 0.01947 (its a_rms line, 0.55 g, agrees).
            let tol = if *f == 16.0 {
                0.000_6
            } else if v < 0.01 {
                0.000_05
            } else {
                0.000_5
            };
            assert!((h2 - v).abs() <= tol, "{f} Hz: {h2} vs {v}");
            assert!(
                (h2 / ap_analog_sq(*f) - 1.0).abs() < 2e-3,
                "{f} Hz vs analog"
            );
        }
    }

    /// At 100 Hz: |H|² within 1.3 % of analog from 1 to 8 Hz, 2.8 % low at 10 Hz and 11.3 %
    /// low at 16 Hz (Tustin's zero at Nyquist); asserted with margin.
    #[test]
    fn absorbed_power_at_100_hz_measured_error() {
        let ap = absorbed_power_vertical(100.0).unwrap();
        let err = |f: f64| ap.magnitude(f).powi(2) / ap_analog_sq(f) - 1.0;
        let worst_8 = (100..=800)
            .map(|i| err(i as f64 * 0.01))
            .fold(0.0, |m: f64, e| m.max(e.abs()));
        let worst_10 = (100..=1000)
            .map(|i| err(i as f64 * 0.01))
            .fold(0.0, |m: f64, e| m.max(e.abs()));
        assert!(worst_8 < 0.015, "1–8 Hz: {worst_8}");
        assert!(worst_10 < 0.032, "1–10 Hz: {worst_10}");
        assert!(err(16.0).abs() < 0.12, "16 Hz: {}", err(16.0));
        for (f, v) in AP_FREQS.iter().zip(AP_TABLE).take(7) {
            let h2 = ap.magnitude(*f).powi(2);
            assert!((h2 / v - 1.0).abs() < 0.035, "{f} Hz: {h2} vs {v}");
        }
    }

    #[test]
    fn six_watts_at_0_17_g_rms_4_5_hz() {
        let a_rms = 0.17 * STANDARD_GRAVITY_MPS2;
        for fs in [2000.0, 100.0] {
            let x = sine(a_rms * SQRT_2, 4.5, fs, 120.0);
            let p = absorbed_power_w(&x, fs).unwrap();
            let expect = (a_rms * FT_PER_M).powi(2) * ap_analog_sq(4.5);
            assert!((p / expect - 1.0).abs() < 0.012, "fs {fs}: {p} vs {expect}");
            // The table's 0.17 g is 0.1668 g rounded, so the line is 6.23 W, not 6.00 W.
            assert!((p - 6.0).abs() < 0.36, "fs {fs}: {p} W");
        }
    }

    #[test]
    fn weighted_rms_and_vdv_of_a_sinusoid() {
        let fs = 2000.0;
        let (amp, f, t) = (2.0, 5.0, 60.0);
        let x = sine(amp, f, fs, t);
        let gain = iso2631_wk(fs).unwrap().magnitude(f);
        let a_w = weighted_rms(&x, fs).unwrap();
        assert!((a_w / (amp / SQRT_2 * gain) - 1.0).abs() < 2e-3, "{a_w}");
        assert!((a_w / (amp / SQRT_2 * 1.039) - 1.0).abs() < 0.01);
        // ∫ (B sin)⁴ dt = 3 B⁴ T / 8.
        let v = vdv(&x, fs).unwrap();
        let expect = amp * gain * (3.0 * t / 8.0).powf(0.25);
        assert!((v / expect - 1.0).abs() < 2e-3, "{v} vs {expect}");
    }

    #[test]
    fn bad_signals_are_errors_naming_the_sample() {
        assert_eq!(
            weighted_rms(&[], 100.0),
            Err(MetricsError::Empty { signal: "signal" })
        );
        let mut x = vec![0.0; 10];
        x[7] = f64::NAN;
        assert!(matches!(
            vdv(&x, 100.0),
            Err(MetricsError::NonFinite {
                signal: "signal",
                sample: 7,
                channel: 0,
                ..
            })
        ));
        assert!(matches!(
            absorbed_power_w(&x, 100.0),
            Err(MetricsError::NonFinite {
                signal: "accel_mps2",
                sample: 7,
                ..
            })
        ));
        assert!(matches!(
            absorbed_power_w(&[0.0], 20.0),
            Err(MetricsError::SampleRateTooLow { .. })
        ));
        assert!(matches!(
            absorbed_power_vertical(f64::INFINITY),
            Err(MetricsError::InvalidSampleRate { .. })
        ));
    }
}
