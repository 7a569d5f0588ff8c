//! Format detection by content (not by extension) and the one entry point that reads any
//! supported mocap file into a [`Recording`].
//!
//! Rules, in order (the first bytes decide; the extension is only used in error messages).
//! Bytes are numbered from 1 as in the C3D specification:
//! - Not a recording: the file starts with the signature of another common format
//!   ([`FOREIGN_SIGNATURES`]: PNG, PDF, ZIP, Parquet, …). PNG and PDF have `0x50` (`P`) at
//!   byte 2, where a C3D has its key, so the key alone does not tell them apart.
//! - C3D: byte 2 is `0x50` (the C3D key; byte 1 is the parameter section's block number) and
//!   the first bytes are not plain text. A file too short for its header or parameter
//!   section is still a C3D: the reader reports it truncated, with the byte offsets.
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

/// File signatures (magic bytes at byte 1) of common formats that are not mocap recordings,
/// with what they are: such a file is refused naming its format.
pub const FOREIGN_SIGNATURES: [(&[u8], &str); 12] = [
    (b"\x89PNG\r\n\x1a\n", "a PNG image"),
    (b"%PDF-", "a PDF document"),
    (b"PK\x03\x04", "a ZIP archive (or .xlsx, .docx, .npz)"),
    (
        b"PAR1",
        "a Parquet file (`freexo angles` reads marker Parquet files)",
    ),
    (b"\x1f\x8b", "a gzip file"),
    (b"\xff\xd8\xff", "a JPEG image"),
    (b"GIF8", "a GIF image"),
    (
        b"\x89HDF\r\n\x1a\n",
        "an HDF5 file (e.g. a MATLAB v7.3 MAT-file)",
    ),
    (b"MATLAB 5.0 MAT-file", "a MATLAB MAT-file"),
    (b"\x7fELF", "an ELF executable"),
    (b"SQLite format 3\0", "an SQLite database"),
    (b"RIFF", "a RIFF file (WAV, AVI)"),
];

/// The signature and name of the foreign format `bytes` start with, if any
/// ([`FOREIGN_SIGNATURES`]).
pub fn foreign_format(bytes: &[u8]) -> Option<(&'static [u8], &'static str)> {
    FOREIGN_SIGNATURES
        .into_iter()
        .find(|(sig, _)| bytes.starts_with(sig))
}

/// The C3D key: byte 2 (1-based) of a C3D file.
pub const C3D_KEY: u8 = 0x50;

/// True when the first bytes (up to 16) are plain ASCII text (printable, tab, CR, LF): a
/// C3D header is binary (its point count, frame numbers and scale hold zero bytes and
/// non-ASCII ones), so a text file with a `P` second (`SPAM…`) is not taken for one.
fn starts_as_text(bytes: &[u8]) -> bool {
    bytes
        .iter()
        .take(16)
        .all(|&b| matches!(b, b'\t' | b'\n' | b'\r' | 0x20..=0x7e))
}

/// Detects the format of a file from its first bytes; `None` when none matches.
pub fn detect(bytes: &[u8]) -> Option<SourceFormat> {
    if foreign_format(bytes).is_some() {
        return None;
    }
    if bytes.len() >= 2 && bytes[1] == C3D_KEY && !starts_as_text(bytes) {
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
    let format = detect(bytes).ok_or_else(|| unrecognised(bytes, path))?;
    let mut rec = if format == SourceFormat::C3d {
        c3d::parse(bytes, path)?
    } else {
        parse_text(bytes, path, format, opts)?
    };
    rec.make_labels_unique();
    Ok(rec)
}

/// What a file that is no supported recording gets: its first bytes, escaped
/// ([`crate::error::shown_bytes`]), and which byte or signature rules it out.
pub(crate) fn unrecognised(bytes: &[u8], path: &Path) -> Error {
    const FORMATS: &str = "C3D, Vicon Nexus CSV, TRC, Motive CSV, Qualisys TSV";
    let reason = if let Some((sig, what)) = foreign_format(bytes) {
        format!(
            "not a mocap recording: bytes 1–{} are the signature of {what} (freexo reads {FORMATS})",
            sig.len()
        )
    } else if bytes.is_empty() {
        format!("the file is empty: not a recognised mocap format ({FORMATS})")
    } else {
        let c3d_named = path
            .extension()
            .is_some_and(|e| e.eq_ignore_ascii_case("c3d"));
        let c3d = match bytes.get(1) {
            None => "it has 1 byte".to_string(),
            Some(&b) if b != C3D_KEY => format!(
                "byte 2 is {}, a C3D has {} there (byte 1 is its parameter section's block number)",
                crate::error::shown_byte(b),
                crate::error::shown_byte(C3D_KEY)
            ),
            Some(_) => "its first bytes are text, a C3D header is binary".to_string(),
        };
        if c3d_named {
            format!(
                "not a C3D: {c3d}; nor any other recognised mocap format ({FORMATS}: see the first line of each)"
            )
        } else {
            format!("not a recognised mocap format ({FORMATS}); not a C3D: {c3d}")
        }
    };
    Error::Malformed {
        path: path.to_path_buf(),
        field: "file content".into(),
        value: crate::error::shown_bytes(bytes),
        reason,
    }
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
        // Truncated, it is still a C3D (the reader says so, with the offsets).
        assert_eq!(detect(&c3d[..300]), Some(SourceFormat::C3d));
        assert_eq!(detect(b"hello"), None);
        assert_eq!(detect(b""), None);
        // A P second, but text, or a PNG/PDF: not a C3D.
        assert_eq!(detect(b"SPAM and more text\n"), None);
        assert_eq!(detect(b"\x89PNG\r\n\x1a\n\0\0\0\rIHDR"), None);
        assert_eq!(detect(b"%PDF-1.7\n%\xe2\xe3\xcf\xd3"), None);
    }

    #[test]
    fn unknown_content_is_a_clear_error() {
        let e = parse_bytes(b"\x00\x01garbage", Path::new("x.c3d")).unwrap_err();
        assert_eq!(
            e.to_string(),
            "x.c3d: field `file content` = \"\\0\\x01garbage\": not a C3D: byte 2 is 0x01, a C3D \
             has 0x50 ('P') there (byte 1 is its parameter section's block number); nor any \
             other recognised mocap format (C3D, Vicon Nexus CSV, TRC, Motive CSV, Qualisys \
             TSV: see the first line of each)"
        );
        let e = parse_bytes(b"\x00\x01garbage", Path::new("x.bin")).unwrap_err();
        assert!(
            e.to_string().contains("not a recognised mocap format"),
            "{e}"
        );
        // A PNG renamed .c3d: its signature rules it out; at most 16 bytes, escaped.
        let mut png = b"\x89PNG\r\n\x1a\n\0\0\0\rIHDR\0\0\x01\0".to_vec();
        png.extend(std::iter::repeat_n(0xffu8, 2000));
        let s = parse_bytes(&png, Path::new("photo.c3d"))
            .unwrap_err()
            .to_string();
        assert_eq!(
            s,
            "photo.c3d: field `file content` = \"\\x89PNG\\r\\n\\x1a\\n\\0\\0\\0\\rIHDR\"…: not a \
             mocap recording: bytes 1–8 are the signature of a PNG image (freexo reads C3D, \
             Vicon Nexus CSV, TRC, Motive CSV, Qualisys TSV)"
        );
    }
}
