//! OptiTrack Motive CSV export, both layout generations: format version 1.21 (Motive 1.x)
//! and 1.22 and later (Motive 2.x/3.x).
//!
//! ```text
//! Format Version,1.23,Take Name,…,Export Frame Rate,120.000000,…,Length Units,Meters,…
//!                                             (blank line)
//! ,Type,Rigid Body,…,Marker,Marker,Marker,…   asset type of each column
//! ,Name,Wand,…,Skel:RSHO,Skel:RSHO,Skel:RSHO   asset names (marker subject prefixes split off)
//! ,ID,1,…,1234,1234,1234                       (Motive 3: a `,Parent,…` row may follow)
//! ,,Rotation,…,Position,Position,Position,…   property of each column
//! Frame,Time (Seconds),X,Y,Z,…                 axis of each column (a TimeCode column may
//! 0,0.000000,0.1234,1.4021,0.2210,…           follow Time); data rows: an empty cell is a gap
//! ```
//!
//! Format 1.21 writes the same rows without their labels: the type, name and ID rows start
//! with `,,`, the IDs are double-quoted, and the time column is `Time`. The rows are
//! therefore recognised by position and content: the property row is the one just above
//! the `Frame` row; a labelled row (`Type`, `Name`, `ID`, `Parent` in its second cell) is
//! taken by its label; the unlabelled rows above the property row are, in order, the type
//! row (recognised by its cells: only asset types such as `Marker` and `Rigid Body`; absent
//! otherwise), the name row and the ID row. Header cells may be double-quoted (`""` is a
//! quote).
//!
//! Columns are grouped into assets by (type, name, ID) and read by type:
//! - `Marker`: each `Position` X,Y,Z triple is a marker. Motive's unlabelled markers keep
//!   their names (`Unlabeled:105`, `Unlabeled 1036`; `Unlabeled` is not a subject). Without
//!   a type row every `Position` triple of an asset without `Rotation` columns is a marker.
//! - `Rigid Body` and `Bone` (skeleton segments): a pose ([`BodyPose`]) per frame from the
//!   `Rotation` X,Y,Z,W quaternion, the `Position` X,Y,Z and the `Mean Marker Error`
//!   (1.21: `Error Per Marker`). Euler-angle exports (Rotation Type XYZ, …: three rotation
//!   columns) keep their positions and errors; their rotations are missing, with a warning,
//!   since the axis order's meaning is not recorded in the file.
//! - `Rigid Body Marker` and `Bone Marker` (the solved positions of an asset's markers,
//!   not measurements) and any other type are not read; one warning counts them.
//!
//! A file with neither markers nor bodies (Motive 3's default export holds only Frame and
//! Time) is an error saying how to export with markers.
//!
//! Motive's default axes are **Y up**. The lab convention of this project is **Z up**, so
//! every point is rotated by +90° about X: `(x, y, z)_motive → (x, −z, y)_lab` (a proper
//! rotation, so distances and handedness are kept). A body's quaternion gets the same axis
//! change, `(w, x, y, z) → (w, x, −z, y)`: its rotation axis turns with the points, so the
//! pose maps the body frame, re-expressed with the same axis change, into the lab frame. The
//! CSV header does not record the export's axis convention, so a file exported with a Z-up
//! convention (Motive's "Measurement" preset) must be read with [`MotiveUp::Z`]
//! (`--motive-up z`), which keeps the axes as they are. Lengths (positions and marker
//! errors) follow `Length Units` (Motive's default is metres; assumed, with a warning, when
//! the header does not say).

use super::units_per_metre;
use super::{FrameCursor, MAX_SAMPLES, MarkerColumns, assemble, cells, malformed, parse_cell};
use crate::recording::{BodyPose, RigidBodies, SourceFormat};
use crate::{Recording, Result};
use std::path::Path;

/// The up axis of a Motive CSV export (the file does not say; the user does).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize)]
#[cfg_attr(feature = "cli", derive(clap::ValueEnum))]
#[serde(rename_all = "lowercase")]
pub enum MotiveUp {
    /// Motive's default Y-up axes: rotated to the lab's Z-up, `(x, y, z) → (x, −z, y)`.
    #[default]
    Y,
    /// Already Z-up (e.g. Motive's "Measurement" axis convention): axes kept as they are.
    Z,
}

impl std::str::FromStr for MotiveUp {
    type Err = String;

    /// `y` or `z` (case-insensitive), as `freexo convert --motive-up` takes it.
    fn from_str(s: &str) -> std::result::Result<Self, String> {
        match s.to_ascii_lowercase().as_str() {
            "y" => Ok(MotiveUp::Y),
            "z" => Ok(MotiveUp::Z),
            _ => Err(format!("motive_up = {s:?}: expected \"y\" or \"z\"")),
        }
    }
}

impl MotiveUp {
    /// The axis change applied to every point, as recorded in the metadata (`axis_change`).
    pub fn axis_change(self) -> &'static str {
        match self {
            MotiveUp::Y => "Motive Y-up to lab Z-up: (x, y, z) -> (x, -z, y)",
            MotiveUp::Z => "none: the export is Z-up (--motive-up z)",
        }
    }
}

/// Asset types a Motive type row holds (how an unlabelled 1.21 type row is recognised).
const ASSET_TYPES: [&str; 5] = [
    "Marker",
    "Rigid Body",
    "Rigid Body Marker",
    "Bone",
    "Bone Marker",
];

/// The role of a header row above the property row.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Role {
    Type,
    Name,
    Id,
    Parent,
}

impl Role {
    const ALL: [Role; 4] = [Role::Type, Role::Name, Role::Id, Role::Parent];

    fn label(self) -> &'static str {
        match self {
            Role::Type => "Type",
            Role::Name => "Name",
            Role::Id => "ID",
            Role::Parent => "Parent",
        }
    }
}

/// Splits a header row on commas, honouring double quotes (`"a,b"`, `""` for a quote);
/// cells are trimmed and unquoted.
fn split_quoted(line: &str) -> Vec<String> {
    let line = line.strip_suffix('\r').unwrap_or(line);
    let mut out = Vec::new();
    let mut cell = String::new();
    let mut quoted = false;
    let mut chars = line.chars().peekable();
    while let Some(c) = chars.next() {
        match c {
            '"' if quoted && chars.peek() == Some(&'"') => {
                cell.push('"');
                chars.next();
            }
            '"' => quoted = !quoted,
            ',' if !quoted => out.push(std::mem::take(&mut cell).trim().to_string()),
            _ => cell.push(c),
        }
    }
    out.push(cell.trim().to_string());
    out
}

/// The header rows between the first line and the `Frame` row, by role (see the module
/// docs), plus the property row.
#[derive(Debug, Default)]
struct HeaderRows {
    types: Option<Vec<String>>,
    names: Option<Vec<String>>,
    ids: Option<Vec<String>>,
    props: Vec<String>,
}

impl HeaderRows {
    /// Assigns `rows` (the non-blank lines between the first line and the `Frame` row, in
    /// order) to their roles.
    fn classify(rows: &[Vec<String>]) -> Self {
        let labelled = |r: &[String]| {
            let l = r.get(1).map_or("", String::as_str);
            Role::ALL
                .into_iter()
                .find(|role| l.eq_ignore_ascii_case(role.label()))
        };
        let mut out = HeaderRows::default();
        // The property row is the last row, unless it is a labelled one.
        let mut rows = rows;
        if let Some((last, rest)) = rows.split_last()
            && labelled(last).is_none()
        {
            out.props = last.clone();
            rows = rest;
        }
        let mut assigned: Vec<Role> = rows.iter().filter_map(|r| labelled(r)).collect();
        for r in rows {
            let role = match labelled(r) {
                Some(role) => Some(role),
                None => {
                    let is_types = r.iter().skip(2).any(|c| !c.is_empty())
                        && r.iter().skip(2).all(|c| {
                            c.is_empty() || ASSET_TYPES.iter().any(|t| c.eq_ignore_ascii_case(t))
                        });
                    let next = Role::ALL
                        .into_iter()
                        .filter(|role| !assigned.contains(role))
                        .find(|&role| role != Role::Type || is_types);
                    if next == Some(Role::Name) && !assigned.contains(&Role::Type) {
                        // The type row comes first or not at all.
                        assigned.push(Role::Type);
                    }
                    if let Some(role) = next {
                        assigned.push(role);
                    }
                    next
                }
            };
            let slot = match role {
                Some(Role::Type) => &mut out.types,
                Some(Role::Name) => &mut out.names,
                Some(Role::Id) => &mut out.ids,
                Some(Role::Parent) | None => continue,
            };
            slot.get_or_insert_with(|| r.clone());
        }
        out
    }
}

/// A column group of one asset: its type (empty without a type row), name and columns
/// `(column, property, axis)`.
#[derive(Debug)]
struct Asset<'a> {
    kind: &'a str,
    name: &'a str,
    columns: Vec<(usize, &'a str, &'a str)>,
}

impl Asset<'_> {
    /// The columns of property `prop` (one of `props`), by axis.
    fn column(&self, props: &[&str], axis: &str) -> Option<usize> {
        self.columns
            .iter()
            .find(|(_, p, a)| {
                props.iter().any(|q| p.eq_ignore_ascii_case(q)) && a.eq_ignore_ascii_case(axis)
            })
            .map(|c| c.0)
    }

    /// The X columns of its `Position` X,Y,Z triples (an asset's columns are consecutive;
    /// without a property row any X,Y,Z triple).
    fn position_triples(&self) -> Vec<usize> {
        let is = |k: usize, axis: &str| {
            let (_, p, a) = self.columns[k];
            (p.is_empty() || p.eq_ignore_ascii_case("Position")) && a.eq_ignore_ascii_case(axis)
        };
        let mut out = Vec::new();
        let mut k = 0;
        while k + 2 < self.columns.len() {
            if is(k, "X") && is(k + 1, "Y") && is(k + 2, "Z") {
                out.push(self.columns[k].0);
                k += 3;
            } else {
                k += 1;
            }
        }
        out
    }

    /// True when some column has property `prop`.
    fn has(&self, prop: &str) -> bool {
        self.columns
            .iter()
            .any(|(_, p, _)| p.eq_ignore_ascii_case(prop))
    }
}

/// Where one body's pose is in a data row; `None` when the export has no such column.
#[derive(Debug, Clone)]
struct BodyColumns {
    /// Quaternion x, y, z, w columns.
    quaternion: Option<[usize; 4]>,
    /// Position x, y, z columns.
    position: Option<[usize; 3]>,
    /// Mean marker error column.
    error: Option<usize>,
}

impl BodyColumns {
    /// Parses this body's pose from a data row (lengths divided by `per_metre`), already
    /// turned by `up`. A group with a missing or empty cell is missing as a whole.
    fn read(
        &self,
        path: &Path,
        line: usize,
        row: &[&str],
        name: &str,
        per_metre: f64,
        up: MotiveUp,
    ) -> Result<BodyPose> {
        let cell = |c: usize| -> Result<f64> {
            match row.get(c) {
                None => Ok(f64::NAN),
                Some(v) => parse_cell(v).ok_or_else(|| {
                    malformed(
                        path,
                        format!("line {line}, column {} ({name})", c + 1),
                        *v,
                        "expected a number or an empty cell",
                    )
                }),
            }
        };
        let all_or_nan = |v: &mut [f64]| {
            if v.iter().any(|x| !x.is_finite()) {
                v.fill(f64::NAN);
            }
        };
        let mut pose = BodyPose::MISSING;
        if let Some([x, y, z, w]) = self.quaternion {
            pose.q_wxyz = [cell(w)?, cell(x)?, cell(y)?, cell(z)?];
            all_or_nan(&mut pose.q_wxyz);
        }
        if let Some(cols) = self.position {
            for (v, c) in pose.position_m.iter_mut().zip(cols) {
                *v = cell(c)? / per_metre;
            }
            all_or_nan(&mut pose.position_m);
        }
        if let Some(c) = self.error {
            pose.mean_error_m = cell(c)? / per_metre;
        }
        if up == MotiveUp::Y {
            let [w, x, y, z] = pose.q_wxyz;
            pose.q_wxyz = [w, x, -z, y];
            let [x, y, z] = pose.position_m;
            pose.position_m = [x, -z, y];
        }
        Ok(pose)
    }
}

/// Parses a Motive CSV file (BOM already removed), either layout generation (see the
/// module docs). `path` is for errors and the trial name.
///
/// Errors when the `Format Version` header, the `Frame` row or the name row is missing,
/// the rate is not a positive number, the file holds neither marker nor rigid-body columns,
/// or a data cell is not a number.
///
/// `up` says which way the export's vertical axis points (see [`MotiveUp`]).
pub fn parse(text: &str, path: &Path, up: MotiveUp) -> Result<Recording> {
    let lines: Vec<&str> = text.lines().collect();
    let head = lines.first().copied().unwrap_or("");
    let kv: Vec<&str> = cells(head, ',').map(str::trim).collect();
    if !kv
        .first()
        .is_some_and(|k| k.eq_ignore_ascii_case("Format Version"))
    {
        return Err(malformed(
            path,
            "header row",
            head,
            "a Motive CSV file starts with `Format Version`",
        ));
    }
    let get = |k: &str| {
        kv.chunks(2)
            .find(|p| p[0].eq_ignore_ascii_case(k))
            .and_then(|p| p.get(1).copied())
            .filter(|v| !v.is_empty())
    };
    let rate_cell = get("Export Frame Rate")
        .or_else(|| get("Capture Frame Rate"))
        .ok_or_else(|| {
            malformed(
                path,
                "Export Frame Rate",
                "",
                "the header has no frame rate",
            )
        })?;
    let rate_hz = super::parse_rate(path, "Export Frame Rate", rate_cell)?;
    let mut warnings = Vec::new();
    let units = match get("Length Units") {
        Some(u) => u,
        None => {
            warnings.push("Motive header has no Length Units; assumed Meters".to_string());
            "Meters"
        }
    };
    let per_metre = units_per_metre(units).ok_or_else(|| {
        malformed(
            path,
            "Length Units",
            units,
            "expected Meters, Centimeters or Millimeters",
        )
    })?;

    let frame_row = lines
        .iter()
        .position(|l| {
            cells(l, ',')
                .next()
                .is_some_and(|c| c.trim().eq_ignore_ascii_case("Frame"))
        })
        .ok_or_else(|| malformed(path, "Frame row", "", "no header row starting with `Frame`"))?;
    let header_rows: Vec<Vec<String>> = lines[1.min(frame_row)..frame_row]
        .iter()
        .filter(|l| !l.trim().is_empty())
        .map(|l| split_quoted(l))
        .collect();
    let rows = HeaderRows::classify(&header_rows);
    let names = rows.names.as_ref().ok_or_else(|| {
        malformed(
            path,
            "Name row",
            "",
            "no row of asset names above the `Frame` row (neither one labelled `Name` nor the \
             unlabelled name row of format 1.21)",
        )
    })?;
    let axes: Vec<&str> = cells(lines[frame_row], ',').map(str::trim).collect();
    fn at(row: Option<&Vec<String>>, c: usize) -> &str {
        row.and_then(|r| r.get(c)).map_or("", String::as_str)
    }

    // Column groups of one asset: consecutive columns with the same type, name and ID.
    let mut assets: Vec<Asset<'_>> = Vec::new();
    for (c, axis) in axes.iter().enumerate().skip(2) {
        let (kind, name) = (at(rows.types.as_ref(), c), at(Some(names), c));
        if name.is_empty() {
            continue;
        }
        let id = at(rows.ids.as_ref(), c);
        let prop = rows.props.get(c).map_or("", String::as_str);
        let same = assets.last().is_some_and(|a| {
            let last = a.columns.last().map_or(0, |l| l.0);
            a.kind == kind && a.name == name && last + 1 == c && at(rows.ids.as_ref(), last) == id
        });
        if !same {
            assets.push(Asset {
                kind,
                name,
                columns: Vec::new(),
            });
        }
        if let Some(a) = assets.last_mut() {
            a.columns.push((c, prop, axis));
        }
    }

    let mut marker_cols = Vec::new();
    let mut raw_labels = Vec::new();
    let mut body_names = Vec::new();
    let mut bodies: Vec<BodyColumns> = Vec::new();
    let mut skipped: Vec<(String, usize)> = Vec::new();
    let mut euler: Vec<String> = Vec::new();
    for a in &assets {
        let is = |t: &str| a.kind.eq_ignore_ascii_case(t);
        if is("Marker") || (rows.types.is_none() && !a.has("Rotation")) {
            for x in a.position_triples() {
                marker_cols.push(x);
                raw_labels.push(a.name.to_string());
            }
        } else if is("Rigid Body") || is("Bone") {
            let rot = |axis| a.column(&["Rotation"], axis);
            let quaternion = match (rot("X"), rot("Y"), rot("Z"), rot("W")) {
                (Some(x), Some(y), Some(z), Some(w)) => Some([x, y, z, w]),
                (Some(_), ..) => {
                    euler.push(a.name.to_string());
                    None
                }
                _ => None,
            };
            let pos = |axis| a.column(&["Position"], axis);
            let position = match (pos("X"), pos("Y"), pos("Z")) {
                (Some(x), Some(y), Some(z)) => Some([x, y, z]),
                _ => None,
            };
            let error = a
                .columns
                .iter()
                .find(|(_, p, _)| {
                    p.eq_ignore_ascii_case("Mean Marker Error")
                        || p.eq_ignore_ascii_case("Error Per Marker")
                })
                .map(|c| c.0);
            body_names.push(a.name.trim().to_string());
            bodies.push(BodyColumns {
                quaternion,
                position,
                error,
            });
        } else {
            let kind = if a.kind.is_empty() {
                "(no type)"
            } else {
                a.kind
            };
            match skipped.iter_mut().find(|(k, _)| k == kind) {
                Some((_, n)) => *n += 1,
                None => skipped.push((kind.to_string(), 1)),
            }
        }
    }
    if !skipped.is_empty() {
        let list: Vec<String> = skipped.iter().map(|(k, n)| format!("{n} {k}")).collect();
        warnings.push(format!(
            "Motive asset columns not read: {} (solved marker positions of rigid bodies and \
             bones are not measurements; the measured markers are read)",
            list.join(", ")
        ));
    }
    if !euler.is_empty() {
        warnings.push(format!(
            "Rotation Type {}: the rotations of {} are Euler angles, whose axis order the file \
             does not define; their quaternions are missing (positions and errors are read). \
             Re-export with Rotation Type Quaternion",
            get("Rotation Type").unwrap_or("not Quaternion"),
            euler.join(", ")
        ));
    }
    if marker_cols.is_empty() && bodies.is_empty() {
        return Err(malformed(
            path,
            "columns",
            lines[frame_row],
            "the file holds no marker or rigid-body data (only Frame and Time columns, or \
             assets that are not read); re-export the take from Motive with the CSV export \
             options Markers (and Unlabeled Markers) or Rigid Bodies switched on",
        ));
    }
    let markers = MarkerColumns::uniform(marker_cols, raw_labels, per_metre);
    let (n_markers, n_bodies) = (markers.len(), bodies.len());
    let mut positions = Vec::new();
    let mut poses: Vec<BodyPose> = Vec::new();
    let mut frames = FrameCursor::default();
    let mut row: Vec<&str> = Vec::new();
    for (i, line) in lines.iter().enumerate().skip(frame_row + 1) {
        row.clear();
        row.extend(cells(line, ','));
        if row.iter().all(|c| c.trim().is_empty()) {
            continue;
        }
        frames.place_cell(path, i + 1, "Frame", row[0], n_markers, &mut positions)?;
        let start = positions.len();
        markers.fill_row(path, i + 1, &row, &mut positions)?;
        if up == MotiveUp::Y {
            // Motive's Y-up axes to the lab's Z-up: (x, y, z) → (x, −z, y).
            for p in &mut positions[start..] {
                *p = [p[0], -p[2], p[1]];
            }
        }
        if n_bodies > 0 {
            let f = frames.n_frames - 1;
            if frames.n_frames.saturating_mul(n_bodies) > MAX_SAMPLES {
                return Err(malformed(
                    path,
                    format!("line {}, column Frame", i + 1),
                    row[0],
                    "more than 500 million rigid-body samples",
                ));
            }
            poses.resize(f * n_bodies, BodyPose::MISSING);
            for (b, cols) in bodies.iter().enumerate() {
                poses.push(cols.read(path, i + 1, &row, &body_names[b], per_metre, up)?);
            }
        }
    }
    let mut rec = assemble(
        path,
        SourceFormat::MotiveCsv,
        rate_hz,
        frames.first.unwrap_or(0),
        units,
        &markers.labels,
        frames.n_frames,
        positions,
        warnings,
    );
    if n_bodies > 0 {
        rec.rigid_bodies = Some(RigidBodies {
            names: body_names,
            poses,
        });
    }
    rec.extra
        .insert("axis_change".into(), up.axis_change().into());
    for (key, name) in [
        ("Format Version", "motive_format_version"),
        ("Take Name", "take_name"),
        ("Capture Start Time", "capture_start_time"),
        ("Rotation Type", "motive_rotation_type"),
    ] {
        if let Some(v) = get(key) {
            rec.extra.insert(name.into(), v.into());
        }
    }
    Ok(rec)
}

#[cfg(test)]
mod tests {
    use super::*;

    const SMALL: &str = "Format Version,1.23,Take Name,T1,Export Frame Rate,120.000000,Length Units,Millimeters\n\
\n,Type,Rigid Body,Rigid Body,Rigid Body,Marker,Marker,Marker\n\
,Name,Wand,Wand,Wand,S:RSHO,S:RSHO,S:RSHO\n,ID,1,1,1,2,2,2\n\
,,Position,Position,Position,Position,Position,Position\n\
Frame,Time (Seconds),X,Y,Z,X,Y,Z\n0,0.0,9,9,9,10,20,30\n1,0.008333,9,9,9,,,\n";

    #[test]
    fn y_up_becomes_z_up_and_a_position_only_body_is_kept() {
        let r = parse(SMALL, Path::new("take.csv"), MotiveUp::Y).unwrap();
        assert_eq!(r.labels, ["RSHO"]);
        assert_eq!(r.subject.as_deref(), Some("S"));
        assert_eq!(r.rate_hz, 120.0);
        assert_eq!(r.first_frame, 0);
        let p = r.position(0, 0).unwrap();
        assert_eq!(p, [0.010, -0.030, 0.020]);
        assert_eq!(r.position(1, 0), None);
        assert_eq!(r.original_units, "Millimeters");
        // The Wand has a position and no rotation: its quaternion is missing.
        let b = r.rigid_bodies.as_ref().unwrap();
        assert_eq!(b.names, ["Wand"]);
        let w = b.pose(1, 0);
        assert_eq!(w.position_m, [0.009, -0.009, 0.009]);
        assert!(w.q_wxyz.iter().all(|v| v.is_nan()) && w.mean_error_m.is_nan());
    }

    /// The cmu take's layout (format 1.21): unlabelled `,,` type/name/ID rows, quoted IDs,
    /// `Time`, `Error Per Marker`, `Unlabeled:105` markers, CRLF.
    const V121: &str = "Format Version,1.21,Take Name,Take 1,Capture Frame Rate,120.000000,Export Frame Rate,120.000000,Total Exported Frames,3,Rotation Type,Quaternion,Length Units,Meters,Coordinate Space,Global\r\n\
\r\n\
,,Rigid Body,Rigid Body,Rigid Body,Rigid Body,Rigid Body,Rigid Body,Rigid Body,Rigid Body,Rigid Body Marker,Rigid Body Marker,Rigid Body Marker,Rigid Body Marker,Marker,Marker,Marker,Marker,Marker,Marker\r\n\
,,Cuff,Cuff,Cuff,Cuff,Cuff,Cuff,Cuff,Cuff,Cuff_1,Cuff_1,Cuff_1,Cuff_1,Cuff:Marker1,Cuff:Marker1,Cuff:Marker1,Unlabeled:105,Unlabeled:105,Unlabeled:105\r\n\
,,\"CF51\",\"CF51\",\"CF51\",\"CF51\",\"CF51\",\"CF51\",\"CF51\",\"CF51\",\"CF51\",\"CF51\",\"CF51\",\"CF51\",\"83A\",\"83A\",\"83A\",\"83B\",\"83B\",\"83B\"\r\n\
,,Rotation,Rotation,Rotation,Rotation,Position,Position,Position,Error Per Marker,Position,Position,Position,Marker Quality,Position,Position,Position,Position,Position,Position\r\n\
Frame,Time,X,Y,Z,W,X,Y,Z,,X,Y,Z,,X,Y,Z,X,Y,Z\r\n\
0,0.000000,0,0.382683,0,0.923880,0.1,1.0,0.2,0.0004,0.11,1.01,0.21,0.99,0.12,1.02,0.22,-0.7,0.7,2.8\r\n\
1,0.008333,,,,,,,,,0.11,1.01,0.21,0.99,0.12,1.02,0.22,,,\r\n\
3,0.025000,0,0.382683,0,0.923880,0.1,1.0,0.2,0.0005,0.11,1.01,0.21,0.99,0.12,1.02,0.22,-0.7,0.7,2.8\r\n";

    #[test]
    fn format_121_rows_are_recognised_by_position_and_content() {
        let r = parse(V121, Path::new("v121.csv"), MotiveUp::Z).unwrap();
        // `Unlabeled` is no subject: the subject is the rigid body's asset name.
        assert_eq!(r.labels, ["Marker1", "Unlabeled:105"]);
        assert_eq!(r.subject.as_deref(), Some("Cuff"));
        assert_eq!((r.rate_hz, r.first_frame, r.n_frames), (120.0, 0, 4));
        assert_eq!(r.position(0, 1), Some([-0.7, 0.7, 2.8]));
        assert_eq!(r.position(1, 1), None);
        assert_eq!(r.position(2, 0), None, "skipped frame 2 is a gap");
        let b = r.rigid_bodies.as_ref().unwrap();
        assert_eq!(b.names, ["Cuff"]);
        let p = b.pose(0, 0);
        assert_eq!(p.q_wxyz, [0.923880, 0.0, 0.382683, 0.0]);
        assert_eq!(p.position_m, [0.1, 1.0, 0.2]);
        assert_eq!(p.mean_error_m, 0.0004);
        assert!(b.pose(1, 0).q_wxyz[0].is_nan() && b.pose(2, 0).position_m[0].is_nan());
        assert_eq!(b.pose(3, 0).mean_error_m, 0.0005);
        assert_eq!(b.poses.len(), 4);
        // One warning counts the rigid-body marker columns that are not read.
        assert!(
            r.warnings.iter().any(|w| w.contains("1 Rigid Body Marker")),
            "{:?}",
            r.warnings
        );
        // The same take in the labelled layout of later versions reads the same.
        let labelled = V121
            .replacen("\r\n,,Rigid Body", "\r\n,Type,Rigid Body", 1)
            .replacen("\r\n,,Cuff", "\r\n,Name,Cuff", 1)
            .replacen("\r\n,,\"CF51\"", "\r\n,ID,\"CF51\"", 1)
            .replace("Frame,Time,", "Frame,Time (Seconds),");
        let l = parse(&labelled, Path::new("v121.csv"), MotiveUp::Z).unwrap();
        assert!(crate::text::same(&r, &l), "{r:?}\n{l:?}");
    }

    #[test]
    fn quaternions_turn_with_the_points() {
        let (y, z) = (
            parse(V121, Path::new("v.csv"), MotiveUp::Y).unwrap(),
            parse(V121, Path::new("v.csv"), MotiveUp::Z).unwrap(),
        );
        let (py, pz) = (
            y.rigid_bodies.as_ref().unwrap().pose(0, 0),
            z.rigid_bodies.as_ref().unwrap().pose(0, 0),
        );
        // A point given in the body frame, mapped by the pose, then turned to Z-up, equals
        // the Z-up pose applied to the same point turned to Z-up: p_lab = A·(R·b + t).
        let turn = |p: [f64; 3]| [p[0], -p[2], p[1]];
        let apply = |q: [f64; 4], t: [f64; 3], b: [f64; 3]| {
            let r = nalgebra::UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(
                q[0], q[1], q[2], q[3],
            ));
            let v = r * nalgebra::Vector3::from(b) + nalgebra::Vector3::from(t);
            [v.x, v.y, v.z]
        };
        for body_point in [[0.1, 0.0, 0.0], [0.0, 0.05, -0.02], [0.3, -0.2, 0.1]] {
            let want = turn(apply(pz.q_wxyz, pz.position_m, body_point));
            let got = apply(py.q_wxyz, py.position_m, turn(body_point));
            assert!(
                (0..3).all(|k| (want[k] - got[k]).abs() < 1e-12),
                "{want:?} {got:?}"
            );
        }
        assert_eq!(py.mean_error_m, pz.mean_error_m);
    }

    #[test]
    fn an_export_without_assets_is_an_error_saying_how_to_export() {
        let text = "Format Version,1.23,Take Name,test,Export Frame Rate,360.000000,Length Units,Millimeters\n\n\
,Type\n,Name\n,ID\n,\nFrame,Time (Seconds)\n0,0.000000\n1,0.003000\n";
        let e = parse(text, Path::new("none.csv"), MotiveUp::Y)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("none.csv")
                && e.contains("no marker or rigid-body data")
                && e.contains("Markers"),
            "{e}"
        );
    }

    #[test]
    fn euler_rotations_are_missing_with_a_warning() {
        let text = "Format Version,1.23,Export Frame Rate,100,Rotation Type,XYZ,Length Units,Meters\n\n\
,Type,Rigid Body,Rigid Body,Rigid Body,Rigid Body,Rigid Body,Rigid Body,Rigid Body\n\
,Name,Hand,Hand,Hand,Hand,Hand,Hand,Hand\n,ID,1,1,1,1,1,1,1\n\
,,Rotation,Rotation,Rotation,Position,Position,Position,Mean Marker Error\n\
Frame,Time (Seconds),X,Y,Z,X,Y,Z,\n0,0,10,20,30,0.1,0.2,0.3,0.001\n";
        let r = parse(text, Path::new("e.csv"), MotiveUp::Z).unwrap();
        assert!(r.labels.is_empty(), "a body and no markers still reads");
        let p = r.rigid_bodies.as_ref().unwrap().pose(0, 0);
        assert!(p.q_wxyz.iter().all(|v| v.is_nan()));
        assert_eq!((p.position_m, p.mean_error_m), ([0.1, 0.2, 0.3], 0.001));
        assert!(
            r.warnings
                .iter()
                .any(|w| w.contains("XYZ") && w.contains("Hand")),
            "{:?}",
            r.warnings
        );
    }

    #[test]
    fn quoted_header_cells_keep_their_commas() {
        assert_eq!(
            split_quoted(",,\"a,b\",\"say \"\"hi\"\"\", c \r"),
            ["", "", "a,b", "say \"hi\"", "c"]
        );
    }

    /// A Motive 3.x-style export: `Parent` row, a `TimeCode` column, rigid-body rotation,
    /// position, mean marker error, rigid-body markers with marker quality, labelled and
    /// unlabelled markers, centimetres, trailing empty cells, CRLF line ends.
    const MOTIVE3: &str = "Format Version,1.25,Take Name,T3,Take Notes,,Capture Frame Rate,240.000000,Export Frame Rate,120.000000,Capture Start Time,2026-01-01 01.02.03.456 PM,Total Frames in Take,4,Total Exported Frames,2,Rotation Type,Quaternion,Length Units,Centimeters,Coordinate Space,Global\r\n\
\r\n\
,Type,,Rigid Body,Rigid Body,Rigid Body,Rigid Body,Rigid Body,Rigid Body,Rigid Body,Rigid Body,Rigid Body Marker,Rigid Body Marker,Rigid Body Marker,Rigid Body Marker,Marker,Marker,Marker,Marker,Marker,Marker\r\n\
,Name,,Cuff,Cuff,Cuff,Cuff,Cuff,Cuff,Cuff,Cuff,Cuff:Marker1,Cuff:Marker1,Cuff:Marker1,Cuff:Marker1,Arm:RELB,Arm:RELB,Arm:RELB,Unlabeled 1002,Unlabeled 1002,Unlabeled 1002\r\n\
,ID,,1,1,1,1,1,1,1,1,2,2,2,2,3,3,3,4,4,4\r\n\
,Parent,,,,,,,,,,,,,,,,,,,\r\n\
,,,Rotation,Rotation,Rotation,Rotation,Position,Position,Position,Mean Marker Error,Position,Position,Position,Marker Quality,Position,Position,Position,Position,Position,Position\r\n\
Frame,Time (Seconds),TimeCode,X,Y,Z,W,X,Y,Z,,X,Y,Z,,X,Y,Z,X,Y,Z,,,\r\n\
10,0.000000,13:00:00:00.00,0,0,0,1,1,2,3,0.01,4,5,6,1.0,10,20,30,7,8,9,,,\r\n\
11,0.008333,13:00:00:00.01,0,0,0,1,1,2,3,0.01,4,5,6,1.0,,,,7.5,8.5,9.5,,,\r\n";

    #[test]
    fn motive3_export_with_timecode_parent_row_and_rigid_bodies() {
        let r = parse(MOTIVE3, Path::new("take3.csv"), MotiveUp::Y).unwrap();
        // Markers are the `Marker` position triples: no rigid-body centre, no rigid-body
        // marker; the body is in its own table.
        assert_eq!(r.labels, ["RELB", "Unlabeled 1002"]);
        let b = r.rigid_bodies.as_ref().unwrap();
        assert_eq!(b.names, ["Cuff"]);
        let cuff = b.pose(1, 0);
        assert_eq!(cuff.q_wxyz, [1.0, 0.0, 0.0, 0.0]);
        assert_eq!(cuff.position_m, [0.01, -0.03, 0.02]);
        assert!((cuff.mean_error_m - 1e-4).abs() < 1e-15, "cm → m");
        assert_eq!(r.rate_hz, 120.0);
        assert_eq!(r.first_frame, 10);
        assert_eq!(r.n_frames, 2);
        assert_eq!(r.original_units, "Centimeters");
        let p = r.position(0, 0).unwrap();
        assert!((p[0] - 0.10).abs() < 1e-12 && (p[1] + 0.30).abs() < 1e-12);
        assert!((p[2] - 0.20).abs() < 1e-12);
        assert_eq!(r.position(1, 0), None, "empty cells are a gap");
        let u = r.position(1, 1).unwrap();
        assert!((u[0] - 0.075).abs() < 1e-12 && (u[1] + 0.095).abs() < 1e-12);
        assert_eq!(
            r.extra.get("motive_format_version").map(String::as_str),
            Some("1.25")
        );
    }

    #[test]
    fn z_up_exports_keep_their_axes() {
        let r = parse(SMALL, Path::new("take.csv"), MotiveUp::Z).unwrap();
        assert_eq!(r.position(0, 0).unwrap(), [0.010, 0.020, 0.030]);
        assert_eq!(
            r.extra.get("axis_change").map(String::as_str),
            Some(MotiveUp::Z.axis_change())
        );
        let y = parse(SMALL, Path::new("take.csv"), MotiveUp::Y).unwrap();
        assert_eq!(
            y.extra.get("axis_change").map(String::as_str),
            Some(MotiveUp::Y.axis_change())
        );
    }
}
