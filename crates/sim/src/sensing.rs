//! What the controller measures: the true sensor outputs delayed by the latency, with
//! white noise and a bias, and road heights with white noise (all off by default, as in
//! the report). Allocation-free after construction.

use crate::config::SensorSection;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};

/// The measurement chain of one run.
///
/// ```
/// use sim::config::SensorSection;
/// use sim::sensing::Measurement;
/// let cfg = SensorSection { latency_steps: 1, bias: vec![0.5], ..Default::default() };
/// let mut m = Measurement::new(&cfg, 1, 7);
/// let mut y = [0.0];
/// m.outputs(&[1.0], &mut y);
/// assert_eq!(y, [0.5]); // nothing has arrived yet: 0 + bias
/// m.outputs(&[2.0], &mut y);
/// assert_eq!(y, [1.5]); // the previous sample + bias
/// ```
#[derive(Debug, Clone)]
pub struct Measurement {
    m: usize,
    latency: usize,
    /// `latency + 1` slots of `m` values: the samples not yet delivered.
    ring: Vec<f64>,
    k: usize,
    noise_std: Vec<f64>,
    bias: Vec<f64>,
    road_noise_std_m: f64,
    rng: ChaCha8Rng,
}

impl Measurement {
    /// The chain of `m` channels described by `cfg`, its noise drawn from `seed`.
    #[must_use]
    pub fn new(cfg: &SensorSection, m: usize, seed: u64) -> Self {
        Self {
            m,
            latency: cfg.latency_steps,
            ring: vec![0.0; (cfg.latency_steps + 1) * m],
            k: 0,
            noise_std: cfg.noise_std.clone(),
            bias: cfg.bias.clone(),
            road_noise_std_m: cfg.road_noise_std_m,
            rng: ChaCha8Rng::seed_from_u64(seed),
        }
    }

    /// Takes the true outputs of this step and writes what the controller sees: the sample
    /// of `latency` steps ago (zero before the first arrives) plus noise and bias.
    pub fn outputs(&mut self, y_true: &[f64], out: &mut [f64]) {
        let (m, slots) = (self.m, self.latency + 1);
        let slot = self.k % slots;
        self.ring[slot * m..(slot + 1) * m].copy_from_slice(&y_true[..m]);
        let old = (self.k + 1) % slots;
        let arrived = self.k >= self.latency;
        for j in 0..m {
            let base = if arrived { self.ring[old * m + j] } else { 0.0 };
            let noise = match self.noise_std.get(j) {
                Some(&s) if s > 0.0 => {
                    let z: f64 = StandardNormal.sample(&mut self.rng);
                    s * z
                }
                _ => 0.0,
            };
            out[j] = base + noise + self.bias.get(j).copied().unwrap_or(0.0);
        }
        self.k += 1;
    }

    /// A measured road height, m: the true one plus white noise.
    pub fn road(&mut self, z_m: f64) -> f64 {
        if self.road_noise_std_m > 0.0 {
            let z: f64 = StandardNormal.sample(&mut self.rng);
            z_m + self.road_noise_std_m * z
        } else {
            z_m
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn off_by_default_is_the_identity() {
        let mut m = Measurement::new(&SensorSection::default(), 3, 1);
        let mut y = [0.0; 3];
        for k in 0..10 {
            let t = [k as f64, -2.0 * k as f64, 0.5];
            m.outputs(&t, &mut y);
            assert_eq!(y, t);
            assert_eq!(m.road(0.1 * k as f64), 0.1 * k as f64);
        }
    }

    #[test]
    fn latency_delays_by_exactly_that_many_steps() {
        for latency in [1, 3] {
            let cfg = SensorSection {
                latency_steps: latency,
                ..Default::default()
            };
            let mut m = Measurement::new(&cfg, 2, 1);
            let mut y = [0.0; 2];
            for k in 0..20 {
                m.outputs(&[k as f64, 100.0 + k as f64], &mut y);
                if k < latency {
                    assert_eq!(y, [0.0, 0.0]);
                } else {
                    let s = (k - latency) as f64;
                    assert_eq!(y, [s, 100.0 + s], "latency {latency}, step {k}");
                }
            }
        }
    }

    #[test]
    fn noise_has_its_standard_deviation_and_is_seeded() {
        let cfg = SensorSection {
            noise_std: vec![0.0, 2.0],
            bias: vec![1.0, -1.0],
            road_noise_std_m: 0.01,
            ..Default::default()
        };
        let n = 200_000;
        let mut m = Measurement::new(&cfg, 2, 42);
        let (mut s1, mut s2, mut r2) = (0.0, 0.0, 0.0);
        let mut y = [0.0; 2];
        for _ in 0..n {
            m.outputs(&[3.0, 3.0], &mut y);
            assert_eq!(y[0], 4.0); // no noise on channel 0, bias 1
            let e = y[1] - 2.0; // true 3, bias −1
            s1 += e;
            s2 += e * e;
            r2 += m.road(0.0).powi(2);
        }
        let mean = s1 / n as f64;
        let std = (s2 / n as f64 - mean * mean).sqrt();
        // Standard error of the sample std ≈ σ/√(2n) = 0.0032; allow 5 of them.
        assert!((std - 2.0).abs() < 0.016, "{std}");
        assert!(mean.abs() < 5.0 * 2.0 / (n as f64).sqrt(), "{mean}");
        let road_std = (r2 / n as f64).sqrt();
        assert!((road_std - 0.01).abs() < 8e-5, "{road_std}");
        // Same seed, same stream; another seed, another.
        let mut a = Measurement::new(&cfg, 2, 42);
        let mut b = Measurement::new(&cfg, 2, 43);
        let (mut ya, mut yb) = ([0.0; 2], [0.0; 2]);
        a.outputs(&[0.0, 0.0], &mut ya);
        b.outputs(&[0.0, 0.0], &mut yb);
        let mut c = Measurement::new(&cfg, 2, 42);
        let mut yc = [0.0; 2];
        c.outputs(&[0.0, 0.0], &mut yc);
        assert_eq!(ya, yc);
        assert_ne!(ya, yb);
    }
}
