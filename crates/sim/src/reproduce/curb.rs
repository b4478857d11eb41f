//! The curb claims (figure 11's rows) and their counter-experiments: explicit GPC with zero
//! road ahead, the lighter basic HMMWV, the bump stops removed.

use super::variants::VariantRows;
use super::{Ctx, VARIANTS, base, claim, col, on_report_vehicle, row, rows_for, verdict_word};
use crate::error::SimError;
use crate::summary::{SummaryRow, fmt_speed};

/// The three curb claims with their counter-experiments.
pub(super) fn claims(cx: &mut Ctx<'_>, rows: &VariantRows) -> Result<(), SimError> {
    let vmax = cx.vmax;
    let curb = rows_for(&rows.equal, "curb");
    let cut_c = cuts_at_top(curb, vmax);
    let best = best_of(&cut_c);
    cx.claims.push(claim(
        "curb-14",
        "Curb: up to 14 % reduction of the response objective at the highest speed",
        format!(
            "at {} km/h: {}",
            fmt_speed(vmax),
            cut_c
                .iter()
                .map(|x| format!("{:.0} %", 100.0 * x))
                .collect::<Vec<_>>()
                .join(", ")
        ),
        curb14_rule(best),
        "best variant within 5–25 %",
        "the best variant's reduction is outside 5–25 % (unexplained: neither the vehicle's mass nor its bump stops account for it, see the counter-experiments)",
    ));
    explicit_claim(cx, curb)?;
    preview_claim(cx, curb)
}

/// The variants' reductions of the response objective on the curb at the top speed.
fn cuts_at_top(rows: &[SummaryRow], vmax: f64) -> Vec<f64> {
    VARIANTS
        .iter()
        .map(|c| row(rows, "curb", vmax, c.name()).map_or(f64::NAN, |x| 1.0 - x.j_y_hat))
        .collect()
}

fn best_of(cuts: &[f64]) -> f64 {
    cuts.iter().copied().fold(f64::MIN, f64::max)
}

/// The curb-14 rule on the best variant's reduction.
fn curb14_rule(best: f64) -> bool {
    (0.05..=0.25).contains(&best)
}

/// Peak force over the curb sweep of implicit, explicit and preview, N.
fn peaks(rows: &[SummaryRow]) -> (f64, f64, f64) {
    let pk = |c: &str| {
        col(rows, "curb", c, |x| x.peak_force_n)
            .iter()
            .map(|p| p.1)
            .fold(0.0, f64::max)
    };
    (pk("gpc-implicit"), pk("gpc-explicit"), pk("gpc-preview"))
}

/// The curb-explicit-highest-loads rule on (implicit, explicit, preview) peaks.
fn explicit_rule((i, e, p): (f64, f64, f64)) -> bool {
    e > i && e > p && e / i >= 1.5
}

/// Preview's largest RMS power above 50 km/h, whether it has the least power of the three
/// there, and whether it has the lowest peak force.
fn preview_case(rows: &[SummaryRow], v: &[f64]) -> (f64, bool, bool) {
    let pmax = col(rows, "curb", "gpc-preview", |x| x.rms_power_w)
        .iter()
        .filter(|p| p.0 > 50.0)
        .map(|p| p.1)
        .fold(0.0, f64::max);
    let least = v.iter().filter(|&&s| s > 50.0).all(|&s| {
        let p = |c: &str| row(rows, "curb", s, c).map_or(f64::NAN, |x| x.rms_power_w);
        p("gpc-preview") <= p("gpc-implicit") && p("gpc-preview") <= p("gpc-explicit")
    });
    let (ki, ke, kp) = peaks(rows);
    let lowest = kp < ki && kp < ke;
    (pmax, least, lowest)
}

/// The curb-preview-least-power rule.
fn preview_rule((pmax, least, lowest): (f64, bool, bool)) -> bool {
    least && lowest && pmax < 200.0
}

/// Explicit GPC's loads, with explicit on zero road ahead as the counter-experiment.
fn explicit_claim(cx: &mut Ctx<'_>, curb: &[SummaryRow]) -> Result<(), SimError> {
    let (v, out) = (cx.v, cx.out);
    let (pi, pe, pp) = peaks(curb);
    // Counter-experiment: explicit GPC with zero road ahead (the convention before hold).
    let mut zero = on_report_vehicle(base("curb explicit zero", &["curb"], v, &VARIANTS));
    zero.gpc.future_disturbance = crate::config::FutureDisturbance::Zero;
    zero.sweep.log_speeds_kmh = vec![];
    let (_, zero_rows) = cx.run(zero, &out.join("counter_curb_explicit_zero"))?;
    let (zi, ze, zp) = peaks(&zero_rows);
    cx.claims.push(
        claim(
            "curb-explicit-highest-loads",
            "Curb: explicit GPC needs the highest loads, about twice implicit's",
            format!("peak force implicit {pi:.0} N, explicit {pe:.0} N, preview {pp:.0} N"),
            explicit_rule((pi, pe, pp)),
            "explicit highest and ≥ 1.5× implicit",
            &if explicit_rule((zi, ze, zp)) {
                format!(
                    "with hold (ridectl's default) explicit is not the highest; with zero road ahead it is, at {:.1}× implicit's peak: the report's explicit GPC behaves as if it took the road ahead as zero, explained by the counter-experiment",
                    ze / zi
                )
            } else {
                "explicit is not the highest, or not 1.5× implicit's peak, with either road-ahead convention (unexplained)".to_owned()
            },
        )
        .with_counter(format!(
            "explicit with zero road ahead (`future_disturbance = \"zero\"`, `counter_curb_explicit_zero/`): peak implicit {zi:.0} N, explicit {ze:.0} N, preview {zp:.0} N: {}",
            verdict_word(explicit_rule((zi, ze, zp)))
        )),
    );
    Ok(())
}

/// Preview's power and peak, with the lighter vehicle and the bump stops removed as
/// counter-experiments (which also count for curb-14).
fn preview_claim(cx: &mut Ctx<'_>, curb: &[SummaryRow]) -> Result<(), SimError> {
    let (v, vmax, out) = (cx.v, cx.vmax, cx.out);
    let (pmax, least, lowest) = preview_case(curb, v);
    // Counter-experiment: the same curb with the report's lighter basic HMMWV (2210 kg).
    let mut light = base("curb light vehicle", &["curb"], v, &VARIANTS);
    light.vehicle.preset = Some("hmmwv-basic".into());
    light.sweep.log_speeds_kmh = vec![];
    let (_, light_rows) = cx.run(light, &out.join("counter_curb_basic_vehicle"))?;
    let light = preview_case(&light_rows, v);
    // Counter-experiment: the same vehicle with its bump stops removed (stiffness 0).
    let stops_dir = out.join("counter_curb_no_stops");
    let mut params = vehicle_dyn::FullCarParams::hmmwv_modified_report();
    params.name = format!("{} (bump stops removed)", params.name);
    params.front.suspension.bump_stop_wheel_n_per_m = 0.0;
    params.rear.suspension.bump_stop_wheel_n_per_m = 0.0;
    let text = toml::to_string(&params).map_err(|e| SimError::Output {
        path: stops_dir.join("vehicle.toml"),
        message: e.to_string(),
    })?;
    crate::output::write_atomic(&stops_dir.join("vehicle.toml"), text.as_bytes())?;
    let mut free = base("curb without bump stops", &["curb"], v, &VARIANTS);
    free.vehicle.preset = None;
    free.vehicle.params_file = Some(stops_dir.join("vehicle.toml"));
    free.sweep.log_speeds_kmh = vec![];
    let (_, free_rows) = cx.run(free, &stops_dir)?;
    let free = preview_case(&free_rows, v);
    if let Some(c) = cx.claims.iter_mut().find(|c| c.id == "curb-14") {
        for (what, rows) in [
            ("the lighter basic HMMWV (2210 kg)", &light_rows),
            ("bump stops removed", &free_rows),
        ] {
            let b = best_of(&cuts_at_top(rows, vmax));
            c.counter_experiments.push(format!(
                "{what}: best reduction {:.0} %: {}",
                100.0 * b,
                verdict_word(curb14_rule(b))
            ));
        }
    }
    cx.claims.push(
        claim(
        "curb-preview-least-power",
        "Curb: preview needs the least power (under 200 W above 50 km/h) and has the lowest peak force",
        format!("preview RMS power above 50 km/h ≤ {pmax:.0} W; least power of the three: {least}; lowest peak force: {lowest}"),
        preview_rule((pmax, least, lowest)),
        "least power, lowest peak and < 200 W",
        &format!(
            "preview's RMS power above 50 km/h reaches {pmax:.0} W{}; it {} the least of the three at every speed above 50 km/h and {} the lowest peak force (unexplained: the lighter vehicle needs more power, not less, so the 5000 kg mass is not the cause)",
            if pmax < 200.0 { "" } else { ", above 200 W" },
            if least { "has" } else { "does not have" },
            if lowest { "has" } else { "does not have" },
        ),
    )
        .with_counter(format!(
            "the lighter basic HMMWV (2210 kg, `counter_curb_basic_vehicle/`): preview power ≤ {:.0} W, least {}, lowest peak {}: {}",
            light.0,
            light.1,
            light.2,
            verdict_word(preview_rule(light))
        ))
        .with_counter(format!(
            "bump stops removed (`counter_curb_no_stops/`): preview power ≤ {:.0} W, least {}, lowest peak {}: {}",
            free.0,
            free.1,
            free.2,
            verdict_word(preview_rule(free))
        )),
    );
    Ok(())
}
