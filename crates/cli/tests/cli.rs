//! End-to-end tests of the `ridectl` binary: the default run on the embedded sample, the
//! model file round trip, the options, and a corpus of bad inputs that must each give exit
//! code 2, a message naming the file (and line and field where there is one), and no
//! output file.

use faer::Mat;
use gpc_core::{ArxModel, FitReport, MODEL_FORMAT, MODEL_FORMAT_VERSION, Segment};
use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

#[allow(dead_code)]
#[path = "../examples/make_sample_data.rs"]
mod make_sample_data;

const OUTPUTS: &str = "body_accel_mps2,susp_travel_m";

fn ridectl(args: &[&str], cwd: &Path) -> Output {
    Command::new(env!("CARGO_BIN_EXE_ridectl"))
        .args(args)
        .current_dir(cwd)
        .output()
        .expect("the ridectl binary runs")
}

fn sample_path() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../data/quarter_car_id.csv")
}

fn sample_text() -> String {
    std::fs::read_to_string(sample_path()).expect("data/quarter_car_id.csv is readable")
}

fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn tempdir() -> tempfile::TempDir {
    tempfile::tempdir().expect("a temporary directory")
}

/// The sorted names of the entries of `dir`.
fn files_in(dir: &Path) -> Vec<String> {
    let mut names: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    names
}

/// Asserts success and returns stdout.
fn ok(o: &Output) -> String {
    assert!(
        o.status.success(),
        "ridectl failed with {:?}\nstdout:\n{}\nstderr:\n{}",
        o.status.code(),
        stdout(o),
        stderr(o)
    );
    stdout(o)
}

/// Runs with `--json` and returns the parsed report.
fn json_report(args: &[&str], cwd: &Path) -> Value {
    let mut all = args.to_vec();
    all.push("--json");
    let text = ok(&ridectl(&all, cwd));
    serde_json::from_str(&text)
        .unwrap_or_else(|e| panic!("--json output is not JSON ({e}):\n{text}"))
}

fn fit_report(report: &Value) -> FitReport {
    serde_json::from_value(report["fit_report"].clone())
        .expect("fit_report is a gpc_core::FitReport")
}

/// The fit (as a fraction) of each output from the text report's table.
fn text_fits(report: &str, outputs: &[&str]) -> Vec<f64> {
    outputs
        .iter()
        .map(|name| {
            let line = report
                .lines()
                .find(|l| l.split_whitespace().next() == Some(name) && l.trim_end().ends_with('%'))
                .unwrap_or_else(|| panic!("no fit line for {name} in:\n{report}"));
            let words: Vec<&str> = line.split_whitespace().collect();
            words[words.len() - 2].parse::<f64>().unwrap() / 100.0
        })
        .collect()
}

/// The sample's columns, parsed independently of the CLI.
fn sample_columns() -> (Vec<String>, Vec<Vec<f64>>) {
    let text = sample_text();
    let mut lines = text.lines();
    let header: Vec<String> = lines
        .next()
        .unwrap()
        .split(',')
        .map(str::to_owned)
        .collect();
    let mut cols = vec![Vec::new(); header.len()];
    for line in lines {
        for (c, cell) in line.split(',').enumerate() {
            cols[c].push(cell.parse::<f64>().unwrap());
        }
    }
    (header, cols)
}

#[test]
fn default_run_reports_a_close_fit_and_writes_nothing() {
    let dir = tempdir();
    let out = ridectl(&["identify"], dir.path());
    let text = ok(&out);
    assert!(text.contains("embedded sample data set"), "{text}");
    assert!(text.contains("ARX model of order 8"), "{text}");
    assert!(
        text.contains("392 windows, 34 regressors per output, rank 34 of 34 (full rank)"),
        "{text}"
    );
    // Measurement noise is 0.6 % (body acceleration) and 0.3 % (travel) of the signal RMS:
    // the one-step fit must be close to, but not exactly, 100 %.
    for fit in text_fits(&text, &["body_accel_mps2", "susp_travel_m"]) {
        assert!(fit > 0.98 && fit < 0.9999, "fit {fit} in:\n{text}");
    }
    assert!(text.contains("model not saved"), "{text}");
    assert!(
        files_in(dir.path()).is_empty(),
        "the default run wrote {:?}",
        files_in(dir.path())
    );
    assert!(stderr(&out).is_empty(), "{}", stderr(&out));
}

#[test]
fn json_report_agrees_with_the_text_report() {
    let dir = tempdir();
    let report = json_report(&["identify"], dir.path());
    let fit = fit_report(&report);
    assert_eq!(report["order"], 8);
    assert_eq!(report["rows"], 400);
    assert_eq!(report["experiments"], 1);
    assert_eq!(
        report["outputs"],
        serde_json::json!(["body_accel_mps2", "susp_travel_m"])
    );
    assert_eq!(report["inputs"], serde_json::json!(["force_N"]));
    assert_eq!(report["disturbances"], serde_json::json!(["road_m"]));
    assert_eq!((fit.windows, fit.n_regressors, fit.rank), (392, 34, 34));
    // The residual RMS is at the noise level of each output (0.02 m/s², 0.1 mm).
    assert!(
        fit.residual_rms[0] > 0.015 && fit.residual_rms[0] < 0.03,
        "{:?}",
        fit.residual_rms
    );
    assert!(
        fit.residual_rms[1] > 0.8e-4 && fit.residual_rms[1] < 1.6e-4,
        "{:?}",
        fit.residual_rms
    );
    let text = ok(&ridectl(&["identify"], dir.path()));
    let shown = text_fits(&text, &["body_accel_mps2", "susp_travel_m"]);
    for (a, b) in shown.iter().zip(&fit.fit) {
        assert!((a - b).abs() < 6e-5, "text {shown:?} vs json {:?}", fit.fit);
    }
}

#[test]
fn out_writes_a_versioned_model_that_loads_and_predicts_as_reported() {
    let dir = tempdir();
    let report = json_report(&["identify", "--out", "model.json"], dir.path());
    assert_eq!(
        files_in(dir.path()),
        ["model.json"],
        "only the model file is left"
    );
    assert_eq!(report["model_file"], "model.json");
    let text = std::fs::read_to_string(dir.path().join("model.json")).unwrap();
    let raw: Value = serde_json::from_str(&text).unwrap();
    assert_eq!(raw["format"], MODEL_FORMAT);
    assert_eq!(raw["version"], MODEL_FORMAT_VERSION);
    let model: ArxModel =
        serde_json::from_str(&text).expect("the file deserialises to an ArxModel");
    assert_eq!(model.order(), 8);
    assert_eq!(
        (
            model.n_outputs(),
            model.n_controls(),
            model.n_disturbances()
        ),
        (2, 1, 1)
    );
    assert_eq!(
        model.metadata().output_names,
        ["body_accel_mps2", "susp_travel_m"]
    );
    assert_eq!(model.metadata().control_names, ["force_N"]);
    assert_eq!(model.metadata().disturbance_names, ["road_m"]);
    let stored = model
        .fit_report()
        .expect("the file keeps the fit report")
        .clone();
    assert_eq!(
        stored,
        fit_report(&report),
        "the printed and the stored fit reports differ"
    );

    // The stored coefficients reproduce the reported residual RMS on the sample data.
    let (header, cols) = sample_columns();
    let col = |name: &str| &cols[header.iter().position(|h| h == name).unwrap()];
    let mat = |names: &[&str]| Mat::from_fn(400, names.len(), |k, j| col(names[j])[k]);
    let (y, u, d) = (
        mat(&["body_accel_mps2", "susp_travel_m"]),
        mat(&["force_N"]),
        mat(&["road_m"]),
    );
    let pred = model
        .predict(&Segment::new(u.as_ref(), y.as_ref()).with_disturbances(d.as_ref()))
        .unwrap();
    for a in 0..2 {
        let rss: f64 = (8..400).map(|k| (y[(k, a)] - pred[(k, a)]).powi(2)).sum();
        let rms = (rss / 392.0).sqrt();
        let want = stored.residual_rms[a];
        assert!(
            (rms - want).abs() <= 1e-9 * want,
            "output {a}: RMS {rms} from the file, {want} reported"
        );
    }
}

#[test]
fn order_and_structure_options_reach_the_model() {
    let dir = tempdir();
    let out = ok(&ridectl(
        &["identify", "--order", "4", "--out", "m4.json"],
        dir.path(),
    ));
    assert!(out.contains("model written to m4.json"), "{out}");
    let model: ArxModel =
        serde_json::from_str(&std::fs::read_to_string(dir.path().join("m4.json")).unwrap())
            .unwrap();
    assert_eq!(model.order(), 4);
    assert_eq!(model.fit_report().unwrap().n_regressors, 2 + 4 * 4);

    let n_reg = |args: &[&str]| {
        let mut all = vec!["identify"];
        all.extend_from_slice(args);
        fit_report(&json_report(&all, dir.path())).n_regressors
    };
    assert_eq!(n_reg(&["--no-direct-feedthrough"]), 33);
    assert_eq!(n_reg(&["--no-direct-disturbance"]), 33);
    assert_eq!(
        n_reg(&["--no-direct-feedthrough", "--no-direct-disturbance"]),
        32
    );
    let sample = sample_path();
    let sample = sample.to_str().unwrap();
    // With --data there are no disturbances unless named: an implicit-disturbance model.
    assert_eq!(
        n_reg(&[
            "--data",
            sample,
            "--outputs",
            OUTPUTS,
            "--inputs",
            "force_N"
        ]),
        1 + 8 * 3
    );

    let qr = fit_report(&json_report(&["identify", "--method", "qr"], dir.path()));
    assert_eq!(serde_json::to_value(qr.solver).unwrap(), "col-piv-qr");
    let auto = fit_report(&json_report(&["identify"], dir.path()));
    assert_eq!(serde_json::to_value(auto.solver).unwrap(), "gram-cholesky");
    for a in 0..2 {
        assert!(
            (qr.fit[a] - auto.fit[a]).abs() < 1e-9,
            "QR {:?} vs Gram {:?}",
            qr.fit,
            auto.fit
        );
    }

    let ridge = fit_report(&json_report(&["identify", "--ridge", "1e-3"], dir.path()));
    assert_eq!(ridge.ridge, 1e-3);
    assert!(
        ridge.fit[0] < auto.fit[0],
        "a ridge must cost some fit: {:?} vs {:?}",
        ridge.fit,
        auto.fit
    );

    let centred = json_report(
        &["identify", "--remove-mean", "--out", "mean.json"],
        dir.path(),
    );
    assert_eq!(centred["remove_mean"], true);
    let model: ArxModel =
        serde_json::from_str(&std::fs::read_to_string(dir.path().join("mean.json")).unwrap())
            .unwrap();
    assert!(
        model.offset().iter().any(|&c| c != 0.0),
        "mean removal gives an offset: {:?}",
        model.offset()
    );
}

#[test]
fn the_sample_file_on_disk_gives_the_embedded_result() {
    let dir = tempdir();
    let embedded = fit_report(&json_report(&["identify"], dir.path()));
    let sample = sample_path();
    let args = [
        "identify",
        "--data",
        sample.to_str().unwrap(),
        "--outputs",
        OUTPUTS,
        "--inputs",
        "force_N",
        "--disturbances",
        "road_m",
    ];
    let report = json_report(&args, dir.path());
    assert_eq!(fit_report(&report), embedded);
    assert!(
        report["source"]
            .as_str()
            .unwrap()
            .ends_with("quarter_car_id.csv")
    );
}

#[test]
fn the_committed_sample_is_what_the_generator_makes() {
    assert!(
        make_sample_data::generate() == sample_text(),
        "data/quarter_car_id.csv differs from `cargo run -p ridectl-cli --example make_sample_data`; \
         regenerate it or fix the generator"
    );
}

#[test]
fn bom_and_crlf_give_the_same_model() {
    let dir = tempdir();
    let crlf = format!("\u{feff}{}", sample_text().replace('\n', "\r\n"));
    std::fs::write(dir.path().join("crlf.csv"), crlf).unwrap();
    let args = [
        "identify",
        "--data",
        "crlf.csv",
        "--outputs",
        OUTPUTS,
        "--inputs",
        "force_N",
        "--disturbances",
        "road_m",
    ];
    let report = fit_report(&json_report(&args, dir.path()));
    assert_eq!(report, fit_report(&json_report(&["identify"], dir.path())));
}

#[test]
fn a_segment_column_splits_the_rows_into_experiments() {
    let dir = tempdir();
    let mut csv = String::new();
    for (i, line) in sample_text().lines().enumerate() {
        let run = match i {
            0 => "run",
            1..=200 => "a",
            _ => "b",
        };
        csv.push_str(&format!("{run},{line}\n"));
    }
    std::fs::write(dir.path().join("runs.csv"), csv).unwrap();
    let base = [
        "identify",
        "--data",
        "runs.csv",
        "--outputs",
        OUTPUTS,
        "--inputs",
        "force_N",
        "--disturbances",
        "road_m",
    ];
    let whole = json_report(&base, dir.path());
    assert_eq!(fit_report(&whole).windows, 392);
    let mut split_args = base.to_vec();
    split_args.extend_from_slice(&["--segment-column", "run"]);
    let split = json_report(&split_args, dir.path());
    assert_eq!(split["experiments"], 2);
    assert_eq!(
        fit_report(&split).windows,
        2 * (200 - 8),
        "no window may straddle the two runs"
    );
}

#[test]
fn noise_free_data_at_a_high_order_gives_the_minimum_norm_solution() {
    // y(k) = 0.5 y(k−1) + 0.2 u(k) + u(k−1): first order, identified at order 3, so two
    // lagged outputs are exact combinations of the other regressors (rank 5 of 7).
    let mut state: u64 = 12345;
    let mut next = || {
        state = state
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((state >> 11) as f64 / (1u64 << 53) as f64) - 0.5
    };
    let u: Vec<f64> = (0..200).map(|_| next()).collect();
    let mut y = vec![0.0; 200];
    for k in 0..200 {
        y[k] = 0.2 * u[k]
            + if k > 0 {
                0.5 * y[k - 1] + u[k - 1]
            } else {
                0.0
            };
    }
    let mut csv = String::from("u,y\n");
    for k in 0..200 {
        csv.push_str(&format!("{},{}\n", u[k], y[k]));
    }
    let dir = tempdir();
    std::fs::write(dir.path().join("exact.csv"), csv).unwrap();
    let args = [
        "identify",
        "--data",
        "exact.csv",
        "--outputs",
        "y",
        "--inputs",
        "u",
        "--order",
        "3",
    ];
    let text = ok(&ridectl(&args, dir.path()));
    assert!(
        text.contains("rank 5 of 7: minimum-norm solution"),
        "{text}"
    );
    assert!(text.contains("complete-orthogonal"), "{text}");
    assert_eq!(text_fits(&text, &["y"]), [1.0], "{text}");
}

/// A bad-input case: the file to write (None: leave it missing), extra arguments, and
/// substrings the error message must hold.
struct Case {
    name: &'static str,
    file: Option<Vec<u8>>,
    args: Vec<String>,
    expect: Vec<String>,
}

/// The sample with the cell of data row `row` (0-based; on line `row + 2`), field `field`
/// (1-based) replaced by `text`.
fn with_cell(row: usize, field: usize, text: &str) -> Vec<u8> {
    let mut out = String::new();
    for (i, line) in sample_text().lines().enumerate() {
        if i == row + 1 {
            let mut cells: Vec<&str> = line.split(',').collect();
            cells[field - 1] = text;
            out.push_str(&cells.join(","));
        } else {
            out.push_str(line);
        }
        out.push('\n');
    }
    out.into_bytes()
}

/// The sample with line `line` (1-based) replaced by the bytes `text`.
fn with_line(line: usize, text: &[u8]) -> Vec<u8> {
    let mut out = Vec::new();
    for (i, l) in sample_text().lines().enumerate() {
        out.extend_from_slice(if i + 1 == line { text } else { l.as_bytes() });
        out.push(b'\n');
    }
    out
}

/// The sample with every value of field `field` (1-based) set by `f(row, old)`.
fn with_column(field: usize, f: impl Fn(usize, &str) -> String) -> Vec<u8> {
    let mut out = String::new();
    for (i, line) in sample_text().lines().enumerate() {
        if i == 0 {
            out.push_str(line);
        } else {
            let mut cells: Vec<String> = line.split(',').map(str::to_owned).collect();
            cells[field - 1] = f(i - 1, &cells[field - 1]);
            out.push_str(&cells.join(","));
        }
        out.push('\n');
    }
    out.into_bytes()
}

/// `bytes` with `\r\n` line ends and a byte-order mark.
fn crlf_bom(bytes: Vec<u8>) -> Vec<u8> {
    let text = String::from_utf8(bytes).unwrap().replace('\n', "\r\n");
    [b"\xEF\xBB\xBF".as_slice(), text.as_bytes()].concat()
}

fn head(lines: usize) -> Vec<u8> {
    sample_text()
        .lines()
        .take(lines)
        .map(|l| format!("{l}\n"))
        .collect::<String>()
        .into_bytes()
}

fn strings(v: &[&str]) -> Vec<String> {
    v.iter().map(|&s| s.to_owned()).collect()
}

/// Default column arguments, used unless a case gives its own.
fn std_args(file: &str) -> Vec<String> {
    strings(&[
        "--data",
        file,
        "--outputs",
        OUTPUTS,
        "--inputs",
        "force_N",
        "--disturbances",
        "road_m",
    ])
}

/// A case on `{name}.csv` with the default columns and `extra` arguments; the message
/// must also name the file.
fn case(name: &'static str, file: Option<Vec<u8>>, extra: &[&str], expect: &[&str]) -> Case {
    let fname = format!("{name}.csv");
    let mut args = strings(&["identify"]);
    args.extend(std_args(&fname));
    args.extend(strings(extra));
    let mut expect = strings(expect);
    expect.push(fname);
    Case {
        name,
        file,
        args,
        expect,
    }
}

/// A case with its own arguments, `{file}` standing for `{name}.csv`.
fn custom(name: &'static str, file: Option<Vec<u8>>, args: &[&str], expect: &[&str]) -> Case {
    Case {
        name,
        file,
        args: args
            .iter()
            .map(|a| a.replace("{file}", &format!("{name}.csv")))
            .collect(),
        expect: strings(expect),
    }
}

/// The file itself: missing, empty, a header without data.
fn file_cases() -> Vec<Case> {
    vec![
        case("missing", None, &[], &["cannot read"]),
        case("empty", Some(Vec::new()), &[], &["empty"]),
        case("blank", Some(b"\n \n\r\n".to_vec()), &[], &["empty"]),
        case("header_only", Some(head(1)), &[], &["no data rows"]),
        case(
            "header_only_crlf_bom",
            Some(b"\xEF\xBB\xBFa,b\r\n".to_vec()),
            &[],
            &["no data rows"],
        ),
    ]
}

/// Columns named by an option that the header lacks.
fn column_cases() -> Vec<Case> {
    vec![
        case(
            "unknown_output",
            Some(head(401)),
            &["--outputs", "body_accel"],
            &["\"body_accel\"", "--outputs", "time_s, force_N, road_m"],
        ),
        case(
            "unknown_input",
            Some(head(401)),
            &["--inputs", "Force_N"],
            &["\"Force_N\"", "--inputs", "force_N"],
        ),
        case(
            "unknown_disturbance",
            Some(head(401)),
            &["--disturbances", "road"],
            &["\"road\"", "--disturbances"],
        ),
        case(
            "unknown_segment",
            Some(head(401)),
            &["--segment-column", "run"],
            &["\"run\"", "--segment-column"],
        ),
    ]
}

/// Cells that are not finite numbers, each located by file, line and field.
fn cell_cases() -> Vec<Case> {
    vec![
        case(
            "non_numeric",
            Some(with_cell(3, 4, "abc")),
            &[],
            &["non_numeric.csv:5:4:", "\"abc\"", "body_accel_mps2"],
        ),
        case(
            "decimal_comma",
            Some(with_cell(10, 2, "\"12,5\"")),
            &[],
            &["decimal_comma.csv:12:2:", "\"12,5\"", "force_N"],
        ),
        case(
            "nul_byte",
            Some(with_cell(30, 3, "0.1\0")),
            &[],
            &["nul_byte.csv:32:3:", "road_m"],
        ),
        case(
            "crlf_bom_non_numeric",
            Some(crlf_bom(with_cell(6, 5, "1.0.0"))),
            &[],
            &[
                "crlf_bom_non_numeric.csv:8:5:",
                "\"1.0.0\"",
                "susp_travel_m",
            ],
        ),
        case(
            "nan",
            Some(with_cell(7, 2, "NaN")),
            &[],
            &["nan.csv:9:2:", "\"NaN\"", "not a finite number"],
        ),
        case(
            "inf",
            Some(with_cell(50, 5, "inf")),
            &[],
            &["inf.csv:52:5:", "\"inf\"", "susp_travel_m"],
        ),
        case(
            "minus_infinity",
            Some(with_cell(399, 3, "-infinity")),
            &[],
            &["minus_infinity.csv:401:3:", "not a finite number"],
        ),
        case(
            "overflow",
            Some(with_cell(0, 4, "1e400")),
            &[],
            &["overflow.csv:2:4:", "\"1e400\"", "not a finite number"],
        ),
        case(
            "empty_cell",
            Some(with_cell(100, 2, "")),
            &[],
            &["empty_cell.csv:102:2:", "empty cell", "force_N"],
        ),
    ]
}

/// Ragged rows, too few rows, bytes that are not UTF-8, a header naming a column twice.
fn shape_cases() -> Vec<Case> {
    let header_dup = sample_text()
        .replacen("unsprung_vel_mps", "body_accel_mps2", 1)
        .into_bytes();
    vec![
        case(
            "ragged_short",
            Some(with_line(12, b"0.10,1.0,0.0,0.0")),
            &[],
            &["ragged_short.csv:12:", "4 fields", "header has 6"],
        ),
        case(
            "ragged_long",
            Some(with_line(300, b"2.98,1,2,3,4,5,6")),
            &[],
            &["ragged_long.csv:300:", "7 fields"],
        ),
        case(
            "one_row",
            Some(head(2)),
            &[],
            &["too few data rows", "order 8"],
        ),
        case(
            "too_short",
            Some(head(31)),
            &[],
            &["too few data rows", "30 rows", "34 unknowns"],
        ),
        case(
            "order_too_high",
            Some(head(401)),
            &["--order", "80"],
            &["too few data rows", "order 80"],
        ),
        case(
            "not_utf8",
            Some(with_line(20, b"0.18,1\xFF,0,0,0,0")),
            &[],
            &["not_utf8.csv:20:", "UTF-8"],
        ),
        case(
            "duplicate_header",
            Some(header_dup),
            &[],
            &[
                "duplicate_header.csv:1:",
                "\"body_accel_mps2\"",
                "more than once",
            ],
        ),
    ]
}

/// Columns that are not persistently exciting.
fn excitation_cases() -> Vec<Case> {
    vec![
        case(
            "zero_force",
            Some(with_column(2, |_, _| "0".to_owned())),
            &[],
            &["not persistently exciting", "force_N"],
        ),
        case(
            "constant_road",
            Some(with_column(3, |_, _| "0.01".to_owned())),
            &["--no-direct-feedthrough"],
            &["not persistently exciting", "road_m"],
        ),
    ]
}

/// Column selections that contradict themselves, and a directory as the data.
fn selection_cases() -> Vec<Case> {
    vec![
        custom(
            "two_roles",
            Some(head(401)),
            &[
                "identify",
                "--data",
                "{file}",
                "--outputs",
                OUTPUTS,
                "--inputs",
                "force_N",
                "--disturbances",
                "force_N",
            ],
            &["\"force_N\"", "selected twice"],
        ),
        custom(
            "same_output_twice",
            Some(head(401)),
            &[
                "identify",
                "--data",
                "{file}",
                "--outputs",
                "susp_travel_m,susp_travel_m",
                "--inputs",
                "force_N",
            ],
            &["\"susp_travel_m\"", "selected twice"],
        ),
        custom(
            "empty_name",
            Some(head(401)),
            &[
                "identify",
                "--data",
                "{file}",
                "--outputs",
                "susp_travel_m,",
                "--inputs",
                "force_N",
            ],
            &["--outputs", "empty column name"],
        ),
        custom(
            "no_outputs",
            Some(head(401)),
            &["identify", "--data", "{file}", "--inputs", "force_N"],
            &["--outputs"],
        ),
        custom(
            "directory",
            None,
            &[
                "identify",
                "--data",
                ".",
                "--outputs",
                OUTPUTS,
                "--inputs",
                "force_N",
            ],
            &["cannot read ."],
        ),
    ]
}

/// Option values the identification rejects.
fn option_cases() -> Vec<Case> {
    vec![
        custom(
            "order_zero",
            None,
            &["identify", "--order", "0"],
            &["--order"],
        ),
        custom(
            "negative_ridge",
            None,
            &["identify", "--ridge", "-1"],
            &["--ridge", "≥ 0"],
        ),
        custom(
            "nan_ridge",
            None,
            &["identify", "--ridge", "NaN"],
            &["--ridge"],
        ),
        custom(
            "unknown_method",
            None,
            &["identify", "--method", "svd"],
            &["--method", "svd"],
        ),
    ]
}

/// Every bad-input case, in order.
fn corpus() -> Vec<Case> {
    [
        file_cases(),
        column_cases(),
        cell_cases(),
        shape_cases(),
        excitation_cases(),
        selection_cases(),
        option_cases(),
    ]
    .into_iter()
    .flatten()
    .collect()
}

#[test]
fn bad_inputs_exit_2_with_a_located_message_and_leave_no_file() {
    let cases = corpus();
    assert!(
        cases.len() >= 30,
        "the corpus shrank to {} cases",
        cases.len()
    );
    let mut failures = Vec::new();
    for case in cases {
        let dir = tempdir();
        if let Some(bytes) = &case.file {
            std::fs::write(dir.path().join(format!("{}.csv", case.name)), bytes).unwrap();
        }
        let before = files_in(dir.path());
        let mut args = case.args.clone();
        args.extend(strings(&["--out", "model.json"]));
        let argv: Vec<&str> = args.iter().map(String::as_str).collect();
        let out = ridectl(&argv, dir.path());
        let err = stderr(&out);
        println!(
            "{}: exit {:?}: {}",
            case.name,
            out.status.code(),
            err.trim_end()
        );
        let mut problems = Vec::new();
        if out.status.code() != Some(2) {
            problems.push(format!("exit code {:?}, expected 2", out.status.code()));
        }
        if !err.starts_with("error: ") {
            problems.push("stderr does not start with \"error: \"".to_owned());
        }
        if err.contains("panicked") {
            problems.push("it panicked".to_owned());
        }
        for want in &case.expect {
            if !err.contains(want.as_str()) {
                problems.push(format!("message lacks {want:?}"));
            }
        }
        if !stdout(&out).is_empty() {
            problems.push(format!("stdout is not empty: {}", stdout(&out)));
        }
        if files_in(dir.path()) != before {
            problems.push(format!(
                "files changed: {:?} -> {:?}",
                before,
                files_in(dir.path())
            ));
        }
        if !problems.is_empty() {
            failures.push(format!(
                "{}: {}\n  stderr: {}",
                case.name,
                problems.join("; "),
                err.trim_end()
            ));
        }
    }
    assert!(
        failures.is_empty(),
        "{} bad-input case(s) failed:\n{}",
        failures.len(),
        failures.join("\n")
    );
}

#[test]
fn a_failed_run_leaves_an_existing_model_file_untouched() {
    let dir = tempdir();
    std::fs::write(dir.path().join("model.json"), "previous model").unwrap();
    std::fs::write(dir.path().join("bad.csv"), with_cell(5, 2, "x")).unwrap();
    let args = [
        "identify",
        "--data",
        "bad.csv",
        "--outputs",
        OUTPUTS,
        "--inputs",
        "force_N",
        "--out",
        "model.json",
    ];
    let out = ridectl(&args, dir.path());
    assert_eq!(out.status.code(), Some(2), "{}", stderr(&out));
    assert_eq!(
        std::fs::read_to_string(dir.path().join("model.json")).unwrap(),
        "previous model"
    );
    assert_eq!(files_in(dir.path()), ["bad.csv", "model.json"]);
    // A successful run replaces it.
    ok(&ridectl(&["identify", "--out", "model.json"], dir.path()));
    let text = std::fs::read_to_string(dir.path().join("model.json")).unwrap();
    serde_json::from_str::<ArxModel>(&text).expect("the new model replaced the old file");
}

#[test]
fn an_unwritable_output_exits_1_and_leaves_no_file() {
    let dir = tempdir();
    let out = ridectl(&["identify", "--out", "no/such/dir/model.json"], dir.path());
    assert_eq!(out.status.code(), Some(1), "{}", stderr(&out));
    assert!(
        stderr(&out).contains("no/such/dir/model.json"),
        "{}",
        stderr(&out)
    );
    assert!(files_in(dir.path()).is_empty());

    // An output path that is a directory is the user's input (issue 21): exit 2, named.
    std::fs::create_dir(dir.path().join("model.json")).unwrap();
    let out = ridectl(&["identify", "--out", "model.json"], dir.path());
    assert_eq!(out.status.code(), Some(2), "{}", stderr(&out));
    assert!(stderr(&out).contains("is a directory"), "{}", stderr(&out));
    assert_eq!(
        files_in(dir.path()),
        ["model.json"],
        "no temporary file may be left"
    );
    assert!(dir.path().join("model.json").is_dir());
}
