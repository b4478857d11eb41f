//! Figures 14 and 15: bGPC on the quarter car with the MR damper (Sine) and on the full
//! vehicle (Perryman 3), and the bGPC claim with the report's implicit form as its
//! counter-experiment.

use super::{Ctx, base, claim, col, mean, verdict_word};
use crate::config::{ActuatorKind, ControllerKind, Experiment, PlantKind};
use crate::error::SimError;
use crate::summary::SummaryRow;
use std::fmt::Write as _;

/// Runs figures 14 and 15 and checks the bGPC claim.
pub(super) fn figures(cx: &mut Ctx<'_>) -> Result<(), SimError> {
    let (v, out) = (cx.v, cx.out);
    // Figure 14: bGPC on the quarter car with the MR damper, Sine road, with skyhook and
    // the semi-active ride law beside, against the quarter car on its stock dampers.
    let quarter = |mut e: Experiment| {
        e.vehicle.model = PlantKind::QuarterCar;
        e.vehicle.preset = None;
        e.gpc.q1 = vec![1.0, 0.0];
        e.sweep.log_speeds_kmh = vec![];
        e
    };
    let (_, q_ref) = cx.run(
        quarter(base("fig14 stock dampers", &["sine"], v, &[])),
        &out.join("fig14_quarter_bgpc/passive_dampers"),
    )?;
    let mut e = quarter(base(
        "fig14",
        &["sine"],
        v,
        &[
            ControllerKind::Skyhook,
            ControllerKind::GpcRide,
            ControllerKind::Bgpc,
        ],
    ));
    e.actuator.kind = ActuatorKind::MrDamper;
    let (_, q_rows) = cx.run(e, &out.join("fig14_quarter_bgpc/mr_damper"))?;
    let _ = writeln!(
        cx.md,
        "## Figure 14: bGPC, quarter car with the MR damper, Sine road\n\n![fig 14](fig14_quarter_bgpc/mr_damper/plots/sine_normalised_response.svg)\n\nThe plot is normalised by the MR vehicle at its fail-safe current. Against the quarter car on its stock dampers, the mean change of the RMS body acceleration over the sweep:\n\n| vehicle | controller | vs passive dampers |\n| --- | --- | --- |"
    );
    // Medians over the sweep: at the lowest speeds the open-loop response is tiny and one
    // ratio would dominate a mean.
    let median = |pts: Vec<(f64, f64)>| {
        let mut v: Vec<f64> = pts.into_iter().map(|p| p.1).collect();
        v.sort_by(f64::total_cmp);
        v.get(v.len() / 2).copied().unwrap_or(f64::NAN)
    };
    // 1 − metric(law) / metric(reference passive), per speed.
    let against = |rows: &[SummaryRow],
                   reference: &[SummaryRow],
                   road: &str,
                   c: &str,
                   f: fn(&SummaryRow) -> f64| {
        col(rows, road, c, f)
            .into_iter()
            .zip(col(reference, road, "passive", f))
            .map(|(a, p)| (a.0, 1.0 - a.1 / p.1))
            .collect::<Vec<_>>()
    };
    for c in ["skyhook", "gpc-ride", "bgpc"] {
        let cut = against(&q_rows, &q_ref, "sine", c, |x| x.rms_driver_accel_mps2);
        let _ = writeln!(
            cx.md,
            "| quarter car | {} | {:+.1} % |",
            crate::report::label(c),
            -100.0 * mean(&cut.iter().map(|p| p.1).collect::<Vec<_>>())
        );
    }
    let _ = writeln!(cx.md);
    // Figure 15: bGPC against linear GPC and the open loop, full vehicle, Perryman 3.
    let e = base(
        "fig15",
        &["perryman3"],
        v,
        &[ControllerKind::GpcImplicit, ControllerKind::Bgpc],
    );
    let (_, f15) = cx.run(e.clone(), &out.join("fig15_full_bgpc"))?;
    let _ = writeln!(
        cx.md,
        "## Figure 15: bGPC against linear GPC and open loop, full vehicle, Perryman 3\n\n![fig 15](fig15_full_bgpc/plots/perryman3_normalised_response.svg)\n"
    );
    let imp = median(col(&f15, "perryman3", "bgpc", |x| 1.0 - x.j_y_hat));
    let imp_q = median(against(&q_rows, &q_ref, "sine", "bgpc", |x| x.j_y));
    let in_rule = |x: f64| (0.05..=0.2).contains(&x);
    // The report's bGPC is "an extension of … GPC with an implicit disturbance model"
    // (§7); ridectl's default reads the road ahead.
    let mut implicit = e;
    implicit.sweep.controllers = vec![ControllerKind::Bgpc];
    implicit.bgpc.variant = gpc_core::control::Variant::Implicit;
    let (_, f15i) = cx.run(implicit, &out.join("counter_fig15_implicit_bgpc"))?;
    let imp_i = median(col(&f15i, "perryman3", "bgpc", |x| 1.0 - x.j_y_hat));
    cx.claims.push(
        claim(
            "bgpc-11",
            "bGPC: about 11 % improvement on Perryman 3 (full vehicle)",
            format!(
                "median improvement over the sweep: full vehicle {:.0} %, quarter car on Sine {:.0} % (against the stock dampers)",
                100.0 * imp,
                100.0 * imp_q
            ),
            in_rule(imp),
            "within 5–20 %",
            "ridectl's bGPC (damping coefficients, the road ahead read as in preview GPC, a model of the MR vehicle) does better than the report's; the report's bGPC had no road information",
        )
        .with_counter(format!(
            "the report's form, bGPC with an implicit disturbance model (`counter_fig15_implicit_bgpc/`): median improvement {:.0} %: {}; it is worse than the open loop because a semi-active identification's input (the damper force) follows the stroke velocity the unmeasured road drives, so the model without the road is biased (docs/semi-active.md §7)",
            100.0 * imp_i,
            verdict_word(in_rule(imp_i))
        )),
    );

    Ok(())
}
