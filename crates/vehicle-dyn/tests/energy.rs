//! Energy: undamped RK4 drift against theory, damped energy balance.

use std::f64::consts::PI;
use vehicle_dyn::road::FlatRoad;
use vehicle_dyn::{Integrator, Plant, QuarterCar, QuarterCarParams};

fn energy(p: &QuarterCarParams, x: &[f64]) -> f64 {
    let ks = p.suspension.wheel_rate_n_per_m();
    let kt = p.tire.stiffness_n_per_m;
    0.5 * p.sprung_mass_kg * x[2] * x[2]
        + 0.5 * p.unsprung_mass_kg * x[3] * x[3]
        + 0.5 * ks * (x[0] - x[1]).powi(2)
        + 0.5 * kt * x[1] * x[1]
}

#[test]
fn undamped_drift_follows_rk4_theory() {
    let mut p = QuarterCarParams::mathworks();
    p.suspension.damper_compression_strut_ns_per_m = 0.0;
    p.suspension.damper_rebound_strut_ns_per_m = 0.0;
    p.tire.damping_ns_per_m = 0.0;
    let (ms, mu, ks, kt) = (
        p.sprung_mass_kg,
        p.unsprung_mass_kg,
        p.suspension.wheel_rate_n_per_m(),
        p.tire.stiffness_n_per_m,
    );
    let b = ks / ms + (ks + kt) / mu;
    let c = ks * kt / (ms * mu);
    let h = 2e-3;
    let t_end = 10.0;
    for (label, w2) in [
        ("wheel hop", 0.5 * (b + (b * b - 4.0 * c).sqrt())),
        ("body", 0.5 * (b - (b * b - 4.0 * c).sqrt())),
    ] {
        let w = w2.sqrt();
        // Mode shape: z_s / z_u = k_s / (k_s − m_s ω²).
        let zu = 1e-3;
        let zs = zu * ks / (ks - ms * w2);
        let mut qc = QuarterCar::new(&p, Integrator::new(h, 1).unwrap()).unwrap();
        qc.set_state(&[zs, zu, 0.0, 0.0]).unwrap();
        let e0 = energy(&p, qc.state());
        let mut prev = e0;
        let n = (t_end / h).round() as usize;
        for _ in 0..n {
            qc.step(&FlatRoad, &[0.0], &mut []).unwrap();
            let e = energy(&p, qc.state());
            assert!(e <= prev, "energy rose");
            prev = e;
        }
        let drift = (e0 - prev) / e0;
        let theory = t_end * w.powi(6) * h.powi(5) / 72.0;
        let ratio = drift / theory;
        println!(
            "{label} mode {:.3} Hz, h = {h}: drift {drift:.4e}, T ω⁶ h⁵ / 72 = {theory:.4e}, ratio {ratio:.4}",
            w / (2.0 * PI)
        );
        assert!((0.9..=1.1).contains(&ratio), "{label}: ratio {ratio}");
    }
}

#[test]
fn damped_energy_balance() {
    let p = QuarterCarParams::hmmwv_modified_front();
    let cs = p.suspension.wheel_damping_rebound_ns_per_m();
    assert_eq!(cs, p.suspension.wheel_damping_compression_ns_per_m());
    let ct = p.tire.damping_ns_per_m;
    let h = 2.5e-4;
    let mut qc = QuarterCar::new(&p, Integrator::new(h, 1).unwrap()).unwrap();
    qc.set_state(&[0.02, 0.0, 0.0, 0.0]).unwrap();
    let e0 = energy(&p, qc.state());
    let power = |x: &[f64]| cs * (x[2] - x[3]).powi(2) + ct * x[3] * x[3];
    let n = 12_000; // 3 s, even for Simpson's rule
    let mut pw = vec![power(qc.state())];
    for _ in 0..n {
        qc.step(&FlatRoad, &[0.0], &mut []).unwrap();
        pw.push(power(qc.state()));
    }
    let dissipated: f64 = (0..n / 2)
        .map(|k| h / 3.0 * (pw[2 * k] + 4.0 * pw[2 * k + 1] + pw[2 * k + 2]))
        .sum();
    let e1 = energy(&p, qc.state());
    let rel = (e0 - e1 - dissipated).abs() / e0;
    println!(
        "E(0) = {e0:.6} J, E(T) = {e1:.6e} J, ∫c v² dt = {dissipated:.6} J, balance error {rel:.2e} of E(0)"
    );
    assert!(rel <= 1e-6);
}
