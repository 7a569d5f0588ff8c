//! TRC (Motion Analysis "Track Row Column", also OpenSim's marker file).
//!
//! ```text
//! PathFileType  4  (X/Y/Z)  name.trc
//! DataRate  CameraRate  NumFrames  NumMarkers  Units  OrigDataRate  OrigDataStartFrame  OrigNumFrames
//! 100       100         660        14          m      100           1                   660
//! Frame#  Time  C7        T8  …    one name per X/Y/Z triple
//!               X1 Y1 Z1  X2 Y2 Z2 …
//! 1       0.01  0.029 …   data rows; an empty or NaN cell is a gap
//! ```
//!
//! Cells are separated by tabs or commas (detected from the header). Blank lines are skipped,
//! the header's `NumFrames` may disagree with the rows (the rows win, with a warning), frames
//! may be numbered from 0 or 1 (the first row's `Frame#` is [`Recording::first_frame`]).

use super::{FrameCursor, MarkerColumns, assemble, cells, malformed, parse_rate, units_per_metre};
use crate::recording::SourceFormat;
use crate::{Recording, Result};
use std::path::Path;

/// Parses a TRC file (BOM already removed). `path` is for errors and the trial name.
///
/// Errors when a header row is missing, `DataRate` or `Units` is missing or invalid, or a
/// data cell is not a number.
pub fn parse(text: &str, path: &Path) -> Result<Recording> {
    let mut lines = text.lines().enumerate();
    let mut next_header = |what: &str| -> Result<&str> {
        lines
            .by_ref()
            .map(|(_, l)| l)
            .find(|l| !l.trim().is_empty())
            .ok_or_else(|| malformed(path, what, "", "the TRC header ends early"))
    };
    let first = next_header("PathFileType row")?;
    if !first.trim_start().starts_with("PathFileType") {
        return Err(malformed(
            path,
            "PathFileType row",
            first,
            "a TRC file starts with `PathFileType`",
        ));
    }
    let key_line = next_header("header keys row")?;
    let sep = if key_line.contains('\t') { '\t' } else { ',' };
    let value_line = next_header("header values row")?;
    let name_line = next_header("marker name row")?;
    let _axis_line = next_header("X1/Y1/Z1 row")?;

    let keys: Vec<&str> = cells(key_line, sep).map(str::trim).collect();
    let values: Vec<&str> = cells(value_line, sep).map(str::trim).collect();
    let get = |k: &str| {
        keys.iter()
            .position(|x| x.eq_ignore_ascii_case(k))
            .and_then(|i| values.get(i).copied())
            .filter(|v| !v.is_empty())
    };
    let rate_cell = get("DataRate")
        .or_else(|| get("CameraRate"))
        .ok_or_else(|| malformed(path, "DataRate", "", "the TRC header has no DataRate value"))?;
    let rate_hz = parse_rate(path, "DataRate", rate_cell)?;
    let mut warnings = Vec::new();
    let units = match get("Units") {
        Some(u) => u,
        None => {
            warnings.push("TRC header has no Units value; assumed mm".to_string());
            "mm"
        }
    };
    let per_metre = units_per_metre(units)
        .ok_or_else(|| malformed(path, "Units", units, "expected a length unit (mm, cm, m)"))?;
    let header_frames = get("NumFrames").and_then(|v| v.parse::<usize>().ok());
    let header_markers = get("NumMarkers").and_then(|v| v.parse::<usize>().ok());

    // Names at columns ≥ 2, one per triple.
    let mut raw_labels = Vec::new();
    let mut cols = Vec::new();
    for (c, name) in cells(name_line, sep).enumerate().skip(2) {
        let name = name.trim();
        if !name.is_empty() {
            raw_labels.push(name.to_string());
            cols.push(c);
        }
    }
    if raw_labels.is_empty() {
        return Err(malformed(
            path,
            "marker name row",
            name_line,
            "no marker names after Frame# and Time",
        ));
    }
    if let Some(n) = header_markers.filter(|&n| n != raw_labels.len()) {
        warnings.push(format!(
            "TRC header says NumMarkers {n}, the name row holds {}",
            raw_labels.len()
        ));
    }
    let markers = MarkerColumns::uniform(cols, raw_labels, per_metre);
    let n_markers = markers.len();

    // A capacity hint only: bounded by the file's size, whatever NumFrames says.
    let hint = header_frames.unwrap_or(0).saturating_mul(n_markers);
    let mut positions: Vec<[f64; 3]> = Vec::with_capacity(hint.min(text.len()));
    let mut frames = FrameCursor::default();
    let mut row: Vec<&str> = Vec::new();
    for (lineno, line) in lines {
        row.clear();
        row.extend(cells(line, sep));
        if row.iter().all(|c| c.trim().is_empty()) {
            continue; // blank line
        }
        frames.place_cell(
            path,
            lineno + 1,
            "Frame#",
            row[0],
            n_markers,
            &mut positions,
        )?;
        markers.fill_row(path, lineno + 1, &row, &mut positions)?;
    }
    if let Some(n) = header_frames.filter(|&n| n != frames.n_frames) {
        warnings.push(format!(
            "TRC header says NumFrames {n}, the file holds {} frames",
            frames.n_frames
        ));
    }
    Ok(assemble(
        path,
        SourceFormat::Trc,
        rate_hz,
        frames.first.unwrap_or(1),
        units,
        &markers.labels,
        frames.n_frames,
        positions,
        warnings,
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn trc(sep: &str, units: &str, first: u32, blank: bool) -> String {
        let rows = [
            "PathFileType|4|(X/Y/Z)|x.trc",
            "DataRate|CameraRate|NumFrames|NumMarkers|Units|OrigDataRate|OrigDataStartFrame|OrigNumFrames",
            &format!("50|50|10|2|{units}|50|1|10"),
            "Frame#|Time|A|||B|||",
            "||X1|Y1|Z1|X2|Y2|Z2|",
        ];
        let mut s: String = rows.iter().map(|r| format!("{r}\n")).collect();
        if blank {
            s.push('\n');
        }
        s += &format!("{first}|0|1|2|3|4|5|6\n{}|0.02|7|8|9|||\n", first + 1);
        s.replace('|', sep)
    }

    #[test]
    fn tab_and_comma_give_the_same_recording() {
        let a = parse(&trc("\t", "mm", 1, false), Path::new("a.trc")).unwrap();
        let b = parse(&trc(",", "mm", 1, true), Path::new("a.trc")).unwrap();
        assert!(crate::text::same(&a, &b), "{a:?}\n{b:?}");
        assert_eq!(a.labels, ["A", "B"]);
        assert_eq!(a.position(0, 1), Some([0.004, 0.005, 0.006]));
        assert_eq!(a.position(1, 1), None);
        assert_eq!(a.n_frames, 2);
        assert!(a.warnings.iter().any(|w| w.contains("NumFrames 10")));
    }

    #[test]
    fn metres_and_frames_from_zero() {
        let r = parse(&trc("\t", "m", 0, false), Path::new("a.trc")).unwrap();
        assert_eq!(r.first_frame, 0);
        assert_eq!(r.original_units, "m");
        assert_eq!(r.position(1, 0), Some([7.0, 8.0, 9.0]));
    }

    #[test]
    fn unknown_unit_is_an_error_naming_the_value() {
        let e = parse(&trc("\t", "inch", 1, false), Path::new("a.trc")).unwrap_err();
        assert!(e.to_string().contains("Units` = inch"), "{e}");
    }
}
