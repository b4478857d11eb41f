//! Times `gpc_core::identify` on data written by `benches/compare_numpy.py`, so that
//! ridectl and numpy are timed on identical arrays in the same run.
//!
//! ```text
//! cargo run --release --example ident_timing -- DATA_FILE [--min-reps N] [--min-secs S] [--max-secs S]
//! ```
//!
//! `DATA_FILE` is little-endian binary:
//!
//! | bytes | content |
//! | --- | --- |
//! | 8 | magic `RIDEDAT1` |
//! | 6 × u64 | `L`, `m`, `r_c`, `r_d`, `p`, `has_ref` (0 or 1) |
//! | `L·r_c` f64 | `u`, sample-major (row `k` is `u(k)`) |
//! | `L·r_d` f64 | `d`, sample-major |
//! | `L·m` f64 | `y`, sample-major |
//! | `n_V·m` f64 | if `has_ref`: reference coefficients `Θ` (`n_V × m`, row-major), rows in the order of `V` (docs/design.md §5.2): `u(k), d(k), u(k−1), d(k−1), y(k−1), …, y(k−p)` |
//!
//! The model is `ArxSpec::new(p, m, r_c).disturbances(r_d)` with every default. After a
//! warm-up, `identify` runs until at least `--min-reps` (200) repetitions and `--min-secs`
//! (1) seconds have passed, or `--max-secs` (10) seconds and at least 10 repetitions.
//! Each repetition is data in memory (the faer matrices of `u`, `y`, `d`) to coefficients.
//!
//! Prints one JSON line: the timings in microseconds (median, min, mean), the solver, the
//! coefficients in the order of `V` and, with a reference, `max_rel_diff`
//! `= max |Θ − Θ_ref| / max |Θ_ref|`. Exits with status 3 when that exceeds `1e-8`.

use faer::{Mat, Par};
use gpc_core::{ArxModel, ArxSpec, Segment, identify};
use std::time::{Duration, Instant};

/// Largest accepted normwise relative difference to the reference coefficients.
const TOLERANCE: f64 = 1e-8;

struct Options {
    path: String,
    min_reps: usize,
    min_time: Duration,
    max_time: Duration,
}

fn parse_args() -> Result<Options, String> {
    let mut args = std::env::args().skip(1);
    let mut opts = Options {
        path: String::new(),
        min_reps: 200,
        min_time: Duration::from_secs(1),
        max_time: Duration::from_secs(10),
    };
    let secs = |v: Option<String>| -> Result<Duration, String> {
        let v = v.ok_or("missing value")?;
        v.parse::<f64>()
            .ok()
            .filter(|s| s.is_finite() && *s >= 0.0)
            .map(Duration::from_secs_f64)
            .ok_or_else(|| format!("bad number of seconds {v:?}"))
    };
    while let Some(arg) = args.next() {
        match arg.as_str() {
            "--min-reps" => {
                let v = args.next().ok_or("missing value of --min-reps")?;
                opts.min_reps = v.parse().map_err(|_| format!("bad --min-reps {v:?}"))?;
            }
            "--min-secs" => opts.min_time = secs(args.next())?,
            "--max-secs" => opts.max_time = secs(args.next())?,
            _ if opts.path.is_empty() && !arg.starts_with("--") => opts.path = arg,
            _ => return Err(format!("unexpected argument {arg:?}")),
        }
    }
    if opts.path.is_empty() {
        return Err(
            "usage: ident_timing DATA_FILE [--min-reps N] [--min-secs S] [--max-secs S]".into(),
        );
    }
    Ok(opts)
}

/// The arrays of a data file.
struct Data {
    p: usize,
    u: Mat<f64>,
    d: Mat<f64>,
    y: Mat<f64>,
    reference: Option<Vec<f64>>,
}

fn read_data(path: &str) -> Result<Data, String> {
    let bytes = std::fs::read(path).map_err(|e| format!("cannot read {path}: {e}"))?;
    if bytes.len() < 56 || &bytes[..8] != b"RIDEDAT1" {
        return Err(format!("{path}: not a RIDEDAT1 file"));
    }
    let word =
        |i: usize| u64::from_le_bytes(bytes[8 + 8 * i..16 + 8 * i].try_into().expect("8 bytes"));
    let dim =
        |i: usize| usize::try_from(word(i)).map_err(|_| format!("{path}: dimension too large"));
    let (len, m, rc, rd, p) = (dim(0)?, dim(1)?, dim(2)?, dim(3)?, dim(4)?);
    let has_ref = word(5) != 0;
    let n_v = rc + rd + p * (rc + rd + m);
    let values = len * (rc + rd + m) + if has_ref { n_v * m } else { 0 };
    if bytes.len() != 56 + 8 * values {
        return Err(format!(
            "{path}: {} bytes, the header announces {}",
            bytes.len(),
            56 + 8 * values
        ));
    }
    let mut at = 56;
    let mut next = || {
        let v = f64::from_le_bytes(bytes[at..at + 8].try_into().expect("8 bytes"));
        at += 8;
        v
    };
    // Sample-major on disk; faer's `from_fn` visits column-major, so read into row order.
    let mut block = |rows: usize, cols: usize| {
        let flat: Vec<f64> = (0..rows * cols).map(|_| next()).collect();
        Mat::from_fn(rows, cols, |i, j| flat[i * cols + j])
    };
    let u = block(len, rc);
    let d = block(len, rd);
    let y = block(len, m);
    let reference = has_ref.then(|| {
        let theta = block(n_v, m);
        (0..n_v)
            .flat_map(|j| (0..m).map(move |a| (j, a)))
            .map(|(j, a)| theta[(j, a)])
            .collect()
    });
    Ok(Data {
        p,
        u,
        d,
        y,
        reference,
    })
}

/// The model's coefficients as `Θ` (`n_V × m`, row-major) in the row order of `V`.
fn theta_in_v_order(model: &ArxModel, p: usize) -> Vec<f64> {
    let m = model.n_outputs();
    let (rc, rd) = (model.n_controls(), model.n_disturbances());
    let mut rows: Vec<Vec<f64>> = Vec::new();
    let gamma = |lag: usize, c: usize, a: usize| {
        model.gamma(lag).expect("the model has disturbances")[(a, c)]
    };
    for lag in 0..=p {
        for c in 0..rc {
            rows.push((0..m).map(|a| model.beta(lag)[(a, c)]).collect());
        }
        for c in 0..rd {
            rows.push((0..m).map(|a| gamma(lag, c, a)).collect());
        }
        if lag > 0 {
            for c in 0..m {
                rows.push((0..m).map(|a| model.alpha(lag)[(a, c)]).collect());
            }
        }
    }
    rows.concat()
}

fn run() -> Result<bool, String> {
    let opts = parse_args()?;
    faer::set_global_parallelism(Par::Seq);
    let data = read_data(&opts.path)?;
    let (len, m, rc, rd) = (
        data.y.nrows(),
        data.y.ncols(),
        data.u.ncols(),
        data.d.ncols(),
    );
    let spec = ArxSpec::new(data.p, m, rc).disturbances(rd);
    let experiments =
        [Segment::new(data.u.as_ref(), data.y.as_ref()).with_disturbances(data.d.as_ref())];
    let once = || {
        identify(
            std::hint::black_box(&spec),
            std::hint::black_box(&experiments),
        )
    };
    let model = once().map_err(|e| format!("identification failed: {e}"))?;

    // Warm-up: at least 3 calls and 0.2 s.
    let start = Instant::now();
    let mut warm = 0;
    while warm < 3 || start.elapsed() < Duration::from_millis(200) {
        std::hint::black_box(once().expect("same data as the first call"));
        warm += 1;
    }
    let mut times = Vec::new();
    let start = Instant::now();
    loop {
        let t = Instant::now();
        let result = once();
        let dt = t.elapsed();
        std::hint::black_box(result.expect("same data as the first call"));
        times.push(dt.as_secs_f64() * 1e6);
        let elapsed = start.elapsed();
        if (times.len() >= opts.min_reps && elapsed >= opts.min_time)
            || (times.len() >= 10 && elapsed >= opts.max_time)
        {
            break;
        }
    }
    let mean = times.iter().sum::<f64>() / times.len() as f64;
    times.sort_by(f64::total_cmp);
    let n = times.len();
    let median = if n % 2 == 1 {
        times[n / 2]
    } else {
        0.5 * (times[n / 2 - 1] + times[n / 2])
    };

    let theta = theta_in_v_order(&model, data.p);
    let max_rel_diff = data.reference.as_ref().map(|r| {
        let scale = r.iter().fold(0.0_f64, |s, v| s.max(v.abs()));
        let diff = theta
            .iter()
            .zip(r)
            .fold(0.0_f64, |s, (a, b)| s.max((a - b).abs()));
        diff / scale
    });
    let fit = model.fit_report().expect("identify gives a fit report");
    let line = serde_json::json!({
        "tool": "ridectl",
        "L": len,
        "p": data.p,
        "m": m,
        "rc": rc,
        "rd": rd,
        "n_v": spec.n_regressors(),
        "reps": n,
        "median_us": median,
        "min_us": times[0],
        "mean_us": mean,
        "solver": fit.solver,
        "condition_estimate": fit.condition_estimate,
        "rank": fit.rank,
        "max_rel_diff": max_rel_diff,
        "tolerance": TOLERANCE,
        "theta": theta,
    });
    println!("{line}");
    Ok(max_rel_diff.is_none_or(|d| d <= TOLERANCE))
}

fn main() {
    match run() {
        Ok(true) => {}
        Ok(false) => {
            eprintln!(
                "ident_timing: coefficients differ from the reference by more than {TOLERANCE:e}"
            );
            std::process::exit(3);
        }
        Err(e) => {
            eprintln!("ident_timing: {e}");
            std::process::exit(2);
        }
    }
}
