//! The library's one error type. Every variant names the file, the field and the value.

use std::path::PathBuf;

/// Result alias for `freexo-pipeline`.
pub type Result<T, E = Error> = std::result::Result<T, E>;

/// Every error the pipeline library returns.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// An I/O error on a named file.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The underlying error.
        source: std::io::Error,
    },

    /// A file's content is not what its format requires.
    #[error("{path}: field `{field}` = {value}: {reason}")]
    Malformed {
        /// The file.
        path: PathBuf,
        /// The field, parameter, column or header entry.
        field: String,
        /// The offending value, formatted.
        value: String,
        /// What was expected.
        reason: String,
    },

    // --- readers / writers / parquet / convert (issue 4) ---
    /// A Parquet or Arrow error while writing or reading a named file.
    #[error("{path}: parquet: {message}")]
    Parquet {
        /// The file.
        path: PathBuf,
        /// The Parquet/Arrow error, formatted.
        message: String,
    },

    // --- angles / synth (issue 5) ---
    /// A landmark the angles stage needs is not in the file under any accepted label.
    #[error(
        "{path}: marker role `{role}` not found (tried labels {candidates:?}; the file has \
         {available}; map roles to labels with `--markers isb|plug_in_gait_upper|FILE.toml`)"
    )]
    MissingMarker {
        /// The file.
        path: PathBuf,
        /// The landmark role, e.g. `"IJ"` or `"EL"`.
        role: String,
        /// The labels looked for.
        candidates: Vec<String>,
        /// The file's labels, for the message (at most 20 listed, then a count).
        available: String,
    },
    /// A marker role maps to a label that several points of the source carried (the later
    /// ones were renamed `label~k`): which of them the role means is unknown.
    #[error(
        "{path}: marker role `{role}` maps to label `{label}`, which the source gives to \
         several points: {points} (later duplicates renamed); map the role to one of the \
         renamed labels, or make the source's labels unique"
    )]
    AmbiguousMarker {
        /// The file.
        path: PathBuf,
        /// The landmark role, e.g. `"EL"`.
        role: String,
        /// The label the role resolved to.
        label: String,
        /// The points carrying it, e.g. ``marker 3 (`RKNE`), marker 7 (`RKNE~2`)``.
        points: String,
    },
    /// A trial has no frame where every required landmark is present.
    #[error("{path}: no usable frame ({frames} frames; {reason})")]
    NoUsableFrames {
        /// The file.
        path: PathBuf,
        /// Frames in the trial.
        frames: usize,
        /// What was missing.
        reason: String,
    },

    // --- train / evaluate / ik / report / mcap / demo (issue 6) ---
    /// An error from `freexo-core`, with the file it concerns.
    #[error("{path}: {source}")]
    Core {
        /// The file being processed.
        path: PathBuf,
        /// The core error.
        source: freexo_core::Error,
    },
}

/// How bytes taken from a file appear in a message: at most [`SHOWN_BYTES`] of them, in
/// double quotes, printable ASCII as itself and every other byte escaped (`\x89`, `\r`, `\n`,
/// `\t`, `\0`, `\"`, `\\`), then `…` when the input was longer. Never the raw bytes: a
/// message must not carry control characters or invalid UTF-8 to a terminal or a log.
pub fn shown_bytes(bytes: &[u8]) -> String {
    let mut s = String::from("\"");
    for &b in bytes.iter().take(SHOWN_BYTES) {
        match b {
            b'"' => s.push_str("\\\""),
            b'\\' => s.push_str("\\\\"),
            b'\n' => s.push_str("\\n"),
            b'\r' => s.push_str("\\r"),
            b'\t' => s.push_str("\\t"),
            0 => s.push_str("\\0"),
            0x20..=0x7e => s.push(char::from(b)),
            _ => s.push_str(&format!("\\x{b:02x}")),
        }
    }
    s.push('"');
    if bytes.len() > SHOWN_BYTES {
        s.push('…');
    }
    s
}

/// Bytes of a file [`shown_bytes`] puts in a message, at most.
pub const SHOWN_BYTES: usize = 16;

/// How text taken from a file (a cell, a label, a header value) appears in a message: at
/// most `max_chars` characters, control characters and U+FFFD (a byte that was not UTF-8)
/// escaped as Rust does (`\u{1b}`, `\u{fffd}`), then `…` when it was longer.
pub fn shown_text(text: &str, max_chars: usize) -> String {
    let mut s = String::new();
    for (i, c) in text.chars().enumerate() {
        if i == max_chars {
            s.push('…');
            break;
        }
        if c.is_control() || c == char::REPLACEMENT_CHARACTER {
            s.extend(c.escape_default());
        } else {
            s.push(c);
        }
    }
    s
}

/// A byte as a message shows it: `0x50 ('P')` for printable ASCII, else `0x89`.
pub fn shown_byte(b: u8) -> String {
    if (0x21..=0x7e).contains(&b) {
        format!("0x{b:02x} ('{}')", char::from(b))
    } else {
        format!("0x{b:02x}")
    }
}
