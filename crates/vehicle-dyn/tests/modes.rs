//! Linearisation: A and B against the hand-written quarter-car equations, and the modal
//! frequencies against the analytic undamped 2-DOF formula.

mod common;

use std::f64::consts::PI;
use vehicle_dyn::{
    FullCar, FullCarParams, Integrator, Plant, QuarterCar, QuarterCarParams, SensorModel,
};

fn undamped(mut p: QuarterCarParams) -> QuarterCarParams {
    p.suspension.damper_compression_strut_ns_per_m = 0.0;
    p.suspension.damper_rebound_strut_ns_per_m = 0.0;
    p.tire.damping_ns_per_m = 0.0;
    p
}

/// Undamped 2-DOF natural frequencies (Hz) from det(K − ω² M) = 0.
fn analytic_hz(p: &QuarterCarParams) -> (f64, f64) {
    let (ms, mu) = (p.sprung_mass_kg, p.unsprung_mass_kg);
    let ks = p.suspension.wheel_rate_n_per_m();
    let kt = p.tire.stiffness_n_per_m;
    let b = ks / ms + (ks + kt) / mu;
    let c = ks * kt / (ms * mu);
    let disc = (b * b - 4.0 * c).sqrt();
    // Smaller root via c / larger, to avoid cancellation.
    let w2_hi = 0.5 * (b + disc);
    let w2_lo = c / w2_hi;
    (w2_lo.sqrt() / (2.0 * PI), w2_hi.sqrt() / (2.0 * PI))
}

#[test]
fn quarter_car_matrices_match_the_equations() {
    for p in [
        QuarterCarParams::hmmwv_modified_front(),
        QuarterCarParams::hmmwv_modified_rear(),
        QuarterCarParams::astr_rig(),
        QuarterCarParams::mathworks(),
    ] {
        let qc = QuarterCar::new(&p, Integrator::default()).unwrap();
        let lin = qc.linearize(&SensorModel::quarter_car()).unwrap();
        let (a, b) = common::quarter_car_ab(&p);
        let ea = (&lin.a - &a).amax() / a.amax();
        let eb = (&lin.b - &b).amax() / b.amax();
        assert!(ea <= 1e-14 && eb <= 1e-14, "{}: {ea:e} {eb:e}", p.name);
        // Outputs: body acceleration = row 3 of A and B; stroke = z_s − z_u.
        assert!((lin.c.row(0) - a.row(2)).amax() <= 1e-14 * a.amax());
        assert!((lin.d.row(0) - b.row(2)).amax() <= 1e-14 * b.amax());
        assert_eq!(
            lin.c.row(1).iter().copied().collect::<Vec<_>>(),
            vec![1.0, -1.0, 0.0, 0.0]
        );
    }
}

#[test]
fn quarter_car_modes_match_the_analytic_formula() {
    for p in [
        QuarterCarParams::hmmwv_modified_front(),
        QuarterCarParams::hmmwv_modified_rear(),
        QuarterCarParams::astr_rig(),
        QuarterCarParams::mathworks(),
    ] {
        let qc = QuarterCar::new(&undamped(p.clone()), Integrator::default()).unwrap();
        let modes = qc.linearize(&SensorModel::quarter_car()).unwrap().modes();
        assert_eq!(modes.len(), 2);
        let (f1, f2) = analytic_hz(&p);
        let e1 = (modes[0].natural_frequency_hz - f1).abs() / f1;
        let e2 = (modes[1].natural_frequency_hz - f2).abs() / f2;
        println!(
            "{}: body {:.4} Hz (analytic {f1:.4}), wheel {:.4} Hz (analytic {f2:.4}); rel. errors {e1:.1e}, {e2:.1e}",
            p.name, modes[0].natural_frequency_hz, modes[1].natural_frequency_hz
        );
        assert!(e1 <= 1e-9 && e2 <= 1e-9);
        assert!(modes.iter().all(|m| m.damping_ratio.abs() <= 1e-9));
        // With damping: the damped modes are reported with a damping ratio in (0, 1).
        let damped = QuarterCar::new(&p, Integrator::default()).unwrap();
        let dm = damped
            .linearize(&SensorModel::quarter_car())
            .unwrap()
            .modes();
        println!(
            "  damped: {:?}",
            dm.iter()
                .map(|m| (m.natural_frequency_hz, m.damping_ratio))
                .collect::<Vec<_>>()
        );
        assert!(
            dm.iter()
                .all(|m| m.damping_ratio > 0.0 && m.damping_ratio <= 1.0)
        );
    }
}

#[test]
fn full_car_undamped_modes_match_eig_of_m_inverse_k() {
    use nalgebra::{DMatrix, DVector};
    for mut p in [
        FullCarParams::hmmwv_basic(),
        FullCarParams::hmmwv_modified(),
    ] {
        p.anti_roll_bar_front_nm_per_rad = 20_000.0; // exercise the anti-roll bar too
        for c in [&mut p.front, &mut p.rear] {
            c.suspension.damper_compression_strut_ns_per_m = 0.0;
            c.suspension.damper_rebound_strut_ns_per_m = 0.0;
            c.tire.damping_ns_per_m = 0.0;
        }
        let car = FullCar::new(&p, Integrator::default()).unwrap();
        let modes = car.linearize(&SensorModel::default()).unwrap().modes();
        // Independent M and K in q = [z, θ, φ, z_u1..4] (docs/design.md §9.1).
        let (a, b) = (p.cg_to_front_axle_m, p.cg_to_rear_axle_m);
        let (tf, tr) = (p.track_front_m, p.track_rear_m);
        let xs = [a, a, -b, -b];
        let ys = [tf / 2.0, -tf / 2.0, tr / 2.0, -tr / 2.0];
        let mut k = DMatrix::<f64>::zeros(7, 7);
        let mut stroke = Vec::new();
        for i in 0..4 {
            let c = if i < 2 { &p.front } else { &p.rear };
            let mut j = DVector::<f64>::zeros(7);
            j[0] = 1.0;
            j[1] = -xs[i];
            j[2] = ys[i];
            j[3 + i] = -1.0;
            k += &j * j.transpose() * c.suspension.wheel_rate_n_per_m();
            k[(3 + i, 3 + i)] += c.tire.stiffness_n_per_m;
            stroke.push(j);
        }
        // Anti-roll bar energy ½ (k_arb / t²) (s_L − s_R)².
        let d = &stroke[0] - &stroke[1];
        k += &d * d.transpose() * (p.anti_roll_bar_front_nm_per_rad / (tf * tf));
        let mdiag = [
            p.sprung_mass_kg,
            p.pitch_inertia_kgm2,
            p.roll_inertia_kgm2,
            p.front.unsprung_mass_kg,
            p.front.unsprung_mass_kg,
            p.rear.unsprung_mass_kg,
            p.rear.unsprung_mass_kg,
        ];
        let ks = DMatrix::from_fn(7, 7, |r, c| k[(r, c)] / (mdiag[r] * mdiag[c]).sqrt());
        let mut f: Vec<f64> = ks
            .symmetric_eigen()
            .eigenvalues
            .iter()
            .map(|w2| w2.sqrt() / (2.0 * PI))
            .collect();
        f.sort_by(f64::total_cmp);
        let got: Vec<f64> = modes.iter().map(|m| m.natural_frequency_hz).collect();
        println!("{}: eig(M⁻¹K) {f:.4?} Hz; plant {got:.4?} Hz", p.name);
        assert_eq!(got.len(), 7);
        for (g, e) in got.iter().zip(&f) {
            assert!((g - e).abs() <= 1e-9 * e, "{g} vs {e}");
        }
    }
}

#[test]
fn full_car_damped_modes_are_stable() {
    for p in [
        FullCarParams::hmmwv_basic(),
        FullCarParams::hmmwv_modified(),
    ] {
        let car = FullCar::new(&p, Integrator::default()).unwrap();
        let modes = car.linearize(&SensorModel::default()).unwrap().modes();
        println!(
            "{}: {:?}",
            p.name,
            modes
                .iter()
                .map(|m| format!("{:.3} Hz ζ {:.3}", m.natural_frequency_hz, m.damping_ratio))
                .collect::<Vec<_>>()
        );
        assert!(modes.iter().all(|m| m.eigenvalue.re < 0.0));
    }
}
