//! Digital Butterworth low-pass as a cascade of second-order sections.
//!
//! The report smooths its squared objectives with "a fourth-order digital low-pass Butterworth
//! filter with a cutoff frequency of 1 Hz" (`docs/design.md` §13.1). We design it exactly as
//! scipy's `butter(N, fc, fs=fs, output='sos')` does — analog prototype poles, cutoff
//! pre-warped so the −3 dB point lands on `fc`, bilinear transform, poles paired into sections
//! ordered as `zpk2sos` orders them, overall gain in the first section — and run it like `sosfilt`
//! (transposed direct form II from zero state), so a run's objectives can be reproduced in
//! Python to rounding.

use std::f64::consts::PI;

use super::{Complex, MetricsError, check_sample_rate};

/// Highest order accepted: far beyond any smoothing use, and it keeps an absurd request from
/// allocating without bound.
const MAX_ORDER: usize = 32;

/// One second-order section `(b0 + b1 z⁻¹ + b2 z⁻²) / (1 + a1 z⁻¹ + a2 z⁻²)`, dimensionless.
///
/// `a0` is normalised to 1 and not stored, as in every row of a scipy `sos` array.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sos {
    /// Numerator coefficient of z⁰.
    pub b0: f64,
    /// Numerator coefficient of z⁻¹.
    pub b1: f64,
    /// Numerator coefficient of z⁻².
    pub b2: f64,
    /// Denominator coefficient of z⁻¹.
    pub a1: f64,
    /// Denominator coefficient of z⁻².
    pub a2: f64,
}

impl Sos {
    /// The section as a scipy `sos` row `[b0, b1, b2, 1, a1, a2]`, for comparing with Python.
    #[must_use]
    pub fn as_row(&self) -> [f64; 6] {
        [self.b0, self.b1, self.b2, 1.0, self.a1, self.a2]
    }

    /// The section's transfer function at `w = z⁻¹`.
    fn response(&self, w: Complex) -> Complex {
        let one = Complex::new(1.0, 0.0);
        let w2 = w * w;
        let num = one * self.b0 + w * self.b1 + w2 * self.b2;
        let den = one + w * self.a1 + w2 * self.a2;
        num / den
    }
}

/// A causal cascade of second-order sections with its state: the Butterworth low-pass of the
/// report's objectives, and (through [`super::Cascade`]) the ISO 2631 and absorbed-power
/// weightings.
///
/// The state starts at zero, like `sosfilt` without `zi`: the report filters each run from
/// rest, and the zero start is what makes J̄ slightly smaller than the plain mean square.
#[derive(Debug, Clone, PartialEq)]
pub struct SosFilter {
    sections: Vec<Sos>,
    state: Vec<[f64; 2]>,
    sample_rate_hz: f64,
}

impl SosFilter {
    /// Designs a digital Butterworth low-pass of even `order` with its −3 dB point at
    /// `cutoff_hz`, for samples taken at `sample_rate_hz`, exactly as scipy's
    /// `butter(order, cutoff_hz, fs=sample_rate_hz, output='sos')`.
    ///
    /// The bilinear transform pre-warps the cutoff, so |H| at `cutoff_hz` is exactly 1/√2 and
    /// the magnitude is `1/sqrt(1 + (tan(πf/fs)/tan(πfc/fs))^(2N))`; the DC gain is 1 to
    /// rounding, which is why a filtered mean square still estimates the mean square.
    ///
    /// # Errors
    /// [`MetricsError::InvalidOrder`] for odd orders and orders outside 2…32,
    /// [`MetricsError::InvalidSampleRate`] for a non-positive or non-finite rate,
    /// [`MetricsError::InvalidCutoff`] unless `0 < cutoff_hz < sample_rate_hz / 2`.
    pub fn new(order: usize, cutoff_hz: f64, sample_rate_hz: f64) -> Result<Self, MetricsError> {
        let fs = check_sample_rate(sample_rate_hz)?;
        if order == 0 || !order.is_multiple_of(2) || order > MAX_ORDER {
            return Err(MetricsError::InvalidOrder { order });
        }
        let nyquist_hz = fs / 2.0;
        if !(cutoff_hz.is_finite() && cutoff_hz > 0.0 && cutoff_hz < nyquist_hz) {
            return Err(MetricsError::InvalidCutoff {
                cutoff_hz,
                nyquist_hz,
            });
        }
        // scipy normalises to fs' = 2: Wn = 2 fc / fs, warped = 2 fs' tan(π Wn / fs').
        let wn = 2.0 * cutoff_hz / fs;
        let warped = 4.0 * (PI * wn / 2.0).tan();
        let four = Complex::new(4.0, 0.0);
        // buttap: p = −exp(jπm/(2N)), m = −N+1, −N+3, …; m < 0 gives the upper half plane,
        // one pole of each conjugate pair.
        let n = order as f64;
        let analog: Vec<Complex> = (0..order / 2)
            .map(|i| {
                let m = -n + 1.0 + 2.0 * i as f64;
                -Complex::cis(PI * m / (2.0 * n)) * warped
            })
            .collect();
        // bilinear_zpk: k = warped^N · Re(1 / Π(4 − p)) over all N analog poles; the product
        // over a conjugate pair is |4 − p|².
        let den: f64 = analog.iter().map(|&p| (four - p).norm_sqr()).product();
        let mut poles: Vec<Complex> = analog.iter().map(|&p| (four + p) / (four - p)).collect();
        let gain = warped.powi(order as i32) / den;
        // zpk2sos ('nearest') fills sections from the last one with the pole closest to the
        // unit circle, so the sections come in order of increasing |p|.
        poles.sort_by(|a, b| a.norm_sqr().total_cmp(&b.norm_sqr()));
        let mut sections: Vec<Sos> = poles
            .iter()
            .map(|p| Sos {
                b0: 1.0,
                b1: 2.0,
                b2: 1.0,
                a1: -2.0 * p.re,
                a2: p.norm_sqr(),
            })
            .collect();
        let first = &mut sections[0];
        first.b0 *= gain;
        first.b1 *= gain;
        first.b2 *= gain;
        Ok(Self::from_parts(sections, fs))
    }

    /// A cascade of given sections at `sample_rate_hz` (the rate only matters for
    /// [`Self::magnitude`]); how the weighting filters are built.
    ///
    /// # Errors
    /// [`MetricsError::InvalidSampleRate`], [`MetricsError::Empty`] for no sections, and
    /// [`MetricsError::NonFinite`] naming the section (sample) and coefficient (channel
    /// b0, b1, b2, a1, a2 = 0…4).
    pub fn from_sections(sections: Vec<Sos>, sample_rate_hz: f64) -> Result<Self, MetricsError> {
        let fs = check_sample_rate(sample_rate_hz)?;
        if sections.is_empty() {
            return Err(MetricsError::Empty { signal: "sections" });
        }
        for (i, s) in sections.iter().enumerate() {
            let c = [s.b0, s.b1, s.b2, s.a1, s.a2];
            if let Some(j) = c.iter().position(|v| !v.is_finite()) {
                return Err(MetricsError::NonFinite {
                    signal: "sections",
                    sample: i,
                    channel: j,
                    value: c[j],
                });
            }
        }
        Ok(Self::from_parts(sections, fs))
    }

    fn from_parts(sections: Vec<Sos>, sample_rate_hz: f64) -> Self {
        let state = vec![[0.0; 2]; sections.len()];
        Self {
            sections,
            state,
            sample_rate_hz,
        }
    }

    /// The sections, in the order they are applied (scipy's row order).
    #[must_use]
    pub fn sections(&self) -> &[Sos] {
        &self.sections
    }

    /// The sample rate the filter was designed for, Hz.
    #[must_use]
    pub fn sample_rate_hz(&self) -> f64 {
        self.sample_rate_hz
    }

    /// Feeds one sample and returns one output sample (transposed direct form II, as
    /// `sosfilt`); allocation-free, for use inside a simulation loop. No validation: a
    /// non-finite input poisons the state until [`Self::reset`].
    pub fn process(&mut self, x: f64) -> f64 {
        let mut v = x;
        for (s, z) in self.sections.iter().zip(self.state.iter_mut()) {
            let y = s.b0 * v + z[0];
            z[0] = s.b1 * v - s.a1 * y + z[1];
            z[1] = s.b2 * v - s.a2 * y;
            v = y;
        }
        v
    }

    /// Filters `signal` in place, continuing from the current state (call [`Self::reset`]
    /// first for a fresh run).
    pub fn filter_in_place(&mut self, signal: &mut [f64]) {
        for v in signal.iter_mut() {
            *v = self.process(*v);
        }
    }

    /// Returns the state to zero, so the next sample starts a new run from rest.
    pub fn reset(&mut self) {
        self.state.fill([0.0; 2]);
    }

    /// |H(e^{j2πf/fs})| at `frequency_hz` (dimensionless), for checking a design against its
    /// analog target.
    #[must_use]
    pub fn magnitude(&self, frequency_hz: f64) -> f64 {
        let w = Complex::cis(-2.0 * PI * frequency_hz / self.sample_rate_hz);
        self.sections
            .iter()
            .fold(Complex::new(1.0, 0.0), |h, s| h * s.response(w))
            .norm()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rel(a: f64, b: f64) -> f64 {
        (a - b).abs() / b.abs()
    }

    /// Second method: the analog section s² + (Ω/Q)s + Ω² (Ω = tan(πfc/fs), s = (1−z⁻¹)/(1+z⁻¹))
    /// expanded by hand in z⁻¹ — real arithmetic, no poles — with Q_k = 1/(2 sin((2k−1)π/(2N))),
    /// sections sorted by increasing Q, gain Π Ω²/a0 in the first section.
    fn closed_form_sos(order: usize, fc: f64, fs: f64) -> Vec<[f64; 6]> {
        let om = (PI * fc / fs).tan();
        let mut qs: Vec<f64> = (1..=order / 2)
            .map(|k| 1.0 / (2.0 * ((2 * k - 1) as f64 * PI / (2 * order) as f64).sin()))
            .collect();
        qs.sort_by(f64::total_cmp);
        let mut gain = 1.0;
        let mut rows: Vec<[f64; 6]> = qs
            .iter()
            .map(|q| {
                let a0 = 1.0 + om / q + om * om;
                gain *= om * om / a0;
                [
                    1.0,
                    2.0,
                    1.0,
                    1.0,
                    2.0 * (om * om - 1.0) / a0,
                    (1.0 - om / q + om * om) / a0,
                ]
            })
            .collect();
        for c in &mut rows[0][..3] {
            *c *= gain;
        }
        rows
    }

    #[test]
    fn order4_1hz_100hz_matches_closed_form_and_scipy() {
        let f = SosFilter::new(4, 1.0, 100.0).unwrap();
        let expect = closed_form_sos(4, 1.0, 100.0);
        assert_eq!(f.sections().len(), 2);
        for (s, e) in f.sections().iter().zip(&expect) {
            for (a, b) in s.as_row().iter().zip(e) {
                assert!(rel(*a, *b) < 1e-12, "{a} vs {b}");
            }
        }
        // Printed by scipy 1.17.1, `butter(4, 1.0, fs=100, output='sos')`; the closed form above
        // derives the same numbers, this guards the shared conventions (row order, gain).
        let scipy = [
            [
                8.984_861_463_970_648e-7,
                1.796_972_292_794_129_6e-6,
                8.984_861_463_970_648e-7,
                1.0,
                -1.886_609_582_621_506_4,
                0.890_339_736_284_024_2,
            ],
            [
                1.0,
                2.0,
                1.0,
                1.0,
                -1.949_215_958_025_841_7,
                0.953_069_895_327_890_9,
            ],
        ];
        for (s, e) in f.sections().iter().zip(&scipy) {
            for (a, b) in s.as_row().iter().zip(e) {
                assert!(rel(*a, *b) < 1e-12, "{a} vs {b}");
            }
        }
    }

    #[test]
    fn other_orders_match_closed_form() {
        for (order, fc, fs) in [
            (2, 5.0, 100.0),
            (6, 1.0, 100.0),
            (8, 3.0, 250.0),
            (4, 40.0, 100.0),
        ] {
            let f = SosFilter::new(order, fc, fs).unwrap();
            let expect = closed_form_sos(order, fc, fs);
            for (s, e) in f.sections().iter().zip(&expect) {
                for (a, b) in s.as_row().iter().zip(e) {
                    assert!(
                        (a - b).abs() <= 1e-12 * b.abs().max(1e-3),
                        "N={order}: {a} vs {b}"
                    );
                }
            }
        }
    }

    #[test]
    fn dc_gain_cutoff_and_prewarped_magnitude() {
        for (order, fc, fs) in [
            (4, 1.0, 100.0),
            (2, 10.0, 100.0),
            (6, 2.0, 50.0),
            (4, 20.0, 1000.0),
        ] {
            let f = SosFilter::new(order, fc, fs).unwrap();
            assert!((f.magnitude(0.0) - 1.0).abs() < 1e-13);
            assert!((f.magnitude(fc) - std::f64::consts::FRAC_1_SQRT_2).abs() < 1e-12);
            for ratio in [0.1, 0.5, 0.9, 1.5, 3.0, 10.0] {
                let freq = fc * ratio;
                if freq >= fs / 2.0 {
                    continue;
                }
                let x = (PI * freq / fs).tan() / (PI * fc / fs).tan();
                let analytic = 1.0 / (1.0 + x.powi(2 * order as i32)).sqrt();
                assert!(
                    (f.magnitude(freq) - analytic).abs() < 1e-12,
                    "N={order} f={freq}: {} vs {analytic}",
                    f.magnitude(freq)
                );
            }
        }
    }

    #[test]
    fn step_response_settles_to_one_and_reset_restarts() {
        let mut f = SosFilter::new(4, 1.0, 100.0).unwrap();
        let mut x = vec![1.0; 2000];
        f.filter_in_place(&mut x);
        assert!((x[1999] - 1.0).abs() < 1e-9);
        // Overshoot of a 4th-order Butterworth step is about 10.8 %.
        let peak = x.iter().cloned().fold(0.0, f64::max);
        assert!(peak > 1.09 && peak < 1.12, "{peak}");
        f.reset();
        let first = f.process(1.0);
        assert_eq!(first, x[0]);
        assert_eq!(first, f.sections()[0].b0);
    }

    #[test]
    fn process_matches_direct_difference_equation() {
        // One biquad against y[n] = b0 x[n] + b1 x[n−1] + b2 x[n−2] − a1 y[n−1] − a2 y[n−2].
        let s = Sos {
            b0: 0.3,
            b1: -0.2,
            b2: 0.1,
            a1: -0.5,
            a2: 0.25,
        };
        let mut f = SosFilter::from_sections(vec![s], 10.0).unwrap();
        let x: Vec<f64> = (0..50).map(|k| ((k * 7 % 11) as f64) - 5.0).collect();
        let (mut x1, mut x2, mut y1, mut y2) = (0.0, 0.0, 0.0, 0.0);
        for &xn in &x {
            let y = s.b0 * xn + s.b1 * x1 + s.b2 * x2 - s.a1 * y1 - s.a2 * y2;
            let got = f.process(xn);
            assert!((got - y).abs() < 1e-12);
            (x2, x1, y2, y1) = (x1, xn, y1, y);
        }
    }

    #[test]
    fn bad_input_is_an_error() {
        assert_eq!(
            SosFilter::new(3, 1.0, 100.0),
            Err(MetricsError::InvalidOrder { order: 3 })
        );
        for order in [0, 34, usize::MAX] {
            assert_eq!(
                SosFilter::new(order, 1.0, 100.0),
                Err(MetricsError::InvalidOrder { order })
            );
        }
        assert!(matches!(
            SosFilter::new(4, 1.0, 0.0),
            Err(MetricsError::InvalidSampleRate { .. })
        ));
        assert!(matches!(
            SosFilter::new(4, 1.0, f64::NAN),
            Err(MetricsError::InvalidSampleRate { .. })
        ));
        for fc in [50.0, 60.0, 0.0, -1.0, f64::INFINITY] {
            assert!(matches!(
                SosFilter::new(4, fc, 100.0),
                Err(MetricsError::InvalidCutoff { .. })
            ));
        }
        assert!(matches!(
            SosFilter::from_sections(vec![], 100.0),
            Err(MetricsError::Empty { .. })
        ));
        let bad = Sos {
            b0: 1.0,
            b1: 0.0,
            b2: f64::NAN,
            a1: 0.0,
            a2: 0.0,
        };
        assert!(matches!(
            SosFilter::from_sections(vec![bad], 100.0),
            Err(MetricsError::NonFinite {
                sample: 0,
                channel: 2,
                ..
            })
        ));
    }
}
