//! Inverse ∘ forward = identity within the achievable range; bounds; clipping.

use mr_damper::{DamperModel, Hysteresis, InverseModel, PmState, presets};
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

    #[test]
    fn pm_inverse_of_forward(v in -2.0f64..2.0, s_i in 0.0f64..1.0, z in -1.0f64..1.0) {
        prop_assume!(v.abs() > 1e-4);
        for d in [
            presets::hmmwv_bidirectional(),
            presets::hmmwv_bidirectional().with_hysteresis(Hysteresis::Dahl { pre_yield_stroke_m: 1e-3 }).unwrap(),
        ] {
            let (lo, hi) = d.current_limits();
            let i = lo + s_i * (hi - lo);
            let s = PmState { z };
            let f = d.force(&s, 0.0, v, i);
            let b = d.force_bounds(&s, 0.0, v);
            prop_assert!(b.min_n <= f + 1e-9 * f.abs() && f <= b.max_n + 1e-9 * f.abs());
            let i2 = d.current_for_force(&s, 0.0, v, f).unwrap();
            prop_assert!((lo..=hi).contains(&i2));
            let f2 = d.force(&s, 0.0, v, i2);
            // 1e-6 relative to the force (absolute floor 1e-6 N for the z ≈ 0, v ≈ 0 corner)
            prop_assert!((f2 - f).abs() <= 1e-6 * f.abs().max(1.0), "i {i} → {i2}: {f} vs {f2}");
            // on the branch at or above the cancelling current the current itself is recovered
            let fy_slope = (d.yield_force_n(i + 1e-3) - d.yield_force_n(i)).abs();
            if i > d.cancelling_current_a() + 1e-3 && fy_slope > 1e-3 && (d.yield_direction(&s, v)).abs() > 1e-3 {
                prop_assert!((i2 - i).abs() < 1e-5 * (hi - lo), "i {i} vs {i2}");
            }
        }
    }

    #[test]
    fn tanh_inverse_of_forward(x in -0.05f64..0.05, v in -1.0f64..1.0, s_i in 0.0f64..1.0) {
        prop_assume!(v.abs() > 1e-4);
        let d = presets::rd_8040_1_tanh();
        let (lo, hi) = d.current_limits();
        let i = lo + s_i * (hi - lo);
        let f = d.force(&(), x, v, i);
        let i2 = d.current_for_force(&(), x, v, f).unwrap();
        prop_assert!((d.force(&(), x, v, i2) - f).abs() <= 1e-6 * f.abs());
        prop_assert!((i2 - i).abs() <= 1e-9);
    }

    /// Outside the achievable interval the inverse returns the current of the nearest bound.
    #[test]
    fn inverse_clips_to_bounds(v in -1.5f64..1.5, wanted in -1e5f64..1e5) {
        prop_assume!(v.abs() > 1e-3);
        let d = presets::hmmwv_bidirectional();
        let s = d.initial_state();
        let b = d.force_bounds(&s, 0.0, v);
        let i = d.current_for_force(&s, 0.0, v, wanted).unwrap();
        let f = d.force(&s, 0.0, v, i);
        let target = b.clip(wanted);
        prop_assert!((f - target).abs() <= 1e-6 * target.abs().max(1.0));
        // passive interval: never of the active sign
        prop_assert!(b.max_n * v.signum() <= 0.0 || b.min_n * v.signum() <= 0.0);
        prop_assert!(-b.min_n * v >= -1e-12 && -b.max_n * v >= -1e-12);
    }
}

/// The bounds at 0.5 m/s against hand values: [F(i_max), F(i_cancel)] = [−(1 kN + F_y,max), −1 kN].
#[test]
fn pm_bounds_hand_values() {
    let d = presets::hmmwv_bidirectional();
    let s = d.initial_state();
    let b = d.force_bounds(&s, 0.0, 0.5);
    let sgn = 0.5 / (0.25_f64 + 4e-4).sqrt();
    assert!((b.max_n + 1000.0).abs() < 1e-9);
    assert!((b.min_n + 1000.0 + d.yield_force_n(1.5) * sgn).abs() < 1e-9);
    println!("F bounds at 0.5 m/s: [{:.1}, {:.1}] N", b.min_n, b.max_n);
    // zero velocity: every current gives zero force; the inverse returns the cancelling current
    assert_eq!(d.current_for_force(&s, 0.0, 0.0, -500.0).unwrap(), -1.0);
    // non-finite inputs are errors, not panics
    assert!(d.current_for_force(&s, 0.0, f64::NAN, -500.0).is_err());
    assert!(d.current_for_force(&s, 0.0, 0.1, f64::INFINITY).is_err());
}

proptest! {
    #![proptest_config(cfg(1000))]

    /// Spencer model: inverse ∘ forward at random states, strokes, velocities and commands;
    /// the bounds contain every force on a fine command grid.
    #[test]
    fn spencer_inverse_of_forward(
        zs in -1.0f64..1.0,
        y in -0.02f64..0.02,
        x in -0.02f64..0.02,
        v in -0.5f64..0.5,
        s_u in 0.0f64..1.0,
    ) {
        let d = presets::spencer_1997();
        let s = mr_damper::BoucWenState { z_m: zs * d.z_max_m(), y_m: y };
        let (lo, hi) = d.current_limits();
        let u = lo + s_u * (hi - lo);
        let f = d.force(&s, x, v, u);
        let b = d.force_bounds(&s, x, v);
        for k in 0..=50 {
            let uk = lo + (hi - lo) * k as f64 / 50.0;
            let fk = d.force(&s, x, v, uk);
            prop_assert!(fk >= b.min_n - 1e-9 * fk.abs().max(1.0) && fk <= b.max_n + 1e-9 * fk.abs().max(1.0));
        }
        let u2 = d.current_for_force(&s, x, v, f).unwrap();
        prop_assert!((lo..=hi).contains(&u2));
        let f2 = d.force(&s, x, v, u2);
        prop_assert!((f2 - f).abs() <= 1e-6 * f.abs().max(1.0), "u {u} → {u2}: {f} vs {f2}");
        // out-of-range wishes go to the nearest bound
        let f_hi = d.force(&s, x, v, d.current_for_force(&s, x, v, b.max_n + 1e4).unwrap());
        prop_assert!((f_hi - b.max_n).abs() <= 1e-9 * b.max_n.abs().max(1.0));
    }
}
