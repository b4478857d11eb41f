//! End-to-end tests of `ridectl sweep`, `run`, `merge`, `roads`, `damper` and `presets`:
//! physical sense of a short sweep, determinism across thread counts and shards, resume,
//! and bad experiment and road files (exit code 2, the field or line named, the output
//! directory untouched).

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn ridectl(args: &[&str], cwd: &Path) -> Output {
    Command::new(env!("CARGO_BIN_EXE_ridectl"))
        .args(args)
        .current_dir(cwd)
        .output()
        .expect("the ridectl binary runs")
}

fn ok(o: &Output) {
    assert!(
        o.status.success(),
        "exit {:?}\nstdout:\n{}\nstderr:\n{}",
        o.status.code(),
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    );
}

/// Three speeds on the Sine and Curb roads with explicit and preview GPC.
const SHORT: &str = r#"
name = "short"
[sweep]
roads = ["sine", "curb"]
speeds_kmh = [20, 50, 72]
controllers = ["gpc-explicit", "gpc-preview"]
log_speeds_kmh = [50]
"#;

fn write_exp(dir: &Path, text: &str) -> PathBuf {
    let p = dir.join("exp.toml");
    std::fs::write(&p, text).unwrap();
    p
}

/// Every file under `dir` (relative path → bytes).
fn files(dir: &Path) -> BTreeMap<String, Vec<u8>> {
    let mut out = BTreeMap::new();
    let mut stack = vec![dir.to_owned()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                stack.push(p);
            } else {
                let rel = p.strip_prefix(dir).unwrap().display().to_string();
                out.insert(rel, std::fs::read(&p).unwrap());
            }
        }
    }
    out
}

struct Row {
    road: String,
    speed: f64,
    controller: String,
    cells: BTreeMap<String, String>,
}

fn summary(dir: &Path) -> Vec<Row> {
    let text = std::fs::read_to_string(dir.join("summary.csv")).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    lines
        .map(|l| {
            let c: Vec<&str> = l.split(',').collect();
            let cells: BTreeMap<String, String> = header
                .iter()
                .zip(&c)
                .map(|(h, v)| ((*h).to_owned(), (*v).to_owned()))
                .collect();
            Row {
                road: c[0].to_owned(),
                speed: c[1].parse().unwrap(),
                controller: c[2].to_owned(),
                cells,
            }
        })
        .collect()
}

fn value(rows: &[Row], road: &str, speed: f64, controller: &str, col: &str) -> f64 {
    rows.iter()
        .find(|r| r.road == road && r.speed == speed && r.controller == controller)
        .unwrap_or_else(|| panic!("no row {road} {speed} {controller}"))
        .cells[col]
        .parse()
        .unwrap()
}

#[test]
fn short_sweep_makes_physical_sense_and_writes_every_output() {
    let d = tempfile::tempdir().unwrap();
    let exp = write_exp(d.path(), SHORT);
    let o = ridectl(
        &["sweep", "-c", exp.to_str().unwrap(), "-o", "out", "-q"],
        d.path(),
    );
    ok(&o);
    let out = d.path().join("out");
    let rows = summary(&out);
    // 2 roads × 3 speeds × (open loop + 2 controllers).
    assert_eq!(rows.len(), 18);
    // GPC below the open loop on Sine at 50 km/h (near the pitch resonance).
    for c in ["gpc-explicit", "gpc-preview"] {
        let j = value(&rows, "sine", 50.0, c, "j_y_hat");
        assert!(j < 0.9, "{c}: Ĵ_y = {j}");
    }
    assert_eq!(value(&rows, "sine", 50.0, "passive", "j_y_hat"), 1.0);
    // The open loop applies no actuator force.
    assert_eq!(value(&rows, "curb", 72.0, "passive", "peak_force_n"), 0.0);
    // Preview knows the curb is coming; explicit (holding the last measured height, the
    // right guess once the wheel is up the curb) learns it one sample late. Preview's peak
    // force is never more than 5 % above explicit's (with the old `zero` convention
    // explicit fought a predicted drop and preview's peak was below it everywhere).
    for v in [20.0, 50.0, 72.0] {
        let pe = value(&rows, "curb", v, "gpc-explicit", "peak_force_n");
        let pp = value(&rows, "curb", v, "gpc-preview", "peak_force_n");
        assert!(
            pp < 1.05 * pe,
            "{v} km/h: preview {pp} N vs explicit {pe} N"
        );
    }
    // Effectiveness follows from its definition (docs/design.md §13.1).
    let j = value(&rows, "sine", 50.0, "gpc-preview", "j_y_hat");
    let f = value(&rows, "sine", 50.0, "gpc-preview", "rms_force_n");
    let e = value(&rows, "sine", 50.0, "gpc-preview", "e_force_per_n");
    assert!((e - (1.0 - j) / f).abs() <= 1e-12 * e.abs());
    // Step count: 150 m at 50 km/h and 0.01 s.
    let steps = value(&rows, "sine", 50.0, "passive", "steps");
    assert_eq!(steps, (150.0 / (50.0 / 3.6) / 0.01f64).ceil());

    let all = files(&out);
    for f in [
        "summary.json",
        "log.mcap",
        "identification/implicit.json",
        "identification/with_road.json",
        "plots/sine_normalised_response.svg",
        "plots/curb_actuator_force.svg",
        "plots/sine_panel.svg",
        "plots/sine_50kmh_pitch.svg",
        "points/curb_72kmh.json",
    ] {
        assert!(all.contains_key(f), "missing {f}; have {:?}", all.keys());
    }
    assert!(
        !all.keys().any(|k| k.contains(".part")),
        "temporary file left"
    );
    let json: serde_json::Value =
        serde_json::from_slice(&all["summary.json"]).expect("summary.json parses");
    assert_eq!(json["format"], "ridectl.summary");
    assert_eq!(json["rows"].as_array().unwrap().len(), 18);
    assert_eq!(json["ride_limited_speed"].as_array().unwrap().len(), 6);
    // Issue 18: the 6 W limit at the driver and at the CG, the 2.5 g obstacle limit, the
    // contact metrics per corner and their plots.
    let limit = &json["ride_limited_speed"][0];
    for k in ["speed_kmh", "status", "cg_speed_kmh", "cg_status"] {
        assert!(
            limit.get(k).is_some(),
            "ride_limited_speed lacks {k}: {limit}"
        );
    }
    assert_eq!(json["obstacle_limited_speed"].as_array().unwrap().len(), 6);
    let row = &json["rows"][0];
    assert_eq!(row["corners"].as_array().unwrap().len(), 4);
    for k in [
        "absorbed_power_cg_w",
        "peak_driver_accel_mps2",
        "stop_contact_fraction",
        "peak_stop_force_n",
        "lift_off_fraction",
        "rms_driver_accel_mps2",
    ] {
        assert!(row[k].is_number(), "row lacks {k}: {row}");
    }
    for f in [
        "plots/sine_absorbed_power.svg",
        "plots/curb_stop_contact.svg",
    ] {
        assert!(all.contains_key(f), "missing {f}");
    }
}

/// `-j 100000` is clamped to 4 threads per core with a warning (it was accepted as is), and
/// the sweep still runs; a non-number is refused by the parser (exit 2).
#[test]
fn thread_counts_are_clamped_with_a_warning() {
    let d = tempfile::tempdir().unwrap();
    let exp = write_exp(d.path(), SHORT);
    let e = exp.to_str().unwrap();
    let o = ridectl(
        &[
            "sweep", "-c", e, "-o", "out", "-j", "100000", "-q", "--speeds", "50",
        ],
        d.path(),
    );
    ok(&o);
    let err = String::from_utf8_lossy(&o.stderr);
    let max = 4 * std::thread::available_parallelism().map_or(1, std::num::NonZero::get);
    assert!(
        err.contains(&format!("warning: -j 100000 is more than {max}")),
        "{err}"
    );
    let bad = ridectl(&["sweep", "-c", e, "-j", "many"], d.path());
    assert_eq!(bad.status.code(), Some(2));
}

/// An output file's path that is a directory is the user's input: exit 2 naming it (it
/// was exit 1 with an internal-looking message).
#[test]
fn an_output_path_that_is_a_directory_exits_2() {
    let d = tempfile::tempdir().unwrap();
    let exp = write_exp(d.path(), SHORT);
    std::fs::create_dir_all(d.path().join("out/summary.csv")).unwrap();
    let o = ridectl(
        &[
            "sweep",
            "-c",
            exp.to_str().unwrap(),
            "-o",
            "out",
            "-q",
            "--speeds",
            "50",
        ],
        d.path(),
    );
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("summary.csv: is a directory"), "{err}");
}

#[test]
fn results_do_not_depend_on_threads_or_shards() {
    let d = tempfile::tempdir().unwrap();
    let exp = write_exp(d.path(), SHORT);
    let e = exp.to_str().unwrap();
    ok(&ridectl(
        &["sweep", "-c", e, "-o", "one", "-j", "1", "-q"],
        d.path(),
    ));
    ok(&ridectl(
        &["sweep", "-c", e, "-o", "two", "-j", "2", "-q"],
        d.path(),
    ));
    let one = files(&d.path().join("one"));
    let two = files(&d.path().join("two"));
    assert_eq!(
        one.keys().collect::<Vec<_>>(),
        two.keys().collect::<Vec<_>>()
    );
    for (k, v) in &one {
        assert!(v == &two[k], "{k} differs between 1 and 2 threads");
    }

    ok(&ridectl(
        &["sweep", "-c", e, "-o", "s1", "--shard", "1/2", "-q"],
        d.path(),
    ));
    ok(&ridectl(
        &["sweep", "-c", e, "-o", "s2", "--shard", "2/2", "-q"],
        d.path(),
    ));
    let s1 = summary(&d.path().join("s1")).len();
    let s2 = summary(&d.path().join("s2")).len();
    assert_eq!(s1 + s2, 18);
    assert!(s1 > 0 && s2 > 0);
    ok(&ridectl(&["merge", "s1", "s2", "-o", "merged"], d.path()));
    let merged = files(&d.path().join("merged"));
    for f in [
        "summary.csv",
        "summary.json",
        "log.mcap",
        "plots/sine_panel.svg",
    ] {
        assert!(
            merged[f] == one[f],
            "merged {f} differs from the whole sweep"
        );
    }
    // A missing shard is refused by name.
    let o = ridectl(&["merge", "s1", "-o", "partial"], d.path());
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("no shard holds"));
}

#[test]
fn resume_reuses_finished_points() {
    let d = tempfile::tempdir().unwrap();
    let exp = write_exp(d.path(), SHORT);
    let e = exp.to_str().unwrap();
    ok(&ridectl(&["sweep", "-c", e, "-o", "out", "-q"], d.path()));
    let before = files(&d.path().join("out"));
    // Tamper with one finished point: a resumed sweep must take it as it is.
    let p = d.path().join("out/points/curb_20kmh.json");
    let text = std::fs::read_to_string(&p).unwrap();
    let marked = text.replacen("\"steps\": ", "\"steps\": 1", 1);
    std::fs::write(&p, &marked).unwrap();
    ok(&ridectl(
        &["sweep", "-c", e, "-o", "out", "-q", "--resume"],
        d.path(),
    ));
    let csv = std::fs::read_to_string(d.path().join("out/summary.csv")).unwrap();
    assert_ne!(
        csv.as_bytes(),
        &before["summary.csv"][..],
        "the point was re-run"
    );
    // Without --resume every point is recomputed.
    ok(&ridectl(&["sweep", "-c", e, "-o", "out", "-q"], d.path()));
    assert_eq!(
        files(&d.path().join("out"))["summary.csv"],
        before["summary.csv"]
    );
}

fn assert_bad_input(d: &Path, args: &[&str], needle: &str) {
    let out = d.join("out");
    std::fs::create_dir_all(&out).unwrap();
    std::fs::write(out.join("keep.txt"), "untouched").unwrap();
    let before = files(&out);
    let o = ridectl(args, d);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
    assert!(err.contains(needle), "{args:?}: `{needle}` not in: {err}");
    assert_eq!(files(&out), before, "{args:?} touched the output directory");
}

#[test]
fn bad_experiment_and_road_files_exit_2_naming_the_problem() {
    let d = tempfile::tempdir().unwrap();
    let cases = [
        ("[sweep]\nspeed_kmh = [10]\n", "unknown field `speed_kmh`"),
        ("[sweep]\nspeeds_kmh = [10, -5]\n", "sweep.speeds_kmh[1]"),
        ("[gpc]\nq1 = [1.0, 2.0]\n", "gpc.q1"),
        ("[sweep]\ncontrollers = [\"lqr\"]\n", "lqr"),
        ("[vehicle]\nsubsteps = 0\n", "vehicle.substeps"),
        (
            "[identification]\namplitude_n = 0.0\n",
            "identification.amplitude_n",
        ),
        (
            "[sweep]\nroads = [\"mine\"]\n[[road]]\nname = \"mine\"\nfile = \"missing.csv\"\n",
            "missing.csv",
        ),
        ("[sweep\nroads = 1\n", "line 1"),
        ("[payload]\nat_s = 5.0\n", "payload.sprung_mass_kg"),
        ("[road_change]\nat_m = 10.0\n", "road_change"),
        ("[adaptive]\nforgetting = 1.5\n", "adaptive.forgetting"),
    ];
    for (text, needle) in cases {
        let exp = write_exp(d.path(), text);
        assert_bad_input(
            d.path(),
            &["sweep", "-c", exp.to_str().unwrap(), "-o", "out", "-q"],
            needle,
        );
    }
    // A road file with a NaN on line 4.
    std::fs::write(
        d.path().join("bad.csv"),
        "distance_m,left_m,right_m\n0,0,0\n1,0.01,0\n2,NaN,0\n3,0,0\n",
    )
    .unwrap();
    let exp = write_exp(
        d.path(),
        "[sweep]\nroads = [\"mine\"]\n[[road]]\nname = \"mine\"\nfile = \"bad.csv\"\n",
    );
    assert_bad_input(
        d.path(),
        &["sweep", "-c", exp.to_str().unwrap(), "-o", "out", "-q"],
        "bad.csv:4",
    );
    assert_bad_input(d.path(), &["roads", "show", "bad.csv"], "bad.csv:4");
    // A short road: the runs would drive off its end.
    std::fs::write(
        d.path().join("short.csv"),
        "distance_m,left_m\n0,0\n50,0.01\n",
    )
    .unwrap();
    let exp = write_exp(
        d.path(),
        "[sweep]\nroads = [\"s\"]\n[[road]]\nname = \"s\"\nfile = \"short.csv\"\n",
    );
    assert_bad_input(
        d.path(),
        &["sweep", "-c", exp.to_str().unwrap(), "-o", "out", "-q"],
        "50.0 m long",
    );
    // Bad command-line values.
    assert_bad_input(
        d.path(),
        &["sweep", "--speeds", "0", "-o", "out"],
        "sweep.speeds_kmh[0]",
    );
    assert_bad_input(
        d.path(),
        &["sweep", "--shard", "3/2", "-o", "out"],
        "--shard",
    );
    assert_bad_input(
        d.path(),
        &["sweep", "--controllers", "pid", "-o", "out"],
        "pid",
    );
    assert_bad_input(
        d.path(),
        &["sweep", "--match-response-to", "pid", "-o", "out"],
        "--match-response-to: unknown controller `pid`",
    );
    assert_bad_input(
        d.path(),
        &["sweep", "--match-response-to", "skyhook", "-o", "out"],
        "response_match.to",
    );
    assert_bad_input(
        d.path(),
        &[
            "sweep",
            "--match-response-to",
            "gpc-constrained",
            "-o",
            "out",
        ],
        "not in sweep.controllers",
    );
    assert_bad_input(d.path(), &["calibrate", "--target-kmh=-1"], "--target-kmh");
    assert_bad_input(
        d.path(),
        &["calibrate", "--target-kmh", "5"],
        "target_peak_kmh",
    );
}

#[test]
fn match_response_to_writes_the_chosen_weights() {
    let d = tempfile::tempdir().unwrap();
    let exp = write_exp(
        d.path(),
        "[sweep]\nroads = [\"sine\"]\nspeeds_kmh = [40]\nrun_length_m = 40\n\
         controllers = [\"gpc-implicit\", \"gpc-explicit\"]\nlog_speeds_kmh = []\n",
    );
    let o = ridectl(
        &[
            "sweep",
            "-c",
            exp.to_str().unwrap(),
            "-o",
            "out",
            "-q",
            "--match-response-to",
            "gpc-explicit",
        ],
        d.path(),
    );
    ok(&o);
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(stdout.contains("response match"), "{stdout}");
    let rows = summary(&d.path().join("out"));
    let ji = value(&rows, "sine", 40.0, "gpc-implicit", "j_y");
    let je = value(&rows, "sine", 40.0, "gpc-explicit", "j_y");
    assert!((ji / je - 1.0).abs() <= 0.02, "J_y {ji} vs {je}");
    let r1 = value(&rows, "sine", 40.0, "gpc-implicit", "r1_matched");
    assert!(r1 > 0.0 && r1.is_finite(), "r1_matched {r1}");
    assert!(d.path().join("out/plots/sine_matched_r1.svg").exists());
}

#[test]
fn run_roads_damper_and_presets_commands() {
    let d = tempfile::tempdir().unwrap();
    let o = ridectl(
        &[
            "run",
            "--speed",
            "40",
            "--road",
            "perryman3",
            "--controllers",
            "skyhook",
            "-o",
            "r",
        ],
        d.path(),
    );
    ok(&o);
    let rows = summary(&d.path().join("r"));
    assert_eq!(rows.len(), 2);
    assert!(value(&rows, "perryman3", 40.0, "skyhook", "j_y_hat") < 1.0);
    assert!(files(&d.path().join("r")).contains_key("plots/perryman3_40kmh_pitch.svg"));

    let o = ridectl(&["roads", "show", "perryman3"], d.path());
    ok(&o);
    let s = String::from_utf8_lossy(&o.stdout);
    assert!(s.contains("class E") && s.contains("250.00 m"), "{s}");

    let o = ridectl(
        &[
            "roads",
            "generate",
            "--iso8608",
            "C",
            "--length-m",
            "200",
            "--seed",
            "3",
            "-o",
            "c.csv",
        ],
        d.path(),
    );
    ok(&o);
    let o = ridectl(&["roads", "show", "c.csv"], d.path());
    ok(&o);
    assert!(String::from_utf8_lossy(&o.stdout).contains("left class C"));

    let o = ridectl(
        &["damper", "characterize", "--currents", "0,1.5", "-o", "dm"],
        d.path(),
    );
    ok(&o);
    let cycles = std::fs::read_to_string(d.path().join("dm/damper_cycles.csv")).unwrap();
    assert_eq!(cycles.lines().count(), 3);

    // Adaptive preview GPC through a payload step and a road change from class C to E.
    std::fs::write(
        d.path().join("adapt.toml"),
        "[sweep]\nroads = [\"c\"]\ncontrollers = [\"gpc-preview\"]\n\
         [[road]]\nname = \"c\"\niso8608_class = \"C\"\nlength_m = 300.0\n\
         [[road]]\nname = \"e\"\niso8608_class = \"E\"\nlength_m = 300.0\nseed = 2\n\
         [road_change]\nat_m = 80.0\nroad = \"e\"\n\
         [payload]\nat_s = 4.0\nsprung_mass_kg = 5500.0\n",
    )
    .unwrap();
    let o = ridectl(
        &[
            "run",
            "-c",
            "adapt.toml",
            "--speed",
            "40",
            "--adaptive",
            "-o",
            "ad",
        ],
        d.path(),
    );
    ok(&o);
    let rows = summary(&d.path().join("ad"));
    let j = value(&rows, "c", 40.0, "gpc-preview", "j_y_hat");
    assert!(j.is_finite() && j < 1.0, "adaptive Ĵ_y = {j}");

    let o = ridectl(&["presets"], d.path());
    ok(&o);
    let s = String::from_utf8_lossy(&o.stdout);
    assert!(s.contains("hmmwv-modified") && s.contains("gpc-preview") && s.contains("perryman3"));
}
