//! Experiment files (TOML): what to simulate, validated field by field.
//!
//! Every section has documented defaults, so an empty file is the embedded default
//! experiment (the report's set-up, [`DEFAULT_EXPERIMENT`]). Unknown keys are refused with
//! toml's line and column; every value is checked by [`Experiment::validate`], and a bad
//! one is reported with its dotted field path (e.g. `sweep.speeds_kmh[3]`).
//! Units: SI everywhere except the fields whose names say `_kmh` (vehicle speed, the unit
//! engineers quote it in).

use crate::error::ConfigError;
pub use gpc_core::control::FutureDisturbance;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// The embedded default experiment: modified HMMWV, 7-DOF, Sine road, open loop, the
/// three linear GPC variants of the report and the ride preset `gpc-ride`, 5 … 80 km/h
/// (`docs/design.md` §14). `ridectl sweep` with no arguments runs it.
pub const DEFAULT_EXPERIMENT: &str = include_str!("../experiments/report_sine.toml");

/// Name used in messages for the embedded default.
pub const EMBEDDED_NAME: &str = "<embedded default experiment>";

/// Which ride model to simulate.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum PlantKind {
    /// The 7-DOF full vehicle (heave, pitch, roll, four wheel hops).
    FullCar,
    /// The 2-DOF quarter car.
    QuarterCar,
}

/// How the controller's command reaches the vehicle.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ActuatorKind {
    /// An ideal force actuator in parallel with the passive damper, clipped at
    /// `force_limit_n`.
    Ideal,
    /// The bidirectional MR damper replaces the passive damper; a wanted force is turned
    /// into a coil current by the damper's inverse model, and what the damper cannot give
    /// is clipped (clipped-optimal semi-active control).
    MrDamper,
}

/// A controller of the sweep.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ControllerKind {
    /// Open loop: the passive vehicle (with an MR damper: held at `mr_damper.passive_current_a`).
    Passive,
    /// Skyhook baseline: `F = −c_sky · v_body` at each corner.
    Skyhook,
    /// GPC with implicit disturbance (road unmeasured).
    GpcImplicit,
    /// GPC with explicit disturbance (past road heights measured).
    GpcExplicit,
    /// GPC with preview (road ahead measured over `hd` steps).
    GpcPreview,
    /// Constrained preview GPC: the force limit (or, with an MR damper, the passivity
    /// constraint) solved as a QP by Clarabel.
    GpcConstrained,
    /// Bilinear GPC commanding the MR damper's coil current directly.
    Bgpc,
    /// The ride preset (`[ride]`): constrained preview GPC on a model that also predicts the
    /// four suspension travels, with a long preview and prediction horizon, move blocking,
    /// the travels softly bounded inside the bump stops and the weights on the body's
    /// heave, pitch and roll accelerations (the crew's vertical acceleration), not on the
    /// report's pitch angle.
    GpcRide,
    /// Semi-active baseline: the MR damper held at the lowest field, the bottom of its
    /// current range (−1 A on the HMMWV preset, where the coil cancels the magnet). Always
    /// drives the MR dampers.
    MrMin,
    /// Semi-active baseline: the MR damper held at the highest field, the top of its current
    /// range (+1.5 A on the HMMWV preset). Always drives the MR dampers.
    MrMax,
    /// Groundhook baseline: a damper from each wheel to the ground, force on the wheel
    /// `−c_gnd · v_wheel` (so `+c_gnd · v_wheel` on the body), `[groundhook]`.
    Groundhook,
    /// Mixed skyhook–ADD (Savaresi & Spelta 2007), `[sh_add]`: a two-state damper (the MR
    /// coil at the low or the high current) switching per corner between skyhook's and the
    /// acceleration-driven damper's rule on the sign of `z̈² − α² ż²`. Always drives the MR
    /// dampers.
    ShAdd,
}

impl ControllerKind {
    /// Every controller, in report order, then the semi-active baselines.
    pub const ALL: [ControllerKind; 12] = [
        ControllerKind::Passive,
        ControllerKind::Skyhook,
        ControllerKind::GpcImplicit,
        ControllerKind::GpcExplicit,
        ControllerKind::GpcPreview,
        ControllerKind::GpcConstrained,
        ControllerKind::Bgpc,
        ControllerKind::GpcRide,
        ControllerKind::MrMin,
        ControllerKind::MrMax,
        ControllerKind::Groundhook,
        ControllerKind::ShAdd,
    ];

    /// The kebab-case name used in files and on the command line.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            ControllerKind::Passive => "passive",
            ControllerKind::Skyhook => "skyhook",
            ControllerKind::GpcImplicit => "gpc-implicit",
            ControllerKind::GpcExplicit => "gpc-explicit",
            ControllerKind::GpcPreview => "gpc-preview",
            ControllerKind::GpcConstrained => "gpc-constrained",
            ControllerKind::Bgpc => "bgpc",
            ControllerKind::GpcRide => "gpc-ride",
            ControllerKind::MrMin => "mr-min",
            ControllerKind::MrMax => "mr-max",
            ControllerKind::Groundhook => "groundhook",
            ControllerKind::ShAdd => "sh-add",
        }
    }

    /// Parses a kebab-case name.
    #[must_use]
    pub fn from_name(s: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|c| c.name() == s)
    }

    /// Whether this controller's design has the one scalar control weight `gpc.r1` (the
    /// linear GPC laws of the report; the response-matched protocol searches it).
    #[must_use]
    pub fn has_scalar_r1(self) -> bool {
        matches!(
            self,
            ControllerKind::GpcImplicit
                | ControllerKind::GpcExplicit
                | ControllerKind::GpcPreview
                | ControllerKind::GpcConstrained
        )
    }

    /// Whether this controller is a GPC law designed from an identified model.
    #[must_use]
    pub fn is_gpc(self) -> bool {
        self.has_scalar_r1() || matches!(self, ControllerKind::Bgpc | ControllerKind::GpcRide)
    }

    /// Whether this controller is one of the baselines the field compares against
    /// (skyhook, groundhook, mixed SH–ADD, the MR damper at fixed currents): neither the
    /// open loop nor a GPC law.
    #[must_use]
    pub fn is_baseline(self) -> bool {
        matches!(
            self,
            ControllerKind::Skyhook
                | ControllerKind::Groundhook
                | ControllerKind::ShAdd
                | ControllerKind::MrMin
                | ControllerKind::MrMax
        )
    }

    /// Whether this controller commands MR coil currents, so that it always runs on the
    /// semi-active vehicle whatever `actuator.kind` says (bGPC, the fixed currents, mixed
    /// SH–ADD).
    #[must_use]
    pub fn drives_mr_damper(self) -> bool {
        matches!(
            self,
            ControllerKind::Bgpc
                | ControllerKind::MrMin
                | ControllerKind::MrMax
                | ControllerKind::ShAdd
        )
    }
}

/// `[vehicle]`: the plant.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct VehicleSection {
    /// `"full-car"` (default) or `"quarter-car"`.
    pub model: PlantKind,
    /// Preset name. Full car: `hmmwv-modified` (default, `docs/design.md` §9.2), `hmmwv-basic` or
    /// `hmmwv-modified-report` (the modified vehicle with its pitch inertia fitted to the
    /// report's open-loop pitch peak, `docs/vehicle.md`).
    /// Quarter car: `hmmwv-modified-front` (default for the quarter car),
    /// `hmmwv-modified-rear`, `astr-rig`, `mathworks`.
    pub preset: Option<String>,
    /// A parameter TOML file (vehicle-dyn's format) instead of a preset, relative to the
    /// experiment file.
    pub params_file: Option<PathBuf>,
    /// Sprung mass override, kg (pitch and roll inertias scaled with it); none: the
    /// preset's.
    pub sprung_mass_kg: Option<f64>,
    /// Pitch inertia override of the full car, kg·m² (applied after `sprung_mass_kg`);
    /// none: the preset's. `ridectl calibrate` fits it (`docs/vehicle.md`).
    pub pitch_inertia_kgm2: Option<f64>,
    /// Control period, s (default 0.01, report).
    pub control_period_s: f64,
    /// RK4 substeps per control period (default 10, i.e. 1 ms).
    pub substeps: usize,
}

impl Default for VehicleSection {
    fn default() -> Self {
        Self {
            model: PlantKind::FullCar,
            preset: None,
            params_file: None,
            sprung_mass_kg: None,
            pitch_inertia_kgm2: None,
            control_period_s: 0.01,
            substeps: 10,
        }
    }
}

/// `[actuator]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ActuatorSection {
    /// `"ideal"` (default) or `"mr-damper"`. bGPC always commands the MR damper's current.
    pub kind: ActuatorKind,
    /// Ideal actuator force limit, N (default 1.5e5, report Table 2).
    pub force_limit_n: f64,
}

impl Default for ActuatorSection {
    fn default() -> Self {
        Self {
            kind: ActuatorKind::Ideal,
            force_limit_n: 1.5e5,
        }
    }
}

/// `[mr_damper]`: the semi-active damper used by `actuator.kind = "mr-damper"` and bGPC.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct MrDamperSection {
    /// Coil current of the open-loop (passive) MR vehicle, A (default 0: the permanent
    /// magnet's fail-safe field alone).
    pub passive_current_a: f64,
    /// Time into each run at which the damper driver loses power (fail-safe test), s;
    /// none by default.
    pub power_loss_at_s: Option<f64>,
    /// The real dampers' yield force relative to the nominal damper the models were
    /// identified with and the inverse believes in (default 1; 0.8 and 1.2 are the ±20 %
    /// mismatch study of `docs/semi-active.md`). Range 0.1 … 10.
    pub yield_scale: f64,
}

impl Default for MrDamperSection {
    fn default() -> Self {
        Self {
            passive_current_a: 0.0,
            power_loss_at_s: None,
            yield_scale: 1.0,
        }
    }
}

/// `[payload]`: a load taken on mid-run (issue 9): at `at_s` the sprung mass and the
/// pitch and roll inertias step to new values (inertias scaled with the mass unless
/// given), and/or the passive dampers change (`damper_scale`, issue 24). The vehicle is taken to be at its new static equilibrium with the same
/// deviation state (the load is set down gently).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PayloadSection {
    /// Time of the step, s from the start of each run (none: no payload change).
    pub at_s: Option<f64>,
    /// Sprung mass after the step, kg.
    pub sprung_mass_kg: Option<f64>,
    /// Pitch inertia after the step, kg·m² (default: scaled with the mass).
    pub pitch_inertia_kgm2: Option<f64>,
    /// Roll inertia after the step, kg·m² (default: scaled with the mass).
    pub roll_inertia_kgm2: Option<f64>,
    /// The passive dampers' rates after the step, as a multiple of the preset's (a damper
    /// failure: e.g. 0.3; range 0 … 10; default: unchanged). With or without a mass.
    pub damper_scale: Option<f64>,
    /// The tyres' vertical stiffness after the step, as a multiple of the preset's (a
    /// pressure change: e.g. 0.5 for deflated tyres; range 0.1 … 10; default: unchanged).
    pub tire_stiffness_scale: Option<f64>,
}

/// `[road_change]`: the road changes mid-run (issue 9), e.g. ISO 8608 class C to E.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RoadChangeSection {
    /// Distance at which the second road starts, m (none: no change).
    pub at_m: Option<f64>,
    /// The road driven from `at_m` on (a built-in or `[[road]]` name).
    pub road: Option<String>,
}

/// `[adaptive]`: adaptive GPC (online identification and redesign, issue 9).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct AdaptiveSection {
    /// Make every GPC variant adaptive (default false).
    pub enabled: bool,
    /// Forgetting factor λ (default 0.995, a memory of ≈ 2 s at 100 Hz).
    pub forgetting: f64,
    /// Samples between scheduled redesigns (default 200).
    pub redesign_every: usize,
    /// Samples between prediction checks (default 25).
    pub check_every: usize,
    /// Samples of the prediction-check window (default 200).
    pub window: usize,
    /// Early redesign at this multiple of the post-redesign prediction error (default 2).
    pub error_trigger: f64,
    /// Dither on each actuator, N (default 0: off).
    pub dither_n: f64,
    /// Start the recursive identification from the identification experiment the initial
    /// model was fitted to (default true), as RLS is started from a batch estimate; off,
    /// the first redesigns are fitted to the first closed-loop samples alone (for the
    /// report's 96 regressors, about one sample per coefficient).
    pub seed_with_identification: bool,
    /// Fresh samples a candidate model must predict better than the running one before
    /// its gains are switched to (default 25 = 0.25 s; 0: switch at once).
    pub validation_samples: usize,
    /// The candidate's RMS error on the fresh samples times this must not exceed the
    /// running model's (default 1.05).
    pub validation_margin: f64,
    /// Largest spectral radius of the candidate gains closed around the candidate model
    /// (default 1: reject designs unstable on their own model; `inf`: no test).
    pub max_closed_loop_radius: f64,
    /// Closed-loop evidence for a switch: the candidate's gains closed around the
    /// candidate model and around the running model over the recent window must predict a
    /// GPC cost this factor below the running gains' measured one (default 1.1; 0: off;
    /// `docs/adaptive.md`).
    pub closed_loop_margin: f64,
    /// Probation after a switch: back to the previous gains when the measured cost per
    /// sample rises above this factor times the window's before the switch (default 1.5;
    /// 0: off).
    pub revert_factor: f64,
}

impl Default for AdaptiveSection {
    /// Off, seeded with the identified model, and otherwise gpc-core's
    /// [`gpc_core::control::AdaptiveSettings`] defaults.
    fn default() -> Self {
        let a = gpc_core::control::AdaptiveSettings::default();
        Self {
            enabled: false,
            forgetting: a.forgetting,
            redesign_every: a.redesign_every,
            check_every: a.check_every,
            window: a.window,
            error_trigger: a.error_trigger,
            dither_n: a.dither_std,
            seed_with_identification: true,
            validation_samples: a.validation_samples,
            validation_margin: a.validation_margin,
            max_closed_loop_radius: a.max_closed_loop_radius,
            closed_loop_margin: a.closed_loop_margin,
            revert_factor: a.revert_factor,
        }
    }
}

/// `[sweep]`: the grid of runs.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SweepSection {
    /// Roads: built-in `sine`, `curb`, `perryman3` (the surrogate, `docs/design.md` §11.4),
    /// `flat`, or the `name` of a `[[road]]` table.
    pub roads: Vec<String>,
    /// Vehicle speeds, km/h (default 5 … 80 in steps of 5, `docs/design.md` §14).
    pub speeds_kmh: Vec<f64>,
    /// Controllers; the open loop (`passive`) is always run beside them (`docs/design.md` §14).
    pub controllers: Vec<ControllerKind>,
    /// Distance driven per run, m (default 150, report §6).
    pub run_length_m: f64,
    /// Speeds whose time histories go into the MCAP log and the time-history plots, km/h.
    pub log_speeds_kmh: Vec<f64>,
    /// The most control steps one run may take (default 2 000 000: 20 000 s at the 0.01 s
    /// control period, a run's trace about 0.6 GB). A sweep with a slower speed is refused
    /// before any work, with its estimate; raise this to run it.
    pub max_run_steps: usize,
}

impl Default for SweepSection {
    fn default() -> Self {
        Self {
            roads: vec!["sine".into()],
            speeds_kmh: (1..=16).map(|k| 5.0 * f64::from(k)).collect(),
            controllers: vec![
                ControllerKind::Passive,
                ControllerKind::GpcImplicit,
                ControllerKind::GpcExplicit,
                ControllerKind::GpcPreview,
                ControllerKind::GpcRide,
            ],
            run_length_m: 150.0,
            log_speeds_kmh: vec![50.0],
            max_run_steps: 2_000_000,
        }
    }
}

/// `[gpc]`: the GPC design shared by every GPC controller (report Table 2 defaults).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct GpcSection {
    /// ARX order p (default 8).
    pub order: usize,
    /// Prediction horizon hp (default 8).
    pub hp: usize,
    /// Control horizon hc ≤ hp (default 8).
    pub hc: usize,
    /// Preview horizon hd ≤ hp (default 8 = 0.08 s).
    pub hd: usize,
    /// Output weights Q1 (diagonal, one per sensor channel; default 50, 10, 1 for body
    /// acceleration in g, pitch in deg, roll in deg).
    pub q1: Vec<f64>,
    /// Control weight R1 = r1·I, per N² (default 1e-7, report §6.2).
    pub r1: f64,
    /// What explicit GPC assumes for the current and future road heights it does not
    /// measure: `"hold"` (default: the last measured height held over the horizon, as
    /// MATLAB's MPC Toolbox assumes for a measured disturbance) or `"zero"`.
    pub future_disturbance: FutureDisturbance,
}

impl Default for GpcSection {
    /// The report's Table 2, as gpc-core's [`GpcSettings`] defaults hold it.
    fn default() -> Self {
        use gpc_core::control::{TABLE2_ORDER, TABLE2_Q1, TABLE2_R1};
        let g = gpc_core::control::GpcSettings::default();
        Self {
            order: TABLE2_ORDER,
            hp: g.horizons.prediction,
            hc: g.horizons.control,
            hd: g.horizons.preview,
            q1: TABLE2_Q1.to_vec(),
            r1: TABLE2_R1,
            future_disturbance: g.future_disturbance,
        }
    }
}

/// `[controller.<name>]`: per-controller overrides of `[gpc]` (e.g. a different R1 for
/// the implicit law, as the report tuned R per variant).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ControllerOverride {
    /// Control weight R1 = r1·I.
    pub r1: Option<f64>,
    /// Output weights Q1.
    pub q1: Option<Vec<f64>>,
    /// Prediction horizon.
    pub hp: Option<usize>,
    /// Control horizon.
    pub hc: Option<usize>,
    /// Preview horizon.
    pub hd: Option<usize>,
    /// Explicit GPC's assumption on the unmeasured road ahead (`"hold"` or `"zero"`).
    pub future_disturbance: Option<FutureDisturbance>,
}

/// `[ride]`: the ride preset `gpc-ride`. Its model predicts, besides the body's heave,
/// pitch and roll accelerations, the suspension travel of every corner (identified from the
/// same experiment as the report's models), and its constrained law keeps the predicted
/// travels inside the bump stops.
///
/// Defaults, and why (`docs/control.md`, "The ride preset"):
/// - horizons of 1 s (`hp = hd = 100` samples): at 80 km/h the road 22 m ahead, two Sine
///   wavelengths and about two body periods (1.4 Hz), so the law sees a whole bump coming
///   and going before it must commit; the report's 8 samples (0.08 s) are shorter than the
///   stroke a bump needs;
/// - 10 blocked moves of 1, 1, 2, 2, 4, 6, 10, 14, 25, 35 samples (40 QP variables for
///   four actuators instead of 400): fine resolution now, coarse later, as in MPC practice;
/// - weights 1, 4, 1 on heave (m/s²), pitch and roll (rad/s²) accelerations: the mean
///   square vertical acceleration over four floor points at x = ±2 m, y = ±1 m from the
///   CG (the cab and the rear of the body), whose cross terms cancel; absorbed power is a
///   weighted vertical acceleration, so this is what the 6 W criterion measures, not the
///   report's pitch angle. Points at ±1 m, ±0.5 m (weights 1, 1, 0.25) left the driver at
///   11.9 W at 80 km/h on Sine; 1, 4, 1 gives 3.6 W (`docs/control.md`);
/// - travel weight 3000 m⁻² and travel bound = the bump-stop clearance (the smaller of
///   compression and rebound travel) less a 10 mm margin, imposed over the first 0.2 s only
///   (where the model predicts best) and softened with a penalty that makes it exact while
///   it can be met; the weight keeps the bound inactive most of the time, so the QP is
///   solved only where it matters.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RideSection {
    /// Prediction horizon, samples (default 100 = 1 s).
    pub hp: usize,
    /// Preview horizon, samples (default 100; ≤ hp).
    pub hd: usize,
    /// Move-blocking lengths, samples (one per move; sum ≤ hp).
    pub move_blocks: Vec<usize>,
    /// Weights on the body accelerations: full car heave (m/s²)⁻², pitch and roll
    /// (rad/s²)⁻²; quarter car: the first entry on the body acceleration.
    pub q_accel: Vec<f64>,
    /// Weight on each suspension travel, m⁻² (default 3000: 0.055 m of travel costs as
    /// much as 3 m/s² of heave acceleration, which lets the body follow the road's long
    /// waves instead of running the wheels into the stops).
    pub q_travel: f64,
    /// Force weight R1 = r1·I, per N² per sample (default 1e-8: a 1 kN force costs as
    /// much as 0.1 m/s² of heave acceleration).
    pub r1: f64,
    /// Travel bound before the margin, m (default: the vehicle's bump-stop clearance).
    pub travel_limit_m: Option<f64>,
    /// Margin inside the travel bound, m (default 0.01).
    pub travel_margin_m: f64,
    /// Bound the travels at all (default true; false: the same law unconstrained but for
    /// the force limit).
    pub constrain_travel: bool,
    /// Slack penalty relative to the QP's largest Hessian diagonal (default 100).
    pub slack_penalty: f64,
    /// Bound the travels at every `constraint_stride`-th sample of the horizon (default 4).
    pub constraint_stride: usize,
    /// Bound the travels over the first `constraint_horizon` samples (default 20 = 0.2 s,
    /// where the identified model predicts best; ≤ hp). With the stride, 5 samples of 4
    /// travels: 40 rows, about 1 ms a QP; a 0.3 s window every 2nd sample measured 3.5×
    /// slower and no better.
    pub constraint_horizon: usize,
    /// Samples of the ride model's identification experiment (default 2000 = 20 s; the
    /// report's 400 samples hold too little of the 1–2 Hz body motion for 1 s predictions).
    pub identification_samples: usize,
    /// On the MR damper (`[actuator] kind = "mr-damper"`): the force weight instead of
    /// `r1` (default 2e-7, N⁻²). A damper gives no force that does not dissipate, so a plan
    /// that leans on cheap force is one the damper cannot follow; a 20 × dearer force
    /// keeps the plan within what it can (tuned on the Perryman 3 surrogate, full car,
    /// 20–80 km/h: `docs/semi-active.md`).
    pub semi_active_r1: f64,
    /// On the MR damper: the weights on the body accelerations instead of `q_accel`
    /// (default `[0.3, 0.3, 0.1]`: with [`Self::semi_active_q_driver`] the driver's own
    /// acceleration carries most of the weight, these keep the rest of the body in it).
    pub semi_active_q_accel: Vec<f64>,
    /// On the MR damper: bound every planned force to the damper's range at its predicted
    /// stroke velocity (default true). `false` plans as an actuator and only the applied
    /// force is clipped to what the damper gives (clipped-optimal control), kept for the
    /// diagnosis in `docs/semi-active.md`.
    pub semi_active_passivity: bool,
    /// On the MR damper: a weight on the driver's floor acceleration
    /// `z̈ − x·θ̈ + y·φ̈` (`[metrics] driver_x_m`, `driver_y_m`), (m/s²)⁻², added to the
    /// acceleration weights as the outer product of `[1, −x, y]` (default 1; 0: the
    /// diagonal weights alone; on the quarter car it adds to the body acceleration's
    /// weight, its one body point).
    pub semi_active_q_driver: f64,
}

impl Default for RideSection {
    fn default() -> Self {
        Self {
            hp: 100,
            hd: 100,
            move_blocks: vec![1, 1, 2, 2, 4, 6, 10, 14, 25, 35],
            q_accel: vec![1.0, 4.0, 1.0],
            q_travel: 3000.0,
            r1: 1e-8,
            travel_limit_m: None,
            travel_margin_m: 0.01,
            constrain_travel: true,
            slack_penalty: 100.0,
            constraint_stride: 4,
            constraint_horizon: 20,
            identification_samples: 2000,
            semi_active_r1: 2e-7,
            semi_active_q_accel: vec![0.3, 0.3, 0.1],
            semi_active_passivity: true,
            semi_active_q_driver: 1.0,
        }
    }
}

/// `[identification]`: the identification experiment of `docs/design.md` §12.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct IdentificationSection {
    /// Road driven during identification (default `perryman3`, the surrogate).
    pub road: String,
    /// Speed, km/h (default 40).
    pub speed_kmh: f64,
    /// Samples L at the control period (default 400).
    pub samples: usize,
    /// Standard deviation of the band-limited white-noise force on each actuator, N.
    ///
    /// Default 8000 N: on the modified HMMWV driving the Perryman 3 surrogate at 40 km/h
    /// this makes the actuator-driven share of the body response about the size of the
    /// road-driven share (`docs/design.md` §12), so neither the road (unmeasured in the implicit
    /// variant) swamps the actuator's effect nor does the excitation drive the suspension
    /// into its bump stops. `crates/sim/tests/identification.rs` checks it (body acceleration 1.4×, pitch 0.64× the road-driven RMS).
    pub amplitude_n: f64,
    /// Seed of the excitation (default 11).
    pub seed: u64,
    /// The user's own identification data (CSV with the columns that
    /// `ridectl run --write-id-data` writes) instead of the simulated experiment, relative
    /// to the experiment file.
    pub data_file: Option<PathBuf>,
    /// On the MR damper (`[actuator] kind = "mr-damper"`): identify the force models on
    /// the semi-active vehicle itself, random coil currents, the realised damper force as
    /// the input (default true). `false` is the old experiment, kept for the diagnosis in
    /// `docs/semi-active.md`: the passive vehicle with force added on top of its stock
    /// dampers, a model of a vehicle that is not the one driven.
    pub on_driven_vehicle: bool,
}

impl Default for IdentificationSection {
    fn default() -> Self {
        Self {
            road: "perryman3".into(),
            speed_kmh: 40.0,
            samples: 400,
            amplitude_n: 8000.0,
            seed: 11,
            data_file: None,
            on_driven_vehicle: true,
        }
    }
}

/// `[metrics]`: where the ride metrics are taken (`docs/design.md` §13.3–§13.4).
///
/// The ride metrics (absorbed power, ISO 2631 a_w and VDV, the 2.5 g obstacle criterion)
/// use the floor's vertical acceleration at the driver, `a_z = z̈ − x·θ̈ + y·φ̈` (θ + nose
/// down, φ + left side up), with no seat model. The default point is Project Chrono's
/// HMMWV (`src/chrono_models/vehicle/hmmwv/HMMWV_Chassis.cpp`, `m_driverCsys`): the driver
/// at (0.87, 0.7, 1.05) m in the chassis frame with the body's centre of mass at
/// (0.056, 0, 0.213) m, i.e. about 0.8 m ahead of it and 0.7 m left of the centreline
/// (left-hand drive; earlier versions put it 0.27 m off the centreline), so 0.8 m ahead and
/// 0.5 m left, mid-range. The quarter car has no pitch or roll, so there the point is the
/// sprung mass whatever these say.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct MetricsSection {
    /// Driver's floor point ahead of the CG, m (+ ahead; default 0.8).
    pub driver_x_m: f64,
    /// Driver's floor point left of the CG, m (+ left; default 0.5).
    pub driver_y_m: f64,
}

impl Default for MetricsSection {
    fn default() -> Self {
        Self {
            driver_x_m: 0.8,
            driver_y_m: 0.5,
        }
    }
}

/// `[response_match]`: the report's response-matched protocol (§6.2). Explicit GPC ran at
/// R = 1e-7 at every speed, "the control weights for the other two algorithms were chosen
/// such that the magnitude of the measured responses matched GPC With Explicit Disturbance
/// at each speed". With `to` set, every other linear GPC controller of the sweep
/// (`gpc-implicit`, `gpc-explicit`, `gpc-preview`, `gpc-constrained`) has its R1 chosen per
/// road and speed by a one-dimensional search on log R so that its J_y is within
/// `tolerance` of the reference controller's J_y at that road and speed.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ResponseMatchSection {
    /// The reference controller (a linear GPC controller of `sweep.controllers`; default
    /// none: every controller at its own R).
    pub to: Option<ControllerKind>,
    /// Relative tolerance on J_y, dimensionless (default 0.02: within 2 %).
    pub tolerance: f64,
    /// Smallest R1 the search may choose, per N² (default 1e-12).
    pub r1_min: f64,
    /// Largest R1 the search may choose, per N² (default 1e-2).
    pub r1_max: f64,
    /// Closed-loop runs the search may spend per controller and speed (default 40).
    pub max_runs: usize,
}

impl Default for ResponseMatchSection {
    fn default() -> Self {
        Self {
            to: None,
            tolerance: 0.02,
            r1_min: 1e-12,
            r1_max: 1e-2,
            max_runs: 40,
        }
    }
}

/// How bGPC commands the MR damper.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum BgpcForm {
    /// The damping coefficient `c ≥ c_off` of each damper, the bilinear product `−c·v` with
    /// the stroke velocity the damper force, through the MR inverse (the default;
    /// `docs/semi-active.md` §7).
    #[default]
    Coefficient,
    /// The coil current of each damper, with the report's bilinear model `u ⊗ y` of
    /// `docs/design.md` §5.4 (kept for the diagnosis: its model cannot represent the damper).
    Current,
}

/// `[bgpc]`: bilinear GPC on the MR damper.
///
/// In the coefficient form the model is the semi-active ride model (body accelerations,
/// strokes and stroke velocities, from the realised damper force, identified on the MR
/// vehicle), and the law's horizons and weights are `[ride]`'s semi-active ones.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct BgpcSection {
    /// What the law commands (default `"coefficient"`).
    pub form: BgpcForm,
    /// Coefficient form: the road information the law uses (`"implicit"`: none,
    /// `"explicit"`: the last measured heights held, `"preview"`: the heights ahead;
    /// default preview).
    pub variant: gpc_core::control::Variant,
    /// Coefficient form: solve–re-predict passes per step (default 1, frozen coupling at the
    /// last step's plan; `docs/semi-active.md` §7 shows why more do not converge).
    pub passes: usize,
    /// Coefficient form: the weight on the damper force, per N² per sample (default 1e-7,
    /// half `[ride] semi_active_r1`: the coefficient form plans only forces a damper gives,
    /// so it may lean on them harder; tuned on the Perryman 3 surrogate, §7).
    pub r1: f64,
}

impl Default for BgpcSection {
    fn default() -> Self {
        Self {
            form: BgpcForm::Coefficient,
            variant: gpc_core::control::Variant::Preview,
            passes: 1,
            r1: 1e-7,
        }
    }
}

/// `[skyhook]`: the skyhook baseline.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SkyhookSection {
    /// Skyhook damping coefficient per corner, N·s/m. Default: none, which means
    /// `2·damping_ratio·√(k_w·m_c)` with the corner's wheel rate and sprung-mass share.
    pub c_sky_ns_per_m: Option<f64>,
    /// Damping ratio of the default coefficient (default 0.7).
    pub damping_ratio: f64,
}

impl Default for SkyhookSection {
    fn default() -> Self {
        Self {
            c_sky_ns_per_m: None,
            damping_ratio: 0.7,
        }
    }
}

/// `[groundhook]`: the groundhook baseline (`groundhook`): a damper from each wheel to the
/// ground, force on the wheel `−c_gnd · v_wheel`, applied through the actuator (with MR
/// dampers, through the damper's inverse, clipped-optimal like skyhook).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct GroundhookSection {
    /// Groundhook coefficient per corner, N·s/m (≥ 0). Default: none, which means
    /// `2·damping_ratio·√((k_w + k_t)·m_u)` with the corner's wheel rate k_w, tire rate
    /// k_t and unsprung mass m_u: the damping ratio of the wheel-hop mode with the body
    /// held, skyhook's default rule moved to the mode groundhook damps (an assumption,
    /// `docs/sim.md`).
    pub c_gnd_ns_per_m: Option<f64>,
    /// Damping ratio of the default coefficient (> 0; default 0.7, as skyhook's).
    pub damping_ratio: f64,
}

impl Default for GroundhookSection {
    fn default() -> Self {
        Self {
            c_gnd_ns_per_m: None,
            damping_ratio: 0.7,
        }
    }
}

/// `[sh_add]`: mixed skyhook–ADD (`sh-add`, Savaresi & Spelta 2007). Per corner, with ż and
/// z̈ the body's vertical velocity and acceleration at the mount and ż − ż_w the stroke
/// velocity: when `z̈² − α²ż² ≤ 0` the damper is high if `ż·(ż − ż_w) > 0` (skyhook),
/// otherwise high if `z̈·(ż − ż_w) > 0` (ADD); low in every other case. As in the paper the
/// command is the damper's setting itself, not a force: high and low are the MR coil at
/// `current_max_a` and `current_min_a`.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ShAddSection {
    /// Crossover frequency α, rad/s (> 0). Default: none, which means the corner's lower
    /// invariant frequency of the body acceleration (`sim::baselines::invariant_frequency_rad_per_s`
    /// of its sprung-mass share, unsprung mass, wheel rate and tire rate), where the
    /// skyhook and ADD responses cross (`docs/sim.md`).
    pub alpha_rad_per_s: Option<f64>,
    /// Coil current of the low state, A. Default: none, the bottom of the damper's range
    /// (−1 A, the lowest field).
    pub current_min_a: Option<f64>,
    /// Coil current of the high state, A. Default: none, the top of the damper's range
    /// (+1.5 A, the highest field).
    pub current_max_a: Option<f64>,
}

/// `[sensors]`: measurement imperfections, all off by default as in the report.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SensorSection {
    /// White-noise standard deviation per sensor channel, in the channel's unit (empty =
    /// no noise).
    pub noise_std: Vec<f64>,
    /// Constant bias per channel (empty = none).
    pub bias: Vec<f64>,
    /// Measurement latency in control periods (default 0).
    pub latency_steps: usize,
    /// White noise on the previewed and measured road heights, m (default 0).
    pub road_noise_std_m: f64,
    /// Seed of the sensor noise (default 0; each run derives its own stream from it).
    pub seed: u64,
}

/// `[[road]]`: a road defined in the experiment.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RoadSection {
    /// Name used in `sweep.roads`.
    pub name: String,
    /// A road CSV (`distance_m,left_m[,right_m]`), relative to the experiment file.
    pub file: Option<PathBuf>,
    /// ISO 8608 class `A` … `H` of a generated two-track road.
    pub iso8608_class: Option<String>,
    /// Length of a generated road, m (default 250).
    pub length_m: Option<f64>,
    /// Seed of a generated road (default 1).
    pub seed: Option<u64>,
}

/// A whole experiment file.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Experiment {
    /// A name for the experiment (shown in logs and plots).
    pub name: Option<String>,
    /// The plant.
    pub vehicle: VehicleSection,
    /// The actuator.
    pub actuator: ActuatorSection,
    /// The MR damper.
    pub mr_damper: MrDamperSection,
    /// The grid.
    pub sweep: SweepSection,
    /// GPC design.
    pub gpc: GpcSection,
    /// Per-controller overrides, keyed by controller name.
    pub controller: BTreeMap<String, ControllerOverride>,
    /// Identification experiment.
    pub identification: IdentificationSection,
    /// Skyhook baseline.
    pub skyhook: SkyhookSection,
    /// Groundhook baseline.
    pub groundhook: GroundhookSection,
    /// Mixed skyhook–ADD baseline.
    pub sh_add: ShAddSection,
    /// Sensor imperfections.
    pub sensors: SensorSection,
    /// Roads defined here.
    pub road: Vec<RoadSection>,
    /// A payload change mid-run.
    pub payload: PayloadSection,
    /// A road change mid-run.
    pub road_change: RoadChangeSection,
    /// Adaptive GPC.
    pub adaptive: AdaptiveSection,
    /// The ride preset `gpc-ride`.
    pub ride: RideSection,
    /// Where the ride metrics are taken.
    pub metrics: MetricsSection,
    /// The report's response-matched protocol.
    pub response_match: ResponseMatchSection,
    /// Bilinear GPC on the MR damper.
    pub bgpc: BgpcSection,
    /// Directory relative paths are resolved against (the experiment file's directory);
    /// not part of the file.
    #[serde(skip)]
    pub base_dir: PathBuf,
    /// Where the experiment came from, for messages; not part of the file.
    #[serde(skip)]
    pub source: String,
}

/// Built-in road names.
pub const BUILTIN_ROADS: [&str; 4] = ["sine", "curb", "perryman3", "flat"];

impl Experiment {
    /// The embedded default experiment.
    ///
    /// # Panics
    /// Never: the embedded file is checked by a unit test.
    #[must_use]
    pub fn embedded_default() -> Self {
        Self::from_toml_str(DEFAULT_EXPERIMENT, EMBEDDED_NAME, Path::new("."))
            .expect("the embedded default experiment is valid")
    }

    /// Parses and validates an experiment; `source` names it in messages and `base_dir`
    /// resolves its relative paths.
    ///
    /// # Errors
    /// A parse error (with line and column) or the first invalid field.
    pub fn from_toml_str(text: &str, source: &str, base_dir: &Path) -> Result<Self, ConfigError> {
        let mut e: Experiment = toml::from_str(text).map_err(|err| ConfigError::Parse {
            file: source.to_owned(),
            message: err.to_string().trim_end().to_owned(),
        })?;
        e.base_dir = base_dir.to_owned();
        e.source = source.to_owned();
        e.validate()?;
        Ok(e)
    }

    /// Reads, parses and validates an experiment file.
    ///
    /// # Errors
    /// As [`Experiment::from_toml_str`], or the file cannot be read.
    pub fn from_path(path: &Path) -> Result<Self, ConfigError> {
        let file = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|source| ConfigError::Io {
            file: file.clone(),
            path: path.to_owned(),
            source,
        })?;
        let base = path.parent().unwrap_or(Path::new(".")).to_owned();
        Self::from_toml_str(&text, &file, &base)
    }

    /// The experiment as TOML (for the log's metadata and `--print-config`).
    #[must_use]
    pub fn to_toml(&self) -> String {
        toml::to_string(self).unwrap_or_default()
    }

    /// Resolves a path given in the file against its directory.
    #[must_use]
    pub fn resolve(&self, p: &Path) -> PathBuf {
        if p.is_absolute() {
            p.to_owned()
        } else {
            self.base_dir.join(p)
        }
    }

    fn validate_response_match(&self) -> Result<(), ConfigError> {
        let r = &self.response_match;
        if !(r.tolerance.is_finite() && r.tolerance > 0.0 && r.tolerance < 1.0) {
            return Err(self.invalid(
                "response_match.tolerance",
                format!("must be a fraction in (0, 1), got {}", r.tolerance),
            ));
        }
        positive_finite(self, "response_match.r1_min", r.r1_min)?;
        positive_finite(self, "response_match.r1_max", r.r1_max)?;
        if r.r1_min >= r.r1_max {
            return Err(self.invalid(
                "response_match.r1_max",
                format!("must be above r1_min = {:e}, got {:e}", r.r1_min, r.r1_max),
            ));
        }
        if r.max_runs < 2 {
            return Err(self.invalid("response_match.max_runs", "must be at least 2"));
        }
        let Some(to) = r.to else { return Ok(()) };
        if !to.has_scalar_r1() {
            return Err(self.invalid(
                "response_match.to",
                format!(
                    "`{}` has no control weight to match against; choose gpc-implicit, gpc-explicit, gpc-preview or gpc-constrained",
                    to.name()
                ),
            ));
        }
        if !self.sweep.controllers.contains(&to) {
            return Err(self.invalid(
                "response_match.to",
                format!("`{}` is not in sweep.controllers", to.name()),
            ));
        }
        if self.adaptive.enabled {
            return Err(self.invalid(
                "response_match.to",
                "the adaptive GPC redesigns its own gains online; turn [adaptive] off to match responses",
            ));
        }
        Ok(())
    }

    fn invalid(&self, field: impl Into<String>, reason: impl Into<String>) -> ConfigError {
        ConfigError::Invalid {
            file: self.source.clone(),
            field: field.into(),
            reason: reason.into(),
        }
    }

    /// The controllers to run: `sweep.controllers` with `passive` first (always run, decision
    /// 12) and duplicates removed, in the order given.
    #[must_use]
    pub fn controllers(&self) -> Vec<ControllerKind> {
        let mut out = vec![ControllerKind::Passive];
        for &c in &self.sweep.controllers {
            if !out.contains(&c) {
                out.push(c);
            }
        }
        out
    }

    /// The GPC settings of a controller: `[gpc]` with its `[controller.<name>]` overrides.
    #[must_use]
    pub fn gpc_for(&self, c: ControllerKind) -> GpcSection {
        let mut g = self.gpc.clone();
        if let Some(o) = self.controller.get(c.name()) {
            if let Some(r) = o.r1 {
                g.r1 = r;
            }
            if let Some(q) = &o.q1 {
                g.q1.clone_from(q);
            }
            if let Some(v) = o.hp {
                g.hp = v;
            }
            if let Some(v) = o.hc {
                g.hc = v;
            }
            if let Some(v) = o.hd {
                g.hd = v;
            }
            if let Some(v) = o.future_disturbance {
                g.future_disturbance = v;
            }
        }
        g
    }

    /// The longest preview any controller of the experiment reads, samples.
    #[must_use]
    pub fn max_preview(&self) -> usize {
        let mut hd = self.gpc.hd;
        for c in self.controllers() {
            hd = hd.max(self.gpc_for(c).hd);
            if c == ControllerKind::GpcRide {
                hd = hd.max(self.ride.hd);
            }
        }
        hd
    }

    /// Number of sensor channels of the plant kind (`docs/design.md` §8 defaults).
    #[must_use]
    pub fn n_sensors(&self) -> usize {
        match self.vehicle.model {
            PlantKind::FullCar => 3,
            PlantKind::QuarterCar => 2,
        }
    }

    /// Checks every field; the first bad one is reported with its path.
    ///
    /// # Errors
    /// [`ConfigError::Invalid`] naming the field.
    pub fn validate(&self) -> Result<(), ConfigError> {
        self.check_vehicle()?;
        self.check_sweep()?;
        self.check_ride()?;
        self.check_identification()?;
        self.check_baselines()?;
        self.check_sensors_and_changes()?;
        self.check_adaptive()?;
        self.check_metrics()?;
        self.validate_response_match()?;
        self.check_bgpc()?;
        self.check_roads()
    }

    /// The vehicle, actuator and MR-damper fields.
    fn check_vehicle(&self) -> Result<(), ConfigError> {
        let v = &self.vehicle;
        positive_finite(self, "vehicle.control_period_s", v.control_period_s)?;
        if v.substeps == 0 || v.substeps > 10_000 {
            return Err(self.invalid("vehicle.substeps", "must be 1 … 10000"));
        }
        if v.preset.is_some() && v.params_file.is_some() {
            return Err(self.invalid(
                "vehicle.params_file",
                "give either `preset` or `params_file`, not both",
            ));
        }
        if let Some(p) = &v.preset {
            let ok: &[&str] = match v.model {
                PlantKind::FullCar => &FULL_CAR_PRESETS,
                PlantKind::QuarterCar => &QUARTER_CAR_PRESETS,
            };
            if !ok.contains(&p.as_str()) {
                return Err(self.invalid(
                    "vehicle.preset",
                    format!("unknown preset `{p}`; choose one of {}", ok.join(", ")),
                ));
            }
        }
        if let Some(i) = v.pitch_inertia_kgm2 {
            positive_finite(self, "vehicle.pitch_inertia_kgm2", i)?;
            if v.model == PlantKind::QuarterCar {
                return Err(self.invalid(
                    "vehicle.pitch_inertia_kgm2",
                    "the quarter car has no pitch; remove it or use the full car",
                ));
            }
        }
        positive_finite(self, "actuator.force_limit_n", self.actuator.force_limit_n)?;
        finite(
            self,
            "mr_damper.passive_current_a",
            self.mr_damper.passive_current_a,
        )?;
        if !(0.1..=10.0).contains(&self.mr_damper.yield_scale) {
            return Err(self.invalid(
                "mr_damper.yield_scale",
                format!(
                    "must be within 0.1 … 10, got {}",
                    self.mr_damper.yield_scale
                ),
            ));
        }
        if let Some(t) = self.mr_damper.power_loss_at_s
            && !(t.is_finite() && t >= 0.0)
        {
            return Err(self.invalid("mr_damper.power_loss_at_s", "must be ≥ 0 s"));
        }
        Ok(())
    }

    /// The sweep and the per-controller sections.
    fn check_sweep(&self) -> Result<(), ConfigError> {
        let s = &self.sweep;
        if s.roads.is_empty() {
            return Err(self.invalid("sweep.roads", "give at least one road"));
        }
        for (i, r) in s.roads.iter().enumerate() {
            if !BUILTIN_ROADS.contains(&r.as_str()) && !self.road.iter().any(|t| &t.name == r) {
                return Err(self.invalid(
                    format!("sweep.roads[{i}]"),
                    format!(
                        "unknown road `{r}`; built-in roads are {}, or define it in a [[road]] table",
                        BUILTIN_ROADS.join(", ")
                    ),
                ));
            }
        }
        if s.speeds_kmh.is_empty() {
            return Err(self.invalid("sweep.speeds_kmh", "give at least one speed"));
        }
        check_speeds(self, "sweep.speeds_kmh", &s.speeds_kmh)?;
        check_speeds(self, "sweep.log_speeds_kmh", &s.log_speeds_kmh)?;
        self.check_run_steps()?;
        positive_finite(self, "sweep.run_length_m", s.run_length_m)?;
        if s.run_length_m > 100_000.0 {
            return Err(self.invalid("sweep.run_length_m", "must be ≤ 100 km"));
        }
        for (i, c) in s.controllers.iter().enumerate() {
            if *c == ControllerKind::GpcConstrained && self.gpc.hc == 0 {
                return Err(self.invalid(format!("sweep.controllers[{i}]"), "needs gpc.hc ≥ 1"));
            }
        }

        let n = self.n_sensors();
        for c in self.controllers() {
            let prefix = if self.controller.contains_key(c.name()) {
                format!("controller.{}", c.name())
            } else {
                "gpc".to_owned()
            };
            self.check_gpc(&prefix, &self.gpc_for(c), n)?;
        }
        self.check_gpc("gpc", &self.gpc, n)?;
        for key in self.controller.keys() {
            match ControllerKind::from_name(key) {
                Some(ControllerKind::GpcRide) => {
                    return Err(self.invalid(
                        format!("controller.{key}"),
                        "gpc-ride is set in the [ride] section",
                    ));
                }
                Some(c) if c.is_gpc() => {}
                _ => {
                    return Err(self.invalid(
                        format!("controller.{key}"),
                        "overrides exist only for gpc-implicit, gpc-explicit, gpc-preview, gpc-constrained and bgpc",
                    ));
                }
            }
        }
        Ok(())
    }

    /// Every run's control steps within `sweep.max_run_steps` (checked before any work: a
    /// very slow speed would otherwise run for hours, or overflow the trace's allocation).
    fn check_run_steps(&self) -> Result<(), ConfigError> {
        let s = &self.sweep;
        if s.max_run_steps == 0 {
            return Err(self.invalid("sweep.max_run_steps", "must be ≥ 1"));
        }
        if !(s.run_length_m.is_finite() && s.run_length_m > 0.0) {
            return Ok(()); // reported by the run-length check
        }
        let dt = self.vehicle.control_period_s;
        for (i, &v) in s.speeds_kmh.iter().enumerate() {
            let steps = (s.run_length_m / (v / 3.6 * dt)).ceil();
            if steps > s.max_run_steps as f64 {
                return Err(self.invalid(
                    format!("sweep.speeds_kmh[{i}]"),
                    format!(
                        "{v:?} km/h needs {steps:.3e} control steps for the {} m run (about \
                         {:.3e} GB of trace), above sweep.max_run_steps = {}; give a higher speed or raise \
                         sweep.max_run_steps",
                        s.run_length_m,
                        steps * TRACE_BYTES_PER_STEP / 1e9,
                        s.max_run_steps
                    ),
                ));
            }
        }
        Ok(())
    }

    /// The identification experiment.
    fn check_identification(&self) -> Result<(), ConfigError> {
        let id = &self.identification;
        if !BUILTIN_ROADS.contains(&id.road.as_str())
            && !self.road.iter().any(|t| t.name == id.road)
        {
            return Err(self.invalid("identification.road", format!("unknown road `{}`", id.road)));
        }
        positive_finite(self, "identification.speed_kmh", id.speed_kmh)?;
        positive_finite(self, "identification.amplitude_n", id.amplitude_n)?;
        let min = 2 * (1 + 11 * self.gpc.order.max(1));
        if id.samples < min || id.samples > 10_000_000 {
            return Err(self.invalid(
                "identification.samples",
                format!(
                    "must be at least {min} (twice the regressors of order {}) and ≤ 1e7",
                    self.gpc.order
                ),
            ));
        }
        Ok(())
    }

    /// Sensor noise, the payload step and the road change.
    fn check_sensors_and_changes(&self) -> Result<(), ConfigError> {
        let n = self.n_sensors();
        let se = &self.sensors;
        for (field, v) in [
            ("sensors.noise_std", &se.noise_std),
            ("sensors.bias", &se.bias),
        ] {
            if !v.is_empty() && v.len() != n {
                return Err(self.invalid(
                    field,
                    format!("give one value per sensor channel ({n}) or none"),
                ));
            }
            for (i, x) in v.iter().enumerate() {
                if !x.is_finite() || (field == "sensors.noise_std" && *x < 0.0) {
                    return Err(self.invalid(
                        format!("{field}[{i}]"),
                        "must be finite (and ≥ 0 for noise)",
                    ));
                }
            }
        }
        if se.latency_steps > 100 {
            return Err(self.invalid("sensors.latency_steps", "must be ≤ 100"));
        }
        if !(se.road_noise_std_m.is_finite() && se.road_noise_std_m >= 0.0) {
            return Err(self.invalid("sensors.road_noise_std_m", "must be ≥ 0"));
        }

        for (field, v) in [
            ("vehicle.sprung_mass_kg", self.vehicle.sprung_mass_kg),
            ("payload.sprung_mass_kg", self.payload.sprung_mass_kg),
            (
                "payload.pitch_inertia_kgm2",
                self.payload.pitch_inertia_kgm2,
            ),
            ("payload.roll_inertia_kgm2", self.payload.roll_inertia_kgm2),
        ] {
            if let Some(x) = v {
                positive_finite(self, field, x)?;
            }
        }
        if let Some(c) = self.payload.damper_scale
            && !(c.is_finite() && (0.0..=10.0).contains(&c))
        {
            return Err(self.invalid(
                "payload.damper_scale",
                format!("must lie in 0 … 10, got {c}"),
            ));
        }
        if let Some(c) = self.payload.tire_stiffness_scale
            && !(c.is_finite() && (0.1..=10.0).contains(&c))
        {
            return Err(self.invalid(
                "payload.tire_stiffness_scale",
                format!("must lie in 0.1 … 10, got {c}"),
            ));
        }
        if let Some(t) = self.payload.at_s {
            positive_finite(self, "payload.at_s", t)?;
            if self.payload.sprung_mass_kg.is_none()
                && self.payload.damper_scale.is_none()
                && self.payload.tire_stiffness_scale.is_none()
            {
                return Err(self.invalid(
                    "payload.sprung_mass_kg",
                    "give the mass (or payload.damper_scale, tire_stiffness_scale) after the step",
                ));
            }
        }
        match (&self.road_change.at_m, &self.road_change.road) {
            (None, None) => {}
            (Some(x), Some(r)) => {
                positive_finite(self, "road_change.at_m", *x)?;
                if !BUILTIN_ROADS.contains(&r.as_str()) && !self.road.iter().any(|t| &t.name == r) {
                    return Err(self.invalid("road_change.road", format!("unknown road `{r}`")));
                }
            }
            _ => return Err(self.invalid("road_change", "give both `at_m` and `road`")),
        }
        Ok(())
    }

    /// The adaptive law's settings.
    fn check_adaptive(&self) -> Result<(), ConfigError> {
        let a = &self.adaptive;
        if !(a.forgetting > 0.0 && a.forgetting <= 1.0) {
            return Err(self.invalid("adaptive.forgetting", "must be in (0, 1]"));
        }
        if a.redesign_every == 0
            || a.check_every == 0
            || a.window <= self.gpc.order + 1 + a.validation_samples
        {
            return Err(self.invalid(
                "adaptive",
                "redesign_every and check_every must be ≥ 1 and window > order + 1 + validation_samples",
            ));
        }
        if !(a.validation_margin.is_finite() && a.validation_margin >= 1.0) {
            return Err(self.invalid("adaptive.validation_margin", "must be ≥ 1"));
        }
        if a.max_closed_loop_radius.is_nan() || a.max_closed_loop_radius <= 0.0 {
            return Err(self.invalid("adaptive.max_closed_loop_radius", "must be > 0"));
        }
        if !(a.closed_loop_margin == 0.0
            || (a.closed_loop_margin.is_finite() && a.closed_loop_margin >= 1.0))
        {
            return Err(self.invalid(
                "adaptive.closed_loop_margin",
                format!("must be 0 (off) or ≥ 1, got {}", a.closed_loop_margin),
            ));
        }
        if !(a.revert_factor == 0.0 || (a.revert_factor.is_finite() && a.revert_factor >= 1.0)) {
            return Err(self.invalid(
                "adaptive.revert_factor",
                format!("must be 0 (off) or ≥ 1, got {}", a.revert_factor),
            ));
        }
        if !(a.error_trigger.is_finite() && a.error_trigger > 1.0) {
            return Err(self.invalid("adaptive.error_trigger", "must be > 1"));
        }
        if !(a.dither_n.is_finite() && a.dither_n >= 0.0) {
            return Err(self.invalid("adaptive.dither_n", "must be ≥ 0"));
        }
        Ok(())
    }

    /// The ride metrics' driver position.
    fn check_metrics(&self) -> Result<(), ConfigError> {
        for (field, v, bound) in [
            ("metrics.driver_x_m", self.metrics.driver_x_m, 10.0),
            ("metrics.driver_y_m", self.metrics.driver_y_m, 5.0),
        ] {
            if !(v.is_finite() && v.abs() <= bound) {
                return Err(self.invalid(
                    field,
                    format!("must be a distance from the CG within ±{bound} m, got {v}"),
                ));
            }
        }
        Ok(())
    }

    /// The bGPC section.
    fn check_bgpc(&self) -> Result<(), ConfigError> {
        if self.identification.data_file.is_some()
            && self.bgpc.form == BgpcForm::Coefficient
            && self.controllers().contains(&ControllerKind::Bgpc)
        {
            return Err(self.invalid(
                "bgpc.form",
                "the coefficient form identifies its own model of the MR vehicle from the \
                 simulated experiment; with identification.data_file use form = \"current\" \
                 or drop bgpc",
            ));
        }
        if !(1..=20).contains(&self.bgpc.passes) {
            return Err(self.invalid(
                "bgpc.passes",
                format!("must lie in 1..=20, got {}", self.bgpc.passes),
            ));
        }
        positive_finite(self, "bgpc.r1", self.bgpc.r1)?;
        Ok(())
    }

    /// The experiment's own roads.
    fn check_roads(&self) -> Result<(), ConfigError> {
        let mut names = std::collections::BTreeSet::new();
        for (i, r) in self.road.iter().enumerate() {
            let f = |k: &str| format!("road[{i}].{k}");
            if r.name.is_empty() || BUILTIN_ROADS.contains(&r.name.as_str()) {
                return Err(
                    self.invalid(f("name"), "must be non-empty and not a built-in road name")
                );
            }
            if !names.insert(r.name.clone()) {
                return Err(self.invalid(f("name"), format!("duplicate road name `{}`", r.name)));
            }
            match (&r.file, &r.iso8608_class) {
                (Some(_), None) | (None, Some(_)) => {}
                _ => {
                    return Err(
                        self.invalid(f("file"), "give exactly one of `file` and `iso8608_class`")
                    );
                }
            }
            if let Some(c) = &r.iso8608_class
                && vehicle_dyn::road::RoadClass::from_letter(c).is_none()
            {
                return Err(self.invalid(f("iso8608_class"), "must be one of A … H"));
            }
            if let Some(l) = r.length_m
                && !(l.is_finite() && l >= 10.0)
            {
                return Err(self.invalid(f("length_m"), "must be ≥ 10 m"));
            }
        }
        Ok(())
    }

    fn check_baselines(&self) -> Result<(), ConfigError> {
        if let Some(c) = self.skyhook.c_sky_ns_per_m
            && !(c.is_finite() && c >= 0.0)
        {
            return Err(self.invalid("skyhook.c_sky_ns_per_m", "must be ≥ 0"));
        }
        positive_finite(self, "skyhook.damping_ratio", self.skyhook.damping_ratio)?;
        if let Some(c) = self.groundhook.c_gnd_ns_per_m
            && !(c.is_finite() && c >= 0.0)
        {
            return Err(self.invalid(
                "groundhook.c_gnd_ns_per_m",
                format!("must be a finite number ≥ 0 N·s/m, got {c}"),
            ));
        }
        positive_finite(
            self,
            "groundhook.damping_ratio",
            self.groundhook.damping_ratio,
        )?;
        let sa = &self.sh_add;
        if let Some(a) = sa.alpha_rad_per_s {
            positive_finite(self, "sh_add.alpha_rad_per_s", a)?;
        }
        let (lo, hi) =
            mr_damper::DamperModel::current_limits(&mr_damper::presets::hmmwv_bidirectional());
        for (field, v) in [
            ("sh_add.current_min_a", sa.current_min_a),
            ("sh_add.current_max_a", sa.current_max_a),
        ] {
            if let Some(i) = v
                && !(i.is_finite() && (lo..=hi).contains(&i))
            {
                return Err(self.invalid(
                    field,
                    format!("must be a current within the damper's range {lo} … {hi} A, got {i}"),
                ));
            }
        }
        let (i_lo, i_hi) = (
            sa.current_min_a.unwrap_or(lo),
            sa.current_max_a.unwrap_or(hi),
        );
        if i_lo >= i_hi {
            return Err(self.invalid(
                "sh_add.current_max_a",
                format!("must be above the low state's current {i_lo} A, got {i_hi}"),
            ));
        }
        Ok(())
    }

    /// The ride preset's semi-active weights.
    fn check_ride_semi_active(&self) -> Result<(), ConfigError> {
        let r = &self.ride;
        if !(r.semi_active_q_driver.is_finite() && r.semi_active_q_driver >= 0.0) {
            return Err(self.invalid(
                "ride.semi_active_q_driver",
                format!(
                    "must be a finite weight ≥ 0, got {}",
                    r.semi_active_q_driver
                ),
            ));
        }
        if !(r.semi_active_r1.is_finite() && r.semi_active_r1 > 0.0) {
            return Err(self.invalid(
                "ride.semi_active_r1",
                format!("must be a finite weight > 0, got {}", r.semi_active_r1),
            ));
        }
        let n_accel = if self.vehicle.model == PlantKind::FullCar {
            3
        } else {
            1
        };
        if r.semi_active_q_accel.len() < n_accel
            || r.semi_active_q_accel
                .iter()
                .any(|q| !(q.is_finite() && *q >= 0.0))
        {
            return Err(self.invalid(
                "ride.semi_active_q_accel",
                format!(
                    "must be {n_accel} finite weights ≥ 0 (heave, pitch, roll; the quarter car: one), got {:?}",
                    r.semi_active_q_accel
                ),
            ));
        }
        Ok(())
    }

    fn check_ride(&self) -> Result<(), ConfigError> {
        let r = &self.ride;
        if r.hp == 0 || r.hp > 500 {
            return Err(self.invalid("ride.hp", format!("must be 1 … 500, got {}", r.hp)));
        }
        if r.hd > r.hp {
            return Err(self.invalid(
                "ride.hd",
                format!("must be ≤ ride.hp ({}), got {}", r.hp, r.hd),
            ));
        }
        if r.move_blocks.is_empty() || r.move_blocks.contains(&0) {
            return Err(self.invalid(
                "ride.move_blocks",
                "give at least one block, each ≥ 1 sample",
            ));
        }
        let sum: usize = r
            .move_blocks
            .iter()
            .fold(0usize, |a, &b| a.saturating_add(b));
        if sum > r.hp {
            return Err(self.invalid(
                "ride.move_blocks",
                format!(
                    "the blocks last {sum} samples, more than ride.hp = {}",
                    r.hp
                ),
            ));
        }
        let na = match self.vehicle.model {
            PlantKind::FullCar => 3,
            PlantKind::QuarterCar => 1,
        };
        if r.q_accel.len() < na {
            return Err(self.invalid(
                "ride.q_accel",
                format!("give {na} weights (heave, pitch, roll accelerations for the full car; body acceleration for the quarter car), got {}", r.q_accel.len()),
            ));
        }
        for (i, q) in r.q_accel.iter().enumerate() {
            if !(q.is_finite() && *q >= 0.0) {
                return Err(self.invalid(
                    format!("ride.q_accel[{i}]"),
                    format!("must be a finite weight ≥ 0, got {q}"),
                ));
            }
        }
        self.check_ride_semi_active()?;
        if !(r.q_travel.is_finite() && r.q_travel >= 0.0) {
            return Err(self.invalid(
                "ride.q_travel",
                format!("must be a finite weight ≥ 0, got {}", r.q_travel),
            ));
        }
        if !(r.r1.is_finite() && r.r1 > 0.0) {
            return Err(self.invalid(
                "ride.r1",
                format!("must be a finite number > 0, got {}", r.r1),
            ));
        }
        if let Some(l) = r.travel_limit_m {
            positive_finite(self, "ride.travel_limit_m", l)?;
        }
        if !(r.travel_margin_m.is_finite() && r.travel_margin_m >= 0.0) {
            return Err(self.invalid(
                "ride.travel_margin_m",
                format!("must be a finite distance ≥ 0 m, got {}", r.travel_margin_m),
            ));
        }
        positive_finite(self, "ride.slack_penalty", r.slack_penalty)?;
        if r.constraint_horizon == 0 || r.constraint_horizon > r.hp {
            return Err(self.invalid(
                "ride.constraint_horizon",
                format!(
                    "must be 1 … ride.hp ({}), got {}",
                    r.hp, r.constraint_horizon
                ),
            ));
        }
        if r.identification_samples < 300 || r.identification_samples > 1_000_000 {
            return Err(self.invalid(
                "ride.identification_samples",
                format!("must be 300 … 1000000, got {}", r.identification_samples),
            ));
        }
        if r.constraint_stride == 0 || r.constraint_stride > r.hp {
            return Err(self.invalid(
                "ride.constraint_stride",
                format!(
                    "must be 1 … ride.hp ({}), got {}",
                    r.hp, r.constraint_stride
                ),
            ));
        }
        Ok(())
    }

    fn check_gpc(&self, prefix: &str, g: &GpcSection, n: usize) -> Result<(), ConfigError> {
        if g.order == 0 || g.order > 64 {
            return Err(self.invalid(format!("{prefix}.order"), "must be 1 … 64"));
        }
        if g.hp == 0 || g.hp > 200 {
            return Err(self.invalid(format!("{prefix}.hp"), "must be 1 … 200"));
        }
        if g.hc == 0 || g.hc > g.hp {
            return Err(self.invalid(format!("{prefix}.hc"), format!("must be 1 … hp ({})", g.hp)));
        }
        if g.hd > g.hp {
            return Err(self.invalid(format!("{prefix}.hd"), format!("must be ≤ hp ({})", g.hp)));
        }
        if g.q1.len() != n {
            return Err(self.invalid(
                format!("{prefix}.q1"),
                format!(
                    "give one weight per sensor channel ({n}), got {}",
                    g.q1.len()
                ),
            ));
        }
        for (i, q) in g.q1.iter().enumerate() {
            if !(q.is_finite() && *q >= 0.0) {
                return Err(self.invalid(format!("{prefix}.q1[{i}]"), "must be ≥ 0"));
            }
        }
        if !(g.r1.is_finite() && g.r1 > 0.0) {
            return Err(self.invalid(format!("{prefix}.r1"), "must be > 0"));
        }
        Ok(())
    }
}

/// Full-car preset names.
pub const FULL_CAR_PRESETS: [&str; 3] = vehicle_dyn::FullCarParams::PRESETS;
/// Quarter-car preset names.
pub const QUARTER_CAR_PRESETS: [&str; 4] = vehicle_dyn::QuarterCarParams::PRESETS;

fn finite(e: &Experiment, field: &str, v: f64) -> Result<(), ConfigError> {
    if v.is_finite() {
        Ok(())
    } else {
        Err(e.invalid(field, "must be finite"))
    }
}

fn positive_finite(e: &Experiment, field: &str, v: f64) -> Result<(), ConfigError> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(e.invalid(field, format!("must be a finite number > 0, got {v}")))
    }
}

/// Bytes of trace a full-car run keeps per control step (measured: 1.5 GB for 5.4e6 steps).
const TRACE_BYTES_PER_STEP: f64 = 280.0;

fn check_speeds(e: &Experiment, field: &str, v: &[f64]) -> Result<(), ConfigError> {
    for (i, s) in v.iter().enumerate() {
        if !(s.is_finite() && *s > 0.0 && *s <= 300.0) {
            return Err(e.invalid(
                format!("{field}[{i}]"),
                format!("must be a speed in (0, 300] km/h, got {s}"),
            ));
        }
        if v[..i].contains(s) {
            return Err(e.invalid(format!("{field}[{i}]"), format!("duplicate speed {s}")));
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn embedded_default_is_the_report_setup() {
        let e = Experiment::embedded_default();
        assert_eq!(e.vehicle.model, PlantKind::FullCar);
        assert_eq!(e.sweep.roads, ["sine"]);
        assert_eq!(e.sweep.speeds_kmh.len(), 16);
        assert_eq!(e.sweep.speeds_kmh[0], 5.0);
        assert_eq!(e.sweep.speeds_kmh[15], 80.0);
        assert_eq!(e.controllers().len(), 5);
        assert_eq!(e.gpc.q1, [50.0, 10.0, 1.0]);
    }

    #[test]
    fn empty_file_equals_defaults() {
        let e = Experiment::from_toml_str("", "x", Path::new(".")).unwrap();
        assert_eq!(e.sweep, SweepSection::default());
        assert_eq!(e.gpc, GpcSection::default());
        assert_eq!((e.metrics.driver_x_m, e.metrics.driver_y_m), (0.8, 0.5));
    }

    fn err(text: &str) -> String {
        Experiment::from_toml_str(text, "exp.toml", Path::new("."))
            .unwrap_err()
            .to_string()
    }

    #[test]
    fn bad_fields_are_named() {
        assert!(err("[sweep]\nspeeds_kmh = [10, -5]").contains("sweep.speeds_kmh[1]"));
        // Too slow to run (1e-300 km/h overflowed the trace's allocation; 0.01 km/h ran
        // for 42 s in 1.5 GB): refused with the estimate and how to lift it. At 0.01 s and
        // 150 m, 0.027 km/h is exactly 2e6 steps.
        for slow in ["1e-300", "0.01", "0.026"] {
            let m = err(&format!("[sweep]\nspeeds_kmh = [40, {slow}]"));
            assert!(
                m.contains("sweep.speeds_kmh[1]") && m.contains("max_run_steps"),
                "{m}"
            );
        }
        let ok = "[sweep]\nspeeds_kmh = [0.028]";
        assert!(Experiment::from_toml_str(ok, "t", Path::new(".")).is_ok());
        let lifted = "[sweep]\nspeeds_kmh = [0.01]\nmax_run_steps = 6000000";
        assert!(Experiment::from_toml_str(lifted, "t", Path::new(".")).is_ok());
        assert!(err("[sweep]\nroads = [\"moon\"]").contains("sweep.roads[0]"));
        assert!(err("[gpc]\nq1 = [1.0]").contains("gpc.q1"));
        assert!(err("[gpc]\nhc = 9").contains("gpc.hc"));
        assert!(err("[controller.gpc-explicit]\nr1 = -1.0").contains("controller.gpc-explicit.r1"));
        assert!(err("[controller.passive]\nr1 = 1.0").contains("controller.passive"));
        assert!(err("[vehicle]\npreset = \"tank\"").contains("vehicle.preset"));
        assert!(err("[identification]\nsamples = 10").contains("identification.samples"));
        assert!(err("[[road]]\nname = \"r\"").contains("road[0].file"));
        assert!(err("[ride]\ntravel_margin_m = -0.01").contains("ride.travel_margin_m"));
        assert!(err("[ride]\nhd = 101").contains("ride.hd"));
        assert!(err("[ride]\nmove_blocks = [60, 60]").contains("ride.move_blocks"));
        assert!(err("[ride]\nq_accel = [1.0]").contains("ride.q_accel"));
        assert!(err("[payload]\nat_s = 1.0\ndamper_scale = -0.5").contains("payload.damper_scale"));
        assert!(
            err("[payload]\nat_s = 1.0\ntire_stiffness_scale = 0.0")
                .contains("payload.tire_stiffness_scale")
        );
        assert!(err("[payload]\nat_s = 1.0").contains("payload.sprung_mass_kg"));
        assert!(
            err("[adaptive]\nclosed_loop_margin = 0.5").contains("adaptive.closed_loop_margin")
        );
        assert!(err("[adaptive]\nrevert_factor = -1.0").contains("adaptive.revert_factor"));
        assert!(err("[bgpc]\npasses = 0").contains("bgpc.passes"));
        assert!(
            err("[sweep]\ncontrollers = [\"bgpc\"]\n[identification]\ndata_file = \"id.csv\"")
                .contains("bgpc.form")
        );
        assert!(err("[bgpc]\nr1 = 0.0").contains("bgpc.r1"));
        assert!(err("[ride]\nconstraint_horizon = 0").contains("ride.constraint_horizon"));
        assert!(err("[gpc]\nfuture_disturbance = \"later\"").contains("future_disturbance"));
        assert!(err("[controller.gpc-ride]\nr1 = 1.0").contains("controller.gpc-ride"));
        assert!(err("[metrics]\ndriver_x_m = 20.0").contains("metrics.driver_x_m"));
        assert!(err("[metrics]\ndriver_y_m = nan").contains("metrics.driver_y_m"));
        assert!(err("[metrics]\ndriver_z_m = 1.0").contains("driver_z_m"));
        assert!(err("[groundhook]\nc_gnd_ns_per_m = -1.0").contains("groundhook.c_gnd_ns_per_m"));
        assert!(err("[groundhook]\ndamping_ratio = 0.0").contains("groundhook.damping_ratio"));
        assert!(err("[sh_add]\nalpha_rad_per_s = nan").contains("sh_add.alpha_rad_per_s"));
        assert!(err("[sh_add]\nalpha_rad_per_s = -3.0").contains("sh_add.alpha_rad_per_s"));
        assert!(err("[sh_add]\ncurrent_min_a = -2.0").contains("sh_add.current_min_a"));
        assert!(err("[sh_add]\ncurrent_max_a = 9.0").contains("sh_add.current_max_a"));
        assert!(
            err("[sh_add]\ncurrent_min_a = 1.0\ncurrent_max_a = 0.5")
                .contains("sh_add.current_max_a")
        );
        assert!(err("[sh_add]\nbeta = 1.0").contains("beta"));
    }

    #[test]
    fn unknown_keys_are_refused_with_position() {
        let m = err("[sweep]\nspeed_kmh = [10]");
        assert!(
            m.contains("exp.toml") && m.contains("speed_kmh") && m.contains("line 2"),
            "{m}"
        );
        let m = err("[sweep]\ncontrollers = [\"lqr\"]");
        assert!(m.contains("lqr"), "{m}");
    }

    #[test]
    fn baseline_names_round_trip_and_are_not_gpc() {
        for (c, name) in [
            (ControllerKind::MrMin, "mr-min"),
            (ControllerKind::MrMax, "mr-max"),
            (ControllerKind::Groundhook, "groundhook"),
            (ControllerKind::ShAdd, "sh-add"),
        ] {
            assert_eq!(c.name(), name);
            assert_eq!(ControllerKind::from_name(name), Some(c));
            assert!(c.is_baseline() && !c.is_gpc());
        }
        assert!(ControllerKind::Skyhook.is_baseline());
        assert!(!ControllerKind::Passive.is_baseline() && !ControllerKind::Passive.is_gpc());
        assert!(ControllerKind::Bgpc.is_gpc() && ControllerKind::Bgpc.drives_mr_damper());
        assert!(!ControllerKind::Groundhook.drives_mr_damper());
        let e = Experiment::from_toml_str(
            "[sweep]\ncontrollers = [\"mr-min\", \"sh-add\", \"groundhook\", \"mr-max\"]",
            "x",
            Path::new("."),
        )
        .unwrap();
        assert_eq!(e.controllers().len(), 5);
    }

    #[test]
    fn overrides_apply_to_one_controller() {
        let e =
            Experiment::from_toml_str("[controller.gpc-implicit]\nr1 = 5e-7", "x", Path::new("."))
                .unwrap();
        assert_eq!(e.gpc_for(ControllerKind::GpcImplicit).r1, 5e-7);
        assert_eq!(e.gpc_for(ControllerKind::GpcPreview).r1, 1e-7);
    }
}
