//! Property tests (docs/design.md §16.1): scaling u by a and y by b scales β by b/a, γ by
//! b, leaves α unchanged; permuting the control channels permutes the columns of β.

use faer::Mat;
use gpc_core::{ArxSpec, Segment, identify};
use proptest::prelude::*;
use ridectl_workspace::{StateSpace, gaussian, rng};

fn data(seed: u64) -> (Mat<f64>, Mat<f64>, Mat<f64>) {
    let mut r = rng(seed);
    let plant = StateSpace::random(&mut r, 3, 2, 2, 1, 0.8);
    let u = gaussian(&mut r, 200, 2);
    let d = gaussian(&mut r, 200, 1);
    let mut y = plant.simulate(&u, &d);
    y += gaussian(&mut r, 200, 2) * faer::Scale(0.1);
    (u, d, y)
}

fn max_rel(a: faer::MatRef<'_, f64>, b: faer::MatRef<'_, f64>) -> f64 {
    (a.to_owned() - b.to_owned()).norm_max() / b.norm_max().max(1e-300)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    #[test]
    fn scaling_u_and_y(seed in 0u64..1000, la in -3.0f64..3.0, lb in -3.0f64..3.0, sa in any::<bool>(), sb in any::<bool>()) {
        let a = 10f64.powf(la) * if sa { -1.0 } else { 1.0 };
        let b = 10f64.powf(lb) * if sb { -1.0 } else { 1.0 };
        let (u, d, y) = data(seed);
        let spec = ArxSpec::new(2, 2, 2).disturbances(1);
        let base = identify(&spec, &[Segment::new(u.as_ref(), y.as_ref()).with_disturbances(d.as_ref())]).unwrap();
        let us = &u * faer::Scale(a);
        let ys = &y * faer::Scale(b);
        let scaled = identify(&spec, &[Segment::new(us.as_ref(), ys.as_ref()).with_disturbances(d.as_ref())]).unwrap();
        for i in 0..=2 {
            let want = base.beta(i).to_owned() * faer::Scale(b / a);
            prop_assert!(max_rel(scaled.beta(i), want.as_ref()) < 1e-10, "β{} a={} b={}", i, a, b);
            let want = base.gamma(i).unwrap().to_owned() * faer::Scale(b);
            prop_assert!(max_rel(scaled.gamma(i).unwrap(), want.as_ref()) < 1e-10, "γ{}", i);
            if i > 0 {
                prop_assert!(max_rel(scaled.alpha(i), base.alpha(i)) < 1e-10, "α{}", i);
            }
        }
    }

    #[test]
    fn permuting_controls_permutes_beta(seed in 0u64..1000) {
        let (u, d, y) = data(seed);
        let spec = ArxSpec::new(2, 2, 2).disturbances(1);
        let base = identify(&spec, &[Segment::new(u.as_ref(), y.as_ref()).with_disturbances(d.as_ref())]).unwrap();
        let swapped = Mat::from_fn(u.nrows(), 2, |k, j| u[(k, 1 - j)]);
        let perm = identify(&spec, &[Segment::new(swapped.as_ref(), y.as_ref()).with_disturbances(d.as_ref())]).unwrap();
        for i in 0..=2 {
            for a in 0..2 {
                for j in 0..2 {
                    let (x, w) = (perm.beta(i)[(a, j)], base.beta(i)[(a, 1 - j)]);
                    prop_assert!((x - w).abs() <= 1e-10 * (1.0 + w.abs()));
                }
            }
        }
        for (h, g) in perm.markov_parameters(10).iter().zip(base.markov_parameters(10)) {
            prop_assert!((h[(0, 0)] - g[(0, 1)]).abs() <= 1e-9 * (1.0 + g[(0, 1)].abs()));
        }
    }
}
