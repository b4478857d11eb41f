//! Noise-free identification: the docs/design.md §15.1 oracle and seeded random MIMO plants whose
//! Markov parameters are known from their state-space form.

use faer::Mat;
use gpc_core::{ArxSpec, LstsqMethod, Segment, SolverUsed, identify};
use ridectl_workspace::{StateSpace, gaussian, rng};

fn rel(a: &Mat<f64>, b: &Mat<f64>) -> f64 {
    (a - b).norm_l2() / b.norm_l2().max(1e-300)
}

#[test]
fn oracle_of_gpc_md_3_3() {
    let u = Mat::from_fn(7, 1, |k, _| [1.0, -1.0, 2.0, 0.0, 1.0, -2.0, 1.0][k]);
    // y from the oracle's model, to full precision (the table rounds y(6) = 2.884438).
    let y = Mat::from_fn(7, 1, |k, _| {
        [0.5, 1.25, 1.775, 3.5375, 5.06375, 5.119375, 2.8844375][k]
    });
    for method in [LstsqMethod::Auto, LstsqMethod::Qr] {
        let spec = ArxSpec::new(2, 1, 1).method(method);
        let model = identify(&spec, &[Segment::new(u.as_ref(), y.as_ref())]).unwrap();
        let got = [
            model.beta(0)[(0, 0)],
            model.beta(1)[(0, 0)],
            model.alpha(1)[(0, 0)],
            model.beta(2)[(0, 0)],
            model.alpha(2)[(0, 0)],
        ];
        let want = [0.5, 1.0, 1.5, 0.25, -0.7];
        for (g, w) in got.iter().zip(want) {
            assert!(
                (g - w).abs() < 1e-12,
                "{method:?}: P = {got:?}, expected {want:?}"
            );
        }
        let rep = model.fit_report().unwrap();
        assert_eq!(rep.rank, 5);
        // cond(V) ≈ 29.7 per docs/design.md §15.1; the estimate is of the scaled V, within a
        // small factor.
        assert!(
            rep.condition_estimate > 3.0 && rep.condition_estimate < 300.0,
            "{}",
            rep.condition_estimate
        );
        println!(
            "{method:?}: solver {:?}, cond {:.3}",
            rep.solver, rep.condition_estimate
        );
    }
}

struct Case {
    plant: StateSpace,
    n: usize,
    m: usize,
    rc: usize,
    rd: usize,
    u: Mat<f64>,
    d: Mat<f64>,
    y: Mat<f64>,
}

fn case(seed: u64, len: usize) -> Case {
    let mut r = rng(seed);
    let n = 1 + (seed as usize * 7) % 8;
    let m = 1 + (seed as usize * 3) % 4;
    let rc = 1 + (seed as usize * 5) % 4;
    let rd = 1 + (seed as usize) % 4;
    let plant = StateSpace::random(&mut r, n, m, rc, rd, 0.9);
    let u = gaussian(&mut r, len, rc);
    let d = gaussian(&mut r, len, rd);
    let y = plant.simulate(&u, &d);
    Case {
        plant,
        n,
        m,
        rc,
        rd,
        u,
        d,
        y,
    }
}

#[test]
fn random_mimo_plants_noise_free() {
    for seed in 0..20u64 {
        let c = case(seed, 400);
        let p_min = c.n.div_ceil(c.m);
        for p in [p_min, 8] {
            let spec = ArxSpec::new(p, c.m, c.rc).disturbances(c.rd);
            let exp = Segment::new(c.u.as_ref(), c.y.as_ref()).with_disturbances(c.d.as_ref());
            let model = identify(&spec, &[exp]).unwrap();
            let rep = model.fit_report().unwrap().clone();
            let pred = model.predict(&exp).unwrap();
            let e = rel(
                &pred.as_ref().subrows(p, 400 - p).to_owned(),
                &c.y.as_ref().subrows(p, 400 - p).to_owned(),
            );
            let h = model.markov_parameters(20);
            let h_true = c.plant.markov(20);
            let mut mk = 0.0f64;
            for (a, b) in h.iter().zip(&h_true) {
                mk = mk.max(
                    (a - b).norm_l2() / h_true.iter().map(|x| x.norm_l2()).fold(0.0, f64::max),
                );
            }
            println!(
                "seed {seed} n={} m={} rc={} rd={} p={p}: rank {}/{} solver {:?} cond {:.2e} pred {e:.2e} markov {mk:.2e}",
                c.n,
                c.m,
                c.rc,
                c.rd,
                rep.rank,
                rep.n_regressors,
                rep.solver,
                rep.condition_estimate
            );
            assert!(
                e < 1e-9,
                "seed {seed} p {p}: one-step prediction error {e:.3e}"
            );
            assert!(
                mk < 1e-8,
                "seed {seed} p {p}: Markov parameter error {mk:.3e}"
            );
            if p * c.m > c.n {
                assert!(
                    rep.rank < rep.n_regressors,
                    "seed {seed} p {p}: expected rank deficiency"
                );
                assert_eq!(rep.solver, SolverUsed::CompleteOrthogonal);
            }
        }
    }
}

#[test]
fn plants_without_feed_through_fit_without_direct_terms() {
    for seed in 40..45u64 {
        let mut c = case(seed, 400);
        c.plant.d.fill(0.0);
        c.plant.f.fill(0.0);
        c.y = c.plant.simulate(&c.u, &c.d);
        let p = c.n.div_ceil(c.m) + 1;
        let spec = ArxSpec::new(p, c.m, c.rc)
            .disturbances(c.rd)
            .direct_control(false)
            .direct_disturbance(false);
        let exp = Segment::new(c.u.as_ref(), c.y.as_ref()).with_disturbances(c.d.as_ref());
        let model = identify(&spec, &[exp]).unwrap();
        assert_eq!(
            model.fit_report().unwrap().n_regressors,
            p * (c.rc + c.rd + c.m)
        );
        assert!(model.beta(0).norm_max() == 0.0 && model.gamma(0).unwrap().norm_max() == 0.0);
        let h = model.markov_parameters(12);
        for (k, (a, b)) in h.iter().zip(c.plant.markov(12)).enumerate() {
            assert!(
                (a - &b).norm_l2() <= 1e-8 * b.norm_l2().max(1.0),
                "seed {seed} h{k}"
            );
        }
    }
}
