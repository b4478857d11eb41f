//! Spencer et al. (1997) preset: published force levels, step size for its stiffness; the
//! tanh preset against the RD-8040-1 figures it was sized to.

use mr_damper::characterize::{SineTest, run_sine};
use mr_damper::{DamperModel, presets};

/// Spencer's identification test: 2.5 Hz sinusoidal stroke, 1.5 cm amplitude [M].
fn spencer_test(u: f64, h: f64) -> SineTest {
    SineTest {
        max_step_s: h,
        ..SineTest::new(0.015, 2.5, u)
    }
}

/// Least-squares Bingham fit F_lit = f_c·sgn(v) + c0·v + f0 to the post-yield part
/// (|v| ≥ v_max/2) of a loop; returns (f_c, c0, f0). Solved by Cramer's rule.
fn bingham_fit(samples: &[mr_damper::characterize::LoopSample], v_max: f64) -> (f64, f64, f64) {
    let mut m = [[0.0; 3]; 3];
    let mut r = [0.0; 3];
    for s in samples
        .iter()
        .filter(|s| s.stroke_velocity_mps.abs() >= 0.5 * v_max)
    {
        let phi = [s.stroke_velocity_mps.signum(), s.stroke_velocity_mps, 1.0];
        let y = -s.force_n; // literature sign
        for a in 0..3 {
            r[a] += phi[a] * y;
            for b in 0..3 {
                m[a][b] += phi[a] * phi[b];
            }
        }
    }
    let det = |m: &[[f64; 3]; 3]| {
        m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1])
            - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0])
            + m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0])
    };
    let d = det(&m);
    let solve = |k: usize| {
        let mut mk = m;
        for row in 0..3 {
            mk[row][k] = r[row];
        }
        det(&mk) / d
    };
    (solve(0), solve(1), solve(2))
}

/// Published levels: the Bingham model Spencer et al. fitted to the same device at 1.5 V,
/// f_c = 670 N and f_0 = −95 N (Spencer et al. 1997, as listed in `docs/design.md` §10.2 [M]).
/// The Spencer preset's post-yield loop at 1.5 V, fitted the same way, must give the yield
/// force f_c within 15 % and the offset f_0 within 30 N. (The Bingham slope c_0 = 50 N·s/cm
/// listed there is NOT reproduced: the fit gives ≈ 27 N·s/cm; see docs/mr-damper.md.)
#[test]
fn spencer_reproduces_published_yield_force() {
    let d = presets::spencer_1997();
    let r = run_sine(&d, &spencer_test(1.5, 1e-5)).unwrap();
    let v_max = 0.015 * 2.0 * core::f64::consts::PI * 2.5;
    let (fc, c0, f0) = bingham_fit(&r.samples, v_max);
    println!(
        "Spencer 1.5 V Bingham fit: f_c = {fc:.1} N (published 670), c0 = {:.2} N·s/cm (listed 50), f0 = {f0:.1} N (published -95)",
        c0 / 100.0
    );
    println!(
        "peak force {:.1} N, energy/cycle {:.2} J",
        r.peak_force_n, r.energy_dissipated_j
    );
    assert!((fc / 670.0 - 1.0).abs() < 0.15, "f_c = {fc}");
    assert!((f0 + 95.0).abs() < 30.0, "f0 = {f0}");
    // independent asymptotic derivation of the yield level: with z at its bound
    // z_max = √(A/(γ+β)), F_lit → c1/(c0+c1)·α·z_max (+ spring terms) after yield
    let (alpha, c0u, c1u) = (
        14_000.0 + 69_500.0 * 1.5,
        2100.0 + 350.0 * 1.5,
        28_300.0 + 295.0 * 1.5,
    );
    let fc_asym = c1u / (c0u + c1u) * alpha * (301.0_f64 / 7.26e6).sqrt();
    println!("asymptotic yield level {fc_asym:.1} N");
    assert!((fc / fc_asym - 1.0).abs() < 0.15);
    // the force grows monotonically with the command, 0 → 2.25 V
    let peaks: Vec<f64> = [0.0, 0.75, 1.5, 2.25]
        .iter()
        .map(|&u| run_sine(&d, &spencer_test(u, 2e-5)).unwrap().peak_force_n)
        .collect();
    println!("peak force at 0, 0.75, 1.5, 2.25 V: {peaks:?}");
    assert!(peaks.windows(2).all(|w| w[1] > w[0]));
}

/// The step size the Bouc–Wen stiffness needs, found numerically: the largest RK4 step
/// (halving from 4e-4 s) whose peak force and energy per cycle agree with a 1e-6 s reference
/// within 1e-3 relative, at Spencer's test (2.5 Hz, 1.5 cm) and the highest command.
#[test]
fn bouc_wen_step_size() {
    let d = presets::spencer_1997();
    let reference = run_sine(&d, &spencer_test(2.25, 1e-6)).unwrap();
    let mut found = None;
    let mut h = 4e-4;
    while h > 1e-6 {
        let r = run_sine(&d, &spencer_test(2.25, h)).unwrap();
        let ep = (r.peak_force_n / reference.peak_force_n - 1.0).abs();
        let ee = (r.energy_dissipated_j / reference.energy_dissipated_j - 1.0).abs();
        let ok = ep.is_finite() && ee.is_finite() && ep < 1e-3 && ee < 1e-3;
        println!(
            "h = {h:.3e} s: peak error {ep:.2e}, energy error {ee:.2e} {}",
            if ok { "ok" } else { "" }
        );
        if ok && found.is_none() {
            found = Some(h);
        }
        h /= 2.0;
    }
    let h_ok = found.expect("some step converges");
    let v_max = 0.015 * 2.0 * core::f64::consts::PI * 2.5;
    let h_est = d.rk4_step_limit_s(v_max);
    println!("largest accurate step {h_ok:.3e} s; rk4_step_limit_s = {h_est:.3e} s");
    // the documented estimate is on the safe side of the numerical finding, within 8×
    assert!(h_est <= 2.0 * h_ok && h_est >= h_ok / 8.0);
    let r = run_sine(&d, &spencer_test(2.25, h_est)).unwrap();
    assert!((r.peak_force_n / reference.peak_force_n - 1.0).abs() < 1e-3);
}

/// The tanh preset against the LORD RD-8040-1 datasheet figures it was sized to
/// (`docs/design.md` §10.4 [M]): > 2447 N peak-to-peak at 5 cm/s and 1 A, < 667 N at 20 cm/s
/// and 0 A; that section's own figures are 2620 N and 620 N [calc].
#[test]
fn tanh_preset_datasheet_levels() {
    let d = presets::rd_8040_1_tanh();
    let pp = |v: f64, i: f64| d.force(&(), 0.0, -v, i) - d.force(&(), 0.0, v, i);
    let (a, b) = (pp(0.05, 1.0), pp(0.20, 0.0));
    println!("tanh p-p: {a:.1} N at 5 cm/s, 1 A; {b:.1} N at 20 cm/s, 0 A");
    assert!(a > 2447.0 && (a - 2620.0).abs() < 5.0);
    assert!(b < 667.0 && (b - 620.0).abs() < 5.0);
}
