//! Field, fluid and force-level checks of the bidirectional PM damper (issue 5 item 5).

use mr_damper::characterize::force_ratios;
use mr_damper::{DamperModel, FluidCurve, presets};

/// docs/design.md §10.5 table, MRF-132DG (values rounded to 0.1 kPa / 0.01 T there).
#[test]
fn fluid_curve_reproduces_the_spec_table() {
    let f = FluidCurve::mrf_132dg();
    let table = [
        (25e3, 7.5e3, 0.18),
        (50e3, 14.7e3, 0.32),
        (100e3, 26.8e3, 0.52),
        (150e3, 35.4e3, 0.65),
        (200e3, 40.8e3, 0.74),
        (250e3, 44.0e3, 0.82),
    ];
    for (h, tau, b) in table {
        let tau_h = f.yield_stress_at_field_strength_pa(h);
        let b_h = f.flux_density_t(h);
        assert!((tau_h - tau).abs() <= 0.051e3, "τ({h}) = {tau_h}");
        assert!((b_h - b).abs() <= 0.0051, "B({h}) = {b_h}");
        // tabulated τ(B) agrees with the parametric pair to 1e-4 relative
        assert!((f.yield_stress_pa(b_h) / tau_h - 1.0).abs() < 1e-4);
    }
}

/// The yield force is non-decreasing in |B| over the whole table, for both field signs.
#[test]
fn force_non_decreasing_in_abs_b() {
    let d = presets::hmmwv_bidirectional();
    let mut prev = -1.0;
    for k in 0..=4000 {
        let b = 2.0 * k as f64 / 4000.0;
        let fy = d.yield_force_at_field_n(b);
        assert!(fy >= prev, "F_y({b}) = {fy} < {prev}");
        assert_eq!(fy, d.yield_force_at_field_n(-b));
        prev = fy;
    }
    // and the total force magnitude at fixed velocity follows |B(i)| over the current range
    let s = d.initial_state();
    let mut pairs: Vec<(f64, f64)> = (0..=500)
        .map(|k| {
            let i = -1.0 + 2.5 * k as f64 / 500.0;
            (d.gap_field_t(i).abs(), d.force(&s, 0.0, 0.3, i).abs())
        })
        .collect();
    pairs.sort_by(|a, b| a.0.total_cmp(&b.0));
    for w in pairs.windows(2) {
        assert!(w[1].1 >= w[0].1);
    }
}

/// At the cancelling current only the viscous part is left (within 5 %); the zero-current
/// force lies strictly between field-off and maximum; HMMWV sizing figures.
#[test]
fn cancel_zero_and_max_force_levels() {
    let d = presets::hmmwv_bidirectional();
    let s = d.initial_state();
    let i_c = d.cancelling_current_a();
    assert_eq!(i_c, -0.30 / 0.30);
    for v in [-1.0, -0.3, -0.05, 0.05, 0.3, 1.0] {
        let viscous = -2000.0 * v; // independent: c_visc·v
        let f_c = d.force(&s, 0.0, v, i_c);
        assert!(
            (f_c / viscous - 1.0).abs() < 0.05,
            "v = {v}: {f_c} vs {viscous}"
        );
        let (f0, fm) = (d.force(&s, 0.0, v, 0.0), d.force(&s, 0.0, v, 1.5));
        assert!(f_c.abs() < f0.abs() && f0.abs() < fm.abs(), "v = {v}");
    }
    let r = force_ratios(&d, &s, 0.0, 0.5, 1.5, i_c).unwrap();
    println!(
        "{}\n{}",
        mr_damper::characterize::ForceRatios::csv_header(),
        r.csv_row()
    );
    // fail-safe = 15 kN·s/m × 0.5 m/s; expected from the fluid curve independently:
    // τ_y(B(0)) with B(0) = 0.8 tanh(0.375)
    let f = FluidCurve::mrf_132dg();
    let b0 = 0.8 * 0.375_f64.tanh();
    let h0 = f.field_strength_apm(b0);
    let tau0 = 0.32_f64.powf(1.5239) * 271_700.0 * (6.33e-6 * h0).tanh();
    let sgn = 0.5 / (0.25_f64 + 4e-4).sqrt();
    let expected = -(1000.0 + 0.5161 * tau0 * sgn);
    assert!((r.force_zero_current_n / expected - 1.0).abs() < 1e-4);
    assert!((r.force_zero_current_n + 7500.0).abs() < 10.0);
    assert!(r.force_max_current_n < -15_000.0 && r.force_max_current_n > -20_000.0);
    assert!(r.dynamic_range > 15.0 && r.dynamic_range < 20.0);
    assert!((r.fail_safe_ratio - 7.5).abs() < 0.01);
}

/// The steepest force slope (what sets the plant's substep) against a finite difference at
/// v = 0 and i_max.
#[test]
fn max_damping_slope_matches_finite_difference() {
    let d = presets::hmmwv_bidirectional();
    let s = d.initial_state();
    let dv = 1e-7;
    let fd = -(d.force(&s, 0.0, dv, 1.5) - d.force(&s, 0.0, -dv, 1.5)) / (2.0 * dv);
    let slope = d.max_damping_slope_nspm();
    println!("max dF/dv: {slope:.4e} N·s/m (finite difference {fd:.4e})");
    assert!((fd / slope - 1.0).abs() < 1e-6);
}
