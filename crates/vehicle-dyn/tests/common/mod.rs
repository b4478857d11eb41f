//! Independent helpers for the tests: a matrix exponential, an FFT and a Welch estimator,
//! and the quarter-car matrices written out by hand.
#![allow(dead_code)]

use nalgebra::{DMatrix, DVector};
use vehicle_dyn::QuarterCarParams;

/// e^A by scaling and squaring with a 30-term Taylor series.
pub fn expm(a: &DMatrix<f64>) -> DMatrix<f64> {
    let n = a.nrows();
    let norm = a.abs().row_sum().max();
    let mut s = 0;
    while norm / 2f64.powi(s) > 0.25 {
        s += 1;
    }
    let x = a / 2f64.powi(s);
    let mut term = DMatrix::<f64>::identity(n, n);
    let mut sum = term.clone();
    for k in 1..30 {
        term = &term * &x / k as f64;
        sum += &term;
    }
    for _ in 0..s {
        sum = &sum * &sum;
    }
    sum
}

/// Quarter-car A (states z_s, z_u, ż_s, ż_u) and B (inputs u, z_r, ż_r), from docs/design.md §9.3.
pub fn quarter_car_ab(p: &QuarterCarParams) -> (DMatrix<f64>, DMatrix<f64>) {
    let (ms, mu) = (p.sprung_mass_kg, p.unsprung_mass_kg);
    let mr2 = p.suspension.motion_ratio.powi(2);
    let ks = p.suspension.spring_strut_n_per_m * mr2;
    let cs = 0.5
        * (p.suspension.damper_compression_strut_ns_per_m
            + p.suspension.damper_rebound_strut_ns_per_m)
        * mr2;
    let (kt, ct) = (p.tire.stiffness_n_per_m, p.tire.damping_ns_per_m);
    #[rustfmt::skip]
    let a = DMatrix::from_row_slice(4, 4, &[
        0.0, 0.0, 1.0, 0.0,
        0.0, 0.0, 0.0, 1.0,
        -ks / ms, ks / ms, -cs / ms, cs / ms,
        ks / mu, -(ks + kt) / mu, cs / mu, -(cs + ct) / mu,
    ]);
    #[rustfmt::skip]
    let b = DMatrix::from_row_slice(4, 3, &[
        0.0, 0.0, 0.0,
        0.0, 0.0, 0.0,
        1.0 / ms, 0.0, 0.0,
        -1.0 / mu, kt / mu, ct / mu,
    ]);
    (a, b)
}

/// In-place radix-2 FFT of (re, im); length must be a power of two.
pub fn fft(re: &mut [f64], im: &mut [f64]) {
    let n = re.len();
    let mut j = 0;
    for i in 1..n {
        let mut bit = n >> 1;
        while j & bit != 0 {
            j ^= bit;
            bit >>= 1;
        }
        j |= bit;
        if i < j {
            re.swap(i, j);
            im.swap(i, j);
        }
    }
    let mut len = 2;
    while len <= n {
        let ang = -2.0 * std::f64::consts::PI / len as f64;
        for start in (0..n).step_by(len) {
            for k in 0..len / 2 {
                let (s, c) = (ang * k as f64).sin_cos();
                let (a, b) = (start + k, start + k + len / 2);
                let tr = re[b] * c - im[b] * s;
                let ti = re[b] * s + im[b] * c;
                re[b] = re[a] - tr;
                im[b] = im[a] - ti;
                re[a] += tr;
                im[a] += ti;
            }
        }
        len <<= 1;
    }
}

/// Welch estimate (Hann window, 50 % overlap, one-sided, per cycle/m) of the auto spectra
/// of x and y and the real part of their cross spectrum. Returns (frequencies, Sxx, Syy, Re Sxy).
pub fn welch(
    x: &[f64],
    y: &[f64],
    dx: f64,
    seg: usize,
) -> (Vec<f64>, Vec<f64>, Vec<f64>, Vec<f64>) {
    let w: Vec<f64> = (0..seg)
        .map(|i| 0.5 * (1.0 - (2.0 * std::f64::consts::PI * i as f64 / seg as f64).cos()))
        .collect();
    let u: f64 = w.iter().map(|v| v * v).sum();
    let nf = seg / 2 + 1;
    let (mut sxx, mut syy, mut sxy) = (vec![0.0; nf], vec![0.0; nf], vec![0.0; nf]);
    let mut count = 0;
    let mut start = 0;
    while start + seg <= x.len() {
        let mx = x[start..start + seg].iter().sum::<f64>() / seg as f64;
        let my = y[start..start + seg].iter().sum::<f64>() / seg as f64;
        let mut xr: Vec<f64> = (0..seg).map(|i| (x[start + i] - mx) * w[i]).collect();
        let mut yr: Vec<f64> = (0..seg).map(|i| (y[start + i] - my) * w[i]).collect();
        let (mut xi, mut yi) = (vec![0.0; seg], vec![0.0; seg]);
        fft(&mut xr, &mut xi);
        fft(&mut yr, &mut yi);
        for k in 0..nf {
            let scale = if k == 0 || k == seg / 2 { 1.0 } else { 2.0 } * dx / u;
            sxx[k] += scale * (xr[k] * xr[k] + xi[k] * xi[k]);
            syy[k] += scale * (yr[k] * yr[k] + yi[k] * yi[k]);
            sxy[k] += scale * (xr[k] * yr[k] + xi[k] * yi[k]);
        }
        count += 1;
        start += seg / 2;
    }
    for k in 0..nf {
        sxx[k] /= count as f64;
        syy[k] /= count as f64;
        sxy[k] /= count as f64;
    }
    let f = (0..nf).map(|k| k as f64 / (seg as f64 * dx)).collect();
    (f, sxx, syy, sxy)
}

/// Max-abs norm of a vector.
pub fn max_abs(v: &DVector<f64>) -> f64 {
    v.amax()
}
