//! C3D writer: Intel processor type, float32 or int16 storage, POINT/ANALOG/EVENT/SUBJECTS/TRIAL/
//! MANUFACTURER groups. Files open in ezc3d (tested through the Python venv).

use super::Ctx;
use super::codec::BLOCK;
use crate::Result;
use crate::recording::Recording;
use std::path::Path;

/// Length unit of the written POINT data.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum WriteUnits {
    /// Millimetres (`POINT:UNITS = "mm"`), the usual C3D unit.
    #[default]
    Mm,
    /// Metres (`POINT:UNITS = "m"`).
    M,
}

/// How the written POINT and ANALOG values are stored.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Storage {
    /// 32-bit floats (`POINT:SCALE` < 0), the default: no rounding beyond `f32`.
    #[default]
    Float32,
    /// 16-bit integers (`POINT:SCALE` > 0): each coordinate is rounded to a step of
    /// `POINT:SCALE` = the largest |coordinate| / 32 000 (0.1 mm when there is none), each
    /// analog channel to its `ANALOG:SCALE` = its largest |value| / 32 000 (1 when all zero).
    Int16,
}

/// Options of [`to_bytes_with`].
#[derive(Debug, Clone, Default, PartialEq)]
pub struct WriteOptions {
    /// Length unit of the stored coordinates.
    pub units: WriteUnits,
    /// Float or integer storage.
    pub storage: Storage,
}

/// The integer step for values whose largest magnitude is `max_abs` (`fallback` when 0 or
/// not finite): the range ±32 000 covers them.
fn int_step(max_abs: f64, fallback: f64) -> f64 {
    if max_abs.is_finite() && max_abs > 0.0 {
        max_abs / 32_000.0
    } else {
        fallback
    }
}

/// Serialises `rec` as a C3D file (Intel, `opts.storage` (float32 by default),
/// `opts.units`). `path` is for errors only.
///
/// Missing samples (any NaN coordinate) are stored as 0,0,0 with residual word −1 (the spec's
/// "invalid"). Residuals are stored as a byte times |POINT:SCALE| (0.01 mm resolution).
/// Preconditions checked (else [`crate::Error::Malformed`]): `rate_hz > 0`; positions hold
/// `n_frames × n_markers` samples; analog rate an integer multiple of the point rate with
/// `n_frames × per_frame` samples; at most 255 analog channels and 255 events.
pub fn to_bytes_with(rec: &Recording, path: &Path, opts: &WriteOptions) -> Result<Vec<u8>> {
    let ctx = Ctx { path };
    let n_m = rec.labels.len();
    let n_f = rec.n_frames;
    if !(rec.rate_hz.is_finite() && rec.rate_hz > 0.0) {
        return Err(ctx.malformed("rate_hz", rec.rate_hz.to_string(), "must be > 0"));
    }
    if rec.positions_m.len() != n_f * n_m {
        return Err(ctx.malformed(
            "positions_m",
            format!("{} samples", rec.positions_m.len()),
            format!("expected n_frames × n_markers = {n_f} × {n_m}"),
        ));
    }
    if n_m > usize::from(u16::MAX) {
        return Err(ctx.malformed(
            "labels",
            format!("{n_m} markers"),
            "C3D holds at most 65535 points",
        ));
    }
    let (unit_name, per_m, float_scale) = match opts.units {
        WriteUnits::Mm => ("mm", 1000.0, -0.01f32),
        WriteUnits::M => ("m", 1.0, -0.00001f32),
    };
    let int = opts.storage == Storage::Int16;
    let scale = if int {
        let max_abs = rec
            .positions_m
            .iter()
            .filter(|p| p.iter().all(|c| c.is_finite()))
            .flat_map(|p| p.iter().map(|c| (c * per_m).abs()))
            .fold(0.0, f64::max);
        int_step(max_abs, 0.1e-3 * per_m) as f32
    } else {
        float_scale
    };
    // Analog layout.
    let (channels, per_frame) = match &rec.analog {
        None => (0, 0),
        Some(a) if a.labels.is_empty() => (0, 0),
        Some(a) => {
            let ratio = a.rate_hz / rec.rate_hz;
            let per = ratio.round();
            if !(per >= 1.0 && (ratio - per).abs() < 1e-6 && per <= 65535.0) {
                return Err(ctx.malformed(
                    "analog.rate_hz",
                    a.rate_hz.to_string(),
                    format!(
                        "must be an integer multiple of the point rate {} Hz",
                        rec.rate_hz
                    ),
                ));
            }
            let per = per as usize;
            if a.labels.len() > 255 {
                return Err(ctx.malformed(
                    "analog.labels",
                    a.labels.len().to_string(),
                    "at most 255 channels",
                ));
            }
            if a.samples.len() != n_f * per * a.labels.len() {
                return Err(ctx.malformed(
                    "analog.samples",
                    a.samples.len().to_string(),
                    format!("expected n_frames × {per} × {} channels", a.labels.len()),
                ));
            }
            if per * a.labels.len() > usize::from(u16::MAX) {
                return Err(ctx.malformed("analog", "too many samples per frame", "at most 65535"));
            }
            (a.labels.len(), per)
        }
    };
    if rec.events.len() > 255 {
        return Err(ctx.malformed("events", rec.events.len().to_string(), "at most 255 events"));
    }

    let first = rec.first_frame.min(u32::from(u16::MAX));
    let last = (u64::from(first) + n_f as u64).saturating_sub(1);
    let analog_words = channels * per_frame;

    // ---- parameter section ----
    let mut p = ParamWriter::default();
    let g_point = p.group("POINT", "3D point parameters");
    p.int(g_point, "USED", &[n_m as u16 as i16]);
    p.float(g_point, "SCALE", &[scale]);
    p.float(g_point, "RATE", &[rec.rate_hz as f32]);
    let ds_at = p.int(g_point, "DATA_START", &[0]); // patched below
    p.int(
        g_point,
        "FRAMES",
        &[n_f.min(usize::from(u16::MAX)) as u16 as i16],
    );
    let subject = rec.subject.as_deref().filter(|s| !s.is_empty());
    // Per-marker subjects kept by the reader for multi-subject files, else `subject`.
    let per_marker: Option<Vec<String>> = rec
        .extra
        .get("c3d.marker_subjects")
        .and_then(|s| serde_json::from_str::<Vec<String>>(s).ok())
        .filter(|v| v.len() == n_m);
    let marker_subject = |m: usize| -> Option<&str> {
        match &per_marker {
            Some(v) if !v[m].is_empty() => Some(v[m].as_str()),
            Some(_) => None,
            None => subject,
        }
    };
    let prefixed: Vec<String> = rec
        .labels
        .iter()
        .enumerate()
        .map(|(m, l)| match marker_subject(m) {
            Some(s) if !l.contains(':') => format!("{s}:{l}"),
            _ => l.clone(),
        })
        .collect();
    let mut subjects: Vec<&str> = subject.into_iter().collect();
    for m in 0..n_m {
        if let Some(s) = marker_subject(m)
            && !subjects.contains(&s)
        {
            subjects.push(s);
        }
    }
    p.strings_continued(g_point, "LABELS", &prefixed);
    let empty: Vec<String> = vec![String::new(); n_m];
    p.strings_continued(g_point, "DESCRIPTIONS", &empty);
    p.strings(g_point, "UNITS", &[unit_name.to_string()]);

    // Per-channel analog step: 1 for floats, else the channel's largest |value| / 32 000.
    let analog_scale: Vec<f64> = match rec.analog.as_ref().filter(|_| channels > 0) {
        Some(a) if int => (0..channels)
            .map(|c| {
                let max_abs = a
                    .samples
                    .iter()
                    .skip(c)
                    .step_by(channels)
                    .filter(|v| v.is_finite())
                    .fold(0.0, |m: f64, v| m.max(v.abs()));
                // The step as stored (f32), so raw × ANALOG:SCALE is what was meant.
                f64::from(int_step(max_abs, 1.0) as f32)
            })
            .collect(),
        _ => vec![1.0; channels],
    };
    let g_analog = p.group("ANALOG", "Analog data parameters");
    p.int(g_analog, "USED", &[channels as i16]);
    if let Some(a) = rec.analog.as_ref().filter(|_| channels > 0) {
        p.strings(g_analog, "LABELS", &a.labels);
        p.strings(g_analog, "DESCRIPTIONS", &vec![String::new(); channels]);
        let scales: Vec<f32> = analog_scale.iter().map(|&s| s as f32).collect();
        p.float(g_analog, "SCALE", &scales);
        p.int(g_analog, "OFFSET", &vec![0; channels]);
        let mut units = a.units.clone();
        units.resize(channels, String::new());
        p.strings(g_analog, "UNITS", &units);
        p.float(g_analog, "RATE", &[a.rate_hz as f32]);
    } else {
        p.float(g_analog, "RATE", &[rec.rate_hz as f32]);
    }
    p.float(g_analog, "GEN_SCALE", &[1.0]);
    p.strings(g_analog, "FORMAT", &["SIGNED".to_string()]);

    let g_event = p.group("EVENT", "Event parameters");
    let n_e = rec.events.len();
    p.int(g_event, "USED", &[n_e as i16]);
    let labels: Vec<String> = rec.events.iter().map(|e| e.label.clone()).collect();
    let contexts: Vec<String> = rec.events.iter().map(|e| e.context.clone()).collect();
    p.strings(g_event, "LABELS", &labels);
    p.strings(g_event, "CONTEXTS", &contexts);
    p.strings(g_event, "DESCRIPTIONS", &vec![String::new(); n_e]);
    let mut times = Vec::with_capacity(2 * n_e);
    for e in &rec.events {
        let minutes = (e.time_s / 60.0).floor();
        times.push(minutes as f32);
        times.push((e.time_s - 60.0 * minutes) as f32);
    }
    p.param(g_event, "TIMES", 4, &[2, n_e as u8], &f32_bytes(&times));

    if !subjects.is_empty() {
        let g = p.group("SUBJECTS", "Subject parameters");
        let names: Vec<String> = subjects.iter().take(255).map(|s| s.to_string()).collect();
        let prefixes: Vec<String> = names.iter().map(|s| format!("{s}:")).collect();
        p.int(g, "USED", &[names.len() as i16]);
        p.int(g, "USES_PREFIXES", &[1]);
        p.strings(g, "NAMES", &names);
        p.strings(g, "LABEL_PREFIXES", &prefixes);
    }
    if last > u64::from(u16::MAX) {
        let g = p.group("TRIAL", "Trial parameters");
        let split = |v: u64| {
            [
                (v & 0xffff) as u16 as i16,
                ((v >> 16) & 0xffff) as u16 as i16,
            ]
        };
        p.int(g, "ACTUAL_START_FIELD", &split(u64::from(first)));
        p.int(g, "ACTUAL_END_FIELD", &split(last));
    }
    let g_m = p.group("MANUFACTURER", "Writer of the file");
    p.strings(g_m, "COMPANY", &["freexo".to_string()]);
    p.strings(g_m, "SOFTWARE", &["freexo-pipeline".to_string()]);
    p.strings(
        g_m,
        "VERSION_LABEL",
        &[env!("CARGO_PKG_VERSION").to_string()],
    );

    let mut section = p.finish();
    let n_blocks = section.len().div_ceil(BLOCK).max(1);
    if n_blocks > 255 {
        return Err(ctx.malformed(
            "labels",
            format!("{n_m} markers"),
            "parameter section over 255 blocks",
        ));
    }
    section.resize(n_blocks * BLOCK, 0);
    section[2] = n_blocks as u8;
    let data_block = 2 + n_blocks;
    section[ds_at..ds_at + 2].copy_from_slice(&(data_block as u16).to_le_bytes());

    // ---- header ----
    let elem = if int { 2 } else { 4 };
    let mut out =
        Vec::with_capacity(BLOCK * data_block + n_f * (n_m * 4 + analog_words) * elem + BLOCK);
    let mut h = [0u8; BLOCK];
    h[0] = 2;
    h[1] = 0x50;
    let put16 =
        |h: &mut [u8; BLOCK], at: usize, v: u16| h[at..at + 2].copy_from_slice(&v.to_le_bytes());
    put16(&mut h, 2, n_m as u16);
    put16(&mut h, 4, analog_words as u16);
    put16(&mut h, 6, first as u16);
    put16(&mut h, 8, last.min(u64::from(u16::MAX)) as u16);
    put16(&mut h, 10, 10);
    h[12..16].copy_from_slice(&scale.to_le_bytes());
    put16(&mut h, 16, data_block as u16);
    put16(&mut h, 18, per_frame as u16);
    h[20..24].copy_from_slice(&(rec.rate_hz as f32).to_le_bytes());
    put16(&mut h, 298, 12345);
    out.extend_from_slice(&h);
    out.extend_from_slice(&section);

    // ---- data ----
    let res_scale = scale.abs();
    // One stored value: an f32, or an i16 in steps of `step` (rounded, saturating).
    let put = |out: &mut Vec<u8>, v: f64, step: f64| {
        if int {
            out.extend_from_slice(&((v / step).round() as i16).to_le_bytes());
        } else {
            out.extend_from_slice(&(v as f32).to_le_bytes());
        }
    };
    let step = f64::from(scale);
    for f in 0..n_f {
        for m in 0..n_m {
            let i = f * n_m + m;
            let p = rec.positions_m[i];
            if p.iter().all(|c| c.is_finite()) {
                for c in p {
                    put(&mut out, c * per_m, step);
                }
                let r = rec
                    .residuals
                    .as_ref()
                    .and_then(|r| r.get(i).copied())
                    .filter(|r| r.is_finite() && *r >= 0.0)
                    .map_or(0.0, |r| (r / res_scale).round().min(255.0));
                // The residual word is the residual byte itself (no camera bits).
                put(&mut out, f64::from(r), 1.0);
            } else {
                for _ in 0..3 {
                    put(&mut out, 0.0, 1.0);
                }
                put(&mut out, -1.0, 1.0);
            }
        }
        if let Some(a) = rec.analog.as_ref().filter(|_| channels > 0) {
            let s = &a.samples[f * per_frame * channels..(f + 1) * per_frame * channels];
            for (k, v) in s.iter().enumerate() {
                put(&mut out, *v, analog_scale[k % channels]);
            }
        }
    }
    let pad = out.len().next_multiple_of(BLOCK);
    out.resize(pad, 0);
    Ok(out)
}

fn f32_bytes(v: &[f32]) -> Vec<u8> {
    v.iter().flat_map(|x| x.to_le_bytes()).collect()
}

/// Builds a parameter section (Intel byte order).
#[derive(Default)]
struct ParamWriter {
    buf: Vec<u8>,
    /// Byte index of the previous entry's offset field, to fill when the next entry starts.
    n_groups: u8,
}

impl ParamWriter {
    fn start(&mut self) {
        if self.buf.is_empty() {
            self.buf.extend_from_slice(&[1, 0x50, 0, 84]);
        }
    }

    fn entry(&mut self, name: &str, id: i8, body: &[u8]) -> usize {
        self.start();
        let name = name.as_bytes();
        self.buf.push(name.len() as u8);
        self.buf.push(id as u8);
        self.buf.extend_from_slice(name);
        // Offset from the offset field to the next entry: 2 (itself) + body.
        let off = (2 + body.len()) as u16;
        self.buf.extend_from_slice(&off.to_le_bytes());
        let body_at = self.buf.len();
        self.buf.extend_from_slice(body);
        body_at
    }

    fn group(&mut self, name: &str, desc: &str) -> u8 {
        self.n_groups += 1;
        let id = self.n_groups;
        let mut body = vec![desc.len() as u8];
        body.extend_from_slice(desc.as_bytes());
        self.entry(name, -(id as i8), &body);
        id
    }

    /// Writes a parameter; returns the byte index (in the section) of its data.
    fn param(&mut self, group: u8, name: &str, ty: i8, dims: &[u8], data: &[u8]) -> usize {
        let mut body = vec![ty as u8, dims.len() as u8];
        body.extend_from_slice(dims);
        let data_at = body.len();
        body.extend_from_slice(data);
        body.push(0); // no description
        self.entry(name, group as i8, &body) + data_at
    }

    fn int(&mut self, group: u8, name: &str, v: &[i16]) -> usize {
        let data: Vec<u8> = v.iter().flat_map(|x| x.to_le_bytes()).collect();
        let dims: &[u8] = if v.len() == 1 { &[] } else { &[v.len() as u8] };
        self.param(group, name, 2, dims, &data)
    }

    fn float(&mut self, group: u8, name: &str, v: &[f32]) -> usize {
        let dims: &[u8] = if v.len() == 1 { &[] } else { &[v.len() as u8] };
        self.param(group, name, 4, dims, &f32_bytes(v))
    }

    /// A 2-D character array (at most 255 strings, each cut to 127 bytes).
    fn strings(&mut self, group: u8, name: &str, v: &[String]) {
        let len = v.iter().map(|s| s.len()).max().unwrap_or(0).clamp(1, 127);
        let mut data = Vec::with_capacity(len * v.len());
        for s in v.iter().take(255) {
            let b = s.as_bytes();
            let n = b.len().min(len);
            data.extend_from_slice(&b[..n]);
            data.resize(data.len() + len - n, b' ');
        }
        self.param(group, name, -1, &[len as u8, v.len().min(255) as u8], &data);
    }

    /// `NAME`, `NAME2`, … holding 255 strings each.
    fn strings_continued(&mut self, group: u8, name: &str, v: &[String]) {
        if v.is_empty() {
            self.strings(group, name, v);
        }
        for (k, chunk) in v.chunks(255).enumerate() {
            let n = if k == 0 {
                name.to_string()
            } else {
                format!("{name}{}", k + 1)
            };
            self.strings(group, &n, chunk);
        }
    }

    fn finish(mut self) -> Vec<u8> {
        self.start();
        // Terminator: name length 0, id 0.
        self.buf.extend_from_slice(&[0, 0]);
        self.buf
    }
}
