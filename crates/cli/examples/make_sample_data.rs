//! Generates `data/quarter_car_id.csv`, the sample identification data set that
//! `ridectl identify` embeds and runs on when it is given no `--data`.
//!
//! ```text
//! cargo run -p ridectl-cli --example make_sample_data            # writes data/quarter_car_id.csv
//! cargo run -p ridectl-cli --example make_sample_data -- out.csv # writes elsewhere
//! ```
//!
//! The plant is the linear quarter car of `docs/design.md` §9.3 with the "HMMWV modified,
//! front" parameter set; the experiment follows `docs/design.md` §12 / report §6
//! (band-limited white noise on the actuator while the passive corner drives over a random
//! road at 40 km/h, L = 400 samples at 0.01 s). Every parameter is a named constant below, and
//! `data/README.md` lists each one with its source. The output is deterministic: all random
//! draws come from a `ChaCha8Rng` with a fixed seed, one stream per signal, so changing one
//! signal's draws leaves the others unchanged.
//!
//! The CLI's tests include this file and check that the committed CSV is exactly what
//! [`generate`] returns.

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};
use std::fmt::Write as _;

/// Sprung mass per corner, kg (`docs/design.md` §9.3, HMMWV modified, front).
pub const SPRUNG_MASS: f64 = 1250.0;
/// Unsprung mass per corner, kg (`docs/design.md` §9.3, an assumed value there).
pub const UNSPRUNG_MASS: f64 = 100.0;
/// Suspension wheel rate, N/m (`docs/design.md` §9.3: strut 250 kN/m × motion ratio² 0.238).
pub const SPRING_RATE: f64 = 60_000.0;
/// Suspension wheel damping, N·s/m (`docs/design.md` §9.3: strut 15 kN·s/m × 0.238).
pub const DAMPING: f64 = 3_600.0;
/// Tire vertical stiffness, N/m (`docs/design.md` §9.3, assumed there). No tire damping.
pub const TIRE_STIFFNESS: f64 = 500_000.0;

/// Control (sample) period, s (report Table 2, `docs/design.md` §12).
pub const DT: f64 = 0.01;
/// RK4 substeps per control period (1 ms substeps).
pub const SUBSTEPS: usize = 10;
/// Recorded samples L (report §6, `docs/design.md` §12).
pub const SAMPLES: usize = 400;
/// Samples simulated and discarded before recording (3 s), so that the start-up from rest
/// has decayed: the body mode (1.04 Hz, ζ = 0.21) decays with a time constant of 0.73 s.
pub const WARMUP: usize = 300;

/// Vehicle speed, m/s (40 km/h, `docs/design.md` §12).
pub const SPEED: f64 = 40.0 / 3.6;
/// Stationary RMS of the road elevation, m: 30 mm, inside the 25–38 mm band that
/// `docs/design.md` §11.4 gives for the Perryman 3 surrogate (this road is not that surrogate).
pub const ROAD_RMS: f64 = 0.03;
/// Wavelength, m, above which the road's `n⁻²` elevation spectrum is flattened by the leak
/// of the integrator (`docs/design.md` §11.4: wavelengths above 20 m removed).
pub const ROAD_CUTOFF_WAVELENGTH: f64 = 20.0;

/// Standard deviation of the actuator force, N.
///
/// Chosen so that the actuator-driven body acceleration is of the same order as the
/// road-driven one (`docs/design.md` §12): if the force were much smaller, the road would
/// dominate the data and the control Markov parameters (`β`) would be poorly determined,
/// which is what the GPC is built on; if it were much larger, the data would not represent
/// the road-driven operating condition that the controller must handle. A white force
/// acts on the body almost directly (`z̈_s ≈ u / m_s` above the body mode), so 2.5 kN
/// gives about 2.3 m/s² RMS, beside about 2.4 m/s² from the road (the generator prints
/// both contributions to stderr). 2.5 kN is under 2 % of the 150 kN actuator limit.
pub const FORCE_STD: f64 = 2500.0;

/// Measurement noise on the body acceleration, m/s² (standard deviation, white).
pub const NOISE_BODY_ACCEL: f64 = 0.02;
/// Measurement noise on the suspension travel, m (standard deviation, white).
pub const NOISE_SUSP_TRAVEL: f64 = 1.0e-4;
/// Measurement noise on the unsprung-mass velocity, m/s (standard deviation, white).
pub const NOISE_UNSPRUNG_VEL: f64 = 2.0e-3;

/// Seed of the random generator.
pub const SEED: u64 = 6415;
/// Random stream of the actuator force.
const STREAM_FORCE: u64 = 1;
/// Random stream of the road.
const STREAM_ROAD: u64 = 2;
/// Random stream of the measurement noise.
const STREAM_NOISE: u64 = 3;

/// The CSV header.
pub const HEADER: &str = "time_s,force_N,road_m,body_accel_mps2,susp_travel_m,unsprung_vel_mps";

/// State `x = [z_s, ż_s, z_u, ż_u]` (m, m/s), deviations from static equilibrium, + up.
type State = [f64; 4];

/// Body acceleration `z̈_s`: `m_s z̈_s = −k_s(z_s−z_u) − c_s(ż_s−ż_u) + u` (`docs/design.md` §9.3;
/// the actuator force `u` acts up on the body and down on the wheel).
fn body_accel(x: &State, u: f64) -> f64 {
    (-SPRING_RATE * (x[0] - x[2]) - DAMPING * (x[1] - x[3]) + u) / SPRUNG_MASS
}

/// `ẋ` of the quarter car: `m_u z̈_u = k_s(z_s−z_u) + c_s(ż_s−ż_u) − u − k_t(z_u−z_r)`.
fn derivative(x: &State, u: f64, road: f64) -> State {
    let suspension = SPRING_RATE * (x[0] - x[2]) + DAMPING * (x[1] - x[3]) - u;
    let tire = TIRE_STIFFNESS * (x[2] - road);
    [
        x[1],
        body_accel(x, u),
        x[3],
        (suspension - tire) / UNSPRUNG_MASS,
    ]
}

/// One control period: RK4 substeps with `u` and the road held (zero-order hold).
fn step(x: &State, u: f64, road: f64) -> State {
    let h = DT / SUBSTEPS as f64;
    let mut x = *x;
    let add = |a: &State, k: &State, s: f64| {
        [
            a[0] + s * k[0],
            a[1] + s * k[1],
            a[2] + s * k[2],
            a[3] + s * k[3],
        ]
    };
    for _ in 0..SUBSTEPS {
        let k1 = derivative(&x, u, road);
        let k2 = derivative(&add(&x, &k1, h / 2.0), u, road);
        let k3 = derivative(&add(&x, &k2, h / 2.0), u, road);
        let k4 = derivative(&add(&x, &k3, h), u, road);
        for i in 0..4 {
            x[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
        }
    }
    x
}

/// Rounds to a multiple of `quantum` (so the value printed is the value simulated).
fn quantise(v: f64, quantum: f64) -> f64 {
    (v / quantum).round() * quantum
}

fn rng(stream: u64) -> ChaCha8Rng {
    let mut r = ChaCha8Rng::seed_from_u64(SEED);
    r.set_stream(stream);
    r
}

/// The noise-free responses of one simulation, sampled at the start of each period.
struct Responses {
    body_accel: Vec<f64>,
    susp_travel: Vec<f64>,
    unsprung_vel: Vec<f64>,
}

/// Simulates from rest; sample `k` is taken at `t_k`, before the period `[t_k, t_k+1)`
/// over which `u(k)` and `road(k)` are held, so `z̈_s(k)` has direct feed-through of `u(k)`.
fn simulate(force: &[f64], road: &[f64]) -> Responses {
    let mut x: State = [0.0; 4];
    let mut out = Responses {
        body_accel: Vec::with_capacity(force.len()),
        susp_travel: Vec::with_capacity(force.len()),
        unsprung_vel: Vec::with_capacity(force.len()),
    };
    for (&u, &r) in force.iter().zip(road) {
        out.body_accel.push(body_accel(&x, u));
        out.susp_travel.push(x[0] - x[2]);
        out.unsprung_vel.push(x[3]);
        x = step(&x, u, r);
    }
    out
}

/// The excitation: zero-order-hold Gaussian white force, and a road that is integrated
/// white noise in distance with a leak, `dz/ds = −a z + w(s)` with `a = 2π / 20 m`,
/// sampled exactly every `V·Δt` (an AR(1) process with stationary RMS [`ROAD_RMS`]).
fn excitation() -> (Vec<f64>, Vec<f64>) {
    let total = WARMUP + SAMPLES;
    let mut rf = rng(STREAM_FORCE);
    let force = (0..total)
        .map(|_| {
            let g: f64 = StandardNormal.sample(&mut rf);
            quantise(FORCE_STD * g, 1e-3)
        })
        .collect();
    let mut rr = rng(STREAM_ROAD);
    let leak = 2.0 * std::f64::consts::PI / ROAD_CUTOFF_WAVELENGTH;
    let phi = (-leak * SPEED * DT).exp();
    let innovation = ROAD_RMS * (1.0 - phi * phi).sqrt();
    let mut z = 0.0;
    let road = (0..total)
        .map(|_| {
            let value = quantise(z, 1e-7);
            let g: f64 = StandardNormal.sample(&mut rr);
            z = phi * z + innovation * g;
            value
        })
        .collect();
    (force, road)
}

fn rms(v: &[f64]) -> f64 {
    (v.iter().map(|x| x * x).sum::<f64>() / v.len() as f64).sqrt()
}

/// The CSV text of the sample data set (header plus [`SAMPLES`] rows, `\n` line ends).
#[must_use]
pub fn generate() -> String {
    generate_with_stats().0
}

/// [`generate`] plus a human summary of the signal levels.
fn generate_with_stats() -> (String, String) {
    let (force, road) = excitation();
    let y = simulate(&force, &road);
    let mut noise = rng(STREAM_NOISE);
    let mut draw = |std: f64| -> f64 {
        let g: f64 = StandardNormal.sample(&mut noise);
        std * g
    };
    let mut csv = String::with_capacity(64 * (SAMPLES + 1));
    csv.push_str(HEADER);
    csv.push('\n');
    for k in 0..SAMPLES {
        let j = WARMUP + k;
        let accel = y.body_accel[j] + draw(NOISE_BODY_ACCEL);
        let travel = y.susp_travel[j] + draw(NOISE_SUSP_TRAVEL);
        let vel = y.unsprung_vel[j] + draw(NOISE_UNSPRUNG_VEL);
        // Writing to a String cannot fail.
        let _ = writeln!(
            csv,
            "{:.2},{:.3},{:.7},{:.6},{:.8},{:.6}",
            k as f64 * DT,
            force[j],
            road[j],
            accel,
            travel,
            vel
        );
    }
    // Contributions of each input alone (the plant is linear, so they add up).
    let zeros = vec![0.0; force.len()];
    let by_force = simulate(&force, &zeros);
    let by_road = simulate(&zeros, &road);
    let rec = WARMUP..WARMUP + SAMPLES;
    let stats = format!(
        "body acceleration RMS: {:.3} m/s² from the force, {:.3} m/s² from the road, {:.3} m/s² total \
         (noise {NOISE_BODY_ACCEL} m/s²)\n\
         suspension travel RMS: {:.3e} m from the force, {:.3e} m from the road, {:.3e} m total \
         (noise {NOISE_SUSP_TRAVEL:e} m)\n\
         unsprung velocity RMS: {:.3e} m/s total (noise {NOISE_UNSPRUNG_VEL:e} m/s)\n\
         road RMS {:.4} m, force RMS {:.1} N over the {SAMPLES} recorded samples",
        rms(&by_force.body_accel[rec.clone()]),
        rms(&by_road.body_accel[rec.clone()]),
        rms(&y.body_accel[rec.clone()]),
        rms(&by_force.susp_travel[rec.clone()]),
        rms(&by_road.susp_travel[rec.clone()]),
        rms(&y.susp_travel[rec.clone()]),
        rms(&y.unsprung_vel[rec.clone()]),
        rms(&road[rec.clone()]),
        rms(&force[rec]),
    );
    (csv, stats)
}

/// Writes the CSV to the path given as the only argument, or to `data/quarter_car_id.csv`
/// at the workspace root.
fn main() -> std::io::Result<()> {
    let path = std::env::args_os().nth(1).map_or_else(
        || std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../data/quarter_car_id.csv"),
        std::path::PathBuf::from,
    );
    let (csv, stats) = generate_with_stats();
    std::fs::write(&path, csv)?;
    eprintln!("{stats}");
    eprintln!("wrote {}", path.display());
    Ok(())
}
