//! Steady-state response to a sine road against |H(jω)| of the linear model.

use nalgebra::Complex;
use std::f64::consts::PI;
use vehicle_dyn::road::WheelRoad;
use vehicle_dyn::{
    Integrator, Plant, Quantity, QuarterCar, QuarterCarParams, SensorChannel, SensorModel,
};

struct SineInput {
    amplitude_m: f64,
    omega: f64,
}

impl WheelRoad for SineInput {
    fn sample(&self, t_s: f64, h: &mut [f64], v: &mut [f64]) {
        h.fill(self.amplitude_m * (self.omega * t_s).sin());
        v.fill(self.amplitude_m * self.omega * (self.omega * t_s).cos());
    }
}

#[test]
fn sine_road_steady_state_matches_the_transfer_function() {
    let p = QuarterCarParams::hmmwv_modified_front();
    let sensors = SensorModel {
        channels: vec![
            SensorChannel::new("body_accel_mps2", Quantity::HeaveAccel, 1.0),
            SensorChannel::new("stroke_m", Quantity::Stroke(0), 1.0),
        ],
    };
    let dt = 0.01;
    let mut worst: f64 = 0.0;
    for f in [0.5, 0.8, 1.2, 2.0, 3.0, 5.0, 8.0, 12.0, 16.0, 20.0] {
        let w = 2.0 * PI * f;
        let mut qc = QuarterCar::new(&p, Integrator::new(dt, 10).unwrap()).unwrap();
        let lin = qc.linearize(&sensors).unwrap();
        let h = lin.frequency_response(w).unwrap();
        let road = SineInput {
            amplitude_m: 1e-3,
            omega: w,
        };
        let settle = 1200; // 12 s: the slowest mode (1.05 Hz, ζ 0.18) decays by e^-14
        let window = 1000; // 10 s: an integer number of periods at every test frequency
        for _ in 0..settle {
            qc.step(&road, &[0.0], &mut []).unwrap();
        }
        let mut proj = [[0.0; 2]; 2];
        for _ in 0..window {
            qc.step(&road, &[0.0], &mut []).unwrap();
            let t = qc.time_s();
            for (ch, q) in [Quantity::HeaveAccel, Quantity::Stroke(0)]
                .into_iter()
                .enumerate()
            {
                let y = qc.quantity(q).unwrap();
                proj[ch][0] += y * (w * t).sin();
                proj[ch][1] += y * (w * t).cos();
            }
        }
        for ch in 0..2 {
            let amp = 2.0 / window as f64 * (proj[ch][0].powi(2) + proj[ch][1].powi(2)).sqrt()
                / road.amplitude_m;
            let hz: Complex<f64> =
                h[(ch, lin.road_input(0))] + Complex::new(0.0, w) * h[(ch, lin.road_rate_input(0))];
            let rel = (amp - hz.norm()).abs() / hz.norm();
            worst = worst.max(rel);
            println!(
                "f = {f:5.1} Hz, channel {ch}: simulated {amp:.6e}, |H| {:.6e}, rel. diff {rel:.1e}",
                hz.norm()
            );
            assert!(rel <= 1e-3, "f = {f} Hz channel {ch}: {rel:e}");
        }
        // Small amplitude: the tire never lifts off.
        assert!(qc.wheel_load_n(0).unwrap() > 0.5 * qc.static_wheel_load_n(0).unwrap());
    }
    println!("worst relative difference {worst:.2e}");
}
