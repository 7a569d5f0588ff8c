//! C3D reader and writer (our own; see the README's "C3D reader and writer" section for why
//! not c3dio/c3d-rs).
//!
//! Reading: header ([`header`]), parameter section at any block ([`params`]), then the 3D and
//! analog data ([`data`]) for Intel, DEC and SGI/MIPS files with int16 or float32 storage.
//! Positions come out in **metres** (the source's `POINT:UNITS` is kept in
//! [`Recording::original_units`]); an invalid sample (negative residual word) is NaN.
//! Writing ([`writer`]): Intel, float32 (or int16) storage, mm or m.
//!
//! Every size taken from the file is bounded by the file length, so no input makes the
//! reader panic or allocate more than a small multiple of the file size.

pub mod codec;
pub mod data;
pub mod header;
pub mod params;
pub mod writer;

pub use codec::Processor;
pub use writer::{Storage, WriteOptions, WriteUnits, to_bytes_with};

use crate::{Error, Recording, Result};
use std::path::Path;

/// The file being read, for error messages.
pub(crate) struct Ctx<'a> {
    pub(crate) path: &'a Path,
}

impl Ctx<'_> {
    pub(crate) fn malformed(
        &self,
        field: impl Into<String>,
        value: impl Into<String>,
        reason: impl Into<String>,
    ) -> Error {
        // Values may hold the file's own text (labels, units): escaped and cut, never raw.
        Error::Malformed {
            path: self.path.to_path_buf(),
            field: field.into(),
            value: crate::error::shown_text(&value.into(), 80),
            reason: reason.into(),
        }
    }
}

/// Parses a whole C3D file held in memory. `path` is used only in error messages and for
/// [`Recording::trial`] (the file stem).
///
/// Errors: [`Error::Malformed`] naming the header word or parameter at fault. Non-fatal
/// oddities (missing POINT:UNITS, truncated data, …) go to [`Recording::warnings`].
pub fn parse(bytes: &[u8], path: &Path) -> Result<Recording> {
    let ctx = Ctx { path };
    let block = header::param_block(&ctx, bytes)?;
    let mut warnings = Vec::new();
    let (params, proc_) = params::parse(&ctx, bytes, block, &mut warnings)?;
    let hdr = header::Header::parse(bytes, proc_);
    data::decode(&ctx, bytes, &hdr, &params, proc_, warnings)
}

/// Parses only the header and the parameter section (no data), e.g. for inspection.
pub fn parse_parameters(bytes: &[u8], path: &Path) -> Result<(header::Header, params::Parameters)> {
    let ctx = Ctx { path };
    let block = header::param_block(&ctx, bytes)?;
    let mut warnings = Vec::new();
    let (params, proc_) = params::parse(&ctx, bytes, block, &mut warnings)?;
    Ok((header::Header::parse(bytes, proc_), params))
}

/// Reads a C3D file from disk.
pub fn read(path: &Path) -> Result<Recording> {
    let bytes = std::fs::read(path).map_err(|source| Error::Io {
        path: path.to_path_buf(),
        source,
    })?;
    parse(&bytes, path)
}

/// Serialises a recording as a C3D file (Intel, float storage, mm). `path` is for errors only.
///
/// See [`to_bytes_with`] for metres and the other options.
pub fn to_bytes(rec: &Recording, path: &Path) -> Result<Vec<u8>> {
    to_bytes_with(rec, path, &WriteOptions::default())
}
