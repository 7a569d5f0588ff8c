//! Format detection by content (not by extension) and the one entry point that reads any
//! supported mocap file into a [`Recording`].
//!
//! Rules, in order (the first bytes decide; the extension is only used in error messages):
//! - C3D: byte 1 of the header is `0x50` (the C3D key) and byte 0 points at a block ≥ 1.
//! - Text (after an optional UTF-8 BOM), by the first non-blank line:
//!   `PathFileType…` → TRC; `Format Version,…` → Motive CSV; `NO_OF_FRAMES…` (or
//!   `FILE_VERSION…` followed by a `NO_OF_FRAMES` line, QTM's export format 2.0.0) → Qualisys TSV;
//!   a Nexus section name (`Trajectories`, `Devices`, `Model Outputs`, `Joints`, `Segments`)
//!   alone on its line (trailing commas allowed) → Vicon Nexus CSV.

use crate::recording::SourceFormat;
use crate::text::motive::MotiveUp;
use crate::text::{self, motive, nexus_csv, qtm, trc};
use crate::{Error, Recording, Result, c3d};
use std::path::Path;

/// Section names that open a Vicon Nexus CSV export.
const NEXUS_SECTIONS: [&str; 5] = [
    "Trajectories",
    "Devices",
    "Model Outputs",
    "Joints",
    "Segments",
];

/// Detects the format of a file from its first bytes; `None` when none matches.
pub fn detect(bytes: &[u8]) -> Option<SourceFormat> {
    if bytes.len() >= 512 && bytes[1] == 0x50 && bytes[0] >= 1 {
        return Some(SourceFormat::C3d);
    }
    let body = bytes.strip_prefix(text::UTF8_BOM).unwrap_or(bytes);
    let head = &body[..body.len().min(4096)];
    let head = String::from_utf8_lossy(head);
    let first = head.lines().map(str::trim).find(|l| !l.is_empty())?;
    if first.starts_with("PathFileType") {
        Some(SourceFormat::Trc)
    } else if first.starts_with("Format Version,") {
        Some(SourceFormat::MotiveCsv)
    } else if first.starts_with("NO_OF_FRAMES")
        || (first.starts_with("FILE_VERSION")
            && head.lines().any(|l| l.trim().starts_with("NO_OF_FRAMES")))
    {
        Some(SourceFormat::QualisysTsv)
    } else if NEXUS_SECTIONS.contains(&first.trim_end_matches(',').trim()) {
        Some(SourceFormat::NexusCsv)
    } else {
        None
    }
}

/// Checks that `bytes` are in the format named `format` (`c3d`, `nexus_csv`, `trc`,
/// `motive_csv`, `qualisys_tsv`: the names of [`crate::schema::keys::FORMAT`]). The format
/// is always detected by content; this only turns a mismatch into an error naming the file,
/// the expected and the detected format.
pub fn expect_format(bytes: &[u8], path: &Path, format: &str) -> Result<()> {
    let bad = |reason: String| Error::Malformed {
        path: path.to_path_buf(),
        field: "format".into(),
        value: format.into(),
        reason,
    };
    let want: SourceFormat = serde_json::from_value(serde_json::Value::String(format.into()))
        .map_err(|_| bad("expected one of c3d, nexus_csv, trc, motive_csv, qualisys_tsv".into()))?;
    match detect(bytes) {
        Some(got) if got == want => Ok(()),
        got => Err(bad(format!(
            "the content is {}",
            got.and_then(|g| serde_json::to_value(g).ok())
                .and_then(|v| v.as_str().map(str::to_owned))
                .unwrap_or_else(|| "not a recognised mocap format".into())
        ))),
    }
}

/// Options of the readers that a file cannot answer itself (builder style; the defaults
/// read every format as its vendor's default export).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct ReadOptions {
    motive_up: MotiveUp,
}

impl ReadOptions {
    /// The defaults (Motive exports are Y-up).
    pub fn new() -> Self {
        Self::default()
    }

    /// The up axis of Motive CSV exports (the header does not record it).
    pub fn motive_up(mut self, up: MotiveUp) -> Self {
        self.motive_up = up;
        self
    }
}

/// Parses a whole mocap file held in memory, whatever its format, with the default
/// [`ReadOptions`]; see [`parse_bytes_with`].
pub fn parse_bytes(bytes: &[u8], path: &Path) -> Result<Recording> {
    parse_bytes_with(bytes, path, &ReadOptions::default())
}

/// Parses a whole mocap file held in memory, whatever its format. `path` is used for error
/// messages and the trial name (its stem). Never panics on any input.
///
/// Errors: [`Error::Malformed`] naming the file when the format is not recognised or the
/// content is invalid for the detected format.
///
/// Marker labels of the result are unique ([`Recording::make_labels_unique`]).
pub fn parse_bytes_with(bytes: &[u8], path: &Path, opts: &ReadOptions) -> Result<Recording> {
    let format = detect(bytes).ok_or_else(|| {
        let shown: String = String::from_utf8_lossy(&bytes[..bytes.len().min(24)])
            .chars()
            .map(|c| if c.is_control() { '·' } else { c })
            .collect();
        Error::Malformed {
            path: path.to_path_buf(),
            field: "file content".into(),
            value: shown,
            reason: "not a recognised mocap format (C3D, Vicon Nexus CSV, TRC, Motive CSV, \
                     Qualisys TSV)"
                .into(),
        }
    })?;
    let mut rec = if format == SourceFormat::C3d {
        c3d::parse(bytes, path)?
    } else {
        parse_text(bytes, path, format, opts)?
    };
    rec.make_labels_unique();
    Ok(rec)
}

/// The text formats' half of [`parse_bytes_with`].
fn parse_text(
    bytes: &[u8],
    path: &Path,
    format: SourceFormat,
    opts: &ReadOptions,
) -> Result<Recording> {
    let (text, lossy) = text::decode(bytes);
    let mut rec = match format {
        SourceFormat::NexusCsv => nexus_csv::parse(&text, path),
        SourceFormat::Trc => trc::parse(&text, path),
        SourceFormat::MotiveCsv => motive::parse(&text, path, opts.motive_up),
        SourceFormat::QualisysTsv => qtm::parse(&text, path),
        _ => unreachable!("detect returns text formats only here"),
    }?;
    if lossy {
        rec.warnings
            .push("file is not valid UTF-8; invalid bytes replaced by U+FFFD".into());
    }
    Ok(rec)
}

/// Reads a mocap file from disk and parses it with [`parse_bytes`] (default options).
pub fn read(path: &Path) -> Result<Recording> {
    read_with(path, &ReadOptions::default())
}

/// Reads a mocap file from disk and parses it with [`parse_bytes_with`].
pub fn read_with(path: &Path, opts: &ReadOptions) -> Result<Recording> {
    let bytes = std::fs::read(path).map_err(|source| Error::Io {
        path: path.to_path_buf(),
        source,
    })?;
    parse_bytes_with(&bytes, path, opts)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn detects_each_format_by_content() {
        assert_eq!(
            detect(b"\xEF\xBB\xBFTrajectories\n100\n"),
            Some(SourceFormat::NexusCsv)
        );
        assert_eq!(detect(b"Devices,,,\n1000\n"), Some(SourceFormat::NexusCsv));
        assert_eq!(detect(b"PathFileType\t4\n"), Some(SourceFormat::Trc));
        assert_eq!(
            detect(b"Format Version,1.23,Take"),
            Some(SourceFormat::MotiveCsv)
        );
        assert_eq!(
            detect(b"NO_OF_FRAMES\t10\n"),
            Some(SourceFormat::QualisysTsv)
        );
        assert_eq!(
            detect(b"FILE_VERSION\t2.0.0\nNO_OF_FRAMES\t10\n"),
            Some(SourceFormat::QualisysTsv)
        );
        assert_eq!(detect(b"FILE_VERSION\t2.0.0\nSOMETHING_ELSE\t1\n"), None);
        let mut c3d = vec![0u8; 512];
        c3d[0] = 2;
        c3d[1] = 0x50;
        assert_eq!(detect(&c3d), Some(SourceFormat::C3d));
        assert_eq!(detect(b"hello"), None);
        assert_eq!(detect(b""), None);
    }

    #[test]
    fn unknown_content_is_a_clear_error() {
        let e = parse_bytes(b"\x00\x01garbage", Path::new("x.c3d")).unwrap_err();
        let s = e.to_string();
        assert!(
            s.contains("x.c3d") && s.contains("not a recognised mocap format"),
            "{s}"
        );
    }
}
