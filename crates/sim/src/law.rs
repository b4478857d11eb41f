//! Control laws of the sweep, designed once per experiment and instantiated per run.

use crate::baselines::ShAddGains;
use crate::config::{ActuatorKind, ControllerKind, Experiment, GpcSection, RideSection};
use crate::error::SimError;
use crate::identification::IdentifiedModels;
use crate::laws::{self, RuntimeLaw};
use crate::vehicle::Vehicle;
use gpc_core::ArxModel;
use gpc_core::control::{
    AdaptiveGpc, AdaptiveSettings, BilinearGpc, BilinearSettings, CoefficientGpc,
    CoefficientSettings, ConstrainedGpc, ConstraintSettings, GpcController, GpcGains, GpcSettings,
    Horizons, OutputConstraint, Passivity, PassivityMode, SoftConstraints, Variant, Weight,
};

/// A designed controller, ready to be instantiated for a run.
#[derive(Debug, Clone)]
pub enum Design {
    /// Open loop.
    Passive,
    /// Skyhook with one coefficient per corner, N·s/m.
    Skyhook(Vec<f64>),
    /// Groundhook with one coefficient per corner, N·s/m.
    Groundhook(Vec<f64>),
    /// Mixed skyhook–ADD (two-state: the MR coil at the low or the high current).
    ShAdd(Box<ShAddGains>),
    /// The MR damper held at one coil current, A.
    FixedCurrent(f64),
    /// Linear GPC (implicit, explicit or preview).
    Gpc(Box<GpcController>),
    /// Constrained preview GPC.
    Constrained(Box<GpcGains>, Box<ConstraintSettings>),
    /// Bilinear GPC commanding MR coil currents.
    Bilinear(Box<BilinearGpc>),
    /// Bilinear GPC commanding the damping coefficients (the damper force `−c·v` goes
    /// through the inverse).
    Coefficient(Box<CoefficientGpc>),
    /// Adaptive linear GPC (online identification and redesign).
    Adaptive(Box<AdaptiveGpc>),
    /// The ride preset: constrained preview GPC on the ride model (ride sensors).
    Ride(Box<GpcGains>, Box<ConstraintSettings>),
}

/// bGPC's default current weight R1, per A² (when `[controller.bgpc] r1` is not given):
/// the report's 1e-7 per N² would make a coil current of 1 A free, and the law would bang
/// between the current limits. With Q1 = diag(50, 10, 1) on (g, deg, deg), a weight of
/// 1e-2 charges a full 1.5 A swing like a 0.02 g vertical acceleration.
pub const BGPC_DEFAULT_R1: f64 = 1e-2;

/// The GPC settings of a `[gpc]` section for a variant.
#[must_use]
pub fn gpc_settings(g: &GpcSection, variant: Variant) -> GpcSettings {
    GpcSettings {
        horizons: Horizons {
            prediction: g.hp,
            control: g.hc,
            preview: if variant == Variant::Preview { g.hd } else { 0 },
            beyond_control: gpc_core::control::BeyondControlHorizon::Zero,
        },
        q1: Weight::Diagonal(g.q1.clone()),
        r1: Weight::Scalar(g.r1),
        variant,
        warm_up: gpc_core::control::WarmUp::ZeroCommand,
        future_disturbance: g.future_disturbance,
        move_blocks: Vec::new(),
        output_constraints: Vec::new(),
    }
}

/// The ride preset's GPC settings for a ride model with `n_accel` body-acceleration
/// outputs followed by `n_travel` strokes, with the travel bound `travel_max_m`
/// (`None`: unbounded).
#[must_use]
pub fn ride_settings(
    r: &RideSection,
    n_accel: usize,
    n_travel: usize,
    travel_max_m: Option<f64>,
) -> GpcSettings {
    let mut q1: Vec<f64> = r.q_accel.iter().copied().take(n_accel).collect();
    q1.extend(std::iter::repeat_n(r.q_travel, n_travel));
    let output_constraints = travel_max_m.map_or_else(Vec::new, |max_abs| {
        (n_accel..n_accel + n_travel)
            .map(|output| OutputConstraint { output, max_abs })
            .collect()
    });
    GpcSettings {
        horizons: Horizons {
            prediction: r.hp,
            control: r.move_blocks.len(),
            preview: r.hd,
            beyond_control: gpc_core::control::BeyondControlHorizon::Zero,
        },
        q1: Weight::Diagonal(q1),
        r1: Weight::Scalar(r.r1),
        variant: Variant::Preview,
        warm_up: gpc_core::control::WarmUp::ZeroCommand,
        future_disturbance: gpc_core::control::FutureDisturbance::Hold,
        move_blocks: r.move_blocks.clone(),
        output_constraints,
    }
}

/// Designs the ride preset from the ride model.
///
/// On the MR damper (`semi_active`: the damper's force bounds at the wheel) the model also
/// predicts the stroke velocities (unweighted outputs after the strokes), and every planned
/// force is bounded to what the damper gives at its predicted stroke velocity (sequential
/// passivity, two passes), so the law plans with a damper, not an actuator.
fn design_ride(
    e: &Experiment,
    model: &ArxModel,
    n_corners: usize,
    stop_clearance_m: f64,
    semi_active: Option<Passivity>,
) -> Result<Design, SimError> {
    let r = &e.ride;
    let n_travel = n_corners;
    let n_velocity = if semi_active.is_some() { n_corners } else { 0 };
    let n_accel = model.n_outputs().saturating_sub(n_travel + n_velocity);
    let bound = r
        .constrain_travel
        .then(|| r.travel_limit_m.unwrap_or(stop_clearance_m) - r.travel_margin_m);
    let settings = ride_law_settings(
        e,
        n_accel,
        n_travel,
        n_velocity,
        bound,
        e.actuator.kind == ActuatorKind::MrDamper,
    );
    let err = |source| SimError::Control {
        controller: ControllerKind::GpcRide.name().into(),
        source,
    };
    let g = GpcGains::new(model, &settings).map_err(err)?;
    let mut s = ConstraintSettings::symmetric(g.n_controls, e.actuator.force_limit_n);
    s.soft = SoftConstraints {
        penalty: r.slack_penalty,
        stride: r.constraint_stride,
        horizon: Some(r.constraint_horizon),
    };
    if let Some(mut p) = semi_active {
        p.mode = PassivityMode::Sequential {
            velocity_outputs: (n_accel + n_travel..n_accel + n_travel + n_velocity).collect(),
            passes: 2,
        };
        s.passivity = Some(p);
    }
    // Checked here, once, rather than in every run's instantiation.
    ConstrainedGpc::new(g.clone(), s.clone()).map_err(err)?;
    Ok(Design::Ride(Box::new(g), Box::new(s)))
}

/// The ride law's GPC settings for a model of `n_accel` body accelerations, `n_travel`
/// strokes and `n_velocity` stroke velocities (unweighted), with the travel bound `bound`;
/// `semi_active`: `[ride]`'s weights for a damper, with the driver's floor weighted.
fn ride_law_settings(
    e: &Experiment,
    n_accel: usize,
    n_travel: usize,
    n_velocity: usize,
    bound: Option<f64>,
    semi_active: bool,
) -> GpcSettings {
    let r = &e.ride;
    let tuned;
    let r = if semi_active {
        tuned = RideSection {
            r1: r.semi_active_r1,
            q_accel: r.semi_active_q_accel.clone(),
            ..r.clone()
        };
        &tuned
    } else {
        r
    };
    let mut settings = ride_settings(r, n_accel, n_travel, bound);
    if let Weight::Diagonal(q) = &mut settings.q1 {
        q.extend(std::iter::repeat_n(0.0, n_velocity));
        let w = if semi_active {
            r.semi_active_q_driver
        } else {
            0.0
        };
        if w > 0.0 && n_accel == 1 {
            // The quarter car's one body point is the driver's.
            q[0] += w;
        } else if n_accel == 3 && w > 0.0 {
            let c = [1.0, -e.metrics.driver_x_m, e.metrics.driver_y_m];
            let n = q.len();
            settings.q1 = Weight::Full(
                (0..n)
                    .map(|i| {
                        (0..n)
                            .map(|j| {
                                let d = if i == j { q[i] } else { 0.0 };
                                if i < 3 && j < 3 {
                                    d + w * c[i] * c[j]
                                } else {
                                    d
                                }
                            })
                            .collect()
                    })
                    .collect(),
            );
        }
    }
    settings
}

/// bGPC in damping coefficients (`[bgpc] form = "coefficient"`) on its model of the MR
/// vehicle (outputs: body accelerations, strokes, stroke velocities; input: the damper
/// force at the wheel): `[ride]`'s semi-active weights and horizons with `[bgpc] r1`, one
/// move per sample for the prediction and `[ride] move_blocks` for the coefficient,
/// bounded by the damper's range (`bounds`).
fn design_coefficient(
    e: &Experiment,
    m: &IdentifiedModels,
    n_corners: usize,
    bounds: Option<Passivity>,
) -> Result<Design, SimError> {
    let err = |message: &str| SimError::Metrics {
        run: ControllerKind::Bgpc.name().into(),
        message: message.into(),
    };
    let d = m.damper.as_ref().ok_or_else(|| {
        err("bGPC's coefficient form needs its model of the MR vehicle, identified from the simulated experiment (not from identification.data_file)")
    })?;
    let bounds = bounds.ok_or_else(|| err("bGPC needs the MR damper's bounds"))?;
    let model = if e.bgpc.variant == Variant::Implicit {
        &d.implicit
    } else {
        &d.with_road
    };
    let n_out = model.n_outputs();
    let n_accel = n_out.saturating_sub(2 * n_corners);
    let mut settings = ride_law_settings(e, n_accel, n_corners, n_corners, None, true);
    settings.variant = e.bgpc.variant;
    settings.r1 = Weight::Scalar(e.bgpc.r1);
    settings.horizons.control = settings.horizons.prediction;
    settings.move_blocks.clear();
    let cerr = |source| SimError::Control {
        controller: ControllerKind::Bgpc.name().into(),
        source,
    };
    let gains = GpcGains::new(model, &settings).map_err(cerr)?;
    let c = CoefficientGpc::new(
        gains,
        CoefficientSettings {
            coupling: (n_out - n_corners..n_out).collect(),
            move_blocks: e.ride.move_blocks.clone(),
            bounds,
            passes: e.bgpc.passes,
            ..CoefficientSettings::default()
        },
    )
    .map_err(cerr)?;
    Ok(Design::Coefficient(Box::new(c)))
}

fn gains(
    e: &Experiment,
    c: ControllerKind,
    model: &ArxModel,
    variant: Variant,
) -> Result<GpcGains, SimError> {
    GpcGains::new(model, &gpc_settings(&e.gpc_for(c), variant)).map_err(|source| {
        SimError::Control {
            controller: c.name().to_owned(),
            source,
        }
    })
}

/// The gains of the baselines that are not designed from a model, per corner (see
/// [`crate::baselines`]).
#[derive(Debug, Clone, PartialEq)]
pub struct BaselineGains {
    /// Skyhook coefficient per corner, N·s/m.
    pub skyhook: Vec<f64>,
    /// Groundhook coefficient per corner, N·s/m.
    pub groundhook: Vec<f64>,
    /// Mixed skyhook–ADD.
    pub sh_add: ShAddGains,
    /// The MR damper's current range (lowest, highest field), A: `mr-min` and `mr-max`.
    pub current_range_a: (f64, f64),
}

impl BaselineGains {
    /// The baselines' gains of an experiment on a vehicle: `[skyhook]`, `[groundhook]` and
    /// `[sh_add]` with their per-corner defaults, and the HMMWV MR damper's current range.
    #[must_use]
    pub fn of(e: &Experiment, vehicle: &crate::vehicle::Vehicle) -> Self {
        let (lo, hi) =
            mr_damper::DamperModel::current_limits(&mr_damper::presets::hmmwv_bidirectional());
        Self {
            skyhook: vehicle
                .skyhook_coefficients(e.skyhook.c_sky_ns_per_m, e.skyhook.damping_ratio),
            groundhook: vehicle
                .groundhook_coefficients(e.groundhook.c_gnd_ns_per_m, e.groundhook.damping_ratio),
            sh_add: ShAddGains {
                alpha_rad_per_s: vehicle.sh_add_alphas(e.sh_add.alpha_rad_per_s),
                current_low_a: e.sh_add.current_min_a.unwrap_or(lo),
                current_high_a: e.sh_add.current_max_a.unwrap_or(hi),
            },
            current_range_a: (lo, hi),
        }
    }
}

/// Designs a controller from the identified models (adaptive GPC variants when
/// `[adaptive] enabled`).
///
/// # Errors
/// The GPC design fails (e.g. an ill-posed weight).
pub fn design(
    e: &Experiment,
    c: ControllerKind,
    models: Option<&IdentifiedModels>,
    baselines: &BaselineGains,
    semi_active_bounds: Option<Passivity>,
    stop_clearance_m: f64,
) -> Result<Design, SimError> {
    if c == ControllerKind::GpcRide {
        let model = models
            .and_then(|m| m.ride.as_ref())
            .ok_or_else(|| SimError::Metrics {
                run: c.name().into(),
                message: "no ride model was identified".into(),
            })?;
        return design_ride(
            e,
            model,
            baselines.skyhook.len(),
            stop_clearance_m,
            semi_active_bounds.filter(|_| {
                e.actuator.kind == ActuatorKind::MrDamper && e.ride.semi_active_passivity
            }),
        );
    }
    let d = design_fixed(e, c, models, baselines, semi_active_bounds)?;
    let variant = match c {
        ControllerKind::GpcImplicit => Variant::Implicit,
        ControllerKind::GpcExplicit => Variant::Explicit,
        ControllerKind::GpcPreview => Variant::Preview,
        _ => return Ok(d),
    };
    if !e.adaptive.enabled {
        return Ok(d);
    }
    let Some(m) = models else { return Ok(d) };
    let model = if variant == Variant::Implicit {
        &m.implicit
    } else {
        &m.with_disturbance
    };
    let a = &e.adaptive;
    let mut spec = gpc_core::ArxSpec::new(model.order(), model.n_outputs(), model.n_controls());
    if variant != Variant::Implicit {
        spec = spec.disturbances(model.n_disturbances());
    }
    let settings = AdaptiveSettings {
        gpc: gpc_settings(&e.gpc_for(c), variant),
        forgetting: a.forgetting,
        redesign_every: a.redesign_every,
        check_every: a.check_every,
        window: a.window,
        error_trigger: a.error_trigger,
        dither_std: a.dither_n,
        dither_seed: e.identification.seed,
        validation_samples: a.validation_samples,
        validation_margin: a.validation_margin,
        max_closed_loop_radius: a.max_closed_loop_radius,
        closed_loop_margin: a.closed_loop_margin,
        revert_factor: a.revert_factor,
    };
    let err = |source| SimError::Control {
        controller: c.name().to_owned(),
        source,
    };
    let mut ctl = AdaptiveGpc::new(model.clone(), spec, settings).map_err(err)?;
    if a.seed_with_identification {
        let data = &m.data;
        let mut x = gpc_core::Segment::new(data.u.as_ref(), data.y.as_ref());
        if variant != Variant::Implicit {
            x = x.with_disturbances(data.d.as_ref());
        }
        ctl.seed(&x).map_err(err)?;
    }
    Ok(Design::Adaptive(Box::new(ctl)))
}

/// Designs the fixed-gain controller.
fn design_fixed<'a>(
    e: &Experiment,
    c: ControllerKind,
    models: Option<&'a IdentifiedModels>,
    baselines: &BaselineGains,
    semi_active_bounds: Option<Passivity>,
) -> Result<Design, SimError> {
    let need = |m: Option<&'a IdentifiedModels>| -> Result<&'a IdentifiedModels, SimError> {
        m.ok_or_else(|| SimError::Metrics {
            run: c.name().into(),
            message: "no identified model".into(),
        })
    };
    Ok(match c {
        ControllerKind::Passive => Design::Passive,
        ControllerKind::Skyhook => Design::Skyhook(baselines.skyhook.clone()),
        ControllerKind::Groundhook => Design::Groundhook(baselines.groundhook.clone()),
        ControllerKind::ShAdd => Design::ShAdd(Box::new(baselines.sh_add.clone())),
        ControllerKind::MrMin => Design::FixedCurrent(baselines.current_range_a.0),
        ControllerKind::MrMax => Design::FixedCurrent(baselines.current_range_a.1),
        ControllerKind::GpcImplicit => Design::Gpc(Box::new(GpcController::new(gains(
            e,
            c,
            &need(models)?.implicit,
            Variant::Implicit,
        )?))),
        ControllerKind::GpcExplicit => Design::Gpc(Box::new(GpcController::new(gains(
            e,
            c,
            &need(models)?.with_disturbance,
            Variant::Explicit,
        )?))),
        ControllerKind::GpcPreview => Design::Gpc(Box::new(GpcController::new(gains(
            e,
            c,
            &need(models)?.with_disturbance,
            Variant::Preview,
        )?))),
        ControllerKind::GpcConstrained => {
            let g = gains(e, c, &need(models)?.with_disturbance, Variant::Preview)?;
            let mut s = ConstraintSettings::symmetric(g.n_controls, e.actuator.force_limit_n);
            if e.actuator.kind == ActuatorKind::MrDamper {
                s.passivity = semi_active_bounds;
            }
            Design::Constrained(Box::new(g), Box::new(s))
        }
        ControllerKind::GpcRide => {
            return Err(SimError::Metrics {
                run: c.name().into(),
                message: "gpc-ride is designed from the ride model".into(),
            });
        }
        ControllerKind::Bgpc if e.bgpc.form == crate::config::BgpcForm::Coefficient => {
            design_coefficient(
                e,
                need(models)?,
                baselines.skyhook.len(),
                semi_active_bounds,
            )?
        }
        ControllerKind::Bgpc => {
            let model = need(models)?
                .bilinear
                .as_ref()
                .ok_or_else(|| SimError::Metrics {
                    run: c.name().into(),
                    message: "no bilinear model was identified".into(),
                })?;
            let mut g = e.gpc_for(c);
            if e.controller.get(c.name()).and_then(|o| o.r1).is_none() {
                g.r1 = BGPC_DEFAULT_R1;
            }
            // Stroke velocities are coupling outputs, not objectives: weight 0.
            g.q1.extend(std::iter::repeat_n(0.0, model.n_controls()));
            let settings = BilinearSettings {
                gpc: gpc_settings(&g, Variant::Implicit),
                ..BilinearSettings::default()
            };
            Design::Bilinear(Box::new(BilinearGpc::new(model, settings).map_err(
                |source| SimError::Control {
                    controller: c.name().into(),
                    source,
                },
            )?))
        }
    })
}

impl Design {
    /// A fresh controller for one run.
    ///
    /// # Errors
    /// The constrained QP cannot be set up.
    pub fn instantiate(
        &self,
        name: &str,
        vehicle: &Vehicle,
    ) -> Result<Box<dyn RuntimeLaw>, SimError> {
        let constrained = |g: &GpcGains, s: &ConstraintSettings| {
            ConstrainedGpc::new(g.clone(), s.clone())
                .map(Box::new)
                .map_err(|source| SimError::Control {
                    controller: name.to_owned(),
                    source,
                })
        };
        Ok(match self {
            Design::Passive => Box::new(laws::Passive),
            Design::Skyhook(c) => Box::new(laws::Skyhook(c.clone())),
            Design::Groundhook(c) => Box::new(laws::Groundhook(c.clone())),
            Design::ShAdd(g) => Box::new(laws::ShAdd(g.clone())),
            Design::FixedCurrent(i) => Box::new(laws::FixedCurrent(*i)),
            Design::Gpc(g) => {
                let mut g = g.clone();
                g.reset();
                Box::new(laws::LinearGpc(g))
            }
            Design::Bilinear(b) => {
                let mut b = b.clone();
                b.reset();
                Box::new(laws::CurrentBgpc::new(
                    b,
                    vehicle.sensors.len(),
                    vehicle.n_corners(),
                ))
            }
            Design::Coefficient(b) => {
                let mut b = b.clone();
                b.reset();
                Box::new(laws::CoefficientBgpc::new(b, vehicle.damper_sensors.len()))
            }
            Design::Adaptive(a) => Box::new(laws::Adaptive(a.clone())),
            Design::Ride(g, s) => Box::new(laws::Ride::new(
                constrained(g, s)?,
                vehicle.ride_sensors.len(),
            )),
            Design::Constrained(g, s) => Box::new(laws::Constrained(constrained(g, s)?)),
        })
    }

    /// Preview length in steps (0 unless preview).
    #[must_use]
    pub fn preview_steps(&self) -> usize {
        match self {
            Design::Gpc(g) => g.export().preview,
            Design::Adaptive(a) => a.controller().export().preview,
            Design::Constrained(g, _) | Design::Ride(g, _) => g.preview(),
            Design::Coefficient(b) => b.gains().preview(),
            _ => 0,
        }
    }
}

/// Passivity bounds for the constrained law from the MR damper's field-off slope and
/// controllable force (Bingham-type, `docs/design.md` §7.3), at the wheel of a damper mounted with
/// motion ratio `r`: slope × r², force × r.
#[must_use]
pub fn mr_passivity(damper: &mr_damper::BidirectionalPmDamper, motion_ratio: f64) -> Passivity {
    let (_, hi) = damper.yield_force_range_n();
    let r = motion_ratio;
    let c_off = r * r * (damper.viscous_force_n(1.0)).abs();
    Passivity {
        c_off,
        f_controllable: r * hi,
        v_epsilon: 1e-3,
        mode: PassivityMode::FirstMove,
    }
}
