//! The semi-active study (every semi-active law through the MR damper, quarter car and full
//! vehicle, Perryman 3, against the stock dampers), the programme goal, and the fail-safe
//! run.

use super::{Ctx, base, claim, col, mean, row};
use crate::config::{ActuatorKind, ControllerKind, PlantKind};
use crate::error::SimError;
use crate::report::{label, ride_limits};
use crate::summary::SummaryRow;
use std::fmt::Write as _;

/// Runs the semi-active study and checks the programme goal.
pub(super) fn study(cx: &mut Ctx<'_>) -> Result<(), SimError> {
    let (v, out) = (cx.v, cx.out);
    // Semi-active study: every semi-active law through the MR damper, quarter car and
    // full vehicle, Perryman 3, against the same vehicle with its passive dampers. The
    // baselines the field uses (the damper at its lowest and highest current, skyhook,
    // groundhook, mixed SH–ADD) run beside the GPC laws through the same damper model;
    // only the GPC laws count toward the programme goal.
    let sa = [
        ControllerKind::Skyhook,
        ControllerKind::GpcPreview,
        ControllerKind::GpcConstrained,
        ControllerKind::GpcRide,
        ControllerKind::MrMin,
        ControllerKind::MrMax,
        ControllerKind::Groundhook,
        ControllerKind::ShAdd,
    ];
    let _ = writeln!(
        cx.md,
        "## Semi-active study (bidirectional MR damper, Perryman 3)\n"
    );
    let _ = writeln!(
        cx.md,
        "Mean change of the RMS vertical acceleration over the sweep against the same vehicle with its stock passive dampers, at the driver's floor point (`[metrics]`) and, beside it, at the CG (the quarter car has one body point).\n\n| vehicle | controller | at the driver vs passive dampers | at the CG | 6 W ride-limited speed |\n| --- | --- | --- | --- | --- |"
    );
    // The programme goal counts the GPC laws only; the baselines' best is shown beside.
    let mut best_cut = f64::MIN;
    let mut best_name = String::new();
    let mut speed_gain = f64::MIN;
    let mut base_cut = f64::MIN;
    let mut base_name = String::new();
    for (vname, plant, q1) in [
        ("full car", PlantKind::FullCar, vec![50.0, 10.0, 1.0]),
        ("quarter car", PlantKind::QuarterCar, vec![1.0, 0.0]),
    ] {
        // The passive-damper reference.
        let mut e = base(&format!("passive {vname}"), &["perryman3"], v, &[]);
        e.vehicle.model = plant;
        e.vehicle.preset = None;
        e.gpc.q1.clone_from(&q1);
        e.sweep.log_speeds_kmh = vec![];
        let dir = format!("semi_active_{}", vname.replace(' ', "_"));
        let (ref_setup, ref_rows) = cx.run(e, &out.join(format!("{dir}/passive_dampers")))?;
        let ref_limit = ride_limits(&ref_setup, &ref_rows)?
            .first()
            .and_then(|l| l.speed_kmh);
        let mut e = base(&format!("semi-active {vname}"), &["perryman3"], v, &sa);
        e.sweep.controllers.push(ControllerKind::Bgpc);
        e.vehicle.model = plant;
        e.vehicle.preset = None;
        e.gpc.q1 = q1;
        e.actuator.kind = ActuatorKind::MrDamper;
        e.sweep.log_speeds_kmh = vec![];
        let (setup, rows) = cx.run(e, &out.join(format!("{dir}/mr_damper")))?;
        let limits = ride_limits(&setup, &rows)?;
        let cut_of = |c: &str, metric: fn(&SummaryRow) -> f64| {
            let reference = col(&ref_rows, "perryman3", "passive", metric);
            let a = col(&rows, "perryman3", c, metric);
            mean(
                &a.iter()
                    .zip(&reference)
                    .map(|(x, p)| 1.0 - x.1 / p.1)
                    .collect::<Vec<_>>(),
            )
        };
        for c in setup.experiment.controllers() {
            let cut = cut_of(c.name(), |x| x.rms_driver_accel_mps2);
            let cut_cg = cut_of(c.name(), |x| x.rms_body_accel_mps2);
            let lim = limits
                .iter()
                .find(|l| l.controller == c.name())
                .and_then(|l| l.speed_kmh);
            let name = if c == ControllerKind::Passive {
                "MR damper at 0 A (fail-safe field)".to_owned()
            } else {
                label(c.name())
            };
            let _ = writeln!(
                cx.md,
                "| {vname} | {name} | {:+.1} % | {:+.1} % | {} (passive dampers: {}) |",
                -100.0 * cut,
                -100.0 * cut_cg,
                lim.map_or_else(|| "not reached".into(), |s| format!("{s:.1} km/h")),
                ref_limit.map_or_else(|| "not reached".into(), |s| format!("{s:.1} km/h"))
            );
            if c.is_gpc() {
                if cut > best_cut {
                    best_cut = cut;
                    best_name = format!("{} on the {vname}", label(c.name()));
                }
                if let (Some(a), Some(b)) = (lim, ref_limit) {
                    speed_gain = speed_gain.max(a / b - 1.0);
                }
            } else if c.is_baseline() && cut > base_cut {
                base_cut = cut;
                base_name = format!("{} on the {vname}", label(c.name()));
            }
        }
    }
    cx.claims.push(claim(
        "programme-goal",
        "Programme goal: ≥ 10 % less body acceleration with a semi-active MR damper, or ≥ 10 % higher ride-limited (6 W) speed",
        format!(
            "best semi-active GPC body-acceleration change {:+.1} % ({best_name}); best GPC ride-limited speed gain {}; beside them, best baseline {:+.1} % ({base_name}, not counted)",
            -100.0 * best_cut,
            if speed_gain > f64::MIN { format!("{:+.0} %", 100.0 * speed_gain) } else { "not measurable (6 W not reached)".into() },
            -100.0 * base_cut,
        ),
        best_cut >= 0.10 || speed_gain >= 0.10,
        "a GPC-family law ≥ 10 % below the stock vehicle's RMS body acceleration, or a ≥ 10 % higher 6 W speed (the baselines do not count)",
        "no semi-active GPC law here reaches it (the baselines do not count)",
    ));

    Ok(())
}

/// The MR driver loses power mid-run: the run completes.
pub(super) fn fail_safe(cx: &mut Ctx<'_>) -> Result<(), SimError> {
    let out = cx.out;
    // Fail-safe: the driver loses power mid-run.
    let mut e = base(
        "fail-safe",
        &["perryman3"],
        &[40.0],
        &[ControllerKind::GpcPreview],
    );
    e.actuator.kind = ActuatorKind::MrDamper;
    e.mr_damper.power_loss_at_s = Some(5.0);
    e.sweep.log_speeds_kmh = vec![40.0];
    let (_, fs) = cx.run(e, &out.join("fail_safe"))?;
    let r = row(&fs, "perryman3", 40.0, "gpc-preview");
    let _ = writeln!(
        cx.md,
        "\n## Fail-safe: MR driver power lost at 5 s (Perryman 3, 40 km/h, clipped preview GPC)\n\nThe run completes ({} steps); peak body acceleration {:.2} m/s², peak travel {:.1} mm, Ĵ_y {:.3}. Log: `fail_safe/log.mcap`.\n",
        r.map_or(0, |x| x.steps),
        r.map_or(f64::NAN, |x| x.peak_body_accel_mps2),
        r.map_or(f64::NAN, |x| 1e3 * x.peak_travel_m),
        r.map_or(f64::NAN, |x| x.j_y_hat),
    );

    Ok(())
}
