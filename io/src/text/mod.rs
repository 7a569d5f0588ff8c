//! Text mocap formats: Vicon Nexus CSV, TRC, OptiTrack Motive CSV, Qualisys TSV (issue 4).
//!
//! Every reader takes the whole file as text (byte-order mark already removed by
//! [`decode`]) and returns a [`Recording`] in metres, with NaN for missing samples and labels
//! without subject prefixes (see [`split_subject_prefixes`]). Format detection lives in
//! [`crate::sniff`].

pub mod motive;
pub mod nexus_csv;
pub mod qtm;
pub mod trc;

use crate::recording::SourceFormat;
use crate::{Error, Recording, Result};
use std::borrow::Cow;
use std::collections::{BTreeMap, HashMap};
use std::path::Path;

/// The UTF-8 byte-order mark some exporters (Vicon Nexus) write.
pub const UTF8_BOM: &[u8] = b"\xEF\xBB\xBF";

/// Decodes a text file: strips a UTF-8 BOM; invalid UTF-8 (Latin-1 marker names from old
/// exporters) is replaced rather than rejected, and reported in the returned flag.
pub fn decode(bytes: &[u8]) -> (Cow<'_, str>, bool) {
    let body = bytes.strip_prefix(UTF8_BOM).unwrap_or(bytes);
    match std::str::from_utf8(body) {
        Ok(s) => (Cow::Borrowed(s), false),
        Err(_) => (String::from_utf8_lossy(body), true),
    }
}

/// Units per metre for a length unit name as written by mocap exporters (`"mm"` → 1000,
/// `"cm"` → 100, `"m"` → 1, also `"Millimeters"`, `"Meters"`, …), case-insensitive; `None`
/// when unknown. Readers **divide** by it (`v / 1000` is the f64 nearest to the decimal
/// value in metres, which `v * 0.001` is not always).
pub fn units_per_metre(unit: &str) -> Option<f64> {
    match unit.trim().to_ascii_lowercase().as_str() {
        "mm" | "millimeter" | "millimeters" | "millimetre" | "millimetres" => Some(1e3),
        "cm" | "centimeter" | "centimeters" | "centimetre" | "centimetres" => Some(1e2),
        "m" | "meter" | "meters" | "metre" | "metres" => Some(1.0),
        _ => None,
    }
}

/// Parses one numeric cell: empty, `NaN` or `nan` → NaN (a gap); otherwise a float.
/// Returns `None` on anything else (the caller names the file, row and column).
#[inline]
pub fn parse_cell(cell: &str) -> Option<f64> {
    let c = cell.trim();
    if c.is_empty() {
        return Some(f64::NAN);
    }
    match c.parse::<f64>() {
        Ok(v) => Some(v),
        Err(_) if c.eq_ignore_ascii_case("nan") || c == "-" => Some(f64::NAN),
        Err(_) => None,
    }
}

/// The prefix Motive gives unlabelled markers (`Unlabeled:105`, `Unlabeled 1036`); never a
/// subject.
pub const UNLABELED_PREFIX: &str = "Unlabeled";

/// Marker labels split into subject prefixes and bare names
/// ([`split_subject_prefixes`]); one entry per raw label, in order.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SubjectLabels {
    /// Bare labels; a label whose bare name another subject's label (or an unprefixed
    /// label) also has keeps its full (prefixed) form, so markers of different subjects never
    /// share a name. Labels the source itself repeats stay repeated (the readers' caller
    /// renames them: [`crate::Recording::make_labels_unique`]).
    pub labels: Vec<String>,
    /// Each label's subject prefix (`None` when it has none).
    pub marker_subjects: Vec<Option<String>>,
    /// The subject carrying the most labels (the first seen on a tie); `None` when no label
    /// has a prefix.
    pub subject: Option<String>,
    /// Every subject, in order of first appearance.
    pub subjects: Vec<String>,
}

/// Splits `Subject:Marker` labels (every reader's one rule: C3D, Nexus CSV, TRC, Motive,
/// QTM). A label starting with one of `declared` (C3D's SUBJECTS:LABEL_PREFIXES, e.g.
/// `"Pat:"`) has that prefix as its subject (without the trailing `:`); otherwise the
/// subject is the text before the first `:`. Labels and prefixes are trimmed; a label
/// without a prefix (no `:`, or nothing on one side of it) is left unchanged, and so is a
/// label whose prefix is [`UNLABELED_PREFIX`] (Motive 1.21 names unlabelled markers
/// `Unlabeled:105`: the number is Motive's marker ID, not a marker of a subject `Unlabeled`).
pub fn split_subject_prefixes(raw: &[String], declared: &[String]) -> SubjectLabels {
    let split = |l: &'_ str| -> (Option<String>, String) {
        let l = l.trim();
        for p in declared.iter().filter(|p| !p.trim().is_empty()) {
            if let Some(rest) = l.strip_prefix(p.trim()).map(str::trim)
                && !rest.is_empty()
            {
                return (
                    Some(p.trim().trim_end_matches(':').trim().to_string()),
                    rest.into(),
                );
            }
        }
        match l.split_once(':') {
            Some((pre, _)) if pre.trim().eq_ignore_ascii_case(UNLABELED_PREFIX) => {
                (None, l.to_string())
            }
            Some((pre, name)) if !pre.trim().is_empty() && !name.trim().is_empty() => {
                (Some(pre.trim().to_string()), name.trim().to_string())
            }
            _ => (None, l.to_string()),
        }
    };
    let (marker_subjects, bare): (Vec<Option<String>>, Vec<String>) =
        raw.iter().map(|l| split(l)).unzip();
    // Per bare name: the first subject (or none) it occurs with, and whether another one
    // carries it too (linear: files with thousands of prefixes exist).
    let mut owners: HashMap<&str, (Option<&str>, bool)> = HashMap::new();
    for (name, pre) in bare.iter().zip(&marker_subjects) {
        let e = owners.entry(name).or_insert((pre.as_deref(), false));
        e.1 |= e.0 != pre.as_deref();
    }
    let labels = bare
        .iter()
        .zip(&marker_subjects)
        .zip(raw)
        .map(|((name, pre), full)| {
            if pre.is_some() && owners[name.as_str()].1 {
                full.trim().to_string()
            } else {
                name.clone()
            }
        })
        .collect();
    // Markers per subject in order of first appearance (a map for the index: files with
    // thousands of distinct prefixes stay linear).
    let mut subjects: Vec<String> = Vec::new();
    let mut counts: Vec<usize> = Vec::new();
    let mut index: HashMap<&str, usize> = HashMap::new();
    for s in marker_subjects.iter().flatten() {
        let i = *index.entry(s).or_insert_with(|| {
            subjects.push(s.clone());
            counts.push(0);
            counts.len() - 1
        });
        counts[i] += 1;
    }
    let mut best: Option<usize> = None;
    for (i, &n) in counts.iter().enumerate() {
        if best.is_none_or(|b| n > counts[b]) {
            best = Some(i);
        }
    }
    SubjectLabels {
        labels,
        subject: best.map(|i| subjects[i].clone()),
        marker_subjects,
        subjects,
    }
}

/// Builds the error for a bad field of a text file; `value` (text from the file) is shown
/// escaped and cut to 80 characters ([`crate::error::shown_text`]).
pub(crate) fn malformed(
    path: &Path,
    field: impl Into<String>,
    value: impl Into<String>,
    reason: impl Into<String>,
) -> Error {
    // Text from the file: escaped and cut (`crate::error::shown_text`), never raw.
    Error::Malformed {
        path: path.to_path_buf(),
        field: field.into(),
        value: crate::error::shown_text(&value.into(), 80),
        reason: reason.into(),
    }
}

/// Parses a sample rate cell, which must be a finite number > 0 (Hz).
pub(crate) fn parse_rate(path: &Path, field: &str, cell: &str) -> Result<f64> {
    match cell.trim().parse::<f64>() {
        Ok(r) if r.is_finite() && r > 0.0 => Ok(r),
        _ => Err(malformed(
            path,
            field,
            cell.trim(),
            "expected a sample rate in Hz (a number > 0)",
        )),
    }
}

/// The trial name of a file: its stem.
pub(crate) fn trial_name(path: &Path) -> Option<String> {
    path.file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .filter(|s| !s.is_empty())
}

/// Assembles a [`Recording`] from a text reader's parts. `raw_labels` may carry subject
/// prefixes; `positions_m` is frame-major (`n_frames × raw_labels.len()`), metres.
#[allow(clippy::too_many_arguments)]
pub(crate) fn assemble(
    path: &Path,
    format: SourceFormat,
    rate_hz: f64,
    first_frame: u32,
    original_units: &str,
    raw_labels: &[String],
    n_frames: usize,
    positions_m: Vec<[f64; 3]>,
    mut warnings: Vec<String>,
) -> Recording {
    debug_assert_eq!(positions_m.len(), n_frames * raw_labels.len());
    let SubjectLabels {
        labels,
        subject,
        subjects,
        ..
    } = split_subject_prefixes(raw_labels, &[]);
    let mut extra = BTreeMap::new();
    if subjects.len() > 1 {
        extra.insert("subjects".to_string(), subjects.join(";"));
        warnings.push(format!(
            "labels carry {} subject prefixes ({}); subject set to the most common",
            subjects.len(),
            subjects.join(", ")
        ));
    }
    Recording {
        format,
        rate_hz,
        first_frame,
        original_units: original_units.to_string(),
        subject,
        trial: trial_name(path),
        labels,
        n_frames,
        positions_m,
        residuals: None,
        analog: None,
        rigid_bodies: None,
        events: Vec::new(),
        warnings,
        extra,
    }
}

/// Splits one line on `sep`, dropping a trailing `\r`.
#[inline]
pub(crate) fn cells(line: &str, sep: char) -> std::str::Split<'_, char> {
    line.strip_suffix('\r').unwrap_or(line).split(sep)
}

/// Largest jump in frame numbers filled with gap frames (a bigger one is an error, so a
/// corrupt frame number cannot make a reader allocate without bound).
const MAX_FRAME_JUMP: usize = 1_000_000;
/// Largest number of marker samples a text reader accepts.
pub(crate) const MAX_SAMPLES: usize = 500_000_000;
/// Largest number of gap samples (skipped frames × markers) a file may make a reader fill, in
/// all: 100 million (2.4 GB of positions). Without it, a few kilobytes of rows whose frame
/// numbers each jump by just under [`MAX_FRAME_JUMP`] would fill up to [`MAX_SAMPLES`]
/// (12 GB); a real export skips a few dropped frames, not millions.
const MAX_GAP_SAMPLES: usize = 100_000_000;

/// Places rows by their frame number: `frame − first` is the row index; skipped numbers
/// become gap frames (NaN), and a frame number that does not increase is an error.
#[derive(Debug, Default)]
pub(crate) struct FrameCursor {
    /// The first frame number seen.
    pub first: Option<u32>,
    /// Frames so far (including filled gaps).
    pub n_frames: usize,
    /// Gap frames filled so far.
    gap_frames: usize,
    /// The gap-sample limit; `None` = [`MAX_GAP_SAMPLES`] (tests set a small one).
    gap_limit: Option<usize>,
}

impl FrameCursor {
    /// Makes room for `frame`: pads `positions` with gap frames up to it. The caller then
    /// pushes exactly `n_markers` samples.
    pub fn place(
        &mut self,
        frame: u32,
        n_markers: usize,
        positions: &mut Vec<[f64; 3]>,
    ) -> std::result::Result<(), &'static str> {
        let first = *self.first.get_or_insert(frame);
        match frame.checked_sub(first).map(|d| d as usize) {
            Some(i) if i >= self.n_frames + MAX_FRAME_JUMP => {
                Err("frame number jumps by more than 1 000 000 frames")
            }
            Some(i) if (i + 1).saturating_mul(n_markers.max(1)) > MAX_SAMPLES => {
                Err("more than 500 million marker samples")
            }
            Some(i)
                if (self.gap_frames + (i - self.n_frames.min(i)))
                    .saturating_mul(n_markers.max(1))
                    > self.gap_limit.unwrap_or(MAX_GAP_SAMPLES) =>
            {
                Err("frame numbers skip more than 100 million marker samples in all")
            }
            Some(i) if i >= self.n_frames => {
                positions.resize(i * n_markers, [f64::NAN; 3]);
                self.gap_frames += i - self.n_frames;
                self.n_frames = i + 1;
                Ok(())
            }
            _ => Err("frame numbers must increase"),
        }
    }

    /// Parses `cell` (column `column` of the 1-based `line`) as the row's frame number
    /// ([`parse_frame`]) and [`place`](Self::place)s it; errors name the file, line, column
    /// and cell. Returns the frame number.
    pub fn place_cell(
        &mut self,
        path: &Path,
        line: usize,
        column: &str,
        cell: &str,
        n_markers: usize,
        positions: &mut Vec<[f64; 3]>,
    ) -> Result<u32> {
        let field = || format!("line {line}, column {column}");
        let frame = parse_frame(cell).ok_or_else(|| {
            malformed(
                path,
                field(),
                cell,
                "expected a frame number (non-negative integer)",
            )
        })?;
        self.place(frame, n_markers, positions)
            .map_err(|r| malformed(path, field(), cell, r))?;
        Ok(frame)
    }
}

/// Parses a frame-number cell: a non-negative integer (`"12"`, also `"12.0"`).
pub(crate) fn parse_frame(cell: &str) -> Option<u32> {
    let c = cell.trim();
    c.parse::<u32>().ok().or_else(|| {
        let v: f64 = c.parse().ok()?;
        (v >= 0.0 && v.fract() == 0.0 && v <= f64::from(u32::MAX)).then_some(v as u32)
    })
}

/// The marker columns of a header row: every column `c ≥ start` where `axes` reads `X`,
/// `Y`, `Z` at `c`, `c + 1`, `c + 2` (trimmed) and `marker(c)` names a marker (`Ok(None)`:
/// not a marker, e.g. a rigid body); the scan resumes after an accepted triple. Returns the
/// X columns and the labels, in order.
pub(crate) fn xyz_columns(
    axes: &[&str],
    start: usize,
    mut marker: impl FnMut(usize) -> Result<Option<String>>,
) -> Result<(Vec<usize>, Vec<String>)> {
    let (mut cols, mut labels) = (Vec::new(), Vec::new());
    let mut c = start;
    while c + 2 < axes.len() {
        let is_xyz = ["X", "Y", "Z"]
            .iter()
            .enumerate()
            .all(|(k, a)| axes[c + k].trim() == *a);
        match is_xyz.then(|| marker(c)).transpose()?.flatten() {
            Some(label) => {
                cols.push(c);
                labels.push(label);
                c += 3;
            }
            None => c += 1,
        }
    }
    Ok((cols, labels))
}

/// The marker columns of a text table: marker `m`'s X is column `x_cols[m]` (Y and Z
/// follow), its label (maybe subject-prefixed) is `labels[m]`, and its values are in a unit
/// with `per_metre[m]` units per metre (see [`units_per_metre`]).
#[derive(Debug, Clone)]
pub(crate) struct MarkerColumns {
    /// Column of each marker's X.
    pub x_cols: Vec<usize>,
    /// Each marker's label, as in the file.
    pub labels: Vec<String>,
    /// Each marker's length unit, units per metre.
    pub per_metre: Vec<f64>,
}

impl MarkerColumns {
    /// Markers that all share one length unit.
    pub fn uniform(x_cols: Vec<usize>, labels: Vec<String>, per_metre: f64) -> Self {
        let per_metre = vec![per_metre; x_cols.len()];
        Self {
            x_cols,
            labels,
            per_metre,
        }
    }

    /// Number of markers.
    pub fn len(&self) -> usize {
        self.x_cols.len()
    }

    /// Parses one data row's marker triples, pushing one `[x, y, z]` (metres) per marker onto
    /// `out`; a missing cell (short row) is a gap. A non-numeric cell is an error naming the
    /// file, the 1-based `line`, the column and the marker.
    #[inline]
    pub fn fill_row(
        &self,
        path: &Path,
        line: usize,
        row: &[&str],
        out: &mut Vec<[f64; 3]>,
    ) -> Result<()> {
        for (m, (&c, &per_metre)) in self.x_cols.iter().zip(&self.per_metre).enumerate() {
            let mut p = [f64::NAN; 3];
            for (k, v) in p.iter_mut().enumerate() {
                if let Some(cell) = row.get(c + k) {
                    *v = parse_cell(cell).ok_or_else(|| {
                        let label = self.labels.get(m).map_or("", String::as_str);
                        malformed(
                            path,
                            format!("line {line}, column {} ({label})", c + k + 1),
                            *cell,
                            "expected a number or an empty cell",
                        )
                    })? / per_metre;
                }
            }
            out.push(p);
        }
        Ok(())
    }
}

/// Test helper: recordings equal including NaN positions (compared through `Debug`).
#[cfg(test)]
pub(crate) fn same(a: &Recording, b: &Recording) -> bool {
    format!("{a:?}") == format!("{b:?}")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn prefixes_are_split_and_kept_when_ambiguous() {
        let raw: Vec<String> = ["A:C7", "A:IJ", "B:C7", "B:box", "free"]
            .iter()
            .map(|s| s.to_string())
            .collect();
        let s = split_subject_prefixes(&raw, &[]);
        assert_eq!(s.labels, ["A:C7", "IJ", "B:C7", "box", "free"]);
        assert_eq!(s.subject.as_deref(), Some("A"));
        assert_eq!(s.subjects, ["A", "B"]);
        assert_eq!(s.marker_subjects[3].as_deref(), Some("B"));
        assert_eq!(s.marker_subjects[4], None);
        // Ties go to the first subject seen; a declared prefix wins over the first `:`.
        let raw: Vec<String> = ["X:Y:m1", "Z:m2"].iter().map(|s| s.to_string()).collect();
        let s = split_subject_prefixes(&raw, &["X:Y:".to_string()]);
        assert_eq!(s.labels, ["m1", "m2"]);
        assert_eq!(s.subject.as_deref(), Some("X:Y"));
        let s = split_subject_prefixes(&raw, &[]);
        assert_eq!(s.labels, ["Y:m1", "m2"]);
        assert_eq!(s.subject.as_deref(), Some("X"));
    }

    #[test]
    fn cells_parse_gaps_and_reject_text() {
        assert!(parse_cell("").unwrap().is_nan());
        assert!(parse_cell(" NaN ").unwrap().is_nan());
        assert_eq!(parse_cell("1.5e3"), Some(1500.0));
        assert_eq!(parse_cell("abc"), None);
    }

    #[test]
    fn units_are_recognised() {
        assert_eq!(units_per_metre("mm"), Some(1e3));
        assert_eq!(units_per_metre("Meters"), Some(1.0));
        assert_eq!(units_per_metre("furlong"), None);
    }

    #[test]
    fn corrupt_frame_numbers_are_errors_not_huge_allocations() {
        let mut c = FrameCursor::default();
        let mut v = Vec::new();
        c.place(1, 3, &mut v).unwrap();
        v.extend([[0.0; 3]; 3]);
        assert!(c.place(4_000_000_000, 3, &mut v).is_err());
        assert!(c.place(1, 3, &mut v).is_err(), "no repeated frame");
        c.place(3, 3, &mut v).unwrap();
        assert_eq!((c.n_frames, v.len()), (3, 6));
        // One jump of 999 999 frames of 200 markers is 2·10⁸ gap samples: refused before the
        // allocation (the first row is frame 0).
        let mut c = FrameCursor::default();
        let mut v = Vec::new();
        c.place(0, 200, &mut v).unwrap();
        v.resize(200, [0.0; 3]);
        let e = c.place(1_000_000, 200, &mut v).unwrap_err();
        assert!(e.contains("100 million"), "{e}");
        assert_eq!(v.len(), 200);
        // The limit counts the gaps of the whole file, not one jump: with a limit of 100 gap
        // samples and 10 markers, ten jumps of one gap frame pass and the eleventh is refused.
        let mut c = FrameCursor {
            gap_limit: Some(100),
            ..FrameCursor::default()
        };
        let mut v = Vec::new();
        let refused = (0..20u32).find_map(|k| {
            let r = c.place(2 * k, 10, &mut v);
            v.resize(c.n_frames * 10, [0.0; 3]);
            r.err().map(|e| (k, e))
        });
        assert_eq!(refused.map(|(k, _)| k), Some(11));
    }

    #[test]
    fn bom_is_stripped() {
        let (t, lossy) = decode(b"\xEF\xBB\xBFTrajectories\n");
        assert_eq!(t, "Trajectories\n");
        assert!(!lossy);
    }
}
