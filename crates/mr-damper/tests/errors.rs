//! Invalid parameters give typed errors; nothing panics on user input.

use mr_damper::characterize::{SineTest, run_sine};
use mr_damper::{
    BidirectionalPmDamper, BidirectionalPmParams, DamperError, DamperModel, FluidCurve, Hysteresis,
    SpencerBoucWen, SpencerParams, TanhDamper, TanhParams, presets,
};

fn name_of(e: DamperError) -> &'static str {
    match e {
        DamperError::InvalidParameter { name, .. } => name,
        other => panic!("unexpected {other:?}"),
    }
}

#[test]
fn pm_parameters_one_at_a_time() {
    type Edit = fn(&mut BidirectionalPmParams);
    let cases: [(Edit, &str); 8] = [
        (
            |p| p.viscous_coefficient_nspm = -1.0,
            "viscous_coefficient_nspm",
        ),
        (|p| p.yield_area_m2 = f64::NAN, "yield_area_m2"),
        (|p| p.magnet_field_t = f64::INFINITY, "magnet_field_t"),
        (|p| p.coil_gain_tpa = 0.0, "coil_gain_tpa"),
        (|p| p.saturation_field_t = -0.8, "saturation_field_t"),
        (|p| p.current_max_a = -1.0, "current_max_a"),
        (|p| p.smoothing_velocity_mps = 0.0, "smoothing_velocity_mps"),
        (
            |p| {
                p.hysteresis = Hysteresis::Dahl {
                    pre_yield_stroke_m: -1.0,
                }
            },
            "pre_yield_stroke_m",
        ),
    ];
    for (edit, name) in cases {
        let mut p = mr_damper::presets::hmmwv_bidirectional_params();
        edit(&mut p);
        assert_eq!(name_of(BidirectionalPmDamper::new(p).unwrap_err()), name);
    }
}

#[test]
fn other_models_and_fluid() {
    let mut p = SpencerParams::spencer_1997();
    p.eta_per_s = 0.0;
    assert_eq!(name_of(SpencerBoucWen::new(p).unwrap_err()), "eta_per_s");
    let mut p = SpencerParams::spencer_1997();
    p.voltage_max_v = -1.0;
    assert_eq!(
        name_of(SpencerBoucWen::new(p).unwrap_err()),
        "voltage_max_v"
    );
    let mut p = TanhParams::rd_8040_1();
    p.current_max_a = f64::NAN;
    assert_eq!(name_of(TanhDamper::new(p).unwrap_err()), "current_max_a");
    assert_eq!(
        name_of(FluidCurve::new(0.0, 1.0, 0.1).unwrap_err()),
        "volume_fraction"
    );
    assert_eq!(
        name_of(FluidCurve::new(0.3, -1.0, 0.1).unwrap_err()),
        "carrier_factor"
    );
}

#[test]
fn nan_inputs_do_not_panic() {
    let d = presets::hmmwv_bidirectional();
    let s = d.initial_state();
    assert!(d.force(&s, f64::NAN, f64::NAN, f64::NAN).is_nan());
    assert!(
        d.force(&s, 0.0, 1e300, 1e300).is_finite() || d.force(&s, 0.0, 1e300, 1e300).is_infinite()
    );
    let f = FluidCurve::mrf_132dg();
    assert!(f.yield_stress_pa(f64::NAN).is_nan());
    assert_eq!(f.yield_stress_pa(f64::INFINITY), f.max_yield_stress_pa());
    assert_eq!(f.flux_density_for_yield_stress(f64::NAN), 0.0);
    let t = SineTest {
        samples_per_cycle: 2,
        ..SineTest::new(0.01, 1.0, 0.0)
    };
    assert!(matches!(run_sine(&d, &t), Err(DamperError::InvalidTest(_))));
    let t = SineTest::new(f64::NAN, 1.0, 0.0);
    assert!(matches!(
        run_sine(&d, &t),
        Err(DamperError::NonFiniteInput { .. })
    ));
    let t = SineTest {
        max_step_s: 1e-30,
        ..SineTest::new(0.01, 1.0, 0.0)
    };
    assert!(run_sine(&d, &t).is_err());
}
