//! Vicon Nexus CSV export: reader of the `Trajectories` section, and a writer.
//!
//! Layout of one section (comma-separated, header lines often padded with trailing commas,
//! a UTF-8 BOM before the first line):
//!
//! ```text
//! Trajectories                      section name ("Devices", "Model Outputs", … are skipped)
//! 100                               point rate, Hz
//! ,,Subj:C7,,,Subj:IJ,,,…           name row: one name per X/Y/Z triple (may have one extra field)
//! Frame,Sub Frame,X,Y,Z,X,Y,Z,…     axis row; X' Y' Z' (velocity), X'' … and Magnitude( X ) are skipped
//! ,,mm,mm,mm,…                      units row
//! 1,0,687.706,8.28319,1535.41,…     data rows; an empty cell is a gap
//!                                   a blank line ends the section
//! ```
//!
//! Frames are the file's own numbers (the first data row gives [`Recording::first_frame`]);
//! a jump in frame numbers is filled with gap frames so `frame − first_frame` stays the row.

use super::{FrameCursor, MarkerColumns, assemble, cells, malformed, parse_rate, units_per_metre};
use crate::recording::SourceFormat;
use crate::{Recording, Result};
use std::fmt::Write as _;
use std::path::Path;

/// Parses a Nexus CSV file (BOM already removed). `path` is for errors and the trial name.
///
/// Errors when there is no `Trajectories` section, the rate is not a positive number, a
/// unit is not a length unit, or a data cell is not a number.
pub fn parse(text: &str, path: &Path) -> Result<Recording> {
    let mut lines = text.lines().enumerate();
    // Find the Trajectories section header.
    loop {
        let Some((_, line)) = lines.next() else {
            return Err(malformed(
                path,
                "section",
                "",
                "no `Trajectories` section in this Vicon Nexus CSV file",
            ));
        };
        if first_cell(line).eq_ignore_ascii_case("Trajectories") {
            break;
        }
    }
    let mut header = |what: &str| -> Result<(usize, &str)> {
        lines.next().ok_or_else(|| {
            malformed(
                path,
                what,
                "",
                "the Trajectories section ends before its header rows",
            )
        })
    };
    let (_, rate_line) = header("rate row")?;
    let rate_hz = parse_rate(path, "Trajectories rate row", first_cell(rate_line))?;
    let (_, name_line) = header("name row")?;
    let (_, axis_line) = header("axis row")?;
    let (_, unit_line) = header("units row")?;
    let names: Vec<&str> = cells(name_line, ',').collect();
    let axes: Vec<&str> = cells(axis_line, ',').collect();
    let units: Vec<&str> = cells(unit_line, ',').collect();

    let frame_col = axes
        .iter()
        .position(|a| a.trim().eq_ignore_ascii_case("Frame"))
        .ok_or_else(|| {
            malformed(
                path,
                "axis row",
                axis_line,
                "expected a `Frame` column in the Trajectories axis row",
            )
        })?;

    // Marker position triples: axis X, Y, Z at c, c+1, c+2 and a name at c.
    let mut per_metre_of = Vec::new();
    let mut unit_names: Vec<String> = Vec::new();
    let (x_cols, raw_labels) = super::xyz_columns(&axes, 0, |c| {
        let name = names.get(c).map(|n| n.trim()).unwrap_or("");
        if name.is_empty() {
            return Ok(None);
        }
        let unit = units.get(c).map(|u| u.trim()).unwrap_or("");
        let unit = if unit.is_empty() { "mm" } else { unit };
        let per_metre = units_per_metre(unit).ok_or_else(|| {
            malformed(
                path,
                format!("units row, column {} ({name})", c + 1),
                unit,
                "expected a length unit (mm, cm, m)",
            )
        })?;
        if !unit_names.iter().any(|u| u == unit) {
            unit_names.push(unit.to_string());
        }
        per_metre_of.push(per_metre);
        Ok(Some(name.to_string()))
    })?;
    if raw_labels.is_empty() {
        return Err(malformed(
            path,
            "axis row",
            axis_line,
            "no X,Y,Z marker columns in the Trajectories section",
        ));
    }
    let markers = MarkerColumns {
        x_cols,
        labels: raw_labels,
        per_metre: per_metre_of,
    };
    let n_markers = markers.len();
    let mut warnings = Vec::new();
    if unit_names.len() > 1 {
        warnings.push(format!(
            "markers use several length units ({}); each converted to m",
            unit_names.join(", ")
        ));
    }

    let mut positions: Vec<[f64; 3]> = Vec::new();
    let mut frames = FrameCursor::default();
    let mut row: Vec<&str> = Vec::with_capacity(axes.len());
    for (lineno, line) in lines {
        row.clear();
        row.extend(cells(line, ','));
        if row.iter().all(|c| c.trim().is_empty()) {
            break; // blank line: end of the section
        }
        let fcell = row.get(frame_col).copied().unwrap_or("").trim();
        frames.place_cell(path, lineno + 1, "Frame", fcell, n_markers, &mut positions)?;
        markers.fill_row(path, lineno + 1, &row, &mut positions)?;
    }
    let (first_frame, n_frames) = (frames.first.unwrap_or(1), frames.n_frames);
    if n_frames == 0 {
        warnings.push("the Trajectories section holds no data rows".into());
    }
    let original_units = unit_names.first().cloned().unwrap_or_else(|| "mm".into());
    Ok(assemble(
        path,
        SourceFormat::NexusCsv,
        rate_hz,
        first_frame,
        &original_units,
        &markers.labels,
        n_frames,
        positions,
        warnings,
    ))
}

/// The first comma-separated cell of a line, trimmed.
fn first_cell(line: &str) -> &str {
    line.split(',').next().unwrap_or("").trim()
}

/// Writes a recording as a Vicon Nexus CSV `Trajectories` section (no BOM), lengths in mm,
/// labels prefixed with `subject:` when the recording has a subject, gaps as empty cells.
/// Used by the synthetic generator; [`parse`] reads it back to the same values (to float
/// round-off of the ×1000 conversion).
pub fn to_string(rec: &Recording) -> String {
    let n = rec.n_markers();
    let mut s = String::with_capacity(64 + rec.n_frames * n * 3 * 12);
    s.push_str("Trajectories\n");
    let _ = writeln!(s, "{}", rec.rate_hz);
    s.push(',');
    for l in &rec.labels {
        match &rec.subject {
            Some(sub) if !l.contains(':') => {
                let _ = write!(s, ",{sub}:{l},,");
            }
            _ => {
                let _ = write!(s, ",{l},,");
            }
        }
    }
    s.push_str("\nFrame,Sub Frame");
    for _ in 0..n {
        s.push_str(",X,Y,Z");
    }
    s.push_str("\n,");
    for _ in 0..n {
        s.push_str(",mm,mm,mm");
    }
    s.push('\n');
    for f in 0..rec.n_frames {
        let _ = write!(s, "{},0", rec.frame_number(f));
        for p in &rec.positions_m[f * n..(f + 1) * n] {
            if p.iter().all(|c| c.is_finite()) {
                let _ = write!(s, ",{},{},{}", p[0] * 1e3, p[1] * 1e3, p[2] * 1e3);
            } else {
                s.push_str(",,,");
            }
        }
        s.push('\n');
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    const SMALL: &str = "Devices\n1000\n,,Plate:Fx\nFrame,Sub Frame,Fx\n,,N\n1,0,3.5\n\n\
Trajectories,,,,,,,,,\n100,,,,,,,,,\n,,S:A,,,S:B,,,S:A,,,\n\
Frame,Sub Frame,X,Y,Z,X,Y,Z,X',Y',Z'\n,,mm,mm,mm,mm,mm,mm,mm/s,mm/s,mm/s\n\
5,0,1,2,3,,,,,,\n6,0,4,5,6,7,8,9,1,1,1\n\nModel Outputs\n100\n";

    #[test]
    fn reads_trajectories_and_skips_other_blocks() {
        let r = parse(SMALL, Path::new("t.csv")).unwrap();
        assert_eq!(r.labels, ["A", "B"]);
        assert_eq!(r.subject.as_deref(), Some("S"));
        assert_eq!(r.first_frame, 5);
        assert_eq!(r.n_frames, 2);
        assert_eq!(r.rate_hz, 100.0);
        assert_eq!(r.position(0, 0), Some([0.001, 0.002, 0.003]));
        assert_eq!(r.position(0, 1), None);
        assert_eq!(r.position(1, 1), Some([0.007, 0.008, 0.009]));
    }

    #[test]
    fn bad_cell_names_line_and_column() {
        let bad = SMALL.replace("4,5,6", "4,x,6");
        let e = parse(&bad, Path::new("t.csv")).unwrap_err().to_string();
        assert!(e.contains("line 14, column 4 (S:A)"), "{e}");
        assert!(e.contains("= x:"), "{e}");
    }

    #[test]
    fn frame_jumps_become_gaps() {
        let t = "Trajectories\n50\n,,A,,\nFrame,Sub Frame,X,Y,Z\n,,m,m,m\n1,0,1,1,1\n3,0,2,2,2\n";
        let r = parse(t, Path::new("t.csv")).unwrap();
        assert_eq!(r.n_frames, 3);
        assert_eq!(r.position(1, 0), None);
        assert_eq!(r.position(2, 0), Some([2.0, 2.0, 2.0]));
        assert_eq!(r.original_units, "m");
    }

    #[test]
    fn writer_round_trips() {
        let r = parse(SMALL, Path::new("t.csv")).unwrap();
        let back = parse(&to_string(&r), Path::new("t.csv")).unwrap();
        assert_eq!(back.labels, r.labels);
        assert_eq!(back.subject, r.subject);
        assert_eq!(back.first_frame, r.first_frame);
        for (a, b) in back.positions_m.iter().zip(&r.positions_m) {
            for k in 0..3 {
                assert!(a[k].is_nan() && b[k].is_nan() || (a[k] - b[k]).abs() < 1e-12);
            }
        }
    }
}
