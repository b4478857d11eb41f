//! The plant of an experiment: parameters, integrator and sensor model, and fresh plant
//! instances for each run (runs never share mutable state, so sweeps parallelise freely).

use crate::config::{Experiment, PlantKind};
use crate::error::ConfigError;
use vehicle_dyn::{
    FullCar, FullCarParams, GRAVITY_MPS2, Integrator, Plant, QuarterCar, QuarterCarParams,
    SensorModel,
};

/// Vehicle parameters of either model.
#[derive(Debug, Clone, PartialEq)]
pub enum VehicleParams {
    /// 7-DOF full vehicle.
    Full(FullCarParams),
    /// Quarter car.
    Quarter(QuarterCarParams),
}

impl VehicleParams {
    /// The same vehicle with sprung mass `m_kg`; the pitch and roll inertias (full car)
    /// are the given ones or scaled with the mass (a payload spread like the body).
    #[must_use]
    pub fn with_sprung_mass(
        &self,
        m_kg: f64,
        pitch_kgm2: Option<f64>,
        roll_kgm2: Option<f64>,
    ) -> Self {
        match self {
            VehicleParams::Full(p) => {
                let mut q = p.clone();
                let r = m_kg / p.sprung_mass_kg;
                q.sprung_mass_kg = m_kg;
                q.pitch_inertia_kgm2 = pitch_kgm2.unwrap_or(p.pitch_inertia_kgm2 * r);
                q.roll_inertia_kgm2 = roll_kgm2.unwrap_or(p.roll_inertia_kgm2 * r);
                VehicleParams::Full(q)
            }
            VehicleParams::Quarter(p) => {
                let mut q = p.clone();
                q.sprung_mass_kg = m_kg;
                VehicleParams::Quarter(q)
            }
        }
    }
}

impl VehicleParams {
    /// The same vehicle with every passive damper's rates (compression and rebound)
    /// multiplied by `scale` (a damper failure or a worn damper).
    #[must_use]
    pub fn with_damper_scale(&self, scale: f64) -> Self {
        let s = |p: &mut vehicle_dyn::SuspensionParams| {
            p.damper_compression_strut_ns_per_m *= scale;
            p.damper_rebound_strut_ns_per_m *= scale;
        };
        let mut q = self.clone();
        match &mut q {
            VehicleParams::Full(p) => {
                s(&mut p.front.suspension);
                s(&mut p.rear.suspension);
            }
            VehicleParams::Quarter(p) => s(&mut p.suspension),
        }
        q
    }

    /// The same vehicle with every tyre's vertical stiffness multiplied by `scale` (a tyre
    /// pressure change).
    #[must_use]
    pub fn with_tire_stiffness_scale(&self, scale: f64) -> Self {
        let mut q = self.clone();
        match &mut q {
            VehicleParams::Full(p) => {
                p.front.tire.stiffness_n_per_m *= scale;
                p.rear.tire.stiffness_n_per_m *= scale;
            }
            VehicleParams::Quarter(p) => p.tire.stiffness_n_per_m *= scale,
        }
        q
    }
}

/// A plant of either model (static dispatch in the hot loop).
/// One plant per run, built once and stepped in place: the size difference does not
/// matter, and boxing would add an indirection to every step.
#[allow(clippy::large_enum_variant)]
#[derive(Debug, Clone)]
pub enum AnyPlant {
    /// 7-DOF full vehicle.
    Full(FullCar),
    /// Quarter car.
    Quarter(QuarterCar),
}

impl AnyPlant {
    /// The plant behind the common interface.
    pub fn as_plant(&self) -> &dyn Plant {
        match self {
            AnyPlant::Full(p) => p,
            AnyPlant::Quarter(p) => p,
        }
    }
    /// The plant behind the common interface, mutable.
    pub fn as_plant_mut(&mut self) -> &mut dyn Plant {
        match self {
            AnyPlant::Full(p) => p,
            AnyPlant::Quarter(p) => p,
        }
    }
}

/// Everything about the vehicle that the runs of an experiment share.
#[derive(Debug, Clone)]
pub struct Vehicle {
    /// Parameters as given (the passive vehicle; [`Vehicle::plant`] removes the dampers
    /// when an MR damper takes their place).
    pub params: VehicleParams,
    /// Integration settings.
    pub integrator: Integrator,
    /// Sensor channels of the controllers (`docs/design.md` §8).
    pub sensors: SensorModel,
    /// Sensor channels of the ride preset `gpc-ride` (SI body accelerations, then the
    /// suspension strokes).
    pub ride_sensors: SensorModel,
    /// The semi-active laws' channels: the ride channels with the stroke velocities after
    /// them (bGPC's model, and gpc-ride's on the MR damper).
    pub damper_sensors: SensorModel,
}

impl Vehicle {
    /// Builds the vehicle of an experiment.
    ///
    /// # Errors
    /// Unknown preset, unreadable or invalid parameter file, invalid integrator settings.
    pub fn from_experiment(e: &Experiment) -> Result<Self, ConfigError> {
        let v = &e.vehicle;
        let verr = |source| ConfigError::Vehicle {
            file: e.source.clone(),
            source: Box::new(source),
        };
        let params = match (v.model, &v.params_file) {
            (PlantKind::FullCar, Some(f)) => {
                VehicleParams::Full(FullCarParams::from_toml_file(&e.resolve(f)).map_err(verr)?)
            }
            (PlantKind::QuarterCar, Some(f)) => VehicleParams::Quarter(
                QuarterCarParams::from_toml_file(&e.resolve(f)).map_err(verr)?,
            ),
            // The preset name was validated with the experiment; the default is the first.
            (PlantKind::FullCar, None) => VehicleParams::Full(
                v.preset
                    .as_deref()
                    .and_then(FullCarParams::preset)
                    .unwrap_or_else(FullCarParams::hmmwv_modified),
            ),
            (PlantKind::QuarterCar, None) => VehicleParams::Quarter(
                v.preset
                    .as_deref()
                    .and_then(QuarterCarParams::preset)
                    .unwrap_or_else(QuarterCarParams::hmmwv_modified_front),
            ),
        };
        let params = match v.sprung_mass_kg {
            Some(m) => params.with_sprung_mass(m, None, None),
            None => params,
        };
        let params = match (params, v.pitch_inertia_kgm2) {
            (VehicleParams::Full(mut p), Some(i)) => {
                p.pitch_inertia_kgm2 = i;
                VehicleParams::Full(p)
            }
            (params, _) => params,
        };
        let integrator = Integrator::new(v.control_period_s, v.substeps).map_err(verr)?;
        let sensors = match v.model {
            PlantKind::FullCar => SensorModel::default(),
            PlantKind::QuarterCar => SensorModel::quarter_car(),
        };
        let mut damper_sensors = match v.model {
            PlantKind::FullCar => SensorModel::ride_full_car(),
            PlantKind::QuarterCar => SensorModel::ride_quarter_car(),
        };
        let ride_sensors = damper_sensors.clone();
        // A semi-active law plans with what a damper can give at the stroke velocity it
        // predicts, so its model predicts them too (unweighted outputs after the strokes).
        let n = match v.model {
            PlantKind::FullCar => 4,
            PlantKind::QuarterCar => 1,
        };
        for i in 0..n {
            damper_sensors
                .channels
                .push(vehicle_dyn::SensorChannel::new(
                    &format!("stroke_velocity_{}_mps", ["fl", "fr", "rl", "rr"][i]),
                    vehicle_dyn::Quantity::StrokeVelocity(i),
                    1.0,
                ));
        }
        let ride_sensors = if e.actuator.kind == crate::config::ActuatorKind::MrDamper
            && e.ride.semi_active_passivity
        {
            damper_sensors.clone()
        } else {
            ride_sensors
        };
        Ok(Self {
            params,
            integrator,
            sensors,
            ride_sensors,
            damper_sensors,
        })
    }

    /// Number of corners (actuators).
    #[must_use]
    pub fn n_corners(&self) -> usize {
        match self.params {
            VehicleParams::Full(_) => 4,
            VehicleParams::Quarter(_) => 1,
        }
    }

    /// Motion ratio (strut stroke per wheel stroke) of a corner (FL, FR, RL, RR; 0 for the
    /// quarter car).
    #[must_use]
    pub fn motion_ratio(&self, corner: usize) -> f64 {
        match &self.params {
            VehicleParams::Full(p) if corner < 2 => p.front.suspension.motion_ratio,
            VehicleParams::Full(p) => p.rear.suspension.motion_ratio,
            VehicleParams::Quarter(p) => p.suspension.motion_ratio,
        }
    }

    /// The MR dampers of the semi-active vehicle, one per corner at its motion ratio, at
    /// coil current `current_a` (A).
    #[must_use]
    pub fn mr_elements(&self, current_a: f64) -> Vec<crate::mr_element::MrElement> {
        self.mr_elements_mismatched(current_a, 1.0)
    }

    /// [`Vehicle::mr_elements`] whose real dampers yield `yield_scale` times the nominal
    /// force while their inverses believe in the nominal one (`[mr_damper] yield_scale`).
    #[must_use]
    pub fn mr_elements_mismatched(
        &self,
        current_a: f64,
        yield_scale: f64,
    ) -> Vec<crate::mr_element::MrElement> {
        (0..self.n_corners())
            .map(|c| {
                crate::mr_element::MrElement::hmmwv(current_a)
                    .with_motion_ratio(self.motion_ratio(c))
                    .with_yield_scale(yield_scale)
            })
            .collect()
    }

    /// The integrator of the semi-active vehicle: the configured one, with more substeps if
    /// the MR damper's steepest slope at the wheel needs them to stay stable
    /// ([`vehicle_dyn::integrate::stable_substeps`] on the lightest unsprung mass).
    #[must_use]
    pub fn semi_active_integrator(&self, params: &VehicleParams) -> Integrator {
        use vehicle_dyn::ForceElement;
        let slope = self
            .mr_elements(0.0)
            .iter()
            .map(ForceElement::max_slope_ns_per_m)
            .fold(0.0f64, f64::max);
        let mass = match params {
            VehicleParams::Full(p) => p.front.unsprung_mass_kg.min(p.rear.unsprung_mass_kg),
            VehicleParams::Quarter(p) => p.unsprung_mass_kg,
        };
        let dt = self.integrator.control_period_s();
        let n =
            vehicle_dyn::integrate::stable_substeps(dt, slope, mass, self.integrator.substeps());
        Integrator::new(dt, n).unwrap_or(self.integrator)
    }

    /// Bump-stop clearance, m: the smallest compression or rebound travel of any corner.
    #[must_use]
    pub fn stop_clearance_m(&self) -> f64 {
        let s = |c: &vehicle_dyn::SuspensionParams| c.travel_compression_m.min(c.travel_rebound_m);
        match &self.params {
            VehicleParams::Full(p) => s(&p.front.suspension).min(s(&p.rear.suspension)),
            VehicleParams::Quarter(p) => s(&p.suspension),
        }
    }

    /// Wheelbase, m (0 for the quarter car).
    #[must_use]
    pub fn wheelbase_m(&self) -> f64 {
        match &self.params {
            VehicleParams::Full(p) => p.wheelbase_m(),
            VehicleParams::Quarter(_) => 0.0,
        }
    }

    /// A fresh plant at static equilibrium; `semi_active` removes the passive dampers
    /// (an MR damper takes their place).
    ///
    /// # Errors
    /// Invalid parameters (already validated, so only if they were changed by hand).
    pub fn plant(&self, semi_active: bool) -> Result<AnyPlant, vehicle_dyn::ParamError> {
        self.plant_of(&self.params, semi_active)
    }

    /// A fresh plant of `params` (e.g. after a payload change) with this vehicle's
    /// integrator.
    ///
    /// # Errors
    /// Invalid parameters.
    pub fn plant_of(
        &self,
        params: &VehicleParams,
        semi_active: bool,
    ) -> Result<AnyPlant, vehicle_dyn::ParamError> {
        let integrator = if semi_active {
            self.semi_active_integrator(params)
        } else {
            self.integrator
        };
        Ok(match params {
            VehicleParams::Full(p) => {
                let p = if semi_active {
                    without_dampers_full(p)
                } else {
                    p.clone()
                };
                AnyPlant::Full(FullCar::new(&p, integrator)?)
            }
            VehicleParams::Quarter(p) => {
                let mut p = p.clone();
                if semi_active {
                    p.suspension.damper_compression_strut_ns_per_m = 0.0;
                    p.suspension.damper_rebound_strut_ns_per_m = 0.0;
                }
                AnyPlant::Quarter(QuarterCar::new(&p, integrator)?)
            }
        })
    }

    /// Each corner as a quarter car: its share of the sprung mass (from its static load;
    /// the quarter car's whole sprung mass), unsprung mass, wheel rate and tire rate.
    #[must_use]
    pub fn corner_models(&self) -> Vec<CornerModel> {
        match &self.params {
            VehicleParams::Full(p) => {
                let loads = p.static_wheel_loads_n();
                (0..4)
                    .map(|i| {
                        let c = if i < 2 { &p.front } else { &p.rear };
                        CornerModel {
                            sprung_mass_kg: loads[i] / GRAVITY_MPS2 - c.unsprung_mass_kg,
                            unsprung_mass_kg: c.unsprung_mass_kg,
                            wheel_rate_n_per_m: c.suspension.wheel_rate_n_per_m(),
                            tire_rate_n_per_m: c.tire.stiffness_n_per_m,
                        }
                    })
                    .collect()
            }
            VehicleParams::Quarter(p) => vec![CornerModel {
                sprung_mass_kg: p.sprung_mass_kg,
                unsprung_mass_kg: p.unsprung_mass_kg,
                wheel_rate_n_per_m: p.suspension.wheel_rate_n_per_m(),
                tire_rate_n_per_m: p.tire.stiffness_n_per_m,
            }],
        }
    }

    /// Skyhook coefficient per corner, N·s/m: `2ζ√(k_w m_c)` with the wheel rate and the
    /// corner's share of the sprung mass (from its static load), unless given.
    #[must_use]
    pub fn skyhook_coefficients(&self, c_sky: Option<f64>, zeta: f64) -> Vec<f64> {
        self.corner_models()
            .iter()
            .map(|c| c_sky.unwrap_or(2.0 * zeta * (c.wheel_rate_n_per_m * c.sprung_mass_kg).sqrt()))
            .collect()
    }

    /// Groundhook coefficient per corner, N·s/m: `2ζ√((k_w + k_t) m_u)`
    /// ([`crate::baselines::groundhook_coefficient`]), unless given.
    #[must_use]
    pub fn groundhook_coefficients(&self, c_gnd: Option<f64>, zeta: f64) -> Vec<f64> {
        self.corner_models()
            .iter()
            .map(|c| {
                c_gnd.unwrap_or_else(|| {
                    crate::baselines::groundhook_coefficient(
                        c.wheel_rate_n_per_m,
                        c.tire_rate_n_per_m,
                        c.unsprung_mass_kg,
                        zeta,
                    )
                })
            })
            .collect()
    }

    /// Mixed SH–ADD crossover frequency per corner, rad/s: the corner's lower invariant
    /// frequency ([`crate::baselines::invariant_frequency_rad_per_s`]), unless given.
    #[must_use]
    pub fn sh_add_alphas(&self, alpha: Option<f64>) -> Vec<f64> {
        self.corner_models()
            .iter()
            .map(|c| {
                alpha.unwrap_or_else(|| {
                    crate::baselines::invariant_frequency_rad_per_s(
                        c.sprung_mass_kg,
                        c.unsprung_mass_kg,
                        c.wheel_rate_n_per_m,
                        c.tire_rate_n_per_m,
                    )
                })
            })
            .collect()
    }
}

/// One corner of the vehicle seen as a quarter car (what the baselines' default gains are
/// computed from).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CornerModel {
    /// The corner's share of the sprung mass, kg.
    pub sprung_mass_kg: f64,
    /// Unsprung mass, kg.
    pub unsprung_mass_kg: f64,
    /// Suspension wheel rate (strut rate × motion ratio²), N/m.
    pub wheel_rate_n_per_m: f64,
    /// Tire vertical stiffness, N/m.
    pub tire_rate_n_per_m: f64,
}

fn without_dampers_full(p: &FullCarParams) -> FullCarParams {
    let mut p = p.clone();
    for c in [&mut p.front, &mut p.rear] {
        c.suspension.damper_compression_strut_ns_per_m = 0.0;
        c.suspension.damper_rebound_strut_ns_per_m = 0.0;
    }
    p
}
