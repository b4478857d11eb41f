//! Loading a road CSV file: 1 M and 10 M rows (about 30 and 300 MB), two tracks, parsed by
//! `TabulatedRoad::from_csv_str` (one pass; issue 21 item 3 asks for < 1 s and < 10 s).

use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use std::fmt::Write as _;
use std::hint::black_box;
use vehicle_dyn::road::TabulatedRoad;

/// `rows` samples every 0.05 m of a smooth two-track profile, in the file's format.
fn csv_text(rows: usize) -> String {
    let mut s = String::with_capacity(rows * 32);
    s.push_str("distance_m,left_m,right_m\n");
    for i in 0..rows {
        let x = i as f64 * 0.05;
        let _ = writeln!(
            s,
            "{x:.2},{:.6},{:.6}",
            0.01 * (0.7 * x).sin(),
            0.01 * (0.9 * x).cos()
        );
    }
    s
}

fn bench(c: &mut Criterion) {
    let mut g = c.benchmark_group("road_csv");
    g.sample_size(10);
    for rows in [1_000_000, 10_000_000] {
        let text = csv_text(rows);
        g.throughput(Throughput::Bytes(text.len() as u64));
        g.bench_with_input(BenchmarkId::new("from_csv_str", rows), &text, |b, text| {
            b.iter(|| black_box(TabulatedRoad::from_csv_str(text, "bench.csv").unwrap()));
        });
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
