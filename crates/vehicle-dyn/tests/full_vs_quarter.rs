//! A full car with identical corners and no pitch or roll coupling reproduces the quarter car.

use vehicle_dyn::road::WheelRoad;
use vehicle_dyn::{
    CornerParams, FullCar, FullCarParams, Integrator, Plant, Quantity, QuarterCar, QuarterCarParams,
};

/// Sine road with a sign per tire (FL, FR, RL, RR).
struct Pattern([f64; 4]);

impl WheelRoad for Pattern {
    fn sample(&self, t: f64, h: &mut [f64], v: &mut [f64]) {
        let w = 2.0 * std::f64::consts::PI * 1.3;
        for i in 0..h.len() {
            h[i] = self.0[i] * 0.02 * (w * t).sin();
            v[i] = self.0[i] * 0.02 * w * (w * t).cos();
        }
    }
}

fn decoupled(q: &QuarterCarParams) -> FullCarParams {
    let m = 4.0 * q.sprung_mass_kg;
    let (a, t) = (1.65, 1.82);
    let corner = CornerParams {
        unsprung_mass_kg: q.unsprung_mass_kg,
        suspension: q.suspension.clone(),
        tire: q.tire.clone(),
    };
    FullCarParams {
        name: "decoupled".into(),
        source: "test".into(),
        sprung_mass_kg: m,
        // With I_yy = m a² and I_xx = m (t/2)² the corner points of pitch and roll modes
        // carry m/4 each, as heave does.
        roll_inertia_kgm2: m * (t / 2.0) * (t / 2.0),
        pitch_inertia_kgm2: m * a * a,
        cg_to_front_axle_m: a,
        cg_to_rear_axle_m: a,
        track_front_m: t,
        track_rear_m: t,
        anti_roll_bar_front_nm_per_rad: 0.0,
        anti_roll_bar_rear_nm_per_rad: 0.0,
        actuator_force_limit_n: 1.5e5,
        front: corner.clone(),
        rear: corner,
    }
}

#[test]
fn heave_pitch_and_roll_inputs_reproduce_the_quarter_car() {
    let q = QuarterCarParams::hmmwv_modified_rear();
    let fp = decoupled(&q);
    let (a, t) = (fp.cg_to_front_axle_m, fp.track_front_m);
    let cases = [
        ("heave", [1.0, 1.0, 1.0, 1.0]),
        ("pitch", [1.0, 1.0, -1.0, -1.0]),
        ("roll", [1.0, -1.0, 1.0, -1.0]),
    ];
    for (label, pattern) in cases {
        let road = Pattern(pattern);
        let mut qc = QuarterCar::new(&q, Integrator::default()).unwrap();
        let mut car = FullCar::new(&fp, Integrator::default()).unwrap();
        let mut worst: f64 = 0.0;
        let mut scale: f64 = 0.0;
        for _ in 0..500 {
            let f = 300.0;
            qc.step(&road, &[f], &mut []).unwrap();
            car.step(
                &road,
                &[
                    f * pattern[0],
                    f * pattern[1],
                    f * pattern[2],
                    f * pattern[3],
                ],
                &mut [],
            )
            .unwrap();
            let zs = qc.quantity(Quantity::Heave).unwrap();
            let (z, th, ph) = (car.state()[0], car.state()[1], car.state()[2]);
            let body = match label {
                "heave" => z,
                "pitch" => -a * th,
                _ => 0.5 * t * ph,
            };
            let others = match label {
                "heave" => th.abs() + ph.abs(),
                "pitch" => z.abs() + ph.abs(),
                _ => z.abs() + th.abs(),
            };
            worst = worst.max((body - zs).abs()).max(others);
            for i in 0..4 {
                let e = car.stroke_m(i).unwrap() - pattern[i] * qc.stroke_m(0).unwrap();
                let e2 = car.wheel_load_n(i).unwrap()
                    - (qc.static_wheel_load_n(0).unwrap()
                        + pattern[i] * qc.tire_force_n(0).unwrap());
                worst = worst.max(e.abs()).max(e2.abs() * 1e-6);
            }
            scale = scale.max(zs.abs());
        }
        println!(
            "{label}: max deviation from the quarter car {worst:.2e} m (response amplitude {scale:.3e} m)"
        );
        assert!(worst <= 1e-12, "{label}: {worst:e}");
    }
}
