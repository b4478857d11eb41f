//! Passivity (docs/design.md §16.3, issue 5 item 5).
//!
//! Sign convention: F > 0 extends the damper, v > 0 is extension; the power the damper
//! dissipates is P = −F·v. "F·v ≥ 0 dissipation" of the issue is P ≥ 0 here (the
//! literature's resisting force F_lit = −F gives F_lit·v ≥ 0).

use mr_damper::characterize::{SineTest, run_sine};
use mr_damper::{DamperModel, Hysteresis, presets};
use proptest::prelude::*;

fn cfg(cases: u32) -> ProptestConfig {
    ProptestConfig {
        cases,
        failure_persistence: None,
        ..ProptestConfig::default()
    }
}

proptest! {
    #![proptest_config(cfg(1000))]

    /// Instantaneous dissipation of the memoryless models at 1000 random (x, v, i).
    #[test]
    fn instantaneous_dissipation_non_hysteretic(
        x in -0.1f64..0.1,
        v in -3.0f64..3.0,
        s_i in 0.0f64..1.0,
    ) {
        let pm = presets::hmmwv_bidirectional();
        let (lo, hi) = pm.current_limits();
        let i = lo + s_i * (hi - lo);
        let f = pm.force(&pm.initial_state(), x, v, i);
        prop_assert!(-f * v >= -1e-12, "PM: P = {}", -f * v);
        // independent derivation: P = c v² + F_y |v|·|s(v)| ≥ 0 term by term
        let p_expected = 2000.0 * v * v + pm.yield_force_n(i) * v * v / (v * v + 4e-4).sqrt();
        prop_assert!((-f * v - p_expected).abs() <= 1e-9 * p_expected.max(1.0));

        let th = presets::rd_8040_1_tanh();
        let (lo, hi) = th.current_limits();
        let i = lo + s_i * (hi - lo);
        let f = th.force(&(), x, v, i);
        prop_assert!(-f * v >= -1e-12, "tanh: P = {}", -f * v);
    }

    /// Energy dissipated per closed cycle ≥ 0 for every model, hysteretic ones included, over
    /// 1000 random amplitude / frequency / current cases; and at every recorded instant for the
    /// memoryless ones.
    #[test]
    fn cycle_energy_non_negative(
        amp in 0.002f64..0.05,
        freq in 1.0f64..10.0,
        s_i in 0.0f64..1.0,
    ) {
        let base = SineTest { warmup_cycles: 1, samples_per_cycle: 200, max_step_s: 5e-5, ..SineTest::new(amp, freq, 0.0) };
        let at = |lim: (f64, f64)| SineTest { current_a: lim.0 + s_i * (lim.1 - lim.0), ..base };

        let pm = presets::hmmwv_bidirectional();
        let r = run_sine(&pm, &at(pm.current_limits())).unwrap();
        prop_assert!(r.energy_dissipated_j >= 0.0);
        for s in &r.samples {
            prop_assert!(-s.force_n * s.stroke_velocity_mps >= -1e-12);
        }
        // independent: viscous part alone dissipates π c ω A² per cycle; the yield part adds ≥ 0
        let visc = core::f64::consts::PI * 2000.0 * 2.0 * core::f64::consts::PI * freq * amp * amp;
        prop_assert!(r.energy_dissipated_j >= visc * (1.0 - 1e-3));

        let th = presets::rd_8040_1_tanh();
        let r = run_sine(&th, &at(th.current_limits())).unwrap();
        prop_assert!(r.energy_dissipated_j >= 0.0);
        for s in &r.samples {
            prop_assert!(-s.force_n * s.stroke_velocity_mps >= -1e-12);
        }

        let dahl = pm.with_hysteresis(Hysteresis::Dahl { pre_yield_stroke_m: 1e-3 }).unwrap();
        let r = run_sine(&dahl, &at(dahl.current_limits())).unwrap();
        prop_assert!(r.energy_dissipated_j >= 0.0, "Dahl: {}", r.energy_dissipated_j);

        let sp = presets::spencer_1997();
        let h = sp.rk4_step_limit_s(amp * 2.0 * core::f64::consts::PI * freq).min(5e-5);
        let r = run_sine(&sp, &SineTest { max_step_s: h, ..at(sp.current_limits()) }).unwrap();
        prop_assert!(r.energy_dissipated_j >= 0.0, "Spencer: {}", r.energy_dissipated_j);
    }
}

/// The energy per cycle of the tanh model against an independent quadrature of its
/// closed-form force (δ = k = f0 = 0: P(t) = c v² + α v tanh(β v)).
#[test]
fn tanh_cycle_energy_matches_quadrature() {
    let d = presets::rd_8040_1_tanh();
    let (a, f, i) = (0.02, 2.0, 0.6);
    let r = run_sine(&d, &SineTest::new(a, f, i)).unwrap();
    let w = 2.0 * core::f64::consts::PI * f;
    let (c, alpha) = (800.0 + 1500.0 * i, 150.0 + 1050.0 * i);
    // Simpson's rule on P(t) over one period, 20 000 intervals
    let n = 20_000;
    let h = 1.0 / f / n as f64;
    let p = |t: f64| {
        let v = a * w * (w * t).cos();
        c * v * v + alpha * v * (60.0 * v).tanh()
    };
    let mut e = p(0.0) + p(n as f64 * h);
    for k in 1..n {
        e += if k % 2 == 1 { 4.0 } else { 2.0 } * p(k as f64 * h);
    }
    e *= h / 3.0;
    println!(
        "tanh energy per cycle: dyno {:.6} J, quadrature {:.6} J",
        r.energy_dissipated_j, e
    );
    assert!((r.energy_dissipated_j / e - 1.0).abs() < 1e-4);
}
