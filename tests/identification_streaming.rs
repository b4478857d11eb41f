//! The streaming accumulator against the batch solver and against weighted least squares
//! built from its definition.

use faer::Mat;
use faer::linalg::solvers::SolveLstsq;
use gpc_core::{ArxAccumulator, ArxSpec, Segment, identify};
use ridectl_workspace::{StateSpace, gaussian, parameter_matrix, regressor_matrix, rel_diff, rng};

fn data(seed: u64, len: usize) -> (Mat<f64>, Mat<f64>, Mat<f64>) {
    let mut r = rng(seed);
    let plant = StateSpace::random(&mut r, 3, 2, 2, 1, 0.7);
    let u = gaussian(&mut r, len, 2);
    let d = gaussian(&mut r, len, 1);
    let mut y = plant.simulate(&u, &d);
    y += gaussian(&mut r, len, 2) * faer::Scale(0.2);
    (u, d, y)
}

#[test]
fn streaming_in_blocks_equals_batch() {
    let spec = ArxSpec::new(2, 2, 2).disturbances(1);
    for seed in 0..5u64 {
        let (u, d, y) = data(seed, 500);
        let exp = Segment::new(u.as_ref(), y.as_ref()).with_disturbances(d.as_ref());
        let batch = identify(&spec, &[exp]).unwrap();
        let mut acc = ArxAccumulator::new(spec.clone()).unwrap();
        // Blocks of uneven sizes, including ones shorter than p.
        let mut at = 0;
        for size in [1usize, 1, 37, 200, 61].into_iter().cycle() {
            if at >= 500 {
                break;
            }
            let size = size.min(500 - at);
            let blk = Segment::new(u.as_ref().subrows(at, size), y.as_ref().subrows(at, size))
                .with_disturbances(d.as_ref().subrows(at, size));
            acc.push(&blk).unwrap();
            at += size;
        }
        assert_eq!(acc.windows(), 498);
        let streamed = acc.estimate().unwrap();
        let e = rel_diff(
            &parameter_matrix(&streamed, true, true),
            &parameter_matrix(&batch, true, true),
        );
        let rb = batch.fit_report().unwrap();
        let rs = streamed.fit_report().unwrap();
        println!(
            "seed {seed}: cond {:.1}, |stream − batch| = {e:.2e}",
            rb.condition_estimate
        );
        assert!(e < 1e-12, "seed {seed}: {e:.3e}");
        for (a, b) in rs.residual_rms.iter().zip(&rb.residual_rms) {
            assert!((a - b).abs() < 1e-8 * b, "residual RMS {a} vs {b}");
        }
        assert_eq!(rs.windows, rb.windows);
    }
}

#[test]
fn streaming_experiments_equal_batch_experiments() {
    let spec = ArxSpec::new(3, 2, 2).disturbances(1).remove_mean(true);
    let sets: Vec<_> = (0..3)
        .map(|s| data(50 + s, 120 + 40 * s as usize))
        .collect();
    let exps: Vec<Segment<'_>> = sets
        .iter()
        .map(|(u, d, y)| Segment::new(u.as_ref(), y.as_ref()).with_disturbances(d.as_ref()))
        .collect();
    let batch = identify(&spec, &exps).unwrap();
    let mut acc = ArxAccumulator::new(spec).unwrap();
    for e in &exps {
        acc.push(e).unwrap();
        acc.end_experiment();
    }
    let streamed = acc.estimate().unwrap();
    let e = rel_diff(
        &parameter_matrix(&streamed, true, true),
        &parameter_matrix(&batch, true, true),
    );
    assert!(e < 1e-11, "{e:.3e}");
    for (a, b) in streamed.offset().iter().zip(batch.offset()) {
        assert!((a - b).abs() < 1e-11 * (1.0 + b.abs()), "offset {a} vs {b}");
    }
}

#[test]
fn forgetting_equals_exponentially_weighted_least_squares() {
    let lambda: f64 = 0.98;
    let (u, d, y) = data(77, 400);
    let p = 2;
    let spec = ArxSpec::new(p, 2, 2).disturbances(1);
    let mut acc = ArxAccumulator::new(spec)
        .unwrap()
        .with_forgetting(lambda)
        .unwrap();
    acc.push(&Segment::new(u.as_ref(), y.as_ref()).with_disturbances(d.as_ref()))
        .unwrap();
    let streamed = acc.estimate().unwrap();
    // Weighted LS: row k of V and y multiplied by λ^((N−1−k)/2).
    let (mut vt, mut t) = regressor_matrix(&u, &y, Some(&d), p, true, true);
    let n = vt.nrows();
    for k in 0..n {
        let w = lambda.powf((n - 1 - k) as f64 / 2.0);
        for j in 0..vt.ncols() {
            vt[(k, j)] *= w;
        }
        for a in 0..2 {
            t[(k, a)] *= w;
        }
    }
    let expected = vt.qr().solve_lstsq(&t).transpose().to_owned();
    let e = rel_diff(&parameter_matrix(&streamed, true, true), &expected);
    println!("forgetting 0.98: |stream − weighted LS| = {e:.2e}");
    assert!(e < 1e-10, "{e:.3e}");
    // It differs from the unweighted fit.
    let plain = identify(
        &ArxSpec::new(p, 2, 2).disturbances(1),
        &[Segment::new(u.as_ref(), y.as_ref()).with_disturbances(d.as_ref())],
    )
    .unwrap();
    assert!(rel_diff(&parameter_matrix(&plain, true, true), &expected) > 1e-4);
}
