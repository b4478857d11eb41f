//! Adaptive GPC at the report's size (m = 3, r_c = 4, r_d = 4, p = 8: 96 regressors):
//! one streaming update of the forgetting identifier, one adaptive step between checks,
//! the prediction check on the 200-sample window, one redesign (estimate + GPC design +
//! bumpless switch), the stability test of a candidate (the spectral radius of its gains
//! closed around its model) and the validation of a candidate (two one-step predictions
//! on the 33 samples since its estimate). A redesign step runs the check twice (running
//! model and candidate), the redesign and the stability test; the validation comes
//! `validation_samples` steps later.

use criterion::{Criterion, criterion_group, criterion_main};
use faer::Mat;
use gpc_core::control::{
    AdaptiveGpc, AdaptiveSettings, GpcController, GpcGains, GpcSettings, closed_loop_radius,
};
use gpc_core::{ArxAccumulator, ArxSpec, Segment};
use ridectl_workspace::{gaussian, report_size_model, rng};
use std::hint::black_box;

fn bench(c: &mut Criterion) {
    let model = report_size_model(false);
    let spec = ArxSpec::new(8, 3, 4).disturbances(4);
    let l = 1000;
    let mut r = rng(3);
    let u = gaussian(&mut r, l, 4) * faer::Scale(1000.0);
    let d = gaussian(&mut r, l, 4) * faer::Scale(0.01);
    let y0 = Mat::<f64>::zeros(l, 3);
    let y = model
        .simulate(&Segment::new(u.as_ref(), y0.as_ref()).with_disturbances(d.as_ref()))
        .unwrap();
    let mut acc = ArxAccumulator::new(spec.clone())
        .unwrap()
        .with_forgetting(0.995)
        .unwrap();
    acc.push(&Segment::new(u.as_ref(), y.as_ref()).with_disturbances(d.as_ref()))
        .unwrap();

    let mut k = 0;
    c.bench_function("adaptive/streaming_update", |b| {
        b.iter(|| {
            k = (k + 1) % l;
            let blk = Segment::new(u.as_ref().subrows(k, 1), y.as_ref().subrows(k, 1))
                .with_disturbances(d.as_ref().subrows(k, 1));
            acc.push(black_box(&blk)).unwrap();
        });
    });

    let settings = GpcSettings::default();
    c.bench_function("adaptive/redesign", |b| {
        let ctl = GpcController::new(GpcGains::new(&model, &settings).unwrap());
        b.iter(|| {
            let m = acc.estimate().unwrap();
            let g = GpcGains::new(&m, &settings).unwrap();
            black_box(ctl.with_gains(g).unwrap());
        });
    });

    let gains = GpcGains::new(&model, &settings).unwrap();
    c.bench_function("adaptive/stability_test", |b| {
        b.iter(|| black_box(closed_loop_radius(black_box(&model), &gains)));
    });

    // The first `n` samples as an experiment: the validation's 33 fresh samples (25 since
    // the estimate plus the order) and the check's 200-sample window.
    let first = |n: usize| {
        Segment::new(u.as_ref().subrows(0, n), y.as_ref().subrows(0, n))
            .with_disturbances(d.as_ref().subrows(0, n))
    };
    let fresh = first(33);
    c.bench_function("adaptive/validation", |b| {
        b.iter(|| {
            black_box((
                model.predict(&fresh).unwrap(),
                model.predict(&fresh).unwrap(),
            ))
        });
    });
    let window = first(200);
    c.bench_function("adaptive/prediction_check", |b| {
        b.iter(|| black_box(model.predict(&window).unwrap()));
    });

    let quiet = AdaptiveSettings {
        check_every: 1 << 40,
        redesign_every: 1 << 40,
        ..AdaptiveSettings::default()
    };
    let mut adaptive = AdaptiveGpc::new(model.clone(), spec, quiet).unwrap();
    let preview = vec![0.003; 32];
    let mut j = 0;
    c.bench_function("adaptive/step_between_checks", |b| {
        b.iter(|| {
            j = (j + 1) % l;
            let yk = [y[(j, 0)], y[(j, 1)], y[(j, 2)]];
            let dk = [d[(j, 0)], d[(j, 1)], d[(j, 2)], d[(j, 3)]];
            black_box(adaptive.step(&yk, &dk, &preview).unwrap()[0]);
        });
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
