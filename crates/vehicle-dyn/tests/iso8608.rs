//! ISO 8608 generator: Welch PSD within ±3 dB of the target for classes A–E, left/right
//! coherence within 0.1 of the isotropic target, the coherence function itself, determinism.

mod common;

use vehicle_dyn::road::{Iso8608Params, RoadClass, Track, isotropic_coherence};

/// x K₁(x) from the integral K₁(x) = ∫₀^∞ e^(−x cosh t) cosh t dt (trapezoid, independent of
/// the crate's series).
fn x_k1(x: f64) -> f64 {
    let (n, tmax) = (20_000, 12.0);
    let h = tmax / n as f64;
    let f = |t: f64| (-x * t.cosh()).exp() * t.cosh();
    x * h * (0.5 * f(0.0) + (1..n).map(|i| f(i as f64 * h)).sum::<f64>())
}

#[test]
fn coherence_function_matches_the_integral_and_the_spec_table() {
    let b = 1.82;
    for (n, table) in [
        (0.01, 0.98),
        (0.02, 0.95),
        (0.05, 0.80),
        (0.1, 0.54),
        (0.2, 0.22),
        (0.5, 0.01),
    ] {
        let g = isotropic_coherence(n, b);
        let x = 2.0 * std::f64::consts::PI * n * b;
        let exact = x_k1(x);
        println!("n = {n}: γ = {g:.6}, integral {exact:.6}, design.md §11.2 table {table}");
        assert!((g - exact).abs() <= 2e-6, "{g} vs {exact}");
        // The table is rounded to two decimals (0.02 cycle/m gives 0.9448, listed as 0.95).
        assert!((g - table).abs() <= 0.006);
    }
}

#[test]
fn welch_psd_within_3_db_for_classes_a_to_e() {
    let classes = [
        RoadClass::A,
        RoadClass::B,
        RoadClass::C,
        RoadClass::D,
        RoadClass::E,
    ];
    for (k, class) in classes.into_iter().enumerate() {
        let p = Iso8608Params::class(class, 1000.0, 100 + k as u64);
        let road = p.generate().unwrap();
        let (zl, zr) = (road.heights_m(Track::Left), road.heights_m(Track::Right));
        let (f, sll, srr, _) = common::welch(zl, zr, p.dx_m, 2048);
        // Third-octave bands from 0.05 to 2.5 cycles/m.
        let mut lo = 0.05;
        let mut worst_db: f64 = 0.0;
        while lo * 2f64.powf(1.0 / 3.0) <= 2.5 {
            let hi = lo * 2f64.powf(1.0 / 3.0);
            let bins: Vec<usize> = (0..f.len()).filter(|&i| f[i] >= lo && f[i] < hi).collect();
            let target: f64 = bins.iter().map(|&i| p.psd_m3(f[i])).sum();
            for s in [&sll, &srr] {
                let est: f64 = bins.iter().map(|&i| s[i]).sum();
                let db = 10.0 * (est / target).log10();
                worst_db = worst_db.max(db.abs());
                assert!(
                    db.abs() <= 3.0,
                    "class {class:?}, band {lo:.3}-{hi:.3}: {db:.2} dB"
                );
            }
            lo = hi;
        }
        let rms = (zl.iter().map(|v| v * v).sum::<f64>() / zl.len() as f64).sqrt();
        let (n1, n2) = (p.n_min_cycles_per_m, p.n_max_cycles_per_m);
        let rms_theory = (p.gd_n0_m3 * 0.01 * (1.0 / n1 - 1.0 / n2)).sqrt();
        println!(
            "class {class:?}: worst third-octave PSD error {worst_db:.2} dB, RMS {:.2} mm (theory {:.2} mm)",
            rms * 1e3,
            rms_theory * 1e3
        );
    }
}

/// Band-averaged coherence Re S_LR / √(S_LL S_RR) in octave bands against the PSD-weighted
/// isotropic target. A random-phase synthesis has a sampling spread of about
/// √(1 − γ²) / √(2 N) with N sinusoids per band, so the road is long (4 km: N ≥ 80).
#[test]
fn left_right_coherence_matches_the_isotropic_target() {
    let p = Iso8608Params {
        dx_m: 0.1,
        ..Iso8608Params::class(RoadClass::C, 4000.0, 11)
    };
    let road = p.generate().unwrap();
    let (f, sll, srr, slr) = common::welch(
        road.heights_m(Track::Left),
        road.heights_m(Track::Right),
        p.dx_m,
        2048,
    );
    let mut lo = 0.02;
    while lo < 1.3 {
        let hi = 2.0 * lo;
        let bins: Vec<usize> = (0..f.len()).filter(|&i| f[i] >= lo && f[i] < hi).collect();
        let target: f64 = bins.iter().map(|&i| p.psd_m3(f[i])).sum();
        let coh = bins.iter().map(|&i| slr[i]).sum::<f64>()
            / (bins.iter().map(|&i| sll[i]).sum::<f64>()
                * bins.iter().map(|&i| srr[i]).sum::<f64>())
            .sqrt();
        let coh_target = bins
            .iter()
            .map(|&i| isotropic_coherence(f[i], p.track_width_m) * p.psd_m3(f[i]))
            .sum::<f64>()
            / target;
        println!(
            "band {lo:.2}-{hi:.2} cycles/m: coherence {coh:.3}, target {coh_target:.3}, diff {:.3}",
            coh - coh_target
        );
        assert!((coh - coh_target).abs() <= 0.1);
        lo = hi;
    }
}

#[test]
fn generation_is_deterministic_and_seeded() {
    let p = Iso8608Params::class(RoadClass::C, 200.0, 7);
    assert_eq!(p.generate().unwrap(), p.generate().unwrap());
    let q = Iso8608Params { seed: 8, ..p };
    assert_ne!(p.generate().unwrap(), q.generate().unwrap());
    assert!(Iso8608Params { dx_m: -1.0, ..p }.generate().is_err());
    assert!(
        Iso8608Params {
            n_max_cycles_per_m: 20.0,
            ..p
        }
        .generate()
        .is_err()
    );
    assert!(
        Iso8608Params {
            gd_n0_m3: f64::NAN,
            ..p
        }
        .generate()
        .is_err()
    );
}
