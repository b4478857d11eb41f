//! GPC against independent constructions: prediction matrices from unit-vector
//! simulations of the ARX recursion, the closed loop against the linear closed-loop system
//! assembled from plant and exported gains, output deadbeat, and the report's curb finding
//! on a quarter car.

use faer::Mat;
use gpc_core::control::{
    BeyondControlHorizon, GainExport, GpcController, GpcGains, GpcSettings, Horizons,
    PredictionMatrices, Variant, WarmUp, Weight,
};
use gpc_core::{ArxCoefficients, ArxModel, ArxSpec, Segment, identify};
use ridectl_workspace::{StateSpace, gaussian, hmmwv_front_quarter_car, rng};

fn random_arx(seed: u64, p: usize, m: usize, rc: usize, rd: usize) -> ArxModel {
    let mut r = rng(seed);
    ArxModel::from_coefficients(ArxCoefficients {
        alpha: (0..p)
            .map(|_| gaussian(&mut r, m, m) * faer::Scale(0.3))
            .collect(),
        beta: (0..=p).map(|_| gaussian(&mut r, m, rc)).collect(),
        gamma: (0..=p).map(|_| gaussian(&mut r, m, rd)).collect(),
        eta: vec![],
        coupling: vec![],
        offset: vec![0.0; m],
    })
    .unwrap()
}

/// y(t … t+hp−1) by running the ARX recursion forward from the given past and futures.
fn simulate_future(
    model: &ArxModel,
    hp: usize,
    y_p: &[Vec<f64>],
    u_all: &[Vec<f64>],
    d_all: &[Vec<f64>],
) -> Vec<f64> {
    // u_all, d_all: samples t−p … t+hp−1; y_p: samples t−p … t−1.
    let p = model.order();
    let m = model.n_outputs();
    let mut y: Vec<Vec<f64>> = y_p.to_vec();
    for j in 0..hp {
        let k = p + j; // index of sample t+j
        let mut yk = vec![0.0; m];
        for a in 0..m {
            let mut v = 0.0;
            for i in 1..=p {
                for b in 0..m {
                    v += model.alpha(i)[(a, b)] * y[k - i][b];
                }
            }
            for i in 0..=p {
                for c in 0..model.n_controls() {
                    v += model.beta(i)[(a, c)] * u_all[k - i][c];
                }
                for c in 0..model.n_disturbances() {
                    v += model.gamma(i).unwrap()[(a, c)] * d_all[k - i][c];
                }
            }
            yk[a] = v;
        }
        y.push(yk);
    }
    y[p..].iter().flatten().copied().collect()
}

#[test]
fn prediction_matrices_equal_unit_vector_simulations() {
    for (seed, hp, hc, hd, conv) in [
        (1u64, 6usize, 3usize, 2usize, BeyondControlHorizon::Zero),
        (2, 5, 2, 5, BeyondControlHorizon::Hold),
        (3, 4, 4, 1, BeyondControlHorizon::Zero),
        (4, 7, 1, 0, BeyondControlHorizon::Hold),
    ] {
        let (p, m, rc, rd) = (3, 2, 3, 2);
        let model = random_arx(seed, p, m, rc, rd);
        let pm = PredictionMatrices::new(
            &model,
            Horizons {
                prediction: hp,
                control: hc,
                preview: hd,
                beyond_control: conv,
            },
        )
        .unwrap();
        // Unknowns: u_f (hc·rc), d_f (hd·rd), u_p (p·rc), y_p (p·m), d_p (p·rd).
        let blocks = [(hc, rc), (hd, rd), (p, rc), (p, m), (p, rd)];
        let total: usize = blocks.iter().map(|(a, b)| a * b).sum();
        let mut predicted = Mat::<f64>::zeros(hp * m, total);
        for col in 0..total {
            let mut e = vec![0.0; total];
            e[col] = 1.0;
            let (uf, rest) = e.split_at(hc * rc);
            let (df, rest) = rest.split_at(hd * rd);
            let (up, rest) = rest.split_at(p * rc);
            let (yp, dp) = rest.split_at(p * m);
            let mut u_all: Vec<Vec<f64>> = up.chunks(rc).map(<[f64]>::to_vec).collect();
            for j in 0..hp {
                let blk = if j < hc {
                    Some(j)
                } else if conv == BeyondControlHorizon::Hold {
                    Some(hc - 1)
                } else {
                    None
                };
                u_all.push(blk.map_or(vec![0.0; rc], |b| uf[b * rc..(b + 1) * rc].to_vec()));
            }
            let mut d_all: Vec<Vec<f64>> = dp.chunks(rd).map(<[f64]>::to_vec).collect();
            for j in 0..hp {
                d_all.push(if j < hd {
                    df[j * rd..(j + 1) * rd].to_vec()
                } else {
                    vec![0.0; rd]
                });
            }
            let y_p: Vec<Vec<f64>> = yp.chunks(m).map(<[f64]>::to_vec).collect();
            let yf = simulate_future(&model, hp, &y_p, &u_all, &d_all);
            for (i, v) in yf.iter().enumerate() {
                predicted[(i, col)] = *v;
            }
        }
        let mut assembled = Mat::<f64>::zeros(hp * m, total);
        let mut at = 0;
        for mat in [&pm.t, &pm.gamma, &pm.b, &pm.a, &pm.g] {
            assembled
                .as_mut()
                .subcols_mut(at, mat.ncols())
                .copy_from(mat);
            at += mat.ncols();
        }
        let err = (&assembled - &predicted).norm_max() / predicted.norm_max();
        assert!(err < 1e-12, "seed {seed}: {err:.3e}");
    }
}

/// Closed loop of `plant` with the law `u(t) = W [y_p; u_p; d_p; d_f]` as one linear system
/// with state `X = [x; y_p; u_p; d_p]` and input `D = d_f = [d(t) … d(t+hd−1)]`.
fn closed_loop_system(
    plant: &StateSpace,
    e: &GainExport,
) -> (Mat<f64>, Mat<f64>, Mat<f64>, Mat<f64>) {
    let (p, m, rc, rd, hd) = (
        e.order,
        e.n_outputs,
        e.n_controls,
        e.n_disturbances,
        e.preview,
    );
    assert!(hd >= 1, "the assembly takes d(t) from the preview window");
    let n = plant.a.nrows();
    let nx = n + p * (m + rc + rd);
    let row = |r: &Vec<Vec<f64>>, i: usize| r[i].clone();
    // u = Kx·X + Kd·D
    let mut kx = Mat::<f64>::zeros(rc, nx);
    let mut kd = Mat::<f64>::zeros(rc, hd * rd);
    for i in 0..rc {
        let (a, b, g, d) = (
            row(&e.alpha_c, i),
            row(&e.beta_c, i),
            row(&e.gamma_c, i),
            row(&e.delta_c, i),
        );
        for (j, v) in a.iter().enumerate() {
            kx[(i, n + j)] = *v;
        }
        for (j, v) in b.iter().enumerate() {
            kx[(i, n + p * m + j)] = *v;
        }
        for (j, v) in g.iter().enumerate() {
            kx[(i, n + p * (m + rc) + j)] = *v;
        }
        for (j, v) in d.iter().enumerate() {
            kd[(i, j)] = *v;
        }
    }
    // d(t) = Sd·D
    let sd = Mat::from_fn(rd, hd * rd, |i, j| if i == j { 1.0 } else { 0.0 });
    // y(t) = C x + D u + F d = Cy·X + Dy·D
    let mut cx = Mat::<f64>::zeros(m, nx);
    cx.as_mut().subcols_mut(0, n).copy_from(&plant.c);
    let cy = &cx + &plant.d * &kx;
    let dy = &plant.d * &kd + &plant.f * &sd;
    let mut a = Mat::<f64>::zeros(nx, nx);
    let mut b = Mat::<f64>::zeros(nx, hd * rd);
    // x⁺ = A x + B u + E d
    let mut ax = Mat::<f64>::zeros(n, nx);
    ax.as_mut().subcols_mut(0, n).copy_from(&plant.a);
    a.as_mut().subrows_mut(0, n).copy_from(&ax + &plant.b * &kx);
    b.as_mut()
        .subrows_mut(0, n)
        .copy_from(&plant.b * &kd + &plant.e * &sd);
    // Shift registers: oldest first, newest entry is this step's y, u, d.
    let shift = |a: &mut Mat<f64>,
                 b: &mut Mat<f64>,
                 base: usize,
                 w: usize,
                 new_x: &Mat<f64>,
                 new_d: &Mat<f64>| {
        for k in 0..(p - 1) * w {
            a[(base + k, base + k + w)] = 1.0;
        }
        let last = base + (p - 1) * w;
        a.as_mut().subrows_mut(last, w).copy_from(new_x);
        b.as_mut().subrows_mut(last, w).copy_from(new_d);
    };
    shift(&mut a, &mut b, n, m, &cy, &dy);
    shift(&mut a, &mut b, n + p * m, rc, &kx, &kd);
    shift(
        &mut a,
        &mut b,
        n + p * (m + rc),
        rd,
        &Mat::zeros(rd, nx),
        &sd,
    );
    (a, b, cy, dy)
}

fn spectral_radius(a: &Mat<f64>) -> f64 {
    let ev = a.eigenvalues().unwrap();
    ev.iter().map(|z| z.norm()).fold(0.0, f64::max)
}

#[test]
fn closed_loop_equals_the_assembled_linear_system() {
    for seed in 0..6u64 {
        let mut r = rng(500 + seed);
        let (n, m, rc, rd) = (3 + seed as usize % 3, 2, 2, 1);
        let plant = StateSpace::random(&mut r, n, m, rc, rd, 0.9);
        let u = gaussian(&mut r, 400, rc);
        let d = gaussian(&mut r, 400, rd);
        let y = plant.simulate(&u, &d);
        let p = if seed % 2 == 0 { n.div_ceil(m) } else { 6 }; // odd seeds: rank-deficient fit
        let model = identify(
            &ArxSpec::new(p, m, rc).disturbances(rd),
            &[Segment::new(u.as_ref(), y.as_ref()).with_disturbances(d.as_ref())],
        )
        .unwrap();
        let s = GpcSettings::default()
            .horizons(6, 5, 3)
            .q1(Weight::Scalar(1.0))
            .r1_scalar(0.05)
            .warm_up(WarmUp::ZeroHistory);
        let gains = GpcGains::new(&model, &s).unwrap();
        let export = GainExport::new(&gains);
        let json = serde_json::to_string(&export).unwrap();
        let export: GainExport = serde_json::from_str(&json).unwrap();
        let mut ctrl = GpcController::from_export(&export).unwrap();
        let mut reference = GpcController::new(gains);
        let (acl, bcl, cy, dy) = closed_loop_system(&plant, &export);
        let rho = spectral_radius(&acl);
        // Simulate both.
        let steps = 150;
        let hd = 3;
        let dist = gaussian(&mut r, steps + hd, rd);
        let mut x = Mat::<f64>::zeros(n, 1);
        let mut xc = Mat::<f64>::zeros(acl.nrows(), 1);
        let mut y_prev = vec![0.0; m];
        let mut d_prev = vec![0.0; rd];
        let mut worst = 0.0f64;
        let mut scale = 0.0f64;
        for k in 0..steps {
            let window: Vec<f64> = (0..hd).map(|j| dist[(k + j, 0)]).collect();
            let uk = ctrl.step(&y_prev, &d_prev, &window).unwrap().to_vec();
            let uref = reference.step(&y_prev, &d_prev, &window).unwrap().to_vec();
            assert_eq!(uk, uref, "rebuilt controller differs at step {k}");
            let yk = plant.step(&mut x, &uk, &[dist[(k, 0)]]);
            let dwin = Mat::from_fn(hd, 1, |j, _| window[j]);
            let ylin = &cy * &xc + &dy * &dwin;
            xc = &acl * &xc + &bcl * &dwin;
            for a in 0..m {
                worst = worst.max((yk[a] - ylin[(a, 0)]).abs());
                scale = scale.max(yk[a].abs());
            }
            y_prev = yk;
            d_prev = vec![dist[(k, 0)]];
        }
        println!(
            "seed {seed}: n={n} p={p} closed-loop spectral radius {rho:.4}, max |y − y_lin| / max |y| = {:.2e}",
            worst / scale
        );
        assert!(worst <= 1e-9 * scale.max(1.0), "seed {seed}: {worst:.3e}");
    }
}

#[test]
fn tiny_r_gains_stay_finite_and_match_the_normal_equations() {
    // Report-sized problem: TᵀQT is rank-deficient (24 < 32), only R regularises it.
    let model = random_arx(9, 8, 3, 4, 4);
    for r in [1e-7, 1e-10, 1e-13] {
        let g = GpcGains::new(&model, &GpcSettings::default().r1_scalar(r)).unwrap();
        assert!(
            g.k.col_iter()
                .flat_map(|c| c.iter().copied())
                .all(f64::is_finite)
        );
        // Optimality: H K = −TᵀQ, checked in relative terms.
        let lhs = &g.h * &g.k;
        let rhs = -(g.prediction.t.transpose() * &g.q);
        let err = (&lhs - &rhs).norm_max() / rhs.norm_max();
        println!("r = {r:e}: ‖HK + TᵀQ‖/‖TᵀQ‖ = {err:.2e}");
        assert!(err < 1e-8, "r = {r:e}: {err:.3e}");
    }
}

#[test]
fn output_deadbeat_with_exact_model_and_vanishing_r() {
    // Actuator force → body acceleration of the HMMWV corner: square, β0 = 1/m_s.
    let plant = hmmwv_front_quarter_car().select_outputs(&[0]);
    let mut r = rng(11);
    let u = gaussian(&mut r, 600, 1) * faer::Scale(2000.0);
    let d = gaussian(&mut r, 600, 1) * faer::Scale(0.01);
    let y = plant.simulate(&u, &d);
    let model = identify(
        &ArxSpec::new(4, 1, 1).disturbances(1),
        &[Segment::new(u.as_ref(), y.as_ref()).with_disturbances(d.as_ref())],
    )
    .unwrap();
    let beta0 = model.beta(0)[(0, 0)];
    assert!((beta0 - 1.0 / 1250.0).abs() < 1e-12);
    let rr = 1e-12 * beta0 * beta0;
    let s = GpcSettings::default()
        .horizons(4, 4, 4)
        .q1(Weight::Scalar(1.0))
        .r1_scalar(rr)
        .warm_up(WarmUp::ZeroHistory);
    let mut ctrl = GpcController::new(GpcGains::new(&model, &s).unwrap());
    let road: Vec<f64> = (0..304)
        .map(|k| 0.02 * (0.3 * k as f64).sin() + if k > 50 { 0.05 } else { 0.0 })
        .collect();
    let run = |ctrl: Option<&mut GpcController>| {
        let mut x = Mat::<f64>::zeros(4, 1);
        let (mut yp, mut dp) = (vec![0.0], vec![0.0]);
        let mut out = Vec::new();
        let mut ctrl = ctrl;
        for k in 0..300 {
            let uk = match ctrl.as_deref_mut() {
                Some(c) => c.step(&yp, &dp, &road[k..k + 4]).unwrap()[0],
                None => 0.0,
            };
            let yk = plant.step(&mut x, &[uk], &[road[k]]);
            out.push(yk[0]);
            yp = yk;
            dp = vec![road[k]];
        }
        out
    };
    let open = run(None);
    let closed = run(Some(&mut ctrl));
    let open_max = open.iter().fold(0.0f64, |a, v| a.max(v.abs()));
    let closed_max = closed.iter().fold(0.0f64, |a, v| a.max(v.abs()));
    println!(
        "deadbeat: open-loop max |a| = {open_max:.3e} m/s², closed-loop max = {closed_max:.3e}"
    );
    assert!(
        closed_max <= 1e-6 * open_max,
        "closed {closed_max:.3e} vs open {open_max:.3e}"
    );
}

fn rms(v: &[f64]) -> f64 {
    (v.iter().map(|x| x * x).sum::<f64>() / v.len() as f64).sqrt()
}

#[test]
fn preview_needs_a_lower_peak_force_than_explicit_on_a_curb() {
    let plant = hmmwv_front_quarter_car();
    let mut r = rng(12);
    let u = gaussian(&mut r, 800, 1) * faer::Scale(2000.0);
    let d = gaussian(&mut r, 800, 1) * faer::Scale(0.01);
    let y = plant.simulate(&u, &d);
    let model = identify(
        &ArxSpec::new(8, 2, 1).disturbances(1),
        &[Segment::new(u.as_ref(), y.as_ref()).with_disturbances(d.as_ref())],
    )
    .unwrap();
    // Curb: a 0.1 m step at 1 s; 8 samples of preview.
    let steps = 400;
    let road: Vec<f64> = (0..steps + 8)
        .map(|k| if k >= 100 { 0.1 } else { 0.0 })
        .collect();
    let simulate = |variant: Option<Variant>| {
        let mut ctrl = variant.map(|v| {
            let s = GpcSettings::default()
                .variant(v)
                .q1(Weight::Diagonal(vec![1.0, 100.0]))
                .r1_scalar(1e-7);
            GpcController::new(GpcGains::new(&model, &s).unwrap())
        });
        let mut x = Mat::<f64>::zeros(4, 1);
        let (mut yp, mut dp) = (vec![0.0, 0.0], vec![0.0]);
        let (mut acc, mut force) = (Vec::new(), Vec::new());
        for k in 0..steps {
            let uk = match ctrl.as_mut() {
                Some(c) => {
                    let hd = c.preview_len();
                    c.step(&yp, &dp, &road[k..k + hd]).unwrap()[0]
                }
                None => 0.0,
            };
            let yk = plant.step(&mut x, &[uk], &[road[k]]);
            acc.push(yk[0]);
            force.push(uk);
            yp = yk;
            dp = vec![road[k]];
        }
        (rms(&acc), force.iter().fold(0.0f64, |a, v| a.max(v.abs())))
    };
    let (open_acc, _) = simulate(None);
    let (exp_acc, exp_peak) = simulate(Some(Variant::Explicit));
    let (pre_acc, pre_peak) = simulate(Some(Variant::Preview));
    println!(
        "curb: RMS accel open {open_acc:.3}, explicit {exp_acc:.3}, preview {pre_acc:.3} m/s²; peak force explicit {exp_peak:.0}, preview {pre_peak:.0} N"
    );
    assert!(
        pre_peak < exp_peak,
        "preview peak {pre_peak} ≥ explicit {exp_peak}"
    );
    assert!(exp_acc < open_acc && pre_acc < open_acc);
}
