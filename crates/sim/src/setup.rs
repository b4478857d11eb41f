//! What the runs of an experiment share, prepared once: the vehicle, the roads, the
//! identified models (one identification per vehicle configuration, reused across the
//! whole sweep and cached for the life of the process) and the designed controllers.

use crate::config::{ActuatorKind, BgpcForm, ControllerKind, Experiment};
use crate::error::{ConfigError, SimError};
use crate::identification::{self, FitSummary, HeldOutFit, IdData, IdentifiedModels};
use crate::law::{self, Design};
use crate::roads::{self, Road};
use crate::vehicle::Vehicle;
use std::collections::{BTreeMap, HashMap};
use std::sync::{Arc, Mutex, OnceLock};

/// Shared, read-only state of an experiment's runs.
#[derive(Debug)]
pub struct Setup {
    /// The experiment.
    pub experiment: Experiment,
    /// The vehicle.
    pub vehicle: Vehicle,
    /// Roads of the sweep by name.
    pub roads: BTreeMap<String, Road>,
    /// Identified models (when a GPC controller is run).
    pub models: Option<Arc<IdentifiedModels>>,
    /// Fit summaries of the identified models.
    pub fits: Vec<FitSummary>,
    designs: BTreeMap<ControllerKind, Design>,
    baselines: law::BaselineGains,
    passivity: Option<gpc_core::control::Passivity>,
}

type Cache = Mutex<HashMap<String, Arc<IdentifiedModels>>>;

fn cache() -> &'static Cache {
    static CACHE: OnceLock<Cache> = OnceLock::new();
    CACHE.get_or_init(|| Mutex::new(HashMap::new()))
}

/// The configuration an identification depends on (and nothing else), as a cache key.
fn id_key(e: &Experiment) -> String {
    serde_json::json!({
        "vehicle": e.vehicle,
        "identification": e.identification,
        "order": e.gpc.order,
        "roads": e.road,
        "base": e.base_dir,
        "bgpc": e.controllers().contains(&ControllerKind::Bgpc).then_some(e.bgpc.form),
        "damper": needs_damper_model(e).then_some((e.ride.identification_samples, e.mr_damper.passive_current_a)),
        "semi_active": semi_active_id(e).then_some(e.mr_damper.passive_current_a),
        "ride": needs_ride_model(e).then_some(e.ride.identification_samples),
    })
    .to_string()
}

impl Setup {
    /// Prepares an experiment: builds the vehicle and roads, identifies the models (or
    /// reads the user's identification data) and designs every controller.
    ///
    /// # Errors
    /// Invalid configuration (roads, vehicle), or identification or design failure.
    pub fn new(experiment: Experiment) -> Result<Self, SimError> {
        let e = &experiment;
        let vehicle = Vehicle::from_experiment(e)?;
        let dt = e.vehicle.control_period_s;
        let vmax = e.sweep.speeds_kmh.iter().fold(0.0f64, |a, &b| a.max(b)) / 3.6;
        let needed = e.sweep.run_length_m + vmax * dt * (e.max_preview() + 2) as f64;
        let mut road_map = BTreeMap::new();
        for name in &e.sweep.roads {
            let mut road = roads::build(e, name, needed)?;
            if let (Some(at), Some(next)) = (e.road_change.at_m, &e.road_change.road) {
                let second = roads::build(e, next, needed)?;
                road = Road::Spliced(Arc::new((road, second)), at);
            }
            road_map.insert(name.clone(), road);
        }
        let controllers = e.controllers();
        let models = if controllers.iter().any(|c| c.is_gpc()) {
            Some(identify_cached(e, &vehicle)?)
        } else {
            None
        };
        let fits = models.as_ref().map_or_else(Vec::new, |m| {
            let of = |name: &str, model| FitSummary {
                held_out: m.held_out.get(name).cloned(),
                ..FitSummary::of(name, model)
            };
            let mut v = vec![
                of("implicit", &m.implicit),
                of("with-road", &m.with_disturbance),
            ];
            if let Some(b) = &m.bilinear {
                v.push(of("bilinear", b));
            }
            if let Some(r) = &m.ride {
                v.push(of("ride", r));
            }
            if let Some(d) = &m.damper {
                v.push(of("bgpc", &d.with_road));
                v.push(of("bgpc-implicit", &d.implicit));
            }
            v
        });
        let baselines = law::BaselineGains::of(e, &vehicle);
        let passivity = Some(law::mr_passivity(
            &mr_damper::presets::hmmwv_bidirectional(),
            vehicle.motion_ratio(0),
        ));
        let mut designs = BTreeMap::new();
        for c in controllers {
            designs.insert(
                c,
                law::design(
                    e,
                    c,
                    models.as_deref(),
                    &baselines,
                    passivity.clone(),
                    vehicle.stop_clearance_m(),
                )?,
            );
        }
        Ok(Self {
            experiment,
            vehicle,
            roads: road_map,
            models,
            fits,
            designs,
            baselines,
            passivity,
        })
    }

    /// Controller `c` designed as in the experiment but with the control weight R1 =
    /// `r1`·I (per N²), for the response-matched protocol.
    ///
    /// # Errors
    /// `c` has no scalar control weight ([`ControllerKind::has_scalar_r1`]), `r1` is not
    /// finite and > 0, or the design fails.
    pub fn design_with_r1(&self, c: ControllerKind, r1: f64) -> Result<Design, SimError> {
        let e = &self.experiment;
        if !(c.has_scalar_r1() && r1.is_finite() && r1 > 0.0) {
            return Err(SimError::Config(ConfigError::Invalid {
                file: e.source.clone(),
                field: format!("controller.{}.r1", c.name()),
                reason: format!("a positive control weight of a linear GPC law, got {r1:e}"),
            }));
        }
        let mut e = e.clone();
        e.controller.entry(c.name().to_owned()).or_default().r1 = Some(r1);
        law::design(
            &e,
            c,
            self.models.as_deref(),
            &self.baselines,
            self.passivity.clone(),
            self.vehicle.stop_clearance_m(),
        )
    }

    /// The designed controller `c`.
    ///
    /// # Errors
    /// `c` is not among the experiment's controllers.
    pub fn design(&self, c: ControllerKind) -> Result<&Design, SimError> {
        self.designs.get(&c).ok_or_else(|| {
            SimError::Config(ConfigError::Invalid {
                file: self.experiment.source.clone(),
                field: "sweep.controllers".into(),
                reason: format!("controller `{}` is not part of this experiment", c.name()),
            })
        })
    }
}

/// Whether the force models are identified on the semi-active vehicle (MR dampers driven
/// by random currents, the realised damper force as the input): when the experiment's
/// actuator is the MR damper and the data is simulated, so a force-commanded law has a
/// model of the vehicle it drives.
fn needs_ride_model(e: &Experiment) -> bool {
    e.controllers().contains(&ControllerKind::GpcRide)
}

/// bGPC in the coefficient form has its own models (identified on the MR vehicle).
fn needs_damper_model(e: &Experiment) -> bool {
    e.controllers().contains(&ControllerKind::Bgpc)
        && e.bgpc.form == BgpcForm::Coefficient
        && e.identification.data_file.is_none()
}

fn semi_active_id(e: &Experiment) -> bool {
    e.actuator.kind == ActuatorKind::MrDamper
        && e.identification.data_file.is_none()
        && e.identification.on_driven_vehicle
}

/// A model's one-step fit on held-out data.
fn score(
    model: &gpc_core::ArxModel,
    u: &faer::Mat<f64>,
    y: &faer::Mat<f64>,
    d: &faer::Mat<f64>,
) -> Result<HeldOutFit, SimError> {
    HeldOutFit::of(model, u, y, d).map_err(|source| SimError::Identification {
        what: "held-out fit".into(),
        source,
    })
}

/// bGPC's models of the MR vehicle (with the road and implicit), from the ride experiment
/// when it is shared (`shared`: its data, held-out data and model), else from their own,
/// with their held-out fits.
fn damper_models(
    e: &Experiment,
    vehicle: &Vehicle,
    shared: Option<(IdData, IdData, gpc_core::ArxModel)>,
    held_out: &mut BTreeMap<String, HeldOutFit>,
) -> Result<identification::DamperModels, SimError> {
    let id = &e.identification;
    let next = id.seed.wrapping_add(1);
    // On the MR vehicle whatever `actuator.kind` says: bGPC always drives the damper.
    let (d, h) = match shared {
        Some((data, h, with_road)) => (
            identification::DamperModels {
                with_road,
                implicit: identification::fit_damper_implicit(e, &data)?,
            },
            h,
        ),
        None => {
            let samples = e.ride.identification_samples;
            let dt = e.vehicle.control_period_s;
            let needed = id.speed_kmh / 3.6 * dt * samples as f64 + vehicle.wheelbase_m();
            let road = roads::build(e, &id.road, needed)?;
            let sim = |seed| {
                identification::simulate_semi_active_with(
                    e,
                    vehicle,
                    &vehicle.damper_sensors,
                    &road,
                    samples,
                    seed,
                )
            };
            (identification::fit_damper(e, &sim(id.seed)?)?, sim(next)?)
        }
    };
    let none = faer::Mat::<f64>::zeros(h.u.nrows(), 0);
    held_out.insert(
        "bgpc".to_owned(),
        score(&d.with_road, &h.u, &h.y_ride, &h.d)?,
    );
    held_out.insert(
        "bgpc-implicit".to_owned(),
        score(&d.implicit, &h.u, &h.y_ride, &none)?,
    );
    Ok(d)
}

/// The report's bilinear model (coil currents), with its held-out fit.
fn bilinear_model(
    e: &Experiment,
    vehicle: &Vehicle,
    held_out: &mut BTreeMap<String, HeldOutFit>,
) -> Result<gpc_core::ArxModel, SimError> {
    let id = &e.identification;
    let next = id.seed.wrapping_add(1);
    let dt = e.vehicle.control_period_s;
    let l = identification::bilinear_samples(e, vehicle.n_corners(), vehicle.sensors.len());
    let needed = id.speed_kmh / 3.6 * dt * l as f64 + vehicle.wheelbase_m();
    let road = roads::build(e, &id.road, needed)?;
    let data = identification::simulate_bilinear(e, vehicle, &road)?;
    let model = identification::fit_bilinear(e, &data)?;
    let mut x = e.clone();
    x.identification.seed = next;
    let h = identification::simulate_bilinear(&x, vehicle, &road)?;
    let none = faer::Mat::<f64>::zeros(h.u.nrows(), 0);
    held_out.insert("bilinear".to_owned(), score(&model, &h.u, &h.y, &none)?);
    Ok(model)
}

fn identify_cached(e: &Experiment, vehicle: &Vehicle) -> Result<Arc<IdentifiedModels>, SimError> {
    let key = id_key(e);
    if let Some(m) = cache().lock().ok().and_then(|c| c.get(&key).cloned()) {
        return Ok(m);
    }
    let id = &e.identification;
    // The simulated identification experiment of `samples` samples with `seed`: on the
    // semi-active vehicle when the force models are to be of it, else on the passive one.
    let experiment = |samples: usize, seed: u64| -> Result<IdData, SimError> {
        let dt = e.vehicle.control_period_s;
        let needed = id.speed_kmh / 3.6 * dt * samples as f64 + vehicle.wheelbase_m();
        let road = roads::build(e, &id.road, needed)?;
        if semi_active_id(e) {
            identification::simulate_semi_active(e, vehicle, &road, samples, seed)
        } else {
            let mut x = e.clone();
            x.identification.samples = samples;
            x.identification.seed = seed;
            identification::simulate(&x, vehicle, &road)
        }
    };
    // Held-out data: the same experiment with the next seed.
    let next = id.seed.wrapping_add(1);
    let simulated = id.data_file.is_none();
    let data = if let Some(f) = &id.data_file {
        let names: Vec<String> = vehicle
            .sensors
            .channels
            .iter()
            .map(|c| c.name.clone())
            .collect();
        identification::read_csv(&e.resolve(f), vehicle.n_corners(), &names)?
    } else {
        experiment(id.samples, id.seed)?
    };
    let mut held_out = BTreeMap::new();
    // On the MR vehicle with the semi-active ride law, the ride experiment is bGPC's too
    // (same channels, samples, seed and road): its data and model are shared, not redone.
    let ride_is_damper = simulated && semi_active_id(e) && e.ride.semi_active_passivity;
    let mut shared = None;
    let ride = if needs_ride_model(e) {
        // The same experiment, run for longer (`ride.identification_samples`).
        let ride_data = if simulated {
            experiment(e.ride.identification_samples, id.seed)?
        } else {
            data.clone()
        };
        let model = identification::fit_ride(e, &ride_data)?;
        if simulated {
            let h = experiment(e.ride.identification_samples, next)?;
            held_out.insert("ride".to_owned(), score(&model, &h.u, &h.y_ride, &h.d)?);
            if ride_is_damper {
                shared = Some((ride_data, h, model.clone()));
            }
        }
        Some(model)
    } else {
        None
    };
    let mut models = identification::fit(e, data)?;
    models.ride = ride;
    if simulated {
        let h = experiment(id.samples, next)?;
        let none = faer::Mat::<f64>::zeros(h.u.nrows(), 0);
        held_out.insert(
            "implicit".to_owned(),
            score(&models.implicit, &h.u, &h.y, &none)?,
        );
        held_out.insert(
            "with-road".to_owned(),
            score(&models.with_disturbance, &h.u, &h.y, &h.d)?,
        );
    }
    if needs_damper_model(e) {
        models.damper = Some(damper_models(e, vehicle, shared, &mut held_out)?);
    }
    if e.controllers().contains(&ControllerKind::Bgpc) && e.bgpc.form == BgpcForm::Current {
        models.bilinear = Some(bilinear_model(e, vehicle, &mut held_out)?);
    }
    models.held_out = held_out;
    let models = Arc::new(models);
    if let Ok(mut c) = cache().lock() {
        c.insert(key, Arc::clone(&models));
    }
    Ok(models)
}
