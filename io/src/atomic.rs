//! Atomic file writing: every file the pipeline writes goes through [`write_atomic`] (or
//! [`write_atomic_sync`] for durability), so that an error or a killed process never leaves a
//! partial file under the output's name.
//!
//! Below every writer (Parquet, C3D, JSON, figures) and the batch engine, which re-exports
//! these functions as `batch::write_atomic*` (their path before issue 33).

use std::io::{BufWriter, Write};
use std::path::Path;

use crate::{Error, Result};

/// Writes a file atomically: `write` fills a temporary file (`.freexo-*.part`) in the
/// target's folder (created if needed), which is flushed and renamed over `path`. On error
/// (or a kill of the process) no partial file is left under `path`. No `fsync`: see
/// [`write_atomic_sync`].
pub fn write_atomic(
    path: &Path,
    write: impl FnOnce(&mut BufWriter<&mut std::fs::File>) -> Result<()>,
) -> Result<()> {
    write_atomic_sync(path, false, write)
}

/// Writes `bytes` (C3D, CSV, JSON, HTML, SVG…) to `path` atomically (see [`write_atomic`]).
pub fn write_bytes(path: &Path, bytes: &[u8]) -> Result<()> {
    write_atomic(path, |w| {
        w.write_all(bytes).map_err(|source| Error::Io {
            path: path.to_path_buf(),
            source,
        })
    })
}

/// [`write_atomic`], and with `fsync` also durable: the temporary file is synced before the
/// rename and the folder after it, so the new file survives a power loss or an OS crash
/// (without it, such a crash can leave the old file, no file or, on some file systems, an
/// empty one under `path` — never a partial one from a killed process).
pub fn write_atomic_sync(
    path: &Path,
    fsync: bool,
    write: impl FnOnce(&mut BufWriter<&mut std::fs::File>) -> Result<()>,
) -> Result<()> {
    let io = |source| Error::Io {
        path: path.to_path_buf(),
        source,
    };
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    std::fs::create_dir_all(dir).map_err(io)?;
    let mut tmp = tempfile::Builder::new()
        .prefix(".freexo-")
        .suffix(".part")
        .tempfile_in(dir)
        .map_err(io)?;
    {
        let mut w = BufWriter::new(tmp.as_file_mut());
        write(&mut w)?;
        w.flush().map_err(io)?;
    }
    if fsync {
        tmp.as_file().sync_all().map_err(io)?;
    }
    tmp.persist(path).map_err(|e| io(e.error))?;
    if fsync {
        std::fs::File::open(dir)
            .and_then(|d| d.sync_all())
            .map_err(io)?;
    }
    Ok(())
}
