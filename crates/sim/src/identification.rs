//! The identification experiment of `docs/design.md` §12: band-limited white noise on every
//! actuator while the passive vehicle drives the identification road; then the ARX fits
//! the GPC variants are designed from (without the road for the implicit law, with the
//! road heights under the tires as measured disturbances for explicit and preview).
//!
//! "Band-limited white noise" is what Simulink's block of that name produces: a Gaussian
//! sequence held over each sample period, i.e. white up to the Nyquist frequency of the
//! control rate (50 Hz at 0.01 s), exactly what a zero-order-hold actuator can apply.

use crate::config::Experiment;
use crate::error::{ConfigError, SimError};
use crate::roads::Road;
use crate::vehicle::Vehicle;
use faer::Mat;
use gpc_core::{ArxModel, ArxSpec, ModelMetadata, Segment, identify};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};
use serde::Serialize;
use std::path::Path;
use vehicle_dyn::road::WheelInputs;

/// Identification data at the control rate: row k holds the command applied over
/// `[t_k, t_k+1)` and the outputs and road heights at `t_k+1` (so `y(k)` feels `u(k)`
/// directly, the β0 term of `docs/design.md` §3.1).
#[derive(Debug, Clone, PartialEq)]
pub struct IdData {
    /// Actuator forces, N, `L × n_corners`.
    pub u: Mat<f64>,
    /// Sensor outputs in sensor units, `L × m`.
    pub y: Mat<f64>,
    /// Road heights under the tires, m, `L × n_corners`.
    pub d: Mat<f64>,
    /// Sensor channel names (columns of `y`).
    pub output_names: Vec<String>,
    /// The ride preset's outputs (SI body accelerations and strokes), `L × m_ride`; empty
    /// (`L × 0`) for data read from a file without them.
    pub y_ride: Mat<f64>,
    /// Names of the columns of `y_ride`.
    pub ride_names: Vec<String>,
}

/// The two identified models and their fit reports.
#[derive(Debug, Clone)]
pub struct IdentifiedModels {
    /// ARX without disturbance (implicit GPC).
    pub implicit: ArxModel,
    /// ARX with the road heights as measured disturbances (explicit and preview GPC).
    pub with_disturbance: ArxModel,
    /// Bilinear model from MR coil currents (bGPC), when bGPC is run.
    pub bilinear: Option<ArxModel>,
    /// The ride preset's model (outputs `y_ride`, the road as measured disturbance), when
    /// `gpc-ride` is run.
    pub ride: Option<ArxModel>,
    /// bGPC's models in the coefficient form, when it is run.
    pub damper: Option<DamperModels>,
    /// The data they were fitted to.
    pub data: IdData,
    /// Fits on a held-out experiment (the same experiment with the next seed), by model
    /// name (`implicit`, `with-road`, `bilinear`, `ride`); empty for data read from a file.
    pub held_out: std::collections::BTreeMap<String, HeldOutFit>,
}

/// A model's fit (1 − NRMSE per output, `1 − ‖y − ŷ‖/‖y − ȳ‖`, after the first `p` rows) on
/// data it was not fitted to.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct HeldOutFit {
    /// One-step-ahead prediction from the measured past (the fit GPC's first predicted
    /// sample relies on, and the one [`FitSummary::fit`] reports on the training data).
    pub one_step: Vec<f64>,
    /// Free-run simulation from the inputs (and measured road) alone: the model's own
    /// outputs fed back, the harder test of a long horizon.
    pub free_run: Vec<f64>,
}

impl HeldOutFit {
    /// The fits of `model` on held-out data `(u, y, d)` (`d` empty for a model without
    /// measured disturbances).
    ///
    /// # Errors
    /// The data does not fit the model's shape.
    pub fn of(
        model: &ArxModel,
        u: &Mat<f64>,
        y: &Mat<f64>,
        d: &Mat<f64>,
    ) -> Result<Self, gpc_core::IdentificationError> {
        let mut x = Segment::new(u.as_ref(), y.as_ref());
        if model.n_disturbances() > 0 {
            x = x.with_disturbances(d.as_ref());
        }
        let from = model.order();
        let score = |yhat: &Mat<f64>| {
            (0..y.ncols())
                .map(|j| {
                    let n = y.nrows().saturating_sub(from).max(1) as f64;
                    let mean = (from..y.nrows()).map(|k| y[(k, j)]).sum::<f64>() / n;
                    let (mut err, mut var) = (0.0, 0.0);
                    for k in from..y.nrows() {
                        err += (y[(k, j)] - yhat[(k, j)]).powi(2);
                        var += (y[(k, j)] - mean).powi(2);
                    }
                    let f = 1.0 - (err / var).sqrt();
                    // A diverging free run scores as far below zero as it went; clamp
                    // what is not a number to −∞ so JSON stays valid.
                    if f.is_finite() { f } else { f64::MIN }
                })
                .collect()
        };
        Ok(Self {
            one_step: score(&model.predict(&x)?),
            free_run: score(&model.simulate(&x)?),
        })
    }
}

/// A compact fit summary for logs and the summary JSON.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FitSummary {
    /// Which model.
    pub model: String,
    /// Samples used.
    pub samples: usize,
    /// Regressors.
    pub regressors: usize,
    /// Numerical rank found.
    pub rank: usize,
    /// Estimated condition number of the regressor matrix.
    pub condition_estimate: f64,
    /// Solver used.
    pub solver: String,
    /// Normalised fit per output (1 = perfect one-step prediction).
    pub fit: Vec<f64>,
    /// Fits on a held-out experiment, when one was run.
    pub held_out: Option<HeldOutFit>,
}

impl FitSummary {
    /// Summary of an identified model.
    #[must_use]
    pub fn of(name: &str, m: &ArxModel) -> Self {
        let r = m.fit_report();
        Self {
            model: name.to_owned(),
            samples: r.map_or(0, |r| r.windows),
            regressors: r.map_or(0, |r| r.n_regressors),
            rank: r.map_or(0, |r| r.rank),
            condition_estimate: r.map_or(f64::NAN, |r| r.condition_estimate),
            solver: r.map_or_else(String::new, |r| format!("{:?}", r.solver)),
            fit: r.map_or_else(Vec::new, |r| r.fit.clone()),
            held_out: None,
        }
    }
}

fn names(prefix: &str, n: usize) -> Vec<String> {
    const CORNERS: [&str; 4] = ["fl", "fr", "rl", "rr"];
    (0..n)
        .map(|i| {
            if n == 4 {
                format!("{prefix}_{}", CORNERS[i])
            } else {
                format!("{prefix}_{i}")
            }
        })
        .collect()
}

/// Runs the identification experiment on the passive vehicle.
///
/// # Errors
/// The plant fails to step (e.g. diverges).
pub fn simulate(e: &Experiment, vehicle: &Vehicle, road: &Road) -> Result<IdData, SimError> {
    let id = &e.identification;
    let nc = vehicle.n_corners();
    let m = vehicle.sensors.len();
    let l = id.samples;
    let mut plant = vehicle
        .plant(false)
        .map_err(|source| ConfigError::Vehicle {
            file: e.source.clone(),
            source: Box::new(source),
        })?;
    let inputs = WheelInputs::new(road.clone(), id.speed_kmh / 3.6, vehicle.wheelbase_m());
    let mut rng = ChaCha8Rng::seed_from_u64(id.seed);
    let normal = Normal::new(0.0, id.amplitude_n).map_err(|_| ConfigError::Invalid {
        file: e.source.clone(),
        field: "identification.amplitude_n".into(),
        reason: "must be a finite standard deviation".into(),
    })?;
    let mut u = Mat::zeros(l, nc);
    let mut y = Mat::zeros(l, m);
    let mr = vehicle.ride_sensors.len();
    let mut y_ride = Mat::zeros(l, mr);
    let mut d = Mat::zeros(l, nc);
    let mut force = vec![0.0; nc];
    let mut out = vec![0.0; m];
    let mut out_ride = vec![0.0; mr];
    let p = plant.as_plant_mut();
    for k in 0..l {
        for (c, f) in force.iter_mut().enumerate() {
            *f = normal.sample(&mut rng);
            u[(k, c)] = *f;
        }
        p.step(&inputs, &force, &mut [])
            .map_err(|source| SimError::Step {
                run: "identification experiment".into(),
                time_s: p.time_s(),
                source,
            })?;
        vehicle.sensors.measure(&*p, &mut out)?;
        vehicle.ride_sensors.measure(&*p, &mut out_ride)?;
        let z = inputs.heights_m(p.time_s());
        for j in 0..m {
            y[(k, j)] = out[j];
        }
        for j in 0..mr {
            y_ride[(k, j)] = out_ride[j];
        }
        for c in 0..nc {
            d[(k, c)] = z[c];
        }
    }
    let channel_names =
        |s: &vehicle_dyn::SensorModel| s.channels.iter().map(|c| c.name.clone()).collect();
    Ok(IdData {
        u,
        y,
        d,
        output_names: channel_names(&vehicle.sensors),
        y_ride,
        ride_names: channel_names(&vehicle.ride_sensors),
    })
}

/// The identification experiment of the semi-active vehicle (issue 19 item 2): the MR
/// dampers replace the passive ones, each coil is commanded a random current uniform over
/// the damper's range and held over each sample (the operating point is the whole range,
/// so the model is not linearised about one field), and the recorded command `u(k)` is the
/// damper force the wheel really received over `[t_k, t_k+1)`, N: the mean of the element
/// force at the start and the end of the period (trapezoidal, second order in Δt). The
/// plant from damper force and road to the outputs is the vehicle *without* dampers, which
/// is linear, so the ARX class holds it; a force-commanded law then asks for the whole
/// damper force, not a force on top of a stock damper that is not there.
///
/// # Errors
/// The plant fails to step.
pub fn simulate_semi_active(
    e: &Experiment,
    vehicle: &Vehicle,
    road: &Road,
    samples: usize,
    seed: u64,
) -> Result<IdData, SimError> {
    simulate_semi_active_with(e, vehicle, &vehicle.ride_sensors, road, samples, seed)
}

/// [`simulate_semi_active`] recording `ride` as the ride outputs (`y_ride`): bGPC's model
/// takes [`Vehicle::damper_sensors`] whatever the actuator of the experiment.
///
/// # Errors
/// The plant fails to step.
pub fn simulate_semi_active_with(
    e: &Experiment,
    vehicle: &Vehicle,
    ride: &vehicle_dyn::SensorModel,
    road: &Road,
    samples: usize,
    seed: u64,
) -> Result<IdData, SimError> {
    use rand::Rng;
    use vehicle_dyn::{ForceElement, Quantity};
    let id = &e.identification;
    let nc = vehicle.n_corners();
    let m = vehicle.sensors.len();
    let mr = ride.len();
    let l = samples;
    let mut plant = vehicle.plant(true).map_err(|source| ConfigError::Vehicle {
        file: e.source.clone(),
        source: Box::new(source),
    })?;
    let inputs = WheelInputs::new(road.clone(), id.speed_kmh / 3.6, vehicle.wheelbase_m());
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut elements = vehicle.mr_elements(e.mr_damper.passive_current_a);
    let (lo, hi) = mr_damper::DamperModel::current_limits(elements[0].damper());
    let mut u = Mat::zeros(l, nc);
    let mut y = Mat::zeros(l, m);
    let mut y_ride = Mat::zeros(l, mr);
    let mut d = Mat::zeros(l, nc);
    let mut out = vec![0.0; m];
    let mut out_ride = vec![0.0; mr];
    let mut f0 = vec![0.0; nc];
    let zero = [0.0; 4];
    let p = plant.as_plant_mut();
    for k in 0..l {
        for (c, el) in elements.iter_mut().enumerate() {
            let i: f64 = rng.random_range(lo..=hi);
            el.set_current(i);
            // The force at the start of the period with the new current (the coil's
            // dynamics, if any, are inside the element).
            f0[c] = el.force_n(
                p.stroke_m(c).unwrap_or(0.0),
                p.stroke_velocity_mps(c).unwrap_or(0.0),
            );
        }
        let mut slots: [Option<&mut dyn ForceElement>; 4] = [None, None, None, None];
        for (s, el) in slots.iter_mut().zip(elements.iter_mut()) {
            *s = Some(el);
        }
        p.step(&inputs, &zero[..nc], &mut slots[..nc])
            .map_err(|source| SimError::Step {
                run: "semi-active identification experiment".into(),
                time_s: p.time_s(),
                source,
            })?;
        vehicle.sensors.measure(&*p, &mut out)?;
        ride.measure(&*p, &mut out_ride)?;
        let z = inputs.heights_m(p.time_s());
        for j in 0..m {
            y[(k, j)] = out[j];
        }
        for j in 0..mr {
            y_ride[(k, j)] = out_ride[j];
        }
        for c in 0..nc {
            let f1 = p.quantity(Quantity::ElementForce(c)).unwrap_or(0.0);
            u[(k, c)] = 0.5 * (f0[c] + f1);
            d[(k, c)] = z[c];
        }
    }
    let channel_names =
        |s: &vehicle_dyn::SensorModel| s.channels.iter().map(|c| c.name.clone()).collect();
    Ok(IdData {
        u,
        y,
        d,
        output_names: channel_names(&vehicle.sensors),
        y_ride,
        ride_names: channel_names(ride),
    })
}

/// Fits the implicit and the with-disturbance models of order `gpc.order`.
///
/// # Errors
/// The fit fails (e.g. inputs not persistently exciting).
pub fn fit(e: &Experiment, data: IdData) -> Result<IdentifiedModels, SimError> {
    let p = e.gpc.order;
    let (m, rc, rd) = (data.y.ncols(), data.u.ncols(), data.d.ncols());
    let meta = |with_d: bool| ModelMetadata {
        output_names: data.output_names.clone(),
        control_names: names("force_n", rc),
        disturbance_names: if with_d { names("road_m", rd) } else { vec![] },
        sample_time_s: Some(e.vehicle.control_period_s),
    };
    let wrap = |what: &str| {
        let what = what.to_owned();
        move |source| SimError::Identification { what, source }
    };
    let implicit = identify(
        &ArxSpec::new(p, m, rc),
        &[Segment::new(data.u.as_ref(), data.y.as_ref())],
    )
    .and_then(|model| model.with_metadata(meta(false)))
    .map_err(wrap("implicit model (no road)"))?;
    let with_disturbance = identify(
        &ArxSpec::new(p, m, rc).disturbances(rd),
        &[Segment::new(data.u.as_ref(), data.y.as_ref()).with_disturbances(data.d.as_ref())],
    )
    .and_then(|model| model.with_metadata(meta(true)))
    .map_err(wrap("model with measured road"))?;
    Ok(IdentifiedModels {
        implicit,
        with_disturbance,
        bilinear: None,
        ride: None,
        damper: None,
        data,
        held_out: std::collections::BTreeMap::new(),
    })
}

/// Fits the ride preset's model: the ride outputs (body accelerations and strokes) with the
/// road heights as measured disturbances, order `gpc.order`.
///
/// # Errors
/// The data has no ride outputs (read from a file), or the fit fails.
pub fn fit_ride(e: &Experiment, data: &IdData) -> Result<ArxModel, SimError> {
    fit_ride_outputs(e, data, true, "ride model (gpc-ride)")
}

/// bGPC's models on the MR vehicle (coefficient form): the ride outputs with the stroke
/// velocities from the realised damper force.
#[derive(Debug, Clone)]
pub struct DamperModels {
    /// With the road heights as measured disturbances (explicit and preview bGPC).
    pub with_road: ArxModel,
    /// Without them (implicit bGPC).
    pub implicit: ArxModel,
}

/// Fits [`DamperModels`] to data from [`simulate_semi_active_with`] and
/// [`Vehicle::damper_sensors`].
///
/// # Errors
/// As [`fit_ride`].
pub fn fit_damper(e: &Experiment, data: &IdData) -> Result<DamperModels, SimError> {
    Ok(DamperModels {
        with_road: fit_ride_outputs(e, data, true, "bGPC model with the road")?,
        implicit: fit_damper_implicit(e, data)?,
    })
}

/// [`DamperModels::implicit`] alone (the with-road model is the semi-active ride model when
/// the experiment identifies that one on the same data).
///
/// # Errors
/// As [`fit_ride`].
pub fn fit_damper_implicit(e: &Experiment, data: &IdData) -> Result<ArxModel, SimError> {
    fit_ride_outputs(e, data, false, "bGPC model without the road")
}

/// The ride outputs' model, with or without the road as measured disturbances.
fn fit_ride_outputs(
    e: &Experiment,
    data: &IdData,
    with_road: bool,
    what: &str,
) -> Result<ArxModel, SimError> {
    let (m, rc) = (data.y_ride.ncols(), data.u.ncols());
    let rd = if with_road { data.d.ncols() } else { 0 };
    let none = Mat::<f64>::zeros(data.u.nrows(), 0);
    let d = if with_road {
        data.d.as_ref()
    } else {
        none.as_ref()
    };
    if m == 0 {
        return Err(SimError::Identification {
            what: what.into(),
            source: gpc_core::IdentificationError::InvalidSpec {
                field: "outputs",
                reason: "the identification data has no ride outputs (strokes and body \
                         accelerations); gpc-ride needs the simulated identification experiment"
                    .into(),
            },
        });
    }
    identify(
        &ArxSpec::new(e.gpc.order, m, rc).disturbances(rd),
        &[Segment::new(data.u.as_ref(), data.y_ride.as_ref()).with_disturbances(d)],
    )
    .and_then(|model| {
        model.with_metadata(ModelMetadata {
            output_names: data.ride_names.clone(),
            control_names: names("force_n", rc),
            disturbance_names: names("road_m", rd),
            sample_time_s: Some(e.vehicle.control_period_s),
        })
    })
    .map_err(|source| SimError::Identification {
        what: what.into(),
        source,
    })
}

/// Writes identification data as CSV with a header (`force_n_*`, `road_m_*`, then the
/// sensor names), the format [`read_csv`] reads.
///
/// # Errors
/// Writing fails.
pub fn write_csv(data: &IdData, path: &Path) -> Result<(), SimError> {
    let mut s = String::new();
    let rc = data.u.ncols();
    let mut header = names("force_n", rc);
    header.extend(names("road_m", data.d.ncols()));
    header.extend(data.output_names.iter().cloned());
    s.push_str(&header.join(","));
    s.push('\n');
    for k in 0..data.u.nrows() {
        let row: Vec<String> = (0..rc)
            .map(|c| data.u[(k, c)])
            .chain((0..data.d.ncols()).map(|c| data.d[(k, c)]))
            .chain((0..data.y.ncols()).map(|c| data.y[(k, c)]))
            .map(|v| format!("{v:e}"))
            .collect();
        s.push_str(&row.join(","));
        s.push('\n');
    }
    crate::output::write_atomic(path, s.as_bytes())
}

/// Reads identification data written by [`write_csv`] (or by the user in that format)
/// for a vehicle with `n_corners` actuators and the given sensor names.
///
/// # Errors
/// Missing columns, non-numeric or non-finite values, naming the file, line and column.
pub fn read_csv(path: &Path, n_corners: usize, sensors: &[String]) -> Result<IdData, ConfigError> {
    let file = path.display().to_string();
    let bad = |field: String, reason: String| ConfigError::Invalid {
        file: file.clone(),
        field,
        reason,
    };
    let mut rdr = csv::ReaderBuilder::new()
        .trim(csv::Trim::All)
        .from_path(path)
        .map_err(|err| bad("(file)".into(), err.to_string()))?;
    let header: Vec<String> = rdr
        .headers()
        .map_err(|err| bad("header".into(), err.to_string()))?
        .iter()
        .map(str::to_owned)
        .collect();
    let mut wanted = names("force_n", n_corners);
    wanted.extend(names("road_m", n_corners));
    wanted.extend(sensors.iter().cloned());
    let mut cols = Vec::with_capacity(wanted.len());
    for w in &wanted {
        match header.iter().position(|h| h == w) {
            Some(i) => cols.push(i),
            None => {
                return Err(bad(
                    "header".into(),
                    format!("missing column `{w}` (need {})", wanted.join(", ")),
                ));
            }
        }
    }
    let mut rows: Vec<Vec<f64>> = Vec::new();
    for (r, rec) in rdr.records().enumerate() {
        let line = r + 2;
        let rec = rec.map_err(|err| bad(format!("line {line}"), err.to_string()))?;
        let mut row = Vec::with_capacity(cols.len());
        for (&c, w) in cols.iter().zip(&wanted) {
            let text = rec.get(c).unwrap_or("");
            let v: f64 = text.parse().map_err(|_| {
                bad(
                    format!("line {line}, column `{w}`"),
                    format!("`{text}` is not a number"),
                )
            })?;
            if !v.is_finite() {
                return Err(bad(
                    format!("line {line}, column `{w}`"),
                    "must be finite".into(),
                ));
            }
            row.push(v);
        }
        rows.push(row);
    }
    let l = rows.len();
    let nc = n_corners;
    let m = sensors.len();
    Ok(IdData {
        u: Mat::from_fn(l, nc, |k, c| rows[k][c]),
        d: Mat::from_fn(l, nc, |k, c| rows[k][nc + c]),
        y: Mat::from_fn(l, m, |k, c| rows[k][2 * nc + c]),
        output_names: sensors.to_vec(),
        y_ride: Mat::zeros(l, 0),
        ride_names: Vec::new(),
    })
}

/// Samples of the bGPC identification: at least `identification.samples`, and at least four
/// times the bilinear model's regressors (its `u ⊗ v` terms make it much larger than the
/// linear one: 220 regressors for the full car at p = 8, `docs/design.md` §5.4).
#[must_use]
pub fn bilinear_samples(e: &Experiment, n_corners: usize, n_sensors: usize) -> usize {
    let (rc, m) = (n_corners, n_sensors + n_corners);
    let regressors = rc + (rc + m + rc * n_corners) * e.gpc.order;
    e.identification.samples.max(4 * regressors)
}

/// The bGPC identification experiment: the semi-active vehicle (MR dampers instead of the
/// passive dampers) on the identification road, each coil commanded a random current level
/// uniform over the damper's range and held over each sample (amplitude-varying, so the
/// `u ⊗ v` products are not collinear with `u` and `y`, `docs/design.md` §5.4). Outputs: the
/// sensors, then the stroke velocity of each corner (the coupling outputs).
///
/// # Errors
/// The plant fails to step.
pub fn simulate_bilinear(
    e: &Experiment,
    vehicle: &Vehicle,
    road: &Road,
) -> Result<IdData, SimError> {
    use rand::Rng;
    use vehicle_dyn::ForceElement;
    let id = &e.identification;
    let nc = vehicle.n_corners();
    let ns = vehicle.sensors.len();
    let l = bilinear_samples(e, nc, ns);
    let mut plant = vehicle.plant(true).map_err(|source| ConfigError::Vehicle {
        file: e.source.clone(),
        source: Box::new(source),
    })?;
    let inputs = WheelInputs::new(road.clone(), id.speed_kmh / 3.6, vehicle.wheelbase_m());
    let mut rng = ChaCha8Rng::seed_from_u64(id.seed ^ 0xb11_1ea7);
    let mut elements = vehicle.mr_elements(0.0);
    let (lo, hi) = mr_damper::DamperModel::current_limits(elements[0].damper());
    let mut u = Mat::zeros(l, nc);
    let mut y = Mat::zeros(l, ns + nc);
    let mut d = Mat::zeros(l, nc);
    let mut out = vec![0.0; ns];
    let zero = [0.0; 4];
    let p = plant.as_plant_mut();
    for k in 0..l {
        for (c, el) in elements.iter_mut().enumerate() {
            let i: f64 = rng.random_range(lo..=hi);
            el.set_current(i);
            u[(k, c)] = i;
        }
        let mut slots: [Option<&mut dyn ForceElement>; 4] = [None, None, None, None];
        for (s, el) in slots.iter_mut().zip(elements.iter_mut()) {
            *s = Some(el);
        }
        p.step(&inputs, &zero[..nc], &mut slots[..nc])
            .map_err(|source| SimError::Step {
                run: "bGPC identification experiment".into(),
                time_s: p.time_s(),
                source,
            })?;
        vehicle.sensors.measure(&*p, &mut out)?;
        let z = inputs.heights_m(p.time_s());
        for j in 0..ns {
            y[(k, j)] = out[j];
        }
        for c in 0..nc {
            y[(k, ns + c)] = p.stroke_velocity_mps(c).unwrap_or(0.0);
            d[(k, c)] = z[c];
        }
    }
    let mut names: Vec<String> = vehicle
        .sensors
        .channels
        .iter()
        .map(|c| c.name.clone())
        .collect();
    names.extend(self::names("stroke_velocity_mps", nc));
    Ok(IdData {
        u,
        y,
        d,
        output_names: names,
        y_ride: Mat::zeros(l, 0),
        ride_names: Vec::new(),
    })
}

/// Fits the bilinear model (coupling outputs: the stroke velocities, the last `n_corners`
/// outputs) to bGPC identification data.
///
/// # Errors
/// The fit fails.
pub fn fit_bilinear(e: &Experiment, data: &IdData) -> Result<ArxModel, SimError> {
    let (m, rc) = (data.y.ncols(), data.u.ncols());
    let coupling: Vec<usize> = (m - rc..m).collect();
    identify(
        &ArxSpec::new(e.gpc.order, m, rc).bilinear(coupling),
        &[Segment::new(data.u.as_ref(), data.y.as_ref())],
    )
    .and_then(|model| {
        model.with_metadata(ModelMetadata {
            output_names: data.output_names.clone(),
            control_names: names("current_a", rc),
            disturbance_names: vec![],
            sample_time_s: Some(e.vehicle.control_period_s),
        })
    })
    .map_err(|source| SimError::Identification {
        what: "bilinear model (MR currents)".into(),
        source,
    })
}
