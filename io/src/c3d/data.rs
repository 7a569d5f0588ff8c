//! The 3D point and analog data section, decoded into a [`Recording`].

use super::Ctx;
use super::codec::{BLOCK, Codec, Dec, Intel, Processor, Sgi};
use super::header::Header;
use super::params::{Parameters, Value};
use crate::Result;
use crate::recording::{Analog, Event, Recording, SourceFormat};
use crate::text::{SubjectLabels, split_subject_prefixes};
use std::collections::BTreeMap;

/// A POINT:UNITS value read: the canonical unit name and metres per unit, `None` when
/// unknown. The canonical names are `mm`, `cm`, `dm`, `m`, `in` and `ft`; other spellings
/// that writers store are accepted too: any letter case, the words (`meters`, `metres`,
/// `millimeters`, `inches`, …, singular or plural) and `mete` (a `meters` cut to the 4
/// characters of a fixed-width parameter).
pub fn parse_unit(units: &str) -> Option<(&'static str, f64)> {
    let u = units.trim().to_ascii_lowercase();
    let word = u.trim_end_matches('s');
    Some(match (u.as_str(), word) {
        ("mm", _) | (_, "millimeter" | "millimetre") => ("mm", 1e-3),
        ("cm", _) | (_, "centimeter" | "centimetre") => ("cm", 1e-2),
        ("dm", _) | (_, "decimeter" | "decimetre") => ("dm", 1e-1),
        ("m" | "mete", _) | (_, "meter" | "metre") => ("m", 1.0),
        ("in" | "inch" | "inches", _) => ("in", 0.0254),
        ("ft" | "feet" | "foot", _) => ("ft", 0.3048),
        _ => return None,
    })
}

/// Metres per unit for a POINT:UNITS string, `None` when unknown ([`parse_unit`]).
pub fn unit_to_m(units: &str) -> Option<f64> {
    parse_unit(units).map(|(_, f)| f)
}

/// How the data section is laid out, from the header and the parameters.
struct Layout {
    float: bool,
    n_points: usize,
    analog_words: usize,
    n_channels: usize,
    n_frames: usize,
}

impl Layout {
    fn elem(&self) -> usize {
        if self.float { 4 } else { 2 }
    }
    fn frame_bytes(&self) -> usize {
        (self.n_points * 4 + self.analog_words) * self.elem()
    }
}

/// Builds the recording from header, parameters and the raw file.
pub(crate) fn decode(
    ctx: &Ctx,
    bytes: &[u8],
    hdr: &Header,
    params: &Parameters,
    proc_: Processor,
    mut warnings: Vec<String>,
) -> Result<Recording> {
    // --- storage and scale -------------------------------------------------------------
    let scale = params
        .number("POINT", "SCALE")
        .unwrap_or(f64::from(hdr.scale));
    if !scale.is_finite() {
        return Err(ctx.malformed("POINT:SCALE", scale.to_string(), "must be a finite number"));
    }
    let float = scale < 0.0;
    let scale_abs = scale.abs();

    // --- rate ---------------------------------------------------------------------------
    let mut rate_hz = f64::from(hdr.rate_hz);
    if !(rate_hz.is_finite() && rate_hz > 0.0) {
        match params.number("POINT", "RATE") {
            Some(r) if r.is_finite() && r > 0.0 => {
                warnings.push(format!(
                    "header frame rate {rate_hz} invalid; POINT:RATE {r} used"
                ));
                rate_hz = r;
            }
            _ => {
                return Err(ctx.malformed(
                    "header frame rate",
                    rate_hz.to_string(),
                    "the 3D frame rate must be > 0 (and POINT:RATE gives none either)",
                ));
            }
        }
    }

    // --- units --------------------------------------------------------------------------
    let (original_units, to_m) = match params.strings("POINT", "UNITS").first() {
        Some(u) if !u.trim().is_empty() => {
            let (name, f) = parse_unit(u).ok_or_else(|| {
                ctx.malformed(
                    "POINT:UNITS",
                    format!("{u:?}"),
                    "expected mm, cm, dm, m, in or ft (or those units' names)",
                )
            })?;
            if u.trim() != name {
                warnings.push(format!("POINT:UNITS = {u:?} read as {name}"));
            }
            (name.to_string(), f)
        }
        _ => {
            warnings.push("POINT:UNITS missing, assumed mm".into());
            ("mm".to_string(), 1e-3)
        }
    };

    // --- data start and frame count ----------------------------------------------------
    let param_ds = params.number("POINT", "DATA_START");
    let data_block = if hdr.data_block > 0 {
        if let Some(p) = param_ds
            && p != f64::from(hdr.data_block)
        {
            warnings.push(format!(
                "POINT:DATA_START = {p} disagrees with the header ({}); the header is used",
                hdr.data_block
            ));
        }
        usize::from(hdr.data_block)
    } else {
        match param_ds {
            Some(p) if p >= 1.0 => p as u16 as usize,
            _ => {
                return Err(ctx.malformed(
                    "header word 9 (data start block)",
                    "0",
                    "the 3D data start block is 1-based and POINT:DATA_START gives none",
                ));
            }
        }
    };
    let data_off = (data_block - 1) * BLOCK;

    let first_frame = u32::from(hdr.first_frame);
    let mut last_frame = u32::from(hdr.last_frame);
    if hdr.last_frame == u16::MAX
        && let (Some(s), Some(e)) = (
            params.get("TRIAL", "ACTUAL_START_FIELD"),
            params.get("TRIAL", "ACTUAL_END_FIELD"),
        )
        && let (Value::Ints(s), Value::Ints(e)) = (&s.value, &e.value)
        && s.len() >= 2
        && e.len() >= 2
    {
        let s32 = u32::from(s[0] as u16) | (u32::from(s[1] as u16) << 16);
        let e32 = u32::from(e[0] as u16) | (u32::from(e[1] as u16) << 16);
        if s32 == first_frame && e32 >= s32 {
            last_frame = e32;
        }
    }
    let mut n_frames = if last_frame >= first_frame {
        (last_frame - first_frame + 1) as usize
    } else {
        warnings.push(format!(
            "last frame {last_frame} < first frame {first_frame}: no frames"
        ));
        0
    };

    // --- points and analog layout --------------------------------------------------------
    let data_len = bytes.len().saturating_sub(data_off);
    let FrameLayout {
        n_points,
        analog_words,
        analog_used,
        analog_rate_fits,
    } = frame_layout(
        ctx,
        hdr,
        params,
        float,
        rate_hz,
        n_frames,
        data_len,
        &mut warnings,
    )?;
    let (n_channels, per_frame) = if analog_words == 0 {
        (0, 0)
    } else {
        let used = analog_used
            .or_else(|| {
                (hdr.analog_per_frame > 0).then(|| analog_words / usize::from(hdr.analog_per_frame))
            })
            .unwrap_or(analog_words);
        if used == 0 || analog_words % used != 0 {
            return Err(ctx.malformed(
                "ANALOG:USED",
                used.to_string(),
                format!("must divide the {analog_words} analog values per frame"),
            ));
        }
        (used, analog_words / used)
    };
    let mut layout = Layout {
        float,
        n_points,
        analog_words,
        n_channels,
        n_frames,
    };
    let frame_bytes = layout.frame_bytes();
    if let Some(avail) = bytes
        .len()
        .saturating_sub(data_off)
        .checked_div(frame_bytes)
    {
        if avail < n_frames {
            warnings.push(format!(
                "truncated C3D: the header announces {n_frames} frames of {frame_bytes} bytes \
                 from byte offset {data_off}, but the file ends at byte offset {}: {avail} \
                 frames read",
                bytes.len()
            ));
            n_frames = avail;
            layout.n_frames = avail;
        }
    }

    // --- analog conversion factors (before decoding, so bad parameters fail early) -------
    let analog_conv = if n_channels > 0 {
        Some(analog_factors(ctx, params, n_channels, &mut warnings)?)
    } else {
        None
    };

    // --- decode -------------------------------------------------------------------------
    let mut positions = Vec::with_capacity(n_frames * n_points);
    let mut residuals = Vec::with_capacity(n_frames * n_points);
    let mut analog = Vec::with_capacity(n_frames * analog_words);
    let conv = PointConv {
        scale: if float { to_m } else { scale * to_m },
        residual_scale: scale_abs as f32,
    };
    let ac = analog_conv.as_ref();
    let sink = Sink {
        positions: &mut positions,
        residuals: &mut residuals,
        analog: &mut analog,
    };
    let data = &bytes[data_off.min(bytes.len())..];
    match proc_ {
        Processor::Intel => decode_frames::<Intel>(data, &layout, &conv, ac, sink),
        Processor::Dec => decode_frames::<Dec>(data, &layout, &conv, ac, sink),
        Processor::Sgi => decode_frames::<Sgi>(data, &layout, &conv, ac, sink),
    }

    // --- labels and subjects ---------------------------------------------------------------
    let raw_labels = params.strings_continued("POINT", "LABELS");
    let named: Vec<String> = (0..n_points)
        .map(|i| match raw_labels.get(i).map(|l| l.trim()) {
            Some(l) if !l.is_empty() => l.to_string(),
            _ => crate::recording::unnamed_label(i),
        })
        .collect();
    if raw_labels.len() < n_points {
        warnings.push(format!(
            "POINT:LABELS holds {} labels for {n_points} points; the rest are named *N",
            raw_labels.len()
        ));
    }
    let SubjectLabels {
        labels,
        mut marker_subjects,
        subject: mut best,
        mut subjects,
    } = split_subject_prefixes(&named, params.strings("SUBJECTS", "LABEL_PREFIXES"));
    if let Some(owner) = bare_labels_owner(
        params.strings("SUBJECTS", "NAMES"),
        &subjects,
        &labels,
        &marker_subjects,
    ) {
        attribute_bare_labels(
            &owner,
            &labels,
            &mut marker_subjects,
            &mut subjects,
            &mut best,
            &mut warnings,
        );
    }
    let mut extra = BTreeMap::new();
    let subject = best.or_else(|| {
        params
            .strings("SUBJECTS", "NAMES")
            .iter()
            .find(|s| !s.is_empty())
            .cloned()
    });
    if subjects.len() > 1 {
        let per_marker: Vec<&str> = marker_subjects
            .iter()
            .map(|s| s.as_deref().unwrap_or(""))
            .collect();
        extra.insert(
            "c3d.marker_subjects".into(),
            serde_json::to_string(&per_marker).unwrap_or_default(),
        );
    }
    let names = params.strings("SUBJECTS", "NAMES");
    if !names.is_empty() {
        extra.insert(
            "c3d.subjects".into(),
            serde_json::to_string(names).unwrap_or_default(),
        );
    }
    extra.insert("c3d.processor".into(), proc_.name().into());
    extra.insert(
        "c3d.storage".into(),
        if float { "float32" } else { "int16" }.into(),
    );
    extra.insert("c3d.point_scale".into(), scale.to_string());
    for (key, name) in [("manufacturer", "COMPANY"), ("software", "SOFTWARE")] {
        if let Some(v) = params.strings("MANUFACTURER", name).first() {
            extra.insert(format!("c3d.{key}"), v.clone());
        }
    }

    // --- analog -----------------------------------------------------------------------------
    let analog = analog_conv.map(|_| {
        let mut labels = params.strings_continued("ANALOG", "LABELS");
        labels.truncate(n_channels);
        for i in labels.len()..n_channels {
            labels.push(format!("A{}", i + 1));
        }
        for (i, l) in labels.iter_mut().enumerate() {
            if l.is_empty() {
                *l = format!("A{}", i + 1);
            }
        }
        let mut units = params.strings_continued("ANALOG", "UNITS");
        units.resize(n_channels, String::new());
        let rate = params
            .number("ANALOG", "RATE")
            .filter(|r| r.is_finite() && *r > 0.0 && analog_rate_fits)
            .unwrap_or(rate_hz * per_frame as f64);
        Analog {
            rate_hz: rate,
            labels,
            units,
            samples: analog,
        }
    });

    // --- events ---------------------------------------------------------------------------
    let events = events(params, hdr);

    Ok(Recording {
        format: SourceFormat::C3d,
        rate_hz,
        first_frame,
        original_units,
        subject,
        trial: ctx
            .path
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned()),
        labels,
        n_frames,
        positions_m: positions,
        residuals: Some(residuals),
        analog,
        rigid_bodies: None,
        events,
        warnings,
        extra,
    })
}

/// The frame layout of the data section ([`frame_layout`]).
struct FrameLayout {
    n_points: usize,
    /// Analog values per point frame.
    analog_words: usize,
    /// ANALOG:USED, when given and > 0.
    analog_used: Option<usize>,
    /// False when the layout used is not the one ANALOG:RATE implies: the analog rate is
    /// then the point rate × samples per frame.
    analog_rate_fits: bool,
}

/// The frame layout of the data section.
///
/// The header (words 2 and 3) and the parameters (POINT:USED; ANALOG:USED ×
/// ANALOG:RATE / POINT:RATE) each describe a layout. When they agree, that one is used.
/// When they disagree, the layout used is the first of (header points, header analog),
/// (parameter points, header analog), (header points, parameter analog), (parameter points,
/// parameter analog) whose `n_frames` frames fill the `data_len` bytes of the data section
/// up to its last 512-byte block, with a warning naming both readings and the one used; an
/// error when none does.
#[allow(clippy::too_many_arguments)]
fn frame_layout(
    ctx: &Ctx,
    hdr: &Header,
    params: &Parameters,
    float: bool,
    rate_hz: f64,
    n_frames: usize,
    data_len: usize,
    warnings: &mut Vec<String>,
) -> Result<FrameLayout> {
    let count = |group: &str| {
        params
            .number(group, "USED")
            .map(|u| u as i16 as u16 as usize)
    };
    let analog_used = count("ANALOG");
    let header = (usize::from(hdr.n_points), usize::from(hdr.analog_words));
    let point_rate = params
        .number("POINT", "RATE")
        .filter(|r| r.is_finite() && *r > 0.0)
        .unwrap_or(rate_hz);
    // ANALOG:USED × samples per point frame, when ANALOG:RATE is a whole multiple of it.
    let param_analog = analog_used.and_then(|used| {
        if used == 0 {
            return Some((0, 0));
        }
        let ratio = params.number("ANALOG", "RATE")? / point_rate;
        let per = ratio.round();
        (per >= 1.0 && (ratio - per).abs() < 1e-3 && per <= 65535.0).then_some((used, per as usize))
    });
    let params_layout = (
        count("POINT").unwrap_or(header.0),
        param_analog.map_or(header.1, |(used, per)| used * per),
    );
    let used = analog_used.filter(|&u| u > 0);
    let layout = |(n_points, analog_words): (usize, usize)| FrameLayout {
        n_points,
        analog_words,
        analog_used: used,
        analog_rate_fits: analog_words == params_layout.1,
    };
    if params_layout == header {
        return Ok(layout(header));
    }
    let elem = if float { 4 } else { 2 };
    let blocks = |bytes: usize| bytes.div_ceil(BLOCK);
    let fits = |(p, a): (usize, usize)| {
        (p * 4 + a)
            .checked_mul(elem)
            .and_then(|fb| fb.checked_mul(n_frames))
            .is_some_and(|need| need <= data_len && blocks(need) == blocks(data_len))
    };
    let candidates = [
        header,
        (params_layout.0, header.1),
        (header.0, params_layout.1),
        params_layout,
    ];
    let describe = |(p, a): (usize, usize)| format!("{p} points and {a} analog values");
    let analog_param = match param_analog {
        Some((u, per)) if u > 0 => format!("ANALOG:USED × ANALOG:RATE / POINT:RATE = {u} × {per}"),
        _ => "ANALOG:USED".into(),
    };
    let readings = format!(
        "the header gives {} per frame, the parameters {} (POINT:USED, {analog_param})",
        describe(header),
        describe(params_layout),
    );
    let data =
        format!("the data section ({data_len} bytes, {n_frames} frames of {elem}-byte values)");
    match candidates.into_iter().find(|&c| fits(c)) {
        Some(c) => {
            warnings.push(format!(
                "{readings}; {data} fits {} per frame, which is used",
                describe(c)
            ));
            Ok(layout(c))
        }
        None => Err(ctx.malformed(
            "data layout",
            format!("{data_len} bytes"),
            format!("{readings}, and {data} fits neither"),
        )),
    }
}

/// Per-channel analog conversion: `value = (raw − offset) · scale · gen_scale`.
struct AnalogConv {
    unsigned: bool,
    offset: Vec<f64>,
    factor: Vec<f64>,
}

fn analog_factors(
    ctx: &Ctx,
    params: &Parameters,
    n: usize,
    warnings: &mut Vec<String>,
) -> Result<AnalogConv> {
    let unsigned = params
        .strings("ANALOG", "FORMAT")
        .first()
        .is_some_and(|f| f.trim().eq_ignore_ascii_case("UNSIGNED"));
    let gen_scale = params.number("ANALOG", "GEN_SCALE").unwrap_or(1.0);
    let scales = params
        .get("ANALOG", "SCALE")
        .and_then(|p| p.numbers())
        .unwrap_or_default();
    let offsets: Vec<f64> = match params.get("ANALOG", "OFFSET") {
        None => Vec::new(),
        Some(p) => match &p.value {
            Value::Ints(v) => v
                .iter()
                .map(|&o| {
                    if unsigned {
                        f64::from(o as u16)
                    } else {
                        f64::from(o)
                    }
                })
                .collect(),
            Value::Bytes(v) => v.iter().map(|&o| f64::from(o as i8)).collect(),
            _ => {
                return Err(ctx.malformed(
                    "ANALOG:OFFSET",
                    format!("type {}", p.type_name()),
                    "the C3D spec stores analog offsets as 16-bit integers",
                ));
            }
        },
    };
    if scales.len() < n {
        warnings.push(format!(
            "ANALOG:SCALE has {} entries for {n} channels; 1 assumed for the rest",
            scales.len()
        ));
    }
    if offsets.len() < n && params.get("ANALOG", "OFFSET").is_some() {
        warnings.push(format!(
            "ANALOG:OFFSET has {} entries for {n} channels; 0 assumed for the rest",
            offsets.len()
        ));
    }
    Ok(AnalogConv {
        unsigned,
        offset: (0..n)
            .map(|c| offsets.get(c).copied().unwrap_or(0.0))
            .collect(),
        factor: (0..n)
            .map(|c| scales.get(c).copied().unwrap_or(1.0) * gen_scale)
            .collect(),
    })
}

struct PointConv {
    /// Raw value → metres (int: scale · unit factor; float: unit factor).
    scale: f64,
    /// |POINT:SCALE|, multiplies the residual byte.
    residual_scale: f32,
}

struct Sink<'a> {
    positions: &'a mut Vec<[f64; 3]>,
    residuals: &'a mut Vec<f32>,
    analog: &'a mut Vec<f64>,
}

#[inline]
fn rd2(b: &[u8], i: usize) -> [u8; 2] {
    [b[i], b[i + 1]]
}

#[inline]
fn rd4(b: &[u8], i: usize) -> [u8; 4] {
    [b[i], b[i + 1], b[i + 2], b[i + 3]]
}

/// Decodes `layout.n_frames` frames (the caller checked they fit in `data`).
fn decode_frames<C: Codec>(
    data: &[u8],
    layout: &Layout,
    conv: &PointConv,
    analog: Option<&AnalogConv>,
    sink: Sink<'_>,
) {
    let fb = layout.frame_bytes();
    if fb == 0 {
        return;
    }
    let nan3 = [f64::NAN; 3];
    let pt_bytes = layout.n_points * 4 * layout.elem();
    for frame in data.chunks_exact(fb).take(layout.n_frames) {
        let (pts, an) = frame.split_at(pt_bytes);
        if layout.float {
            for p in pts.chunks_exact(16) {
                let r = C::f32(rd4(p, 12));
                if r >= 0.0 {
                    sink.positions.push([
                        f64::from(C::f32(rd4(p, 0))) * conv.scale,
                        f64::from(C::f32(rd4(p, 4))) * conv.scale,
                        f64::from(C::f32(rd4(p, 8))) * conv.scale,
                    ]);
                    let word = if r < 65536.0 { r as u32 } else { 0xff };
                    sink.residuals
                        .push((word & 0xff) as f32 * conv.residual_scale);
                } else {
                    // Negative (or NaN) residual word: invalid sample.
                    sink.positions.push(nan3);
                    sink.residuals.push(f32::NAN);
                }
            }
        } else {
            for p in pts.chunks_exact(8) {
                let r = C::u16(rd2(p, 6)) as i16;
                if r >= 0 {
                    sink.positions.push([
                        f64::from(C::u16(rd2(p, 0)) as i16) * conv.scale,
                        f64::from(C::u16(rd2(p, 2)) as i16) * conv.scale,
                        f64::from(C::u16(rd2(p, 4)) as i16) * conv.scale,
                    ]);
                    sink.residuals.push((r & 0xff) as f32 * conv.residual_scale);
                } else {
                    sink.positions.push(nan3);
                    sink.residuals.push(f32::NAN);
                }
            }
        }
        if let Some(ac) = analog {
            let nc = layout.n_channels;
            if layout.float {
                for (i, s) in an.chunks_exact(4).enumerate() {
                    let c = i % nc;
                    let raw = f64::from(C::f32(rd4(s, 0)));
                    sink.analog.push((raw - ac.offset[c]) * ac.factor[c]);
                }
            } else {
                for (i, s) in an.chunks_exact(2).enumerate() {
                    let c = i % nc;
                    let w = C::u16(rd2(s, 0));
                    let raw = if ac.unsigned {
                        f64::from(w)
                    } else {
                        f64::from(w as i16)
                    };
                    sink.analog.push((raw - ac.offset[c]) * ac.factor[c]);
                }
            }
        }
    }
}

/// Events from the EVENT group (times = 60·minutes + seconds), then header events that the
/// group does not already hold (same time within 0.1 ms).
fn events(params: &Parameters, hdr: &Header) -> Vec<Event> {
    let mut out = Vec::new();
    let labels = params.strings("EVENT", "LABELS");
    let contexts = params.strings("EVENT", "CONTEXTS");
    let times = params
        .get("EVENT", "TIMES")
        .and_then(|p| p.numbers())
        .unwrap_or_default();
    let used = params
        .number("EVENT", "USED")
        .map(|u| u as i16 as u16 as usize)
        .unwrap_or(labels.len());
    for i in 0..used.min(labels.len()).min(times.len() / 2) {
        out.push(Event {
            label: labels[i].clone(),
            context: contexts.get(i).cloned().unwrap_or_default(),
            time_s: 60.0 * times[2 * i] + times[2 * i + 1],
        });
    }
    let n_group = out.len();
    for e in &hdr.events {
        let t = f64::from(e.time_s);
        if e.label.is_empty() && t == 0.0 {
            continue;
        }
        if out[..n_group].iter().any(|g| (g.time_s - t).abs() < 1e-4) {
            continue;
        }
        out.push(Event {
            label: e.label.clone(),
            context: String::new(),
            time_s: t,
        });
    }
    out
}

/// Whether `label` names a marker (not a `*N` placeholder for a point without a label).
fn is_named(label: &str) -> bool {
    !(label.starts_with('*') && label[1..].bytes().all(|b| b.is_ascii_digit()))
}

/// The subject the labels without a prefix belong to, by the file's own evidence: Vicon
/// Nexus declares every subject in SUBJECTS:NAMES (and its prefix in LABEL_PREFIXES) but may
/// write one subject's labels bare (bioptim_exo's F3: `SLT_RD` and `Table` declared, only
/// `Table:Table1..5` prefixed, the 23–25 anatomical markers bare). When exactly one declared
/// subject has no prefixed label and some named labels are bare, they are that subject's.
/// `None` otherwise (no declared subject, every one in use, or several unused: no evidence).
fn bare_labels_owner(
    declared: &[String],
    seen: &[String],
    labels: &[String],
    marker_subjects: &[Option<String>],
) -> Option<String> {
    let any_bare = labels
        .iter()
        .zip(marker_subjects)
        .any(|(l, s)| s.is_none() && is_named(l));
    if !any_bare || seen.is_empty() {
        return None;
    }
    let mut unused = declared
        .iter()
        .map(|d| d.trim())
        .filter(|d| !d.is_empty() && !seen.iter().any(|s| s == d));
    match (unused.next(), unused.next()) {
        (Some(owner), None) => Some(owner.to_string()),
        _ => None,
    }
}

/// Gives `owner` the bare named labels, makes it the recording's subject when it then has the
/// most markers, and says so in `warnings` (the labels and the declared prefixes disagree).
fn attribute_bare_labels(
    owner: &str,
    labels: &[String],
    marker_subjects: &mut [Option<String>],
    subjects: &mut Vec<String>,
    best: &mut Option<String>,
    warnings: &mut Vec<String>,
) {
    let mut n_bare = 0;
    for (l, s) in labels.iter().zip(marker_subjects.iter_mut()) {
        if s.is_none() && is_named(l) {
            *s = Some(owner.to_string());
            n_bare += 1;
        }
    }
    subjects.push(owner.to_string());
    let count = |name: &str| {
        marker_subjects
            .iter()
            .filter(|s| s.as_deref() == Some(name))
            .count()
    };
    let before = best.clone();
    let (top, n_top) = subjects
        .iter()
        .map(|s| (s.clone(), count(s)))
        .fold(None::<(String, usize)>, |acc, (s, n)| match acc {
            Some((_, m)) if m >= n => acc,
            _ => Some((s, n)),
        })
        .expect("owner was pushed");
    *best = Some(top.clone());
    let others: Vec<String> = subjects
        .iter()
        .filter(|s| s.as_str() != top)
        .map(|s| format!("{s} ({})", count(s)))
        .collect();
    warnings.push(format!(
        "SUBJECTS: {n_bare} labels carry no subject prefix; taken as {owner}'s, the one declared subject (SUBJECTS:NAMES) none of whose labels has its prefix; subject {top} ({n_top} markers{}{})",
        if others.is_empty() { String::new() } else { format!(", not {}", others.join(", ")) },
        match before {
            Some(b) if b != top => format!("; the prefixes alone gave {b}"),
            _ => String::new(),
        }
    ));
}
