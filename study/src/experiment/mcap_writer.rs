//! `freexo mcap`: one trial's tables as an MCAP file that replays in Foxglove.
//!
//! Every message is JSON with a JSON-schema channel; log and publish times are the recording's
//! `time_s` in nanoseconds (so the file starts at t = 0). Inputs are recognised by content:
//!
//! | input | topic(s) | message |
//! |---|---|---|
//! | markers (long layout: `marker`/`label`, `x_m`, `y_m`, `z_m`; or wide `<m>_x_m`…) | `/markers` (`foxglove.SceneUpdate`, spheres), `/markers/points` | labels and positions (m, lab frame) |
//! | angles (`phi_po`…, optional `theta_b1..7`, `wrist_*`) | `/angles` | humerus and girdle angles (rad), θb, wrist target |
//! | evaluate predictions (`freexo.kind = predictions`) | `/girdle/predictions` | measured vs predicted φed, φpr (rad) |
//! | ik (`freexo.kind = ik`) | `/ik/<solver>` | θ1…θ7, θb, targets, errors, iterations |
//!
//! Missing samples (NaN/null) are written as JSON `null`. When several inputs map to the same
//! topic, later ones get the file's trial name as a prefix (`/<trial>/angles`).

use super::angles::{AnglesTrial, trial_name};
use super::frames::{IkFrames, PredictionFrames};
use super::io::Table;
use crate::{Error, Result};
use freexo_io::batch::write_atomic;
use freexo_io::schema;
use serde_json::{Value, json};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// Diameter of a marker sphere in the scene, m.
pub const MARKER_DIAMETER_M: f64 = 0.014;

fn num(v: f64) -> Value {
    if v.is_finite() { json!(v) } else { Value::Null }
}

fn nums(v: &[f64]) -> Value {
    Value::Array(v.iter().map(|x| num(*x)).collect())
}

fn ns(t_s: f64) -> u64 {
    if t_s.is_finite() && t_s > 0.0 {
        (t_s * 1e9).round() as u64
    } else {
        0
    }
}

/// One channel's messages before writing.
struct Topic {
    topic: String,
    schema_name: String,
    schema: Value,
    messages: Vec<(u64, Value)>,
}

fn object_schema(title: &str, props: Value) -> Value {
    json!({"$schema": "http://json-schema.org/draft-07/schema#", "title": title,
           "type": "object", "properties": props})
}

fn number_or_null() -> Value {
    json!({"type": ["number", "null"]})
}

fn array_of_numbers(n: usize) -> Value {
    json!({"type": "array", "items": {"type": ["number", "null"]}, "minItems": n, "maxItems": n})
}

fn angles_topic(t: &Table) -> Result<Topic> {
    let a = AnglesTrial::from_table(t)?;
    let mut messages = Vec::with_capacity(a.frame.len());
    for i in 0..a.frame.len() {
        let mut m = serde_json::Map::new();
        m.insert("frame".into(), json!(a.frame[i]));
        m.insert("time_s".into(), num(a.time_s[i]));
        let [po, az] = a.humerus[i];
        let [ed, pr] = a.girdle[i];
        for (c, v) in [
            ("phi_po", po),
            ("phi_az", az),
            ("phi_ed", ed),
            ("phi_pr", pr),
        ] {
            m.insert(format!("{c}_rad"), num(v));
        }
        if let Some(tb) = &a.theta_b {
            m.insert(
                "theta_b_rad".into(),
                Value::Array(tb[i].iter().map(|&v| num(v)).collect()),
            );
        }
        if let Some(w) = &a.wrist {
            let ([x, y, z], [qw, qx, qy, qz]) = w[i];
            m.insert(
                "wrist_target".into(),
                json!({"position_m": {"x": num(x), "y": num(y), "z": num(z)},
                       "orientation": {"w": num(qw), "x": num(qx), "y": num(qy), "z": num(qz)}}),
            );
        }
        messages.push((ns(a.time_s[i]), Value::Object(m)));
    }
    let mut props = json!({"frame": {"type": "integer"}, "time_s": number_or_null(),
        "phi_po_rad": number_or_null(), "phi_az_rad": number_or_null(),
        "phi_ed_rad": number_or_null(), "phi_pr_rad": number_or_null()});
    if a.theta_b.is_some() {
        props["theta_b_rad"] = array_of_numbers(7);
    }
    if a.wrist.is_some() {
        props["wrist_target"] = json!({"type": "object"});
    }
    Ok(Topic {
        topic: "/angles".into(),
        schema_name: "freexo.Angles".into(),
        schema: object_schema(
            "humerus and girdle angles (rad), baseline joint angles, wrist target (thorax frame, m)",
            props,
        ),
        messages,
    })
}

fn predictions_topic(p: &PredictionFrames) -> Topic {
    let messages = (0..p.len())
        .map(|i| {
            (
                ns(p.time_s[i]),
                json!({"frame": p.frame[i], "time_s": num(p.time_s[i]),
                       "measured": {"phi_ed_rad": num(p.phi_ed[i]), "phi_pr_rad": num(p.phi_pr[i])},
                       "mlssvr": {"phi_ed_rad": num(p.mls_ed[i]), "phi_pr_rad": num(p.mls_pr[i])},
                       "polynomial": {"phi_ed_rad": num(p.poly_ed[i]), "phi_pr_rad": num(p.poly_pr[i])}}),
            )
        })
        .collect();
    let pair = json!({"type": "object", "properties":
        {"phi_ed_rad": number_or_null(), "phi_pr_rad": number_or_null()}});
    Topic {
        topic: "/girdle/predictions".into(),
        schema_name: "freexo.GirdlePrediction".into(),
        schema: object_schema(
            "measured and predicted girdle angles (rad)",
            json!({"frame": {"type": "integer"}, "time_s": number_or_null(),
                   "measured": pair, "mlssvr": pair, "polynomial": pair}),
        ),
        messages,
    }
}

fn ik_topic(r: &IkFrames) -> Topic {
    let messages = (0..r.len())
        .map(|i| {
            (
                ns(r.time_s[i]),
                json!({"frame": r.frame[i], "time_s": num(r.time_s[i]),
                       "theta_rad": nums(&r.theta[i]), "theta_b_rad": nums(&r.theta_b[i]),
                       "target_rad": nums(&r.target[i]), "e_theta_rad": nums(&r.e_theta[i]),
                       "e_omega_rad": num(r.e_omega_rad[i]), "e_pos_m": num(r.e_pos_m[i]),
                       "iterations": r.iterations[i], "converged": r.converged[i]}),
            )
        })
        .collect();
    Topic {
        topic: format!("/ik/{}", r.solver),
        schema_name: "freexo.IkFrame".into(),
        schema: object_schema(
            "IK joint angles θ1…θ7 (rad), baseline θb, girdle targets and errors",
            json!({"frame": {"type": "integer"}, "time_s": number_or_null(),
                   "theta_rad": array_of_numbers(7), "theta_b_rad": array_of_numbers(7),
                   "target_rad": array_of_numbers(2), "e_theta_rad": array_of_numbers(2),
                   "e_omega_rad": number_or_null(), "e_pos_m": number_or_null(),
                   "iterations": {"type": "integer"}, "converged": {"type": "boolean"}}),
        ),
        messages,
    }
}

/// Marker positions per frame: labels, times and `positions[f][m]` (NaN = missing).
struct Markers {
    labels: Vec<String>,
    frames: Vec<(i64, f64)>,
    positions: Vec<Vec<[f64; 3]>>,
}

fn read_markers(t: &Table) -> Result<Option<Markers>> {
    let label_col = ["marker", "label", "name"].into_iter().find(|c| t.has(c));
    let xyz = [["x_m", "y_m", "z_m"], ["x", "y", "z"]]
        .into_iter()
        .find(|c| c.iter().all(|n| t.has(n)));
    if let (Some(lc), Some(xyz)) = (label_col, xyz) {
        let labels_all = t.strings(lc)?;
        let frame = t.i64("frame")?;
        let time = t.f64("time_s")?;
        let c: Vec<Vec<f64>> = xyz.iter().map(|n| t.f64(n)).collect::<Result<_>>()?;
        let mut labels: Vec<String> = Vec::new();
        for l in &labels_all {
            if !labels.contains(l) {
                labels.push(l.clone());
            }
        }
        let mut out = Markers {
            labels,
            frames: Vec::new(),
            positions: Vec::new(),
        };
        for i in 0..frame.len() {
            if out.frames.last().is_none_or(|(f, _)| *f != frame[i]) {
                out.frames.push((frame[i], time[i]));
                out.positions.push(vec![[f64::NAN; 3]; out.labels.len()]);
            }
            let m = out
                .labels
                .iter()
                .position(|l| *l == labels_all[i])
                .expect("collected");
            *out.positions
                .last_mut()
                .expect("pushed")
                .get_mut(m)
                .expect("sized") = [c[0][i], c[1][i], c[2][i]];
        }
        return Ok(Some(out));
    }
    let names = t.column_names();
    let labels: Vec<String> = names
        .iter()
        .filter_map(|n| n.strip_suffix("_x_m").map(str::to_string))
        .filter(|l| {
            !l.starts_with("wrist") && t.has(&format!("{l}_y_m")) && t.has(&format!("{l}_z_m"))
        })
        .collect();
    if labels.is_empty() || !t.has("frame") {
        return Ok(None);
    }
    let frame = t.i64("frame")?;
    let time = t.f64("time_s")?;
    let cols: Vec<[Vec<f64>; 3]> = labels
        .iter()
        .map(|l| {
            Ok([
                t.f64(&format!("{l}_x_m"))?,
                t.f64(&format!("{l}_y_m"))?,
                t.f64(&format!("{l}_z_m"))?,
            ])
        })
        .collect::<Result<_>>()?;
    Ok(Some(Markers {
        frames: frame.iter().copied().zip(time.iter().copied()).collect(),
        positions: (0..frame.len())
            .map(|i| cols.iter().map(|c| [c[0][i], c[1][i], c[2][i]]).collect())
            .collect(),
        labels,
    }))
}

fn marker_topics(m: &Markers) -> [Topic; 2] {
    let mut scene = Vec::new();
    let mut points = Vec::new();
    for ((frame, time), pos) in m.frames.iter().zip(&m.positions) {
        let t = ns(*time);
        let stamp = json!({"sec": t / 1_000_000_000, "nsec": t % 1_000_000_000});
        let spheres: Vec<Value> = pos
            .iter()
            .filter(|p| p.iter().all(|c| c.is_finite()))
            .map(|p| {
                json!({"pose": {"position": {"x": p[0], "y": p[1], "z": p[2]},
                                "orientation": {"x": 0.0, "y": 0.0, "z": 0.0, "w": 1.0}},
                       "size": {"x": MARKER_DIAMETER_M, "y": MARKER_DIAMETER_M, "z": MARKER_DIAMETER_M},
                       "color": {"r": 0.1, "g": 0.6, "b": 1.0, "a": 1.0}})
            })
            .collect();
        scene.push((
            t,
            json!({"deletions": [], "entities": [{
                "timestamp": stamp, "frame_id": "lab", "id": "markers",
                "lifetime": {"sec": 0, "nsec": 0}, "frame_locked": false,
                "metadata": [], "arrows": [], "cubes": [], "spheres": spheres,
                "cylinders": [], "lines": [], "triangles": [], "texts": [], "models": []}]}),
        ));
        points.push((
            t,
            json!({"frame": frame, "time_s": num(*time), "labels": m.labels,
                   "positions_m": pos.iter().map(|p| if p.iter().all(|c| c.is_finite()) {
                       json!([p[0], p[1], p[2]]) } else { Value::Null }).collect::<Vec<_>>()}),
        ));
    }
    [
        Topic {
            topic: "/markers".into(),
            schema_name: "foxglove.SceneUpdate".into(),
            schema: object_schema(
                "foxglove.SceneUpdate: marker spheres (m, lab frame)",
                json!({"deletions": {"type": "array"}, "entities": {"type": "array"}}),
            ),
            messages: scene,
        },
        Topic {
            topic: "/markers/points".into(),
            schema_name: "freexo.MarkerPoints".into(),
            schema: object_schema(
                "marker labels and positions (m, lab frame; null = missing)",
                json!({"frame": {"type": "integer"}, "time_s": number_or_null(),
                       "labels": {"type": "array", "items": {"type": "string"}},
                       "positions_m": {"type": "array"}}),
            ),
            messages: points,
        },
    ]
}

/// What was written: topic → message count.
pub type McapSummary = BTreeMap<String, usize>;

fn topics_of(path: &Path) -> Result<Vec<Topic>> {
    let t = Table::read(path)?;
    Ok(match t.metadata(schema::KIND_KEY) {
        Some(schema::KIND_PREDICTIONS) => {
            vec![predictions_topic(&PredictionFrames::from_table(&t)?)]
        }
        Some(schema::KIND_IK) => IkFrames::from_table(&t)?.iter().map(ik_topic).collect(),
        _ if t.has("phi_po") && t.has("phi_ed") => vec![angles_topic(&t)?],
        _ => match read_markers(&t)? {
            Some(m) => marker_topics(&m).into(),
            None => {
                return Err(Error::Malformed {
                    path: path.to_path_buf(),
                    field: "columns".into(),
                    value: t.column_names().join(", "),
                    reason: "not a markers, angles, predictions or ik table".into(),
                });
            }
        },
    })
}

fn mcap_err(path: &Path, e: mcap::McapError) -> Error {
    Error::Malformed {
        path: path.to_path_buf(),
        field: "mcap".into(),
        value: "write".into(),
        reason: e.to_string(),
    }
}

/// Writes the inputs' tables into one MCAP file (atomically), messages in time order.
pub fn write_mcap(inputs: &[PathBuf], out: &Path) -> Result<McapSummary> {
    let mut topics: Vec<Topic> = Vec::new();
    for p in inputs {
        for mut t in topics_of(p)? {
            if topics.iter().any(|o| o.topic == t.topic) {
                t.topic = format!("/{}{}", super::io::file_safe(&trial_name(p)), t.topic);
            }
            topics.push(t);
        }
    }
    let mut summary = McapSummary::new();
    write_atomic(out, |file| {
        let opts = mcap::WriteOptions::new()
            .compression(Some(mcap::Compression::Zstd))
            .profile("")
            .library(concat!("freexo ", env!("CARGO_PKG_VERSION")));
        let mut w = opts.create(file).map_err(|e| mcap_err(out, e))?;
        let mut all: Vec<(u64, u16, usize, &Value)> = Vec::new();
        for t in &topics {
            let sid = w
                .add_schema(
                    &t.schema_name,
                    "jsonschema",
                    serde_json::to_string(&t.schema).expect("json").as_bytes(),
                )
                .map_err(|e| mcap_err(out, e))?;
            let cid = w
                .add_channel(sid, &t.topic, "json", &BTreeMap::new())
                .map_err(|e| mcap_err(out, e))?;
            summary.insert(t.topic.clone(), t.messages.len());
            all.extend(
                t.messages
                    .iter()
                    .enumerate()
                    .map(|(i, (ts, v))| (*ts, cid, i, v)),
            );
        }
        all.sort_by_key(|(ts, cid, i, _)| (*ts, *cid, *i));
        for (seq, (ts, cid, _, v)) in all.into_iter().enumerate() {
            let data = serde_json::to_vec(v).expect("json");
            w.write_to_known_channel(
                &mcap::records::MessageHeader {
                    channel_id: cid,
                    sequence: seq as u32,
                    log_time: ts,
                    publish_time: ts,
                },
                &data,
            )
            .map_err(|e| mcap_err(out, e))?;
        }
        w.finish().map_err(|e| mcap_err(out, e))?;
        Ok(())
    })?;
    Ok(summary)
}
