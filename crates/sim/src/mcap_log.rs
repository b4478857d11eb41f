//! The sweep's MCAP log, readable by Foxglove: JSON messages with JSON Schemas.
//!
//! Per logged run (the speeds of `sweep.log_speeds_kmh`) five channels at the control rate,
//! under `/<road>/<speed>kmh/<controller>/`: `body`, `corners`, `actuators`, `road` and
//! `controller`. Every run of the sweep also gets one message on `/metrics` (its summary
//! row). A metadata record `ridectl` holds the version, the experiment (TOML) and its
//! seeds. Message times are simulation times from the start of each run, so runs overlay
//! in Foxglove's plots; nothing depends on the wall clock, so the file is reproducible
//! byte for byte.

use crate::error::SimError;
use crate::summary::{SummaryRow, fmt_speed};
use crate::trace::Trace;
use mcap::records::{MessageHeader, Metadata};
use mcap::{Compression, WriteOptions};
use serde_json::{Value, json};
use std::collections::BTreeMap;
use std::io::{Seek, Write};

/// Foxglove's time type.
fn time_schema() -> Value {
    json!({
        "type": "object",
        "title": "time",
        "properties": {"sec": {"type": "integer"}, "nsec": {"type": "integer"}}
    })
}

fn arr(desc: &str) -> Value {
    json!({"type": "array", "items": {"type": "number"}, "description": desc})
}

fn num(desc: &str) -> Value {
    json!({"type": "number", "description": desc})
}

/// The `/metrics` message's properties: every column of the metrics table
/// ([`crate::summary::columns`]) with its unit, then the JSON-only `extra` ones.
fn metrics_properties(extra: Value) -> Value {
    let mut p = serde_json::Map::new();
    for c in &crate::summary::columns::COLUMNS {
        let v = match c.kind {
            crate::summary::columns::Kind::Text => {
                json!({"type": "string", "description": c.description})
            }
            crate::summary::columns::Kind::Optional => {
                json!({"type": ["number", "null"], "description": c.described()})
            }
            _ => num(&c.described()),
        };
        p.insert(c.name.to_owned(), v);
    }
    if let Value::Object(extra) = extra {
        p.extend(extra);
    }
    Value::Object(p)
}

/// The schemas by name: (name, JSON Schema).
#[must_use]
pub fn schemas() -> Vec<(&'static str, Value)> {
    let obj = |title: &str, props: Value| {
        let mut p = props;
        p["timestamp"] = time_schema();
        json!({"title": title, "type": "object", "properties": p})
    };
    vec![
        (
            "ridectl.Body",
            obj(
                "ridectl.Body",
                json!({
                    "heave_m": num("body heave from static, m (+ up)"),
                    "pitch_deg": num("pitch, deg (+ nose down)"),
                    "roll_deg": num("roll, deg (+ left side up)"),
                    "accel_g": num("vertical acceleration at the CG, g"),
                    "accel_mps2": num("vertical acceleration at the CG, m/s²"),
                    "driver_accel_mps2": num("floor vertical acceleration at the driver's point ([metrics] driver_x_m, driver_y_m), m/s²"),
                }),
            ),
        ),
        (
            "ridectl.Corners",
            obj(
                "ridectl.Corners",
                json!({
                    "stroke_m": arr("suspension stroke from static per corner (FL, FR, RL, RR), m (+ extension)"),
                    "stroke_velocity_mps": arr("stroke velocity per corner, m/s"),
                    "tire_force_n": arr("dynamic tire force per corner, N"),
                    "stop_force_n": arr("bump-/rebound-stop force per corner, N (+ up on the body, 0 off the stops)"),
                }),
            ),
        ),
        (
            "ridectl.Actuators",
            obj(
                "ridectl.Actuators",
                json!({
                    "wanted_n": arr("force the controller asked for per corner, N (+ up on the body)"),
                    "force_n": arr("force applied per corner, N"),
                    "power_w": arr("actuator power F·v per corner, W"),
                    "current_a": arr("MR coil current per corner, A (0 without MR damper)"),
                }),
            ),
        ),
        (
            "ridectl.Road",
            obj(
                "ridectl.Road",
                json!({"height_m": arr("road height under each tire, m")}),
            ),
        ),
        (
            "ridectl.Controller",
            obj(
                "ridectl.Controller",
                json!({"outputs": arr("controller outputs y in sensor units (default: accel g, pitch deg, roll deg)"),
                       "qp": {"type": "object", "description": "constrained laws only: status (warm-up, unconstrained, solved, clipped, fallback), interior-point iterations, largest output-bound slack in the output's unit (m for travels)"}}),
            ),
        ),
        (
            "ridectl.Metrics",
            obj(
                "ridectl.Metrics",
                metrics_properties(json!({
                    "law": {"type": "object", "description": "what a constrained or bilinear law did over the run (QP solves, fallbacks, slack, Gauss–Newton convergence); absent for the other laws"},
                    "response_match": {"type": "object", "description": "the response match that chose this run's R1: target, R1, J_y ratio, status, runs"},
                    "corners": {
                        "type": "array",
                        "description": "contact metrics per corner (FL, FR, RL, RR)",
                        "items": {
                            "type": "object",
                            "properties": {
                                "stop_contact_fraction": num("fraction of the run on a stop"),
                                "peak_stop_force_n": num("peak |stop force|, N"),
                                "lift_off_fraction": num("fraction of the run with the tire lifted off"),
                            },
                        },
                    },
                })),
            ),
        ),
    ]
}

fn stamp(t_s: f64) -> (u64, Value) {
    let ns = (t_s * 1e9).round().max(0.0) as u64;
    (
        ns,
        json!({"sec": ns / 1_000_000_000, "nsec": ns % 1_000_000_000}),
    )
}

/// Writes the log to `w`.
///
/// # Errors
/// The MCAP writer fails.
pub fn write<W: Write + Seek>(
    w: W,
    traces: &[(&str, f64, &str, &Trace)],
    rows: &[SummaryRow],
    metadata: BTreeMap<String, String>,
) -> Result<(), SimError> {
    let err = |e: mcap::McapError| SimError::Output {
        path: "log.mcap".into(),
        message: e.to_string(),
    };
    let mut out = WriteOptions::new()
        .compression(Some(Compression::Zstd))
        .chunk_size(Some(1 << 20))
        .library(format!("ridectl {}", env!("CARGO_PKG_VERSION")))
        .create(w)
        .map_err(err)?;
    let mut ids = BTreeMap::new();
    for (name, schema) in schemas() {
        let id = out
            .add_schema(name, "jsonschema", schema.to_string().as_bytes())
            .map_err(err)?;
        ids.insert(name, id);
    }
    let none = BTreeMap::new();
    let deg = 180.0 / std::f64::consts::PI;
    let g = vehicle_dyn::GRAVITY_MPS2;
    for &(road, speed, controller, t) in traces {
        let base = format!("/{road}/{}kmh/{controller}", fmt_speed(speed));
        let ch = |out: &mut mcap::Writer<W>, leaf: &str, schema: &str| {
            out.add_channel(ids[schema], &format!("{base}/{leaf}"), "json", &none)
        };
        let body = ch(&mut out, "body", "ridectl.Body").map_err(err)?;
        let corners = ch(&mut out, "corners", "ridectl.Corners").map_err(err)?;
        let act = ch(&mut out, "actuators", "ridectl.Actuators").map_err(err)?;
        let road_ch = ch(&mut out, "road", "ridectl.Road").map_err(err)?;
        let ctl = ch(&mut out, "controller", "ridectl.Controller").map_err(err)?;
        let (m, nc) = (t.n_outputs, t.n_corners);
        for k in 0..t.len() {
            let (ns, ts) = stamp(t.t_s[k]);
            let s = |v: &[f64], w: usize| v[k * w..(k + 1) * w].to_vec();
            let force = s(&t.force_n, nc);
            let vel = s(&t.stroke_velocity_mps, nc);
            let power: Vec<f64> = force.iter().zip(&vel).map(|(f, v)| f * v).collect();
            let msgs = [
                (
                    body,
                    json!({"timestamp": ts, "heave_m": t.heave_m[k], "pitch_deg": t.pitch_rad[k] * deg,
                           "roll_deg": t.roll_rad[k] * deg, "accel_g": t.body_accel_mps2[k] / g,
                           "accel_mps2": t.body_accel_mps2[k],
                           "driver_accel_mps2": t.driver_accel_mps2[k]}),
                ),
                (
                    corners,
                    json!({"timestamp": ts, "stroke_m": s(&t.stroke_m, nc), "stroke_velocity_mps": vel,
                           "tire_force_n": s(&t.tire_force_n, nc), "stop_force_n": s(&t.stop_force_n, nc)}),
                ),
                (
                    act,
                    json!({"timestamp": ts, "wanted_n": s(&t.wanted_n, nc), "force_n": force,
                           "power_w": power, "current_a": s(&t.current_a, nc)}),
                ),
                (
                    road_ch,
                    json!({"timestamp": ts, "height_m": s(&t.road_m, nc)}),
                ),
                (
                    ctl,
                    match t.qp.get(k) {
                        Some(q) => json!({"timestamp": ts, "outputs": s(&t.outputs, m), "qp": q}),
                        None => json!({"timestamp": ts, "outputs": s(&t.outputs, m)}),
                    },
                ),
            ];
            for (channel_id, msg) in msgs {
                out.write_to_known_channel(
                    &MessageHeader {
                        channel_id,
                        sequence: k as u32,
                        log_time: ns,
                        publish_time: ns,
                    },
                    &serde_json::to_vec(&msg).unwrap_or_default(),
                )
                .map_err(err)?;
            }
        }
    }
    let metrics = out
        .add_channel(ids["ridectl.Metrics"], "/metrics", "json", &none)
        .map_err(err)?;
    for (i, r) in rows.iter().enumerate() {
        let mut v = serde_json::to_value(r).unwrap_or(Value::Null);
        v["timestamp"] = json!({"sec": 0, "nsec": 0});
        out.write_to_known_channel(
            &MessageHeader {
                channel_id: metrics,
                sequence: i as u32,
                log_time: 0,
                publish_time: 0,
            },
            &serde_json::to_vec(&v).unwrap_or_default(),
        )
        .map_err(err)?;
    }
    out.write_metadata(&Metadata {
        name: "ridectl".into(),
        metadata,
    })
    .map_err(err)?;
    out.finish().map_err(err)?;
    Ok(())
}
