//! Coil and driver dynamics, power loss and the fail-safe force.

use mr_damper::{CoilCommand, CoilDriver, CoilParams, DamperModel, presets};

/// Time at which a rising (or falling) response first crosses `level`, by linear
/// interpolation between samples taken every `dt`.
fn crossing_time(samples: &[f64], dt: f64, level: f64) -> f64 {
    for k in 1..samples.len() {
        let (a, b) = (samples[k - 1] - level, samples[k] - level);
        if a == 0.0 {
            return (k - 1) as f64 * dt;
        }
        if a * b <= 0.0 {
            return (k - 1) as f64 * dt + dt * a / (a - b);
        }
    }
    f64::NAN
}

fn record(c: &CoilDriver, i0: f64, cmd: CoilCommand, dt: f64, n: usize) -> Vec<f64> {
    let mut out = vec![i0];
    let mut i = i0;
    for _ in 0..n {
        i = c.advance(i, cmd, dt).unwrap();
        out.push(i);
    }
    out
}

/// Voltage step on the bare coil: i(t) = (V/R)(1 − e^{−tR/L}); the 63.2 % time is L/R.
#[test]
fn coil_step_time_constant_is_l_over_r() {
    let c = presets::default_coil();
    let tau = 0.050 / 5.0; // L/R from the datasheet-style parameters, independently
    let v = 5.0;
    let dt = tau / 1000.0;
    let s = record(&c, 0.0, CoilCommand::Voltage(v), dt, 6000);
    let i_inf = v / 5.0;
    let t63 = crossing_time(&s, dt, (1.0 - (-1.0_f64).exp()) * i_inf);
    println!("voltage step: 63.2 % at {t63:.6e} s, L/R = {tau:.6e} s");
    assert!((t63 / tau - 1.0).abs() < 0.01);
    assert!((s[6000] / i_inf - 1.0).abs() < 1e-2);
}

/// Current set-point step within the supply: time constant τ_d; a large step saturates the
/// supply and slews at (V_s − R i)/L.
#[test]
fn driver_step_and_saturation() {
    let c = presets::default_coil();
    let dt = 3e-6;
    let s = record(&c, 0.0, CoilCommand::CurrentSetPoint(0.3), dt, 10_000);
    // V needed at t = 0: (L/τ_d)·0.3 = 5 V < 24 V, so the response is first order with τ_d
    let t63 = crossing_time(&s, dt, (1.0 - (-1.0_f64).exp()) * 0.3);
    println!("set-point step 0.3 A: 63.2 % at {t63:.6e} s, τ_d = 3e-3 s");
    assert!((t63 / 3e-3 - 1.0).abs() < 0.01);
    // 0 → 2.5 A needs 41.7 V > 24 V: initial slope V_s/L = 480 A/s
    let d0 = c.current_derivative_aps(0.0, CoilCommand::CurrentSetPoint(2.5));
    assert!((d0 - 24.0 / 0.05).abs() < 1e-9);
}

/// Power loss: the driver stops, the current freewheels down with τ = L/(R + R_fw) and the
/// damper is left with its permanent-magnet fail-safe force.
#[test]
fn power_loss_leaves_fail_safe_force() {
    let mut p = CoilParams::default_driver();
    p.freewheel_resistance_ohm = 5.0;
    let c = CoilDriver::new(p).unwrap();
    let tau = 0.05 / (5.0 + 5.0);
    let dt = tau / 1000.0;
    let s = record(&c, 1.5, CoilCommand::PowerLoss, dt, 20_000);
    let t37 = crossing_time(&s, dt, 1.5 * (-1.0_f64).exp());
    println!("power loss: 36.8 % at {t37:.6e} s, L/(R+R_fw) = {tau:.6e} s");
    assert!((t37 / tau - 1.0).abs() < 0.01);
    let i_end = s[20_000];
    assert!(i_end.abs() < 1.5 * (-19.0_f64).exp());
    let d = presets::hmmwv_bidirectional();
    let st = d.initial_state();
    let f = d.force(&st, 0.0, 0.5, i_end);
    let f_fail_safe = d.force(&st, 0.0, 0.5, 0.0);
    assert!((f / f_fail_safe - 1.0).abs() < 1e-6);
    // the fail-safe force is strictly above the cancelled (field-off) force
    assert!(f_fail_safe.abs() > 5.0 * d.force(&st, 0.0, 0.5, -1.0).abs());
}

#[test]
fn invalid_inputs_are_typed_errors() {
    let c = presets::default_coil();
    assert!(c.advance(f64::NAN, CoilCommand::PowerLoss, 1e-3).is_err());
    assert!(
        c.advance(0.0, CoilCommand::Voltage(f64::INFINITY), 1e-3)
            .is_err()
    );
    assert!(c.advance(0.0, CoilCommand::PowerLoss, -1.0).is_err());
    let mut p = CoilParams::default_driver();
    p.supply_voltage_v = f64::NAN;
    assert!(CoilDriver::new(p).is_err());
    assert!(CoilDriver::ideal_first_order(0.0).is_err());
}
