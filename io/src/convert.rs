//! What `freexo convert` makes of one source file, without the command line: the settings
//! that change an output ([`ConvertSettings`]), the per-file writer options, the marker,
//! analog and rigid-body tables in memory with the exact key-value metadata the command writes, and the Hive
//! partition values of `--partition`.
//!
//! `freexo convert` (`freexo_pipeline::commands::convert`) writes these tables to Parquet; the Python
//! binding (`freexo.read`, `freexo.read_analog`) and the Spark and Ray map steps return them as
//! Arrow. One function each, so a table read from Python equals the command's file (schema,
//! rows and metadata).
//!
//! ```no_run
//! use freexo_io::convert::{self, ConvertSettings};
//! # fn main() -> freexo_io::Result<()> {
//! let bytes = std::fs::read("trial.c3d").unwrap();
//! let settings = ConvertSettings::default();
//! let src = convert::parse_source(&bytes, "trial.c3d".as_ref(), &settings)?;
//! let (schema, batches) = convert::markers_table(&src)?;
//! assert_eq!(schema.metadata()["freexo.format"], "c3d");
//! # let _ = batches; Ok(()) }
//! ```

use crate::parquet_io::{self, WriteOptions};
use crate::presets::Preset;
use crate::sniff::{self, ReadOptions};
use crate::text::motive::MotiveUp;
use crate::{Recording, Result, batch, schema};
use arrow_array::RecordBatch;
use arrow_schema::{Schema, SchemaRef};
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// The `freexo convert` options that change an output: the Motive up axis and the marker
/// preset (`--motive-up`, `--markers`). Recorded as JSON under
/// [`schema::keys::CONVERT_SETTINGS`] ([`ConvertSettings::json`]).
#[derive(Debug, Clone, Default)]
pub struct ConvertSettings {
    /// Up axis of Motive CSV exports.
    pub motive_up: MotiveUp,
    /// The marker preset resolved against every recording, if any.
    pub preset: Option<Preset>,
}

impl ConvertSettings {
    /// Settings from the option values; `markers` is a built-in preset name or a TOML file
    /// (errors name the file).
    pub fn new(motive_up: MotiveUp, markers: Option<&str>) -> Result<Self> {
        Ok(Self {
            motive_up,
            preset: markers.map(Preset::from_spec).transpose()?,
        })
    }

    /// The settings as the JSON recorded under [`schema::keys::CONVERT_SETTINGS`] and
    /// compared by the resumability check.
    pub fn json(&self) -> String {
        serde_json::json!({
            "motive_up": self.motive_up,
            "preset": self.preset,
        })
        .to_string()
    }

    /// The reader options these settings imply.
    pub fn read_options(&self) -> ReadOptions {
        ReadOptions::new().motive_up(self.motive_up)
    }

    /// Writer options with the defaults (zstd level 3, no fsync) and these settings recorded.
    pub fn write_options(&self) -> WriteOptions {
        WriteOptions::new().convert_settings(self.json())
    }
}

/// One parsed source file and the writer options of its outputs (source path, sha256,
/// resolved preset and settings filled in).
#[derive(Debug, Clone)]
pub struct Source {
    /// The recording (metres, seconds).
    pub rec: Recording,
    /// Writer options whose metadata describe this source.
    pub write: WriteOptions,
    /// The path as given (error messages and `freexo.source_path`).
    pub path: PathBuf,
}

/// The writer options of one source's outputs: `base` (compression, fsync, settings) plus
/// the source's path and hex sha256 and `preset` resolved against `rec`.
pub fn source_options(
    base: &WriteOptions,
    path: &Path,
    sha256_hex: String,
    preset: Option<&Preset>,
    rec: &Recording,
) -> Result<WriteOptions> {
    Ok(base
        .clone()
        .source(path.display().to_string(), sha256_hex)
        .preset(preset.map(|p| p.resolve(rec, path)).transpose()?))
}

/// Parses one source file held in memory, whatever its format, as `freexo convert` does;
/// `path` names it in errors and in the metadata (and gives the trial name its stem).
///
/// Errors: [`crate::Error::Malformed`] naming the file, the field and the value.
pub fn parse_source(bytes: &[u8], path: &Path, settings: &ConvertSettings) -> Result<Source> {
    let rec = sniff::parse_bytes_with(bytes, path, &settings.read_options())?;
    let write = source_options(
        &settings.write_options(),
        path,
        batch::sha256_hex(bytes),
        settings.preset.as_ref(),
        &rec,
    )?;
    Ok(Source {
        rec,
        write,
        path: path.to_path_buf(),
    })
}

/// `schema` with the key-value metadata `kv` as its schema metadata.
fn with_metadata(schema: SchemaRef, kv: Vec<parquet::file::metadata::KeyValue>) -> SchemaRef {
    Arc::new(Schema::clone(&schema).with_metadata(parquet_io::kv_map(&kv)))
}

/// The long marker table of a source ([`schema::markers`]) as `freexo convert` writes it:
/// the schema carries the file's key-value metadata ([`parquet_io::markers_metadata`]) and
/// the batches are those the writer gets ([`parquet_io::marker_batches`]).
pub fn markers_table(src: &Source) -> Result<(SchemaRef, Vec<RecordBatch>)> {
    let schema = with_metadata(
        schema::markers(),
        parquet_io::markers_metadata(&src.rec, &src.write),
    );
    let batches = parquet_io::marker_batches(&src.rec, &src.path)?
        .map(|b| b.and_then(|b| with_schema(b, &schema, &src.path)))
        .collect::<Result<_>>()?;
    Ok((schema, batches))
}

/// The long analog table of a source ([`schema::analog`]) as `freexo convert` writes it to
/// `<trial>.analog.parquet`; `None` when the source has no analog channel (the command then
/// writes no analog file).
pub fn analog_table(src: &Source) -> Result<Option<(SchemaRef, Vec<RecordBatch>)>> {
    let parts = parquet_io::analog_parts(&src.rec, &src.write, &src.path)?;
    in_memory(schema::analog(), parts, &src.path)
}

/// The long rigid-body table of a source ([`schema::rigid_bodies`]) as `freexo convert`
/// writes it to `<trial>.rigid_bodies.parquet`; `None` when the source has no rigid body
/// (the command then writes no such file).
pub fn rigid_bodies_table(src: &Source) -> Result<Option<(SchemaRef, Vec<RecordBatch>)>> {
    let parts = parquet_io::rigid_bodies_parts(&src.rec, &src.write, &src.path)?;
    in_memory(schema::rigid_bodies(), parts, &src.path)
}

/// A writer's `(key-value metadata, batches)` as the table in memory: `schema` carrying the
/// metadata, and the batches with that schema.
fn in_memory(
    schema: SchemaRef,
    parts: Option<(
        Vec<parquet::file::metadata::KeyValue>,
        impl Iterator<Item = Result<RecordBatch>>,
    )>,
    path: &Path,
) -> Result<Option<(SchemaRef, Vec<RecordBatch>)>> {
    let Some((kv, batches)) = parts else {
        return Ok(None);
    };
    let schema = with_metadata(schema, kv);
    let batches = batches
        .map(|b| b.and_then(|b| with_schema(b, &schema, path)))
        .collect::<Result<_>>()?;
    Ok(Some((schema, batches)))
}

fn with_schema(b: RecordBatch, schema: &SchemaRef, path: &Path) -> Result<RecordBatch> {
    b.with_schema(schema.clone())
        .map_err(|e| parquet_io::pq_err(path, e))
}

/// A Hive partition value safe for a folder name (`freexo convert --partition`): trimmed,
/// `unknown` when empty or absent, `/ \ = : NUL` replaced by `_`.
pub fn partition_value(v: Option<&str>) -> String {
    let v = v
        .map(str::trim)
        .filter(|v| !v.is_empty())
        .unwrap_or("unknown");
    v.chars()
        .map(|c| {
            if matches!(c, '/' | '\\' | '=' | ':' | '\0') {
                '_'
            } else {
                c
            }
        })
        .collect()
}

/// The `subject=<s>/trial=<t>` folder of a recording (values by [`partition_value`]).
pub fn partition_dir(rec: &Recording) -> PathBuf {
    PathBuf::from(format!(
        "subject={}",
        partition_value(rec.subject.as_deref())
    ))
    .join(format!("trial={}", partition_value(rec.trial.as_deref())))
}

/// True for content whose first bytes (up to 4 KiB) look like a supported mocap format:
/// what decides whether `freexo convert` takes a file as an input.
pub fn is_mocap(bytes: &[u8]) -> bool {
    sniff::detect(&bytes[..bytes.len().min(4096)]).is_some()
}

/// True for a file whose first bytes look like a supported mocap format ([`is_mocap`] of
/// its first 4 KiB).
pub fn looks_like_mocap(path: &Path) -> bool {
    use std::io::Read;
    let mut head = [0u8; 4096];
    let Ok(mut f) = std::fs::File::open(path) else {
        return false;
    };
    let mut n = 0;
    while n < head.len() {
        match f.read(&mut head[n..]) {
            Ok(0) => break,
            Ok(k) => n += k,
            Err(_) => return false,
        }
    }
    // A C3D shorter than its header is still one (and is reported truncated).
    is_mocap(&head[..n])
}
