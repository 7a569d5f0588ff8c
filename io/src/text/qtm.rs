//! Qualisys Track Manager (QTM) 3D TSV export.
//!
//! Tab-separated (shown here with spaces):
//!
//! ```text
//! FILE_VERSION  2.0.0               export format 2.0.0 and later only
//! NO_OF_FRAMES  3
//! NO_OF_CAMERAS  8
//! NO_OF_MARKERS  2
//! FREQUENCY  100
//! NO_OF_ANALOG  0
//! ANALOG_FREQUENCY  0
//! DESCRIPTION  --
//! TIME_STAMP  2019-05-02, 10:31:02.120  1234.5
//! DATA_INCLUDED  3D
//! EVENT  Start  2  0.01            zero or more events: label, frame, time (s)
//! MARKER_NAMES  RSHO  RELB
//! TRAJECTORY_TYPES  Measured  Measured
//! Frame  Time  RSHO X  RSHO Y  RSHO Z  …   optional column-name row; older exports name only
//! 1  0.00000  250.1  10.2  1400.3  …       the marker columns (`RSHO X …`, no Frame/Time)
//! 250.1  10.2  1400.3  …                    without any column-name row: X Y Z per marker
//! ```
//!
//! Header keys are read by name (capitals, digits, `_`), so keys added by later QTM versions
//! are skipped. Every trajectory is read: `NO_OF_MARKERS` is their count, and an empty
//! `MARKER_NAMES` entry (QTM writes one for each unidentified trajectory, whose columns are
//! headed just ` X`, ` Y`, ` Z`) becomes the marker `*N`, N its 0-based position, with a
//! warning. With a column-name row each marker's columns are found by name, in
//! `MARKER_NAMES` order (`<marker> X`, `Y`, `Z`: other columns between them are ignored);
//! without one they are consecutive triples. Lengths are mm. QTM writes a missing 3D sample as `0.000 0.000 0.000` (older
//! versions) or as empty cells; both become gaps. Without a `Frame` column frames are
//! numbered from 1. `FREQUENCY EXT` (edge-triggered external timebase) takes the rate from
//! the Time column (1 / median frame interval, with a warning), else it is an error.

use super::{FrameCursor, MarkerColumns, assemble, cells, malformed, parse_rate};
use crate::recording::{Event, SourceFormat, unnamed_label};
use crate::{Recording, Result};
use std::path::Path;

/// Parses a QTM TSV file (BOM already removed). `path` is for errors and the trial name.
///
/// Every trajectory becomes a marker: an unnamed one (an empty `MARKER_NAMES` entry, columns
/// headed ` X`, ` Y`, ` Z`) is named by its 0-based position, `*N`, with a warning.
///
/// Errors when `FREQUENCY` is missing, the header names no trajectory (neither
/// `MARKER_NAMES` nor `NO_OF_MARKERS`), or a data cell is not a number.
pub fn parse(text: &str, path: &Path) -> Result<Recording> {
    let mut rate_cell: Option<String> = None;
    let mut names: Option<Vec<String>> = None;
    let mut header_markers: Option<usize> = None;
    let mut six_dof = false;
    let mut header_frames = None;
    let mut file_version = None;
    let mut events = Vec::new();
    let mut warnings = Vec::new();
    let mut lines = text.lines().enumerate().peekable();
    // Header: `KEY<TAB>values…` lines (KEY in capitals, e.g. FILE_VERSION, NO_OF_FRAMES) until
    // the column-name row or the first data row.
    while let Some(&(i, line)) = lines.peek() {
        let mut it = cells(line, '\t');
        let key = it.next().unwrap_or("").trim();
        if key.is_empty() {
            lines.next();
            continue;
        }
        if !is_header_key(key) {
            break;
        }
        lines.next();
        let vals: Vec<&str> = it.map(str::trim).collect();
        let first = vals.first().copied().unwrap_or("");
        match key {
            "FILE_VERSION" => file_version = Some(first.to_string()),
            "FREQUENCY" => rate_cell = Some(first.to_string()),
            "NO_OF_FRAMES" => header_frames = first.parse::<usize>().ok(),
            "NO_OF_MARKERS" => header_markers = first.parse::<usize>().ok(),
            // Empty entries are unnamed trajectories (QTM writes them for unidentified ones).
            "MARKER_NAMES" => names = Some(vals.iter().map(|v| v.to_string()).collect()),
            "NO_OF_BODIES" | "BODY_NAMES" => six_dof = true,
            "EVENT" => {
                let time_s = vals.get(2).and_then(|t| t.parse::<f64>().ok());
                match time_s {
                    Some(t) => events.push(Event {
                        label: first.to_string(),
                        context: String::new(),
                        time_s: t,
                    }),
                    None => warnings.push(format!("line {}: EVENT without a time, skipped", i + 1)),
                }
            }
            _ => {}
        }
    }
    let rate_cell = rate_cell
        .ok_or_else(|| malformed(path, "FREQUENCY", "", "the QTM header has no FREQUENCY"))?;
    // Every export writes at least a byte per trajectory: a larger count is refused before
    // anything is allocated for it (fuzzing: NO_OF_MARKERS 4294967296 aborted on a 103 GB
    // allocation).
    if let Some(n) = header_markers.filter(|&n| n > text.len()) {
        return Err(malformed(
            path,
            "NO_OF_MARKERS",
            n.to_string(),
            format!("more trajectories than the file has bytes ({})", text.len()),
        ));
    }
    let names = marker_names(path, names, header_markers, six_dof, &mut warnings)?;
    let n_markers = names.len();
    // Optional column-name row: `Frame Time RSHO X RSHO Y RSHO Z …` ("include header"), or
    // the marker columns alone (older exports). Marker columns are found by name, so extra
    // columns between them are skipped; without the row they are X Y Z triples from column 0.
    let header_row: Option<Vec<&str>> = match lines.peek() {
        Some(&(_, l)) if !starts_with_number(l) => {
            lines.next();
            Some(cells(l, '\t').map(str::trim).collect())
        }
        _ => None,
    };
    let (has_frame, time_col, x_cols) = match &header_row {
        Some(h) => {
            let has_frame = h.first().is_some_and(|c| c.eq_ignore_ascii_case("Frame"));
            let time_col = h.iter().position(|c| c.eq_ignore_ascii_case("Time"));
            // In MARKER_NAMES order, each marker's triple after the previous one's (so
            // repeated names and unnamed trajectories, headed ` X`, ` Y`, ` Z`, each get
            // their own columns).
            let mut from = 0;
            let mut x_cols = Vec::with_capacity(n_markers);
            for (m, n) in names.iter().enumerate() {
                let xyz = ["X", "Y", "Z"].map(|a| format!("{n} {a}").trim().to_string());
                let c = h
                    .get(from..)
                    .and_then(|h| h.windows(3).position(|w| w == xyz))
                    .ok_or_else(|| {
                        malformed(
                            path,
                            "column names",
                            format!("{n} (trajectory {})", m + 1),
                            "no `<marker> X`, `Y`, `Z` columns for this MARKER_NAMES entry",
                        )
                    })?;
                x_cols.push(from + c);
                from += c + 3;
            }
            (has_frame, time_col, x_cols)
        }
        None => (false, None, (0..n_markers).map(|m| 3 * m).collect()),
    };
    // QTM lengths are millimetres. Unnamed trajectories are named by position.
    let labels = label_unnamed(names, &mut warnings);
    let markers = MarkerColumns::uniform(x_cols, labels, 1e3);
    // A capacity hint only: bounded by the file's size, whatever NO_OF_FRAMES says.
    let hint = header_frames.unwrap_or(0).saturating_mul(n_markers);
    let mut positions = Vec::with_capacity(hint.min(text.len()));
    let mut frames = FrameCursor::default();
    let mut times_s: Vec<(u32, f64)> = Vec::new();
    let mut row: Vec<&str> = Vec::new();
    let mut next_frame = 1u32;
    for (i, line) in lines {
        row.clear();
        row.extend(cells(line, '\t'));
        if row.iter().all(|c| c.trim().is_empty()) {
            continue;
        }
        let frame = if has_frame {
            frames.place_cell(path, i + 1, "Frame", row[0], n_markers, &mut positions)?
        } else {
            frames
                .place(next_frame, n_markers, &mut positions)
                .map_err(|r| malformed(path, format!("line {}", i + 1), "", r))?;
            next_frame
        };
        next_frame = frame.saturating_add(1);
        if let Some(t) = time_col.and_then(|c| row.get(c)?.trim().parse::<f64>().ok()) {
            times_s.push((frame, t));
        }
        let start = positions.len();
        markers.fill_row(path, i + 1, &row, &mut positions)?;
        for p in &mut positions[start..] {
            if *p == [0.0; 3] {
                *p = [f64::NAN; 3];
            }
        }
    }
    if let Some(n) = header_frames.filter(|&n| n != frames.n_frames) {
        warnings.push(format!(
            "QTM header says NO_OF_FRAMES {n}, the file holds {} frames",
            frames.n_frames
        ));
    }
    let rate_hz = if rate_cell.eq_ignore_ascii_case("EXT") {
        let r = rate_from_times(&times_s).ok_or_else(|| {
            malformed(
                path,
                "FREQUENCY",
                &rate_cell,
                "edge-triggered external timebase and no usable Time column: the frame rate \
                 is unknown",
            )
        })?;
        warnings.push(format!(
            "FREQUENCY EXT (edge-triggered external timebase): rate {r} Hz estimated from the \
             Time column (median frame interval); time_s assumes it is constant"
        ));
        r
    } else {
        parse_rate(path, "FREQUENCY", &rate_cell)?
    };
    let mut rec = assemble(
        path,
        SourceFormat::QualisysTsv,
        rate_hz,
        frames.first.unwrap_or(1),
        "mm",
        &markers.labels,
        frames.n_frames,
        positions,
        warnings,
    );
    rec.events = events;
    if let Some(v) = file_version {
        rec.extra.insert("qtm_file_version".into(), v);
    }
    Ok(rec)
}

/// The trajectories' names: `MARKER_NAMES` (empty entries kept: unnamed trajectories)
/// reconciled with `NO_OF_MARKERS`, which is the count when both are present (a trailing
/// run of empty names beyond it is dropped; missing names are unnamed trajectories).
fn marker_names(
    path: &Path,
    names: Option<Vec<String>>,
    header_markers: Option<usize>,
    six_dof: bool,
    warnings: &mut Vec<String>,
) -> Result<Vec<String>> {
    let no_markers = || {
        let reason = if six_dof {
            "the QTM header has no MARKER_NAMES: this is a 6DOF (rigid-body) export, which \
             freexo does not read; export the 3D data (trajectories) to TSV instead"
        } else {
            "the QTM header has no MARKER_NAMES"
        };
        malformed(path, "MARKER_NAMES", "", reason)
    };
    let mut names = match (names, header_markers) {
        (None, None | Some(0)) => return Err(no_markers()),
        (None, Some(n)) => {
            warnings.push(format!(
                "QTM header has NO_OF_MARKERS {n} but no MARKER_NAMES; every trajectory is \
                 unnamed"
            ));
            vec![String::new(); n]
        }
        (Some(names), _) => names,
    };
    if let Some(n) = header_markers {
        let listed = names.len();
        if listed > n && names[n..].iter().all(String::is_empty) {
            names.truncate(n);
        } else if listed < n {
            names.resize(n, String::new());
            warnings.push(format!(
                "QTM header says NO_OF_MARKERS {n}, MARKER_NAMES lists {listed}; the other {} \
                 trajectories are unnamed",
                n - listed
            ));
        } else if listed != n {
            warnings.push(format!(
                "QTM header says NO_OF_MARKERS {n}, MARKER_NAMES lists {listed} names; all \
                 {listed} are read"
            ));
        }
    } else if names.iter().any(|n| !n.is_empty()) {
        // Without a count, a trailing run of empty names is taken for trailing tabs.
        while names.last().is_some_and(String::is_empty) {
            names.pop();
        }
    }
    if names.is_empty() {
        return Err(no_markers());
    }
    Ok(names)
}

/// Names each unnamed trajectory by its position ([`unnamed_label`]), with one warning
/// listing them.
fn label_unnamed(mut names: Vec<String>, warnings: &mut Vec<String>) -> Vec<String> {
    let mut named = Vec::new();
    for (m, n) in names.iter_mut().enumerate() {
        if n.is_empty() {
            *n = unnamed_label(m);
            named.push(n.clone());
        }
    }
    if !named.is_empty() {
        warnings.push(format!(
            "{} of {} QTM trajectories have no name (empty MARKER_NAMES entries); named by \
             their 0-based position: {}",
            named.len(),
            names.len(),
            named.join(", ")
        ));
    }
    names
}

/// A QTM header key: capitals, digits and `_`, starting with a capital (`NO_OF_FRAMES`,
/// `FILE_VERSION`, …); a column name (`Frame`, `RSHO X`) or a number is not one.
fn is_header_key(cell: &str) -> bool {
    let mut chars = cell.chars();
    chars.next().is_some_and(|c| c.is_ascii_uppercase())
        && chars.all(|c| c.is_ascii_uppercase() || c.is_ascii_digit() || c == '_')
}

/// True when the line's first cell is a number (a data row).
fn starts_with_number(line: &str) -> bool {
    cells(line, '\t')
        .next()
        .is_some_and(|c| c.trim().parse::<f64>().is_ok())
}

/// Frame rate (Hz) from `(frame, time_s)` pairs: 1 / the median time per frame step.
fn rate_from_times(times_s: &[(u32, f64)]) -> Option<f64> {
    let dt: Vec<f64> = times_s
        .windows(2)
        .filter(|w| w[1].0 > w[0].0)
        .map(|w| (w[1].1 - w[0].1) / f64::from(w[1].0 - w[0].0))
        .filter(|d| d.is_finite() && *d > 0.0)
        .collect();
    (!dt.is_empty()).then(|| 1.0 / freexo_core::human::oc::median(&dt))
}

#[cfg(test)]
mod tests {
    use super::*;

    const HEAD: &str = "NO_OF_FRAMES\t2\nNO_OF_CAMERAS\t8\nNO_OF_MARKERS\t2\nFREQUENCY\t100\n\
NO_OF_ANALOG\t0\nANALOG_FREQUENCY\t0\nDESCRIPTION\t--\nTIME_STAMP\t2019-05-02, 10:31:02.120\t12.5\n\
DATA_INCLUDED\t3D\nEVENT\tLift\t2\t0.010\nMARKER_NAMES\tRSHO\tRELB\nTRAJECTORY_TYPES\tMeasured\tMeasured\n";

    #[test]
    fn with_and_without_the_frame_row_agree() {
        let with = format!(
            "{HEAD}Frame\tTime\tRSHO X\tRSHO Y\tRSHO Z\tRELB X\tRELB Y\tRELB Z\n\
1\t0.000\t1\t2\t3\t0.000\t0.000\t0.000\n2\t0.010\t4\t5\t6\t7\t8\t9\n"
        );
        let without = format!("{HEAD}1\t2\t3\t0.000\t0.000\t0.000\n4\t5\t6\t7\t8\t9\n");
        let a = parse(&with, Path::new("m.tsv")).unwrap();
        let b = parse(&without, Path::new("m.tsv")).unwrap();
        assert!(crate::text::same(&a, &b), "{a:?}\n{b:?}");
        assert_eq!(a.first_frame, 1);
        assert_eq!(a.position(0, 0), Some([0.001, 0.002, 0.003]));
        assert_eq!(a.position(0, 1), None, "QTM zeros are gaps");
        assert_eq!(a.events.len(), 1);
        assert_eq!(a.events[0].time_s, 0.01);
    }

    /// QTM export format 2.0.0 (`FILE_VERSION` first), with the marker columns named but no
    /// Frame/Time columns (older exports), and with an extra column between markers.
    #[test]
    fn file_version_2_and_named_columns_without_frame() {
        let v2 = format!("FILE_VERSION\t2.0.0\n{HEAD}");
        let names_only = format!(
            "{v2}RSHO X\tRSHO Y\tRSHO Z\tRELB X\tRELB Y\tRELB Z\n\
1\t2\t3\t0.000\t0.000\t0.000\n4\t5\t6\t7\t8\t9\n"
        );
        let extra_col = format!(
            "{v2}Frame\tTime\tRSHO X\tRSHO Y\tRSHO Z\tRSHO Type\tRELB X\tRELB Y\tRELB Z\n\
1\t0.000\t1\t2\t3\tMeasured\t0.000\t0.000\t0.000\n2\t0.010\t4\t5\t6\tMeasured\t7\t8\t9\n"
        );
        let plain = format!("{HEAD}1\t2\t3\t0.000\t0.000\t0.000\n4\t5\t6\t7\t8\t9\n");
        let want = parse(&plain, Path::new("m.tsv")).unwrap();
        for text in [&names_only, &extra_col] {
            assert_eq!(
                crate::sniff::detect(text.as_bytes()),
                Some(SourceFormat::QualisysTsv)
            );
            let r = parse(text, Path::new("m.tsv")).unwrap();
            assert_eq!(r.positions_m.len(), want.positions_m.len());
            assert!(
                r.positions_m
                    .iter()
                    .zip(&want.positions_m)
                    .all(|(a, b)| a == b || (a[0].is_nan() && b[0].is_nan())),
                "{r:?}"
            );
            assert_eq!(
                r.extra.get("qtm_file_version").map(String::as_str),
                Some("2.0.0")
            );
        }
        // A named marker without its columns is an error naming it.
        let bad = format!("{v2}Frame\tTime\tRSHO X\tRSHO Y\tRSHO Z\n1\t0\t1\t2\t3\n");
        let e = parse(&bad, Path::new("m.tsv")).unwrap_err().to_string();
        assert!(e.contains("m.tsv") && e.contains("RELB"), "{e}");
    }

    /// The 3throws layout: 6 named trajectories then unnamed ones (empty MARKER_NAMES
    /// entries, columns headed ` X`, ` Y`, ` Z`); and an export where every name is empty.
    #[test]
    fn unnamed_trajectories_are_read_and_named_by_position() {
        let head = HEAD
            .replace("NO_OF_MARKERS\t2", "NO_OF_MARKERS\t3")
            .replace("MARKER_NAMES\tRSHO\tRELB", "MARKER_NAMES\tRSHO\t\t");
        let text = format!(
            "{head}Frame\tTime\tRSHO X\tRSHO Y\tRSHO Z\t X\t Y\t Z\t X\t Y\t Z\n\
1\t0.000\t1\t2\t3\t4\t5\t6\t0.000\t0.000\t0.000\n2\t0.010\t1\t2\t3\t7\t8\t9\t10\t11\t12\n"
        );
        let r = parse(&text, Path::new("u.tsv")).unwrap();
        assert_eq!(r.labels, ["RSHO", "*1", "*2"]);
        assert_eq!(r.position(0, 1), Some([0.004, 0.005, 0.006]));
        assert_eq!(r.position(0, 2), None);
        assert_eq!(r.position(1, 2), Some([0.010, 0.011, 0.012]));
        assert!(
            r.warnings
                .iter()
                .any(|w| w.contains("2 of 3") && w.contains("*1, *2")),
            "{:?}",
            r.warnings
        );
        // Every name empty: the export is read, not refused.
        let all_empty = text
            .replace("MARKER_NAMES\tRSHO\t\t", "MARKER_NAMES\t\t\t")
            .replace("RSHO X\tRSHO Y\tRSHO Z", " X\t Y\t Z");
        let a = parse(&all_empty, Path::new("u.tsv")).unwrap();
        assert_eq!(a.labels, ["*0", "*1", "*2"]);
        assert_eq!(a.positions_m.len(), r.positions_m.len());
        // Without a column-name row as well.
        let no_row = format!(
            "{}1\t2\t3\t4\t5\t6\t0\t0\t0\n",
            head.replace("MARKER_NAMES\tRSHO\t\t", "MARKER_NAMES\t\t\t")
        );
        let n = parse(&no_row, Path::new("u.tsv")).unwrap();
        assert_eq!(n.labels, ["*0", "*1", "*2"]);
        assert_eq!(n.position(0, 1), Some([0.004, 0.005, 0.006]));
    }

    /// NO_OF_MARKERS decides the count: a trailing tab after MARKER_NAMES adds no marker;
    /// repeated names each get their own columns; a 6DOF export's error says what it is.
    #[test]
    fn marker_count_repeated_names_and_6dof_exports() {
        let head = HEAD.replace("MARKER_NAMES\tRSHO\tRELB", "MARKER_NAMES\tRSHO\tRSHO\t");
        let text = format!(
            "{head}Frame\tTime\tRSHO X\tRSHO Y\tRSHO Z\tRSHO X\tRSHO Y\tRSHO Z\t\n\
1\t0.000\t1\t2\t3\t4\t5\t6\t\n"
        );
        let r = parse(&text, Path::new("d.tsv")).unwrap();
        assert_eq!(r.labels, ["RSHO", "RSHO"], "made unique by sniff, not here");
        assert_eq!(r.position(0, 1), Some([0.004, 0.005, 0.006]));
        let six = "NO_OF_FRAMES\t1\nNO_OF_CAMERAS\t4\nNO_OF_BODIES\t1\nFREQUENCY\t100\n\
BODY_NAMES\tCuff\nFrame\tTime\tX\tY\tZ\tRoll\tPitch\tYaw\n1\t0\t1\t2\t3\t0\t0\t0\n";
        let e = parse(six, Path::new("b_6D.tsv")).unwrap_err().to_string();
        assert!(e.contains("b_6D.tsv") && e.contains("6DOF"), "{e}");
    }

    /// `FREQUENCY EXT` (edge-triggered external timebase): the rate comes from the Time column
    /// with a warning; without a Time column it is an error naming the field.
    #[test]
    fn external_timebase_rate_from_the_time_column() {
        let head = HEAD.replace("FREQUENCY\t100", "FREQUENCY\tEXT");
        let with_time = format!(
            "{head}Frame\tTime\tRSHO X\tRSHO Y\tRSHO Z\tRELB X\tRELB Y\tRELB Z\n\
1\t0.000\t1\t2\t3\t1\t1\t1\n2\t0.004\t4\t5\t6\t7\t8\t9\n3\t0.008\t4\t5\t6\t7\t8\t9\n\
5\t0.016\t4\t5\t6\t7\t8\t9\n"
        );
        let r = parse(&with_time, Path::new("m.tsv")).unwrap();
        assert!((r.rate_hz - 250.0).abs() < 1e-9, "{}", r.rate_hz);
        assert!(
            r.warnings.iter().any(|w| w.contains("EXT")),
            "{:?}",
            r.warnings
        );
        let no_time = format!("{head}1\t2\t3\t4\t5\t6\n");
        let e = parse(&no_time, Path::new("m.tsv")).unwrap_err().to_string();
        assert!(e.contains("FREQUENCY") && e.contains("EXT"), "{e}");
    }
}
