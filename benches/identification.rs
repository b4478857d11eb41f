//! Criterion benchmarks of ARX identification (issue item 6).
//!
//! Every benchmark times "data in memory to coefficients": one call of
//! [`gpc_core::identify`] (or the streaming [`gpc_core::ArxAccumulator`]) on `u`, `y`, `d`
//! arrays already in memory, which includes validation, building the interleaved and scaled
//! regressor buffer from the raw arrays, the solve and assembling the model.
//!
//! The data is the realistic, full-rank case: a seeded random stable MIMO plant
//! ([`ridectl_workspace::StateSpace::random`], `n = 8`, `m = 3`, `r_c = 4`, `r_d = 4`,
//! spectral norm 0.9) driven by Gaussian white `u` and `d`, with seeded white measurement
//! noise of `1e-3` times each output's RMS added to `y`. The model is
//! `ArxSpec::new(p, 3, 4).disturbances(4)` with the defaults (`β₀`, `γ₀` estimated, so
//! `n_V = 96` at `p = 8`).
//!
//! Groups:
//! - `identify/report_size`: the report's size `p = 8`, `L = 400`, with the default
//!   `LstsqMethod::Auto` (Gram fast path with iterative refinement) and with
//!   `LstsqMethod::Qr` (column-pivoted QR on the explicit `Vᵀ`), plus the streaming
//!   accumulator (push all `L` samples one block, then `estimate`).
//! - `identify/scaling_L`: `p = 8`, `L ∈ {400, 4 000, 40 000, 400 000}` (Auto); throughput
//!   in samples.
//! - `identify/scaling_p`: `L = 4 000`, `p ∈ {4, 8, 16, 32}` (Auto); throughput in
//!   regressor entries `n_V · (L − p)`.
//!
//! faer runs sequentially: the workspace builds it without its `rayon` feature, gpc-core
//! passes `Par::Seq` on the Gram path, and the global parallelism (used by faer's QR) is
//! set to `Par::Seq` here as well. Data longer than 16 384 windows is cut into fixed
//! pieces that gpc-core runs on rayon's global pool (both cores of the 2-core machine).
//!
//! Run with `cargo bench --bench identification` (a few minutes); see `benches/README.md`.

use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use faer::{Mat, Par};
use gpc_core::{ArxAccumulator, ArxSpec, LstsqMethod, Segment, SolverUsed, identify};
use ridectl_workspace::{StateSpace, gaussian, rng};
use std::hint::black_box;
use std::time::Duration;

/// Plant and model dimensions of the report (docs/design.md §5.2).
const N_STATES: usize = 8;
const M: usize = 3;
const RC: usize = 4;
const RD: usize = 4;
/// Relative measurement noise on `y`.
const NOISE: f64 = 1e-3;

/// Simulated experiment data of one length.
struct Data {
    u: Mat<f64>,
    y: Mat<f64>,
    d: Mat<f64>,
}

impl Data {
    /// `L` samples of the seeded plant with white `u`, `d` and measurement noise.
    fn new(len: usize) -> Self {
        let mut g = rng(20_240_601);
        let plant = StateSpace::random(&mut g, N_STATES, M, RC, RD, 0.9);
        let u = gaussian(&mut g, len, RC);
        let d = gaussian(&mut g, len, RD);
        let mut y = plant.simulate(&u, &d);
        let noise = gaussian(&mut g, len, M);
        for a in 0..M {
            let rms = (y.col(a).iter().map(|v| v * v).sum::<f64>() / len as f64).sqrt();
            for k in 0..len {
                y[(k, a)] += NOISE * rms * noise[(k, a)];
            }
        }
        Self { u, y, d }
    }

    fn experiment(&self) -> Segment<'_> {
        Segment::new(self.u.as_ref(), self.y.as_ref()).with_disturbances(self.d.as_ref())
    }
}

fn spec(p: usize) -> ArxSpec {
    ArxSpec::new(p, M, RC).disturbances(RD)
}

/// Identifies once and checks the solver that the benchmark claims to measure.
fn check_solver(spec: &ArxSpec, data: &Data, expected: SolverUsed) {
    let model = identify(spec, &[data.experiment()]).expect("identification succeeds");
    let fit = model.fit_report().expect("identify gives a fit report");
    assert_eq!(
        fit.solver,
        expected,
        "unexpected solver for p = {}, L = {}",
        spec.order,
        data.y.nrows()
    );
    assert_eq!(
        fit.rank,
        spec.n_regressors(),
        "the benchmark data must be full rank"
    );
}

fn report_size(c: &mut Criterion) {
    let data = Data::new(400);
    let auto = spec(8);
    let qr = spec(8).method(LstsqMethod::Qr);
    check_solver(&auto, &data, SolverUsed::GramCholesky);
    check_solver(&qr, &data, SolverUsed::ColPivQr);
    let mut group = c.benchmark_group("identify/report_size");
    group.throughput(Throughput::Elements(400));
    group.bench_function("auto", |b| {
        b.iter(|| identify(black_box(&auto), black_box(&[data.experiment()])).unwrap());
    });
    group.bench_function("qr", |b| {
        b.iter(|| identify(black_box(&qr), black_box(&[data.experiment()])).unwrap());
    });
    group.bench_function("streaming", |b| {
        b.iter(|| {
            let mut acc = ArxAccumulator::new(black_box(auto.clone())).unwrap();
            acc.push(black_box(&data.experiment())).unwrap();
            acc.estimate().unwrap()
        });
    });
    group.finish();
}

fn scaling_len(c: &mut Criterion) {
    let spec = spec(8);
    let mut group = c.benchmark_group("identify/scaling_L");
    for len in [400_usize, 4_000, 40_000, 400_000] {
        let data = Data::new(len);
        check_solver(&spec, &data, SolverUsed::GramCholesky);
        if len >= 40_000 {
            // Milliseconds per call: fewer samples keep the whole bench to a few minutes.
            group
                .sample_size(20)
                .measurement_time(Duration::from_secs(if len >= 400_000 { 10 } else { 5 }));
        } else {
            group
                .sample_size(100)
                .measurement_time(Duration::from_secs(5));
        }
        group.throughput(Throughput::Elements(len as u64));
        group.bench_with_input(BenchmarkId::from_parameter(len), &data, |b, data| {
            b.iter(|| identify(black_box(&spec), black_box(&[data.experiment()])).unwrap());
        });
    }
    group.finish();
}

fn scaling_order(c: &mut Criterion) {
    let len = 4_000;
    let data = Data::new(len);
    let mut group = c.benchmark_group("identify/scaling_p");
    for p in [4_usize, 8, 16, 32] {
        let spec = spec(p);
        check_solver(&spec, &data, SolverUsed::GramCholesky);
        group.throughput(Throughput::Elements(
            (spec.n_regressors() * (len - p)) as u64,
        ));
        group.bench_with_input(BenchmarkId::from_parameter(p), &spec, |b, spec| {
            b.iter(|| identify(black_box(spec), black_box(&[data.experiment()])).unwrap());
        });
    }
    group.finish();
}

fn sequential() -> Criterion {
    faer::set_global_parallelism(Par::Seq);
    Criterion::default()
}

criterion_group! {
    name = benches;
    config = sequential();
    targets = report_size, scaling_len, scaling_order
}
criterion_main!(benches);
