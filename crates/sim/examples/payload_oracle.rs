//! How fast must an adaptive controller be to match the heavy design after a payload step?
//!
//! The scenario of issue 9: the 7-DOF modified HMMWV, sprung mass 2210 → 5000 kg at 5 s,
//! Perryman 3 surrogate at 40 km/h, preview GPC. For each design weight R it prints J_y
//! after the step of the preview GPC identified offline on the light vehicle (kept after
//! the step), of the one identified offline on the heavy vehicle, and of an *oracle* that
//! runs the light design for τ seconds after the step and the heavy design from then on.
//! The oracle's J_y is assembled from the two runs' per-window objectives (J_y is a mean
//! over samples: `J = (n₁J₁ + n₂J₂)/(n₁ + n₂)`); it ignores the transient of the switch
//! itself, so it is a bound on what any scheme that needs τ seconds of post-step data can
//! reach, not a simulation of one.
//!
//! Run with `cargo run --release -p ridectl-sim --example payload_oracle`.

use sim::config::{ControllerKind, Experiment};
use sim::metrics::{RunSignals, run_metrics};
use sim::run::{RunSpec, run};
use sim::setup::Setup;
use sim::trace::Trace;
use std::path::Path;

const SCENARIO: &str = include_str!("../experiments/payload_step.toml");

/// Control step of the payload step (5 s at 0.01 s).
const STEP: usize = 500;

fn setup(extra: &str) -> Result<Setup, Box<dyn std::error::Error>> {
    let text = format!("{SCENARIO}{extra}");
    Ok(Setup::new(Experiment::from_toml_str(
        &text,
        "payload_oracle",
        Path::new("."),
    )?)?)
}

fn trace(setup: &Setup, controller: ControllerKind) -> Result<Trace, Box<dyn std::error::Error>> {
    let spec = RunSpec {
        road_name: "perryman3".into(),
        road: setup.roads["perryman3"].clone(),
        speed_kmh: 40.0,
        controller,
    };
    Ok(run(setup, &spec)?)
}

/// J_y over control steps `from..to` and the number of steps.
fn j_y(
    setup: &Setup,
    t: &Trace,
    from: usize,
    to: usize,
) -> Result<(f64, usize), Box<dyn std::error::Error>> {
    let (m, nc) = (t.n_outputs, t.n_corners);
    let metrics = run_metrics(&RunSignals {
        dt_s: t.dt_s,
        outputs: &t.outputs[from * m..to * m],
        n_outputs: m,
        q1_diag: &setup.experiment.gpc.q1,
        forces_n: &t.force_n[from * nc..to * nc],
        stroke_velocity_mps: &t.stroke_velocity_mps[from * nc..to * nc],
        n_corners: nc,
        body_accel_mps2: &t.body_accel_mps2[from..to],
        driver_accel_mps2: &t.driver_accel_mps2[from..to],
        stop_force_n: &t.stop_force_n[from * nc..to * nc],
        travel_m: &t.stroke_m[from * nc..to * nc],
        tire_force_n: &t.tire_force_n[from * nc..to * nc],
        static_wheel_load_n: &t.static_wheel_load_n,
    })?;
    Ok((metrics.j_y, to - from))
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let light = "[vehicle]\nsprung_mass_kg = 2210.0\n";
    let open = setup(light)?;
    let t = trace(&open, ControllerKind::Passive)?;
    let (j_open, _) = j_y(&open, &t, STEP, t.outputs.len() / t.n_outputs)?;
    println!(
        "J_y after the payload step; open loop {j_open:.3}; oracle: light design for τ s, then heavy"
    );
    println!("| R per N² | fixed light | offline heavy | τ = 0.25 s | 0.5 s | 1 s | 2 s |");
    println!("| --- | --- | --- | --- | --- | --- | --- |");
    for r in ["1e-8", "1e-7", "1e-6"] {
        let sl = setup(&format!("{light}[gpc]\nr1 = {r}\n"))?;
        let sh = setup(&format!("[gpc]\nr1 = {r}\n"))?;
        let gpc = ControllerKind::GpcPreview;
        let (tl, th) = (trace(&sl, gpc)?, trace(&sh, gpc)?);
        let n = tl.outputs.len() / tl.n_outputs;
        let (jl, _) = j_y(&sl, &tl, STEP, n)?;
        let (jh, _) = j_y(&sh, &th, STEP, n)?;
        let mut row = format!("| {r} | {jl:.3} | {jh:.3} |");
        for tau in [25, 50, 100, 200] {
            let (a, na) = j_y(&sl, &tl, STEP, STEP + tau)?;
            let (b, nb) = j_y(&sh, &th, STEP + tau, n)?;
            let oracle = (a * na as f64 + b * nb as f64) / (na + nb) as f64;
            row.push_str(&format!(" {oracle:.3} |"));
        }
        println!("{row}");
    }
    Ok(())
}
