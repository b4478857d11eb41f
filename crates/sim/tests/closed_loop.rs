//! Closed-loop runs through the library: the sensor imperfections reach the controller
//! (and only the controller), and the user's identification data file reproduces the
//! simulated identification exactly.

use sim::config::{ControllerKind, Experiment};
use sim::identification::{simulate, write_csv};
use sim::run::{RunSpec, run};
use sim::setup::Setup;
use sim::sweep::trace_metrics;
use std::path::Path;

fn exp(text: &str) -> Experiment {
    Experiment::from_toml_str(text, "test", Path::new(".")).unwrap()
}

fn j_y(setup: &Setup, c: ControllerKind) -> (f64, Vec<f64>) {
    let spec = RunSpec {
        road_name: "sine".into(),
        road: setup.roads["sine"].clone(),
        speed_kmh: 50.0,
        controller: c,
    };
    let t = run(setup, &spec).unwrap();
    (trace_metrics(setup, &t).unwrap().j_y, t.outputs)
}

const BASE: &str =
    "[sweep]\nroads = [\"sine\"]\nspeeds_kmh = [50]\ncontrollers = [\"gpc-preview\"]\n";

#[test]
fn sensor_imperfections_reach_the_controller_only() {
    let clean = Setup::new(exp(BASE)).unwrap();
    let noisy = Setup::new(exp(&format!(
        "{BASE}[sensors]\nnoise_std = [0.05, 0.2, 0.2]\nbias = [0.0, 0.5, 0.0]\nlatency_steps = 2\nroad_noise_std_m = 0.002\nseed = 5\n"
    )))
    .unwrap();
    // The open loop ignores its sensors: bit-identical response.
    assert_eq!(
        j_y(&clean, ControllerKind::Passive),
        j_y(&noisy, ControllerKind::Passive)
    );
    let (jc, _) = j_y(&clean, ControllerKind::GpcPreview);
    let (jn, yn) = j_y(&noisy, ControllerKind::GpcPreview);
    assert!(jn != jc, "imperfect sensors changed nothing");
    // The trace records true outputs, not measurements; the run is reproducible.
    let (jn2, yn2) = j_y(&noisy, ControllerKind::GpcPreview);
    assert_eq!((jn, &yn), (jn2, &yn2));
    // A 20 ms latency alone does not undo the control (Ĵ_y ≈ 0.44 against 0.50 without);
    // sensor noise does: the report's R = 1e-7 is a high-gain law and turns 0.05 g and
    // 0.2° of noise into forces at the actuator limit.
    let (jo, _) = j_y(&clean, ControllerKind::Passive);
    let late = Setup::new(exp(&format!("{BASE}[sensors]\nlatency_steps = 2\n"))).unwrap();
    let (jl, _) = j_y(&late, ControllerKind::GpcPreview);
    assert!(jl < 0.6 * jo, "latency: GPC {jl} vs open loop {jo}");
    assert!(jn > jo, "noise: GPC {jn} vs open loop {jo}");
}

#[test]
fn identification_data_file_reproduces_the_simulated_identification() {
    let e = exp(BASE);
    let simulated = Setup::new(e.clone()).unwrap();
    let d = tempfile::tempdir().unwrap();
    let v = &simulated.vehicle;
    let road = sim::roads::builtin("perryman3").unwrap();
    let data = simulate(&e, v, &road).unwrap();
    let file = d.path().join("id.csv");
    write_csv(&data, &file).unwrap();
    let from_file = Setup::new(exp(&format!(
        "{BASE}[identification]\ndata_file = \"{}\"\n",
        file.display()
    )))
    .unwrap();
    let (a, b) = (
        simulated.models.as_ref().unwrap(),
        from_file.models.as_ref().unwrap(),
    );
    // The CSV holds shortest round-trip floats: the fits are bit-identical.
    assert_eq!(a.data.u, b.data.u);
    assert_eq!(a.data.y, b.data.y);
    assert_eq!(a.with_disturbance.beta(0), b.with_disturbance.beta(0));
    assert_eq!(a.implicit.alpha(1), b.implicit.alpha(1));
    assert_eq!(
        j_y(&simulated, ControllerKind::GpcPreview),
        j_y(&from_file, ControllerKind::GpcPreview)
    );

    // A bad cell is named by line and column.
    std::fs::write(
        d.path().join("bad.csv"),
        std::fs::read_to_string(&file)
            .unwrap()
            .replacen("\n", "\nx,", 2)
            .replacen("\nx,", "\n", 1),
    )
    .unwrap();
    let err = Setup::new(exp(&format!(
        "{BASE}[identification]\ndata_file = \"{}\"\n",
        d.path().join("bad.csv").display()
    )))
    .unwrap_err()
    .to_string();
    assert!(err.contains("line 3"), "{err}");
}
