//! Equation-error noise: the least-squares estimate is consistent and its error falls as
//! 1/√L (docs/design.md §16.1): the RMS coefficient error at L = 1000 is twice that at
//! L = 4000 in theory; the test accepts 1.6–2.5 over 200 seeds.

use faer::Mat;
use gpc_core::{ArxSpec, Segment, identify};
use ridectl_workspace::{gaussian, rng};

/// Ljung's example: A = [1 −1.5 0.7], B = [0 1 0.5], e white with σ = 0.5.
const THETA: [f64; 5] = [0.0, 1.0, 1.5, 0.5, -0.7]; // β0, β1, α1, β2, α2

fn squared_error(seed: u64, len: usize) -> f64 {
    let mut r = rng(seed);
    let u = gaussian(&mut r, len, 1);
    let e = gaussian(&mut r, len, 1);
    let mut y = Mat::<f64>::zeros(len, 1);
    for k in 0..len {
        let mut v = 0.5 * e[(k, 0)];
        if k >= 1 {
            v += 1.5 * y[(k - 1, 0)] + u[(k - 1, 0)];
        }
        if k >= 2 {
            v += -0.7 * y[(k - 2, 0)] + 0.5 * u[(k - 2, 0)];
        }
        y[(k, 0)] = v;
    }
    let m = identify(
        &ArxSpec::new(2, 1, 1),
        &[Segment::new(u.as_ref(), y.as_ref())],
    )
    .unwrap();
    let got = [
        m.beta(0)[(0, 0)],
        m.beta(1)[(0, 0)],
        m.alpha(1)[(0, 0)],
        m.beta(2)[(0, 0)],
        m.alpha(2)[(0, 0)],
    ];
    got.iter().zip(THETA).map(|(g, t)| (g - t) * (g - t)).sum()
}

#[test]
fn coefficient_error_falls_as_one_over_root_l() {
    let seeds = 200u64;
    let rms = |len: usize, offset: u64| {
        ((0..seeds)
            .map(|s| squared_error(offset + s, len))
            .sum::<f64>()
            / seeds as f64)
            .sqrt()
    };
    let (e1000, e4000) = (rms(1000, 0), rms(4000, 10_000));
    let ratio = e1000 / e4000;
    println!("RMS error L=1000: {e1000:.4e}, L=4000: {e4000:.4e}, ratio {ratio:.3}");
    assert!(
        (1.6..=2.5).contains(&ratio),
        "ratio {ratio:.3} outside 1.6–2.5"
    );
    // And the estimate is unbiased at the level of its spread: the error is noise-sized.
    assert!(e4000 < 0.05, "{e4000}");
}
