//! Parquet files of the pipeline: the long marker, analog and rigid-body tables (schemas in
//! [`crate::schema`]), zstd-compressed, with the recording's provenance in the file's
//! key-value metadata ([`crate::schema::keys`]).
//!
//! Every Parquet file the pipeline writes (markers, analog, angles, synthetic truth,
//! predictions, IK) goes through one writer here: [`WriteOptions`] builds the writer
//! properties, `write_batches` writes a table's batches atomically, and each table names its
//! dictionary-encoded columns (`*_DICTIONARY_COLUMNS`).
//!
//! ```no_run
//! use freexo_io::parquet_io::{self, WriteOptions};
//! # fn main() -> freexo_io::Result<()> {
//! let rec = freexo_io::sniff::read("trial.c3d".as_ref())?;
//! let opts = WriteOptions::new().zstd_level(3).source("trial.c3d", "ab12…");
//! parquet_io::write_markers(&rec, "out/trial.parquet".as_ref(), &opts)?;
//! let back = parquet_io::read_markers("out/trial.parquet".as_ref())?;
//! assert_eq!(back.labels, rec.labels);
//! # Ok(()) }
//! ```

use crate::atomic::write_atomic_sync;
use crate::presets::ResolvedPreset;
use crate::recording::{Analog, BodyPose, Event, RigidBodies, SourceFormat};
use crate::schema::{self, keys};
use crate::{Error, Recording, Result};
use arrow_array::cast::AsArray;
use arrow_array::types::{Float32Type, Float64Type, Int32Type, UInt32Type};
use arrow_array::{
    Array, ArrayRef, DictionaryArray, Float32Array, Float64Array, Int32Array, RecordBatch,
    StringArray, UInt32Array,
};
use arrow_buffer::NullBuffer;
use arrow_schema::{Schema, SchemaRef};
use parquet::arrow::ArrowWriter;
use parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder;
use parquet::basic::{Compression, ZstdLevel};
use parquet::file::metadata::KeyValue;
use parquet::file::properties::{EnabledStatistics, WriterProperties};
use parquet::schema::types::ColumnPath;
use std::collections::{BTreeMap, HashMap};
use std::io::Write;
use std::path::Path;
use std::sync::Arc;

/// Version string written under [`keys::READER_VERSION`].
pub const READER_VERSION: &str = concat!("freexo-pipeline ", env!("CARGO_PKG_VERSION"));

/// Rows per Arrow batch handed to the Parquet writer (bounds memory on large recordings).
const BATCH_ROWS: usize = 1 << 16;

/// Columns of the marker table that are dictionary-encoded: few distinct values, long runs
/// (RLE on the indices). The coordinates and residuals are written plain: they are nearly all
/// distinct, so a dictionary only costs hashing before the writer falls back (measured: the
/// real C3D set encodes 30 % faster and 22 % smaller than with the writer's default of a
/// dictionary on every column).
pub const MARKER_DICTIONARY_COLUMNS: [&str; 3] = ["frame", "time_s", "marker"];
/// Dictionary-encoded columns of the analog table (see [`MARKER_DICTIONARY_COLUMNS`]).
pub const ANALOG_DICTIONARY_COLUMNS: [&str; 4] = ["sample", "time_s", "channel", "unit"];
/// Dictionary-encoded columns of the rigid-body table (see [`MARKER_DICTIONARY_COLUMNS`]).
pub const RIGID_BODY_DICTIONARY_COLUMNS: [&str; 3] = ["frame", "time_s", "body"];
/// Dictionary-encoded columns of `freexo angles`' per-frame table ([`schema::angles`]): none.
/// It is wide, one row per frame: `frame` and `time_s` are distinct on every row (a
/// dictionary would only add a page and indices: +2 % size, measured with pyarrow on a 60 s
/// table of this shape), the angles are floats and Parquet has no dictionary for the boolean
/// flags.
pub const ANGLES_DICTIONARY_COLUMNS: [&str; 0] = [];
/// Dictionary-encoded columns of `freexo synth`'s truth table ([`schema::synth_truth`]): the
/// repetition number (a few values in long runs); `frame`/`time_s` as in
/// [`ANGLES_DICTIONARY_COLUMNS`].
pub const TRUTH_DICTIONARY_COLUMNS: [&str; 1] = ["repetition"];
/// Dictionary-encoded columns of `freexo evaluate`'s predictions ([`schema::predictions_schema`]):
/// the labels, one value per file (a one-entry dictionary and a run of indices instead of the
/// string on every row).
pub const PREDICTIONS_DICTIONARY_COLUMNS: [&str; 2] = ["trial", "motion"];
/// Dictionary-encoded columns of `freexo ik`'s table ([`schema::ik_schema`]): the labels (see
/// [`PREDICTIONS_DICTIONARY_COLUMNS`]) and the solver (two values in two runs). `frame` and
/// `time_s` stand once per solver only, too few repeats for a dictionary to pay.
pub const IK_DICTIONARY_COLUMNS: [&str; 3] = ["trial", "motion", "solver"];
/// Label columns written without min/max statistics: in the long layout every row group
/// holds every label, so their min/max can never prune a row group, and computing them
/// costs a string comparison per row.
const NO_STATISTICS_COLUMNS: [&str; 4] = ["marker", "channel", "unit", "body"];

/// Options of the Parquet writers (builder style; `WriteOptions::new()` gives the defaults:
/// zstd level 3, row groups of at most 1 Mi rows, no fsync, no source, no preset).
#[derive(Debug, Clone)]
pub struct WriteOptions {
    zstd_level: Option<i32>,
    max_row_group_rows: usize,
    fsync: bool,
    source_path: String,
    source_sha256: String,
    preset: Option<ResolvedPreset>,
    convert_settings: Option<String>,
}

impl Default for WriteOptions {
    fn default() -> Self {
        Self::new()
    }
}

impl WriteOptions {
    /// The defaults.
    pub fn new() -> Self {
        Self {
            zstd_level: Some(3),
            max_row_group_rows: 1 << 20,
            fsync: false,
            source_path: String::new(),
            source_sha256: String::new(),
            preset: None,
            convert_settings: None,
        }
    }

    /// Zstd level, 1 (fast) ..= 22 (small); out-of-range values are clamped.
    pub fn zstd_level(mut self, level: i32) -> Self {
        self.zstd_level = Some(level.clamp(1, 22));
        self
    }

    /// No compression at all (the benchmark uses it to measure zstd's share of the time).
    pub fn uncompressed(mut self) -> Self {
        self.zstd_level = None;
        self
    }

    /// Maximum rows per row group (≥ 1).
    pub fn max_row_group_rows(mut self, rows: usize) -> Self {
        self.max_row_group_rows = rows.max(1);
        self
    }

    /// Also `fsync` each output file (and its folder after the rename) so it survives a power
    /// loss or an OS crash; see [`write_atomic_sync`]. Off by default: the temporary file and
    /// rename alone already guarantee that a killed process leaves no partial file.
    pub fn fsync(mut self, fsync: bool) -> Self {
        self.fsync = fsync;
        self
    }

    /// The conversion settings (JSON) recorded under [`keys::CONVERT_SETTINGS`].
    pub fn convert_settings(mut self, json: impl Into<String>) -> Self {
        self.convert_settings = Some(json.into());
        self
    }

    /// The source file's path and hex sha256, recorded in the metadata.
    pub fn source(mut self, path: impl Into<String>, sha256: impl Into<String>) -> Self {
        self.source_path = path.into();
        self.source_sha256 = sha256.into();
        self
    }

    /// The marker preset resolved against this recording, recorded in the metadata.
    pub fn preset(mut self, preset: Option<ResolvedPreset>) -> Self {
        self.preset = preset;
        self
    }

    /// Writer properties: zstd on every column, a dictionary only on `dictionary_columns`,
    /// the parquet crate's default statistics (per page) except on the label columns
    /// ([`NO_STATISTICS_COLUMNS`]), the given key-value metadata.
    fn properties(&self, kv: Vec<KeyValue>, dictionary_columns: &[&str]) -> WriterProperties {
        let b = WriterProperties::builder()
            .set_compression(self.zstd_level.map_or(Compression::UNCOMPRESSED, |l| {
                Compression::ZSTD(ZstdLevel::try_new(l).unwrap_or_default())
            }))
            .set_max_row_group_row_count(Some(self.max_row_group_rows))
            .set_dictionary_enabled(false)
            .set_key_value_metadata(Some(kv));
        let b = dictionary_columns.iter().fold(b, |b, c| {
            b.set_column_dictionary_enabled(ColumnPath::from(*c), true)
        });
        NO_STATISTICS_COLUMNS
            .iter()
            .fold(b, |b, c| {
                b.set_column_statistics_enabled(ColumnPath::from(*c), EnabledStatistics::None)
            })
            .build()
    }
}

/// [`Error::Parquet`] naming `path`, from any Arrow/Parquet error (or message).
pub fn pq_err(path: &Path, e: impl std::fmt::Display) -> Error {
    Error::Parquet {
        path: path.to_path_buf(),
        message: e.to_string(),
    }
}

fn json<T: serde::Serialize + ?Sized>(v: &T) -> String {
    serde_json::to_string(v).unwrap_or_else(|_| "null".into())
}

/// The file key-value metadata of a recording's marker file.
pub fn markers_metadata(rec: &Recording, opts: &WriteOptions) -> Vec<KeyValue> {
    let format = serde_json::to_value(rec.format)
        .ok()
        .and_then(|v| v.as_str().map(str::to_owned))
        .unwrap_or_default();
    let mut kv = vec![
        (keys::SOURCE_PATH, opts.source_path.clone()),
        (keys::SOURCE_SHA256, opts.source_sha256.clone()),
        (keys::FORMAT, format),
        (keys::ORIGINAL_UNITS, rec.original_units.clone()),
        (keys::RATE_HZ, rec.rate_hz.to_string()),
        (keys::FIRST_FRAME, rec.first_frame.to_string()),
        (keys::N_FRAMES, rec.n_frames.to_string()),
        (keys::SUBJECT, rec.subject.clone().unwrap_or_default()),
        (keys::TRIAL, rec.trial.clone().unwrap_or_default()),
        (keys::MARKER_LABELS, json(&rec.labels)),
        (keys::EVENTS, json(&rec.events)),
        (keys::WARNINGS, json(&rec.warnings)),
        (keys::EXTRA, json(&rec.extra)),
        (keys::READER_VERSION, READER_VERSION.to_string()),
    ];
    if let Some(p) = &opts.preset {
        kv.push((keys::PRESET, json(p)));
    }
    if let Some(s) = &opts.convert_settings {
        kv.push((keys::CONVERT_SETTINGS, s.clone()));
    }
    key_values(kv)
}

/// A validity buffer from per-row flags; `None` when every row is valid (the column then
/// carries no null bitmap for the writer to scan).
fn validity(valid: impl Iterator<Item = bool>) -> Option<NullBuffer> {
    Some(NullBuffer::from_iter(valid)).filter(|b| b.null_count() > 0)
}

/// Builds the marker table rows of frames `f0..f1` as one batch (bulk columns: value
/// buffers plus one validity buffer, no per-row `Option`s).
fn markers_batch(rec: &Recording, f0: usize, f1: usize, labels: &ArrayRef) -> Result<RecordBatch> {
    let n = rec.n_markers();
    let rows = (f1 - f0) * n;
    let frame: Vec<u32> = (f0..f1)
        .flat_map(|f| std::iter::repeat_n(rec.frame_number(f), n))
        .collect();
    let time: Vec<f64> = (f0..f1)
        .flat_map(|f| std::iter::repeat_n(rec.time_s(f), n))
        .collect();
    let key: Vec<i32> = (0..f1 - f0).flat_map(|_| 0..n as i32).collect();
    let samples = &rec.positions_m[f0 * n..f1 * n];
    let valid = |p: &[f64; 3]| p.iter().all(|c| c.is_finite());
    let nulls = validity(samples.iter().map(valid));
    let coord = |k: usize| -> ArrayRef {
        let values: Vec<f64> = samples.iter().map(|p| p[k]).collect();
        Arc::new(Float64Array::new(values.into(), nulls.clone()))
    };
    let residual: ArrayRef = match &rec.residuals {
        Some(r) => {
            let r = &r[f0 * n..f1 * n];
            let ok = validity(
                r.iter()
                    .zip(samples)
                    .map(|(r, p)| valid(p) && r.is_finite()),
            );
            Arc::new(Float32Array::new(r.to_vec().into(), ok))
        }
        None => Arc::new(Float32Array::new_null(rows)),
    };
    let marker = DictionaryArray::<Int32Type>::try_new(Int32Array::from(key), labels.clone())
        .map_err(|e| pq_err(Path::new("<batch>"), e))?;
    RecordBatch::try_new(
        schema::markers(),
        vec![
            Arc::new(UInt32Array::from(frame)),
            Arc::new(Float64Array::from(time)),
            Arc::new(marker),
            coord(0),
            coord(1),
            coord(2),
            residual,
        ],
    )
    .map_err(|e| pq_err(Path::new("<batch>"), e))
}

/// The long marker table of `rec` as Arrow record batches of whole frames, about
/// 64 Ki rows each ([`schema::markers`]); what [`write_markers_to`] writes.
///
/// Errors when `rec.positions_m` (or `rec.residuals`) does not hold
/// `n_frames × n_markers` samples, or when a label repeats (every frame would then hold two
/// rows of one marker: `(frame, marker)` is the table's key); `path` is for that message.
/// The readers never produce repeated labels ([`Recording::make_labels_unique`]); this is
/// the writer's own check, whoever built the recording.
pub fn marker_batches<'a>(
    rec: &'a Recording,
    path: &'a Path,
) -> Result<impl Iterator<Item = Result<RecordBatch>> + 'a> {
    let n = rec.n_markers();
    let mut seen = std::collections::HashSet::with_capacity(n);
    if let Some((m, label)) = rec
        .labels
        .iter()
        .enumerate()
        .find(|(_, l)| !seen.insert(l.as_str()))
    {
        let first = rec.marker_index(label).unwrap_or_default();
        return Err(Error::Malformed {
            path: path.to_path_buf(),
            field: "marker".into(),
            value: format!("{label:?}"),
            reason: format!(
                "markers {} and {} share this label, so each frame would hold two rows \
                 (frame, marker); nothing written (make the labels unique, e.g. with \
                 Recording::make_labels_unique)",
                first + 1,
                m + 1
            ),
        });
    }
    let expected = rec.n_frames * n;
    let lens = [
        ("positions", Some(rec.positions_m.len())),
        ("residuals", rec.residuals.as_ref().map(Vec::len)),
    ];
    for (field, len) in lens {
        if let Some(len) = len.filter(|&l| l != expected) {
            return Err(Error::Malformed {
                path: path.to_path_buf(),
                field: field.into(),
                value: len.to_string(),
                reason: format!("expected n_frames × n_markers = {expected}"),
            });
        }
    }
    let labels: ArrayRef = Arc::new(StringArray::from_iter_values(rec.labels.iter()));
    let step = (BATCH_ROWS / n.max(1)).max(1);
    Ok((0..rec.n_frames)
        .step_by(step)
        .map(move |f0| markers_batch(rec, f0, (f0 + step).min(rec.n_frames), &labels)))
}

/// What one Parquet table is written with besides the [`WriteOptions`]: the schema of its
/// batches, the file's key-value metadata and the columns that get a dictionary (every other
/// column is written plain).
pub struct TableSpec<'a> {
    /// Schema of every batch.
    pub schema: SchemaRef,
    /// File key-value metadata (Arrow adds its `ARROW:schema` entry).
    pub key_values: Vec<KeyValue>,
    /// Dictionary-encoded columns (the table's `*_DICTIONARY_COLUMNS`).
    pub dictionary_columns: &'a [&'a str],
}

/// Writes `batches` (each of `table.schema`) as one Parquet file to `w` with the
/// [`WriteOptions`]' properties and `table`'s metadata and dictionary columns. `path` is for
/// error messages. The one Parquet writer of the pipeline (the stages of `freexo-study` write through it too); see [`write_batches`] for the atomic
/// file version.
pub fn write_batches_to<W: Write + Send>(
    w: W,
    path: &Path,
    table: TableSpec<'_>,
    batches: impl IntoIterator<Item = Result<RecordBatch>>,
    opts: &WriteOptions,
) -> Result<()> {
    // The key-value metadata go into the footer (what DuckDB's `parquet_kv_metadata` and
    // Spark see) and into the embedded Arrow schema too, which pyarrow and Polars read as the
    // schema's metadata: every reader sees the same `freexo.*` keys.
    let mut meta: HashMap<String, String> = table.schema.metadata().into();
    meta.extend(kv_map(&table.key_values));
    let schema = Arc::new(Schema::clone(&table.schema).with_metadata(meta));
    let props = opts.properties(table.key_values, table.dictionary_columns);
    let mut writer = ArrowWriter::try_new(w, schema, Some(props)).map_err(|e| pq_err(path, e))?;
    for batch in batches {
        writer.write(&batch?).map_err(|e| pq_err(path, e))?;
    }
    writer.close().map_err(|e| pq_err(path, e))?;
    Ok(())
}

/// [`write_batches_to`] a file, atomically: a temporary file in the same folder, then a
/// rename ([`write_atomic_sync`], with `fsync` when the options ask for it). A failing batch
/// leaves no file under `path`.
pub fn write_batches(
    path: &Path,
    table: TableSpec<'_>,
    batches: impl IntoIterator<Item = Result<RecordBatch>>,
    opts: &WriteOptions,
) -> Result<()> {
    write_atomic_sync(path, opts.fsync, |w| {
        write_batches_to(w, path, table, batches, opts)
    })
}

/// Key-value metadata entries as a map (entries without a value are left out): the form of an
/// Arrow schema's metadata and of the readers' lookups.
pub fn kv_map<'a>(kv: impl IntoIterator<Item = &'a KeyValue>) -> HashMap<String, String> {
    kv.into_iter()
        .filter_map(|k| Some((k.key.clone(), k.value.clone()?)))
        .collect()
}

/// Key-value metadata entries from `(key, value)` pairs.
pub fn key_values<'a>(pairs: impl IntoIterator<Item = (&'a str, String)>) -> Vec<KeyValue> {
    pairs
        .into_iter()
        .map(|(k, v)| KeyValue::new(k.to_string(), v))
        .collect()
}

/// Writes the long marker table of `rec` to `w` (any writer; see [`write_markers`] for the
/// atomic file version). `path` is for error messages.
///
/// Precondition: `rec.positions_m.len() == rec.n_frames * rec.n_markers()` (else an error).
pub fn write_markers_to<W: Write + Send>(
    rec: &Recording,
    w: W,
    opts: &WriteOptions,
    path: &Path,
) -> Result<()> {
    let batches = marker_batches(rec, path)?;
    let table = TableSpec {
        schema: schema::markers(),
        key_values: markers_metadata(rec, opts),
        dictionary_columns: &MARKER_DICTIONARY_COLUMNS,
    };
    write_batches_to(w, path, table, batches, opts)
}

/// Writes the marker file atomically (temporary file in the same folder, then rename).
pub fn write_markers(rec: &Recording, path: &Path, opts: &WriteOptions) -> Result<()> {
    write_atomic_sync(path, opts.fsync, |w| write_markers_to(rec, w, opts, path))
}

/// Writes the analog channels of `rec` (if any) atomically to `path`; returns `false` and
/// writes nothing when the recording has no analog data.
pub fn write_analog(rec: &Recording, path: &Path, opts: &WriteOptions) -> Result<bool> {
    if !has_analog(rec) {
        return Ok(false);
    }
    write_atomic_sync(path, opts.fsync, |w| write_analog_to(rec, w, opts, path))?;
    Ok(true)
}

fn has_analog(rec: &Recording) -> bool {
    rec.analog.as_ref().is_some_and(|a| !a.labels.is_empty())
}

/// Writes the long analog table of `rec` to `w` (see [`write_analog`] for the atomic file
/// version); writes nothing when the recording has no analog channels. `path` is for error
/// messages. Errors (before writing anything) when `samples.len()` is not a multiple of the
/// channel count.
pub fn write_analog_to<W: Write + Send>(
    rec: &Recording,
    w: W,
    opts: &WriteOptions,
    path: &Path,
) -> Result<()> {
    let Some((kv, batches)) = analog_parts(rec, opts, path)? else {
        return Ok(());
    };
    let table = TableSpec {
        schema: schema::analog(),
        key_values: kv,
        dictionary_columns: &ANALOG_DICTIONARY_COLUMNS,
    };
    write_batches_to(w, path, table, batches, opts)
}

/// The analog file's key-value metadata and batches ([`schema::analog`]); `None` when the
/// recording has no analog channel. Errors (before any batch) when `samples.len()` is not a
/// multiple of the channel count. What [`write_analog_to`] writes.
pub fn analog_parts<'a>(
    rec: &'a Recording,
    opts: &WriteOptions,
    path: &'a Path,
) -> Result<
    Option<(
        Vec<KeyValue>,
        impl Iterator<Item = Result<RecordBatch>> + 'a,
    )>,
> {
    let Some(a) = rec.analog.as_ref().filter(|_| has_analog(rec)) else {
        return Ok(None);
    };
    if a.samples.len() % a.labels.len() != 0 {
        return Err(Error::Malformed {
            path: path.to_path_buf(),
            field: "analog samples".into(),
            value: a.samples.len().to_string(),
            reason: format!(
                "not a whole number of samples of {} channels",
                a.labels.len()
            ),
        });
    }
    let mut kv = markers_metadata(rec, opts);
    kv.extend(key_values([(keys::ANALOG_RATE_HZ, a.rate_hz.to_string())]));
    Ok(Some((kv, analog_batches(a, path))))
}

/// The long analog table of `a` (at least one channel) as Arrow record batches of whole
/// samples, about 64 Ki rows each ([`schema::analog`]). `path` is for error messages.
fn analog_batches<'a>(
    a: &'a Analog,
    path: &'a Path,
) -> impl Iterator<Item = Result<RecordBatch>> + 'a {
    let nc = a.labels.len();
    let ns = a.n_samples();
    let channels: ArrayRef = Arc::new(StringArray::from_iter_values(a.labels.iter()));
    let mut units_list: Vec<String> = a.units.clone();
    units_list.resize(nc, String::new());
    let units: ArrayRef = Arc::new(StringArray::from_iter_values(units_list.iter()));
    let step = (BATCH_ROWS / nc.max(1)).max(1);
    (0..ns).step_by(step).map(move |s0| {
        let s1 = (s0 + step).min(ns);
        let sample: Vec<u32> = (s0..s1)
            .flat_map(|s| std::iter::repeat_n(s as u32, nc))
            .collect();
        let time: Vec<f64> = (s0..s1)
            .flat_map(|s| std::iter::repeat_n(s as f64 / a.rate_hz, nc))
            .collect();
        let keys_arr: Int32Array = (s0..s1)
            .flat_map(|_| 0..nc as i32)
            .collect::<Vec<_>>()
            .into();
        let v = &a.samples[s0 * nc..s1 * nc];
        let values =
            Float64Array::new(v.to_vec().into(), validity(v.iter().map(|x| x.is_finite())));
        let dict = |v: &ArrayRef| {
            DictionaryArray::<Int32Type>::try_new(keys_arr.clone(), v.clone())
                .map_err(|e| pq_err(path, e))
        };
        RecordBatch::try_new(
            schema::analog(),
            vec![
                Arc::new(UInt32Array::from(sample)),
                Arc::new(Float64Array::from(time)),
                Arc::new(dict(&channels)?),
                Arc::new(values),
                Arc::new(dict(&units)?),
            ],
        )
        .map_err(|e| pq_err(path, e))
    })
}

/// The recording's rigid bodies when it has at least one.
fn bodies_of(rec: &Recording) -> Option<&RigidBodies> {
    rec.rigid_bodies.as_ref().filter(|b| !b.names.is_empty())
}

/// Writes the rigid-body poses of `rec` (if any) atomically to `path`
/// ([`schema::rigid_bodies`]); returns `false` and writes nothing when the recording has no
/// rigid body.
pub fn write_rigid_bodies(rec: &Recording, path: &Path, opts: &WriteOptions) -> Result<bool> {
    if bodies_of(rec).is_none() {
        return Ok(false);
    }
    write_atomic_sync(path, opts.fsync, |w| {
        write_rigid_bodies_to(rec, w, opts, path)
    })?;
    Ok(true)
}

/// Writes the long rigid-body table of `rec` to `w` (see [`write_rigid_bodies`] for the
/// atomic file version); writes nothing when the recording has no rigid body. The file
/// carries the marker file's metadata plus [`keys::BODY_NAMES`]. `path` is for error
/// messages. Errors (before writing anything) when the poses are not
/// `n_frames × n_bodies`.
pub fn write_rigid_bodies_to<W: Write + Send>(
    rec: &Recording,
    w: W,
    opts: &WriteOptions,
    path: &Path,
) -> Result<()> {
    let Some((kv, batches)) = rigid_bodies_parts(rec, opts, path)? else {
        return Ok(());
    };
    let table = TableSpec {
        schema: schema::rigid_bodies(),
        key_values: kv,
        dictionary_columns: &RIGID_BODY_DICTIONARY_COLUMNS,
    };
    write_batches_to(w, path, table, batches, opts)
}

/// The rigid-body file's key-value metadata and batches ([`schema::rigid_bodies`]); `None`
/// when the recording has no rigid body. Errors (before any batch) when the poses are not
/// `n_frames × n_bodies`. What [`write_rigid_bodies_to`] writes.
pub fn rigid_bodies_parts<'a>(
    rec: &'a Recording,
    opts: &WriteOptions,
    path: &'a Path,
) -> Result<
    Option<(
        Vec<KeyValue>,
        impl Iterator<Item = Result<RecordBatch>> + 'a,
    )>,
> {
    let Some(b) = bodies_of(rec) else {
        return Ok(None);
    };
    let expected = rec.n_frames * b.names.len();
    if b.poses.len() != expected {
        return Err(Error::Malformed {
            path: path.to_path_buf(),
            field: "rigid-body poses".into(),
            value: b.poses.len().to_string(),
            reason: format!("expected n_frames × n_bodies = {expected}"),
        });
    }
    let mut kv = markers_metadata(rec, opts);
    kv.extend(key_values([(keys::BODY_NAMES, json(&b.names))]));
    Ok(Some((kv, rigid_body_batches(rec, b, path))))
}

/// The long rigid-body table as Arrow record batches of whole frames, about 64 Ki rows each.
fn rigid_body_batches<'a>(
    rec: &'a Recording,
    b: &'a RigidBodies,
    path: &'a Path,
) -> impl Iterator<Item = Result<RecordBatch>> + 'a {
    let n = b.names.len();
    let names: ArrayRef = Arc::new(StringArray::from_iter_values(b.names.iter()));
    let step = (BATCH_ROWS / n.max(1)).max(1);
    (0..rec.n_frames).step_by(step).map(move |f0| {
        let f1 = (f0 + step).min(rec.n_frames);
        let frame: Vec<u32> = (f0..f1)
            .flat_map(|f| std::iter::repeat_n(rec.frame_number(f), n))
            .collect();
        let time: Vec<f64> = (f0..f1)
            .flat_map(|f| std::iter::repeat_n(rec.time_s(f), n))
            .collect();
        let key: Vec<i32> = (0..f1 - f0).flat_map(|_| 0..n as i32).collect();
        let poses = &b.poses[f0 * n..f1 * n];
        // One validity per group: a quaternion or position is there whole or not at all.
        let group = |get: &dyn Fn(&BodyPose) -> &[f64]| {
            validity(poses.iter().map(|p| get(p).iter().all(|v| v.is_finite())))
        };
        let q_valid = group(&|p| &p.q_wxyz);
        let p_valid = group(&|p| &p.position_m);
        let column = |v: Vec<f64>, nulls: &Option<NullBuffer>| -> ArrayRef {
            Arc::new(Float64Array::new(v.into(), nulls.clone()))
        };
        let mut columns: Vec<ArrayRef> = vec![
            Arc::new(UInt32Array::from(frame)),
            Arc::new(Float64Array::from(time)),
            Arc::new(
                DictionaryArray::<Int32Type>::try_new(Int32Array::from(key), names.clone())
                    .map_err(|e| pq_err(path, e))?,
            ),
        ];
        for k in 0..4 {
            columns.push(column(
                poses.iter().map(|p| p.q_wxyz[k]).collect(),
                &q_valid,
            ));
        }
        for k in 0..3 {
            columns.push(column(
                poses.iter().map(|p| p.position_m[k]).collect(),
                &p_valid,
            ));
        }
        let err: Vec<f64> = poses.iter().map(|p| p.mean_error_m).collect();
        let e_valid = validity(err.iter().map(|v| v.is_finite()));
        columns.push(column(err, &e_valid));
        RecordBatch::try_new(schema::rigid_bodies(), columns).map_err(|e| pq_err(path, e))
    })
}

/// The `freexo.*` key-value metadata of an opened file, with errors that name the file.
struct FileMeta<'a> {
    path: &'a Path,
    map: &'a HashMap<String, String>,
}

impl<'a> FileMeta<'a> {
    /// A malformed-file error naming the file, `field` and `value`.
    fn bad(&self, field: &str, value: &str, reason: &str) -> Error {
        Error::Malformed {
            path: self.path.to_path_buf(),
            field: field.into(),
            value: value.into(),
            reason: reason.into(),
        }
    }

    /// The value of key `k`; an error naming it when absent.
    fn get(&self, k: &str) -> Result<&'a str> {
        self.map
            .get(k)
            .map(String::as_str)
            .ok_or_else(|| self.bad(k, "", "missing from the Parquet key-value metadata"))
    }
}

/// Reads a rigid-body file written by [`write_rigid_bodies`]; nulls become NaN.
///
/// Errors when the file lacks the metadata ([`keys::BODY_NAMES`], first frame, frame
/// count) or a column, or a row lies outside the recording the metadata describes.
pub fn read_rigid_bodies(path: &Path) -> Result<RigidBodies> {
    let (builder, meta) = open(path)?;
    let m = FileMeta { path, map: &meta };
    let bad = |field: &str, value: &str, reason: &str| m.bad(field, value, reason);
    let get = |k: &str| m.get(k);
    let names: Vec<String> = serde_json::from_str(get(keys::BODY_NAMES)?)
        .map_err(|e| bad(keys::BODY_NAMES, "", &e.to_string()))?;
    let num = |k: &str| -> Result<usize> {
        let v = get(k)?;
        v.parse().map_err(|_| bad(k, v, "expected a whole number"))
    };
    let first_frame = num(keys::FIRST_FRAME)?;
    let n_frames = num(keys::N_FRAMES)?;
    let n = names.len();
    let num_rows = builder.metadata().file_metadata().num_rows();
    if n_frames.checked_mul(n).and_then(|c| i64::try_from(c).ok()) != Some(num_rows) {
        return Err(bad(
            keys::N_FRAMES,
            &n_frames.to_string(),
            &format!("{n} bodies × n_frames must equal the file's {num_rows} rows"),
        ));
    }
    let index: HashMap<&str, usize> = names
        .iter()
        .enumerate()
        .map(|(i, l)| (l.as_str(), i))
        .collect();
    let mut poses = vec![BodyPose::MISSING; n_frames * n];
    for batch in builder.build().map_err(|e| pq_err(path, e))? {
        let batch = batch.map_err(|e| pq_err(path, e))?;
        let col = |name: &str| {
            batch
                .column_by_name(name)
                .ok_or_else(|| bad("column", name, "missing from the rigid-body table"))
        };
        let frame = col("frame")?.as_primitive::<UInt32Type>();
        let body = col("body")?.as_dictionary::<Int32Type>();
        let dict = body.values().as_string::<i32>();
        let map: Vec<Option<usize>> = (0..dict.len())
            .map(|i| index.get(dict.value(i)).copied())
            .collect();
        let floats = |names: &[&str]| -> Result<Vec<Float64Array>> {
            names
                .iter()
                .map(|c| Ok(col(c)?.as_primitive::<Float64Type>().clone()))
                .collect()
        };
        let q = floats(&schema::QUATERNION_COLUMNS)?;
        let p = floats(&["x_m", "y_m", "z_m"])?;
        let e = floats(&["mean_error_m"])?;
        let value = |a: &Float64Array, r: usize| {
            if a.is_valid(r) { a.value(r) } else { f64::NAN }
        };
        for r in 0..batch.num_rows() {
            let f = (frame.value(r) as usize).checked_sub(first_frame);
            let b = map.get(body.keys().value(r) as usize).copied().flatten();
            let (Some(f), Some(b)) = (f.filter(|&f| f < n_frames), b) else {
                return Err(bad(
                    "frame/body",
                    &frame.value(r).to_string(),
                    "row outside the recording",
                ));
            };
            let pose = &mut poses[f * n + b];
            pose.q_wxyz = std::array::from_fn(|k| value(&q[k], r));
            pose.position_m = std::array::from_fn(|k| value(&p[k], r));
            pose.mean_error_m = value(&e[0], r);
        }
    }
    Ok(RigidBodies { names, poses })
}

/// Reads only the `freexo.*` key-value metadata of a Parquet file.
pub fn read_metadata(path: &Path) -> Result<HashMap<String, String>> {
    Ok(open(path)?.1)
}

/// Opens a Parquet file: its reader builder and its key-value metadata as a map. Errors name
/// the file.
pub fn open(
    path: &Path,
) -> Result<(
    ParquetRecordBatchReaderBuilder<std::fs::File>,
    HashMap<String, String>,
)> {
    let file = std::fs::File::open(path).map_err(|source| Error::Io {
        path: path.to_path_buf(),
        source,
    })?;
    let builder = ParquetRecordBatchReaderBuilder::try_new(file).map_err(|e| pq_err(path, e))?;
    let meta = builder
        .metadata()
        .file_metadata()
        .key_value_metadata()
        .map(kv_map)
        .unwrap_or_default();
    Ok((builder, meta))
}

/// Reads a marker file written by [`write_markers`] back into a [`Recording`] (analog not
/// included; see [`read_analog`]). Null coordinates become NaN.
///
/// Errors when the file is not a freexo marker file (missing metadata or columns) or a row's
/// frame/marker is outside the recording the metadata describes.
pub fn read_markers(path: &Path) -> Result<Recording> {
    let (builder, meta) = open(path)?;
    let num_rows = builder.metadata().file_metadata().num_rows();
    let reader = builder.build().map_err(|e| pq_err(path, e))?;
    recording_from_table(
        &meta,
        num_rows,
        reader.map(|b| b.map_err(|e| pq_err(path, e))),
        path,
    )
}

/// A [`Recording`] from a marker table in memory ([`schema::markers`] columns): the
/// `freexo.*` key-value metadata `meta` that [`markers_metadata`] wrote, the table's row
/// count and its batches. What [`read_markers`] does after opening the file; the Python
/// binding uses it on tables from `freexo.read`. `path` names the table in errors.
pub fn recording_from_table(
    meta: &HashMap<String, String>,
    num_rows: i64,
    batches: impl IntoIterator<Item = Result<RecordBatch>>,
    path: &Path,
) -> Result<Recording> {
    let m = FileMeta { path, map: meta };
    let bad = |field: &str, value: &str, reason: &str| m.bad(field, value, reason);
    let get = |k: &str| m.get(k);
    let parse_json = |k: &str| -> Result<serde_json::Value> {
        let v = get(k)?;
        serde_json::from_str(v).map_err(|e| bad(k, v, &e.to_string()))
    };
    let labels: Vec<String> = serde_json::from_value(parse_json(keys::MARKER_LABELS)?)
        .map_err(|e| bad(keys::MARKER_LABELS, "", &e.to_string()))?;
    let events: Vec<Event> = serde_json::from_value(parse_json(keys::EVENTS)?)
        .map_err(|e| bad(keys::EVENTS, "", &e.to_string()))?;
    let warnings: Vec<String> =
        serde_json::from_value(parse_json(keys::WARNINGS)?).unwrap_or_default();
    let extra: BTreeMap<String, String> =
        serde_json::from_value(parse_json(keys::EXTRA)?).unwrap_or_default();
    let num = |k: &str| -> Result<f64> {
        let v = get(k)?;
        v.parse().map_err(|_| bad(k, v, "expected a number"))
    };
    let format: SourceFormat =
        serde_json::from_value(serde_json::Value::String(get(keys::FORMAT)?.to_string()))
            .map_err(|e| bad(keys::FORMAT, "", &e.to_string()))?;
    let rate_hz = num(keys::RATE_HZ)?;
    let first_frame = num(keys::FIRST_FRAME)? as u32;
    let n_frames = num(keys::N_FRAMES)? as usize;
    let nonempty = |k: &str| get(k).ok().filter(|s| !s.is_empty()).map(str::to_owned);
    let n = labels.len();
    if n_frames.checked_mul(n).and_then(|c| i64::try_from(c).ok()) != Some(num_rows) {
        return Err(bad(
            keys::N_FRAMES,
            &n_frames.to_string(),
            &format!("{n} markers × n_frames must equal the file's {num_rows} rows"),
        ));
    }
    let mut positions = vec![[f64::NAN; 3]; n_frames * n];
    let mut residuals = vec![f32::NAN; n_frames * n];
    let mut any_residual = false;
    let index: HashMap<&str, usize> = labels
        .iter()
        .enumerate()
        .map(|(i, l)| (l.as_str(), i))
        .collect();
    for batch in batches {
        let batch = batch?;
        let col = |name: &str| {
            let c = batch
                .column_by_name(name)
                .ok_or_else(|| bad("column", name, "missing from the marker table"))?;
            // The typed views below need the schema's types (a table from elsewhere may differ).
            let want = schema::markers();
            let want = want.field_with_name(name).map(|f| f.data_type().clone());
            match want {
                Ok(t) if &t == c.data_type() => Ok(c),
                _ => Err(bad(
                    name,
                    &c.data_type().to_string(),
                    &format!("expected the marker schema's type {:?}", want.ok()),
                )),
            }
        };
        let frame = col("frame")?.as_primitive::<UInt32Type>();
        let marker = col("marker")?.as_dictionary::<Int32Type>();
        let dict = marker.values().as_string::<i32>();
        let xs = col("x_m")?.as_primitive::<Float64Type>();
        let ys = col("y_m")?.as_primitive::<Float64Type>();
        let zs = col("z_m")?.as_primitive::<Float64Type>();
        let rs = col("residual")?.as_primitive::<Float32Type>();
        // Map this batch's dictionary to label indices once.
        let map: Vec<Option<usize>> = (0..dict.len())
            .map(|i| index.get(dict.value(i)).copied())
            .collect();
        for r in 0..batch.num_rows() {
            let f = frame.value(r).checked_sub(first_frame).map(|d| d as usize);
            let m = map.get(marker.keys().value(r) as usize).copied().flatten();
            let (Some(f), Some(m)) = (f, m) else {
                return Err(bad(
                    "frame/marker",
                    &frame.value(r).to_string(),
                    "row outside the recording",
                ));
            };
            if f >= n_frames {
                return Err(bad(
                    "frame",
                    &frame.value(r).to_string(),
                    "beyond freexo.n_frames",
                ));
            }
            let i = f * n + m;
            if xs.is_valid(r) && ys.is_valid(r) && zs.is_valid(r) {
                positions[i] = [xs.value(r), ys.value(r), zs.value(r)];
            }
            if rs.is_valid(r) {
                residuals[i] = rs.value(r);
                any_residual = true;
            }
        }
    }
    Ok(Recording {
        format,
        rate_hz,
        first_frame,
        original_units: get(keys::ORIGINAL_UNITS)?.to_string(),
        subject: nonempty(keys::SUBJECT),
        trial: nonempty(keys::TRIAL),
        labels,
        n_frames,
        positions_m: positions,
        residuals: any_residual.then_some(residuals),
        analog: None,
        rigid_bodies: None,
        events,
        warnings,
        extra,
    })
}

/// Reads an analog file written by [`write_analog`].
pub fn read_analog(path: &Path) -> Result<Analog> {
    let (builder, meta) = open(path)?;
    let rate_hz: f64 = meta
        .get(keys::ANALOG_RATE_HZ)
        .and_then(|v| v.parse().ok())
        .ok_or_else(|| pq_err(path, "missing freexo.analog_rate_hz"))?;
    let mut labels: Vec<String> = Vec::new();
    let mut units: Vec<String> = Vec::new();
    let mut cells: Vec<(u32, usize, f64)> = Vec::new();
    for batch in builder.build().map_err(|e| pq_err(path, e))? {
        let batch = batch.map_err(|e| pq_err(path, e))?;
        let sample = batch.column(0).as_primitive::<UInt32Type>();
        let channel = batch.column(2).as_dictionary::<Int32Type>();
        let values = batch.column(3).as_primitive::<Float64Type>();
        let unit = batch.column(4).as_dictionary::<Int32Type>();
        let cdict = channel.values().as_string::<i32>();
        let udict = unit.values().as_string::<i32>();
        for r in 0..batch.num_rows() {
            let name = cdict.value(channel.keys().value(r) as usize);
            let c = match labels.iter().position(|l| l == name) {
                Some(c) => c,
                None => {
                    labels.push(name.to_string());
                    units.push(udict.value(unit.keys().value(r) as usize).to_string());
                    labels.len() - 1
                }
            };
            let v = if values.is_valid(r) {
                values.value(r)
            } else {
                f64::NAN
            };
            cells.push((sample.value(r), c, v));
        }
    }
    let nc = labels.len();
    let ns = cells.iter().map(|c| c.0 as usize + 1).max().unwrap_or(0);
    let mut samples = vec![f64::NAN; ns * nc];
    for (s, c, v) in cells {
        samples[s as usize * nc + c] = v;
    }
    Ok(Analog {
        rate_hz,
        labels,
        units,
        samples,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use parquet::file::reader::{FileReader, SerializedFileReader};

    fn recording() -> Recording {
        let (n_frames, labels) = (50, vec!["A".to_string(), "B".to_string()]);
        let positions_m = (0..n_frames * 2)
            .map(|i| {
                if i % 7 == 3 {
                    [f64::NAN; 3]
                } else {
                    let t = i as f64 * 1e-3;
                    [t, t.sin(), 1.0 + t.cos()]
                }
            })
            .collect();
        Recording {
            format: SourceFormat::Synthetic,
            rate_hz: 100.0,
            first_frame: 5,
            original_units: "m".into(),
            subject: None,
            trial: None,
            labels,
            n_frames,
            positions_m,
            residuals: Some((0..n_frames * 2).map(|i| i as f32).collect()),
            analog: Some(Analog {
                rate_hz: 1000.0,
                labels: vec!["Fz".into()],
                units: vec!["N".into()],
                samples: (0..500).map(|i| i as f64).collect(),
            }),
            rigid_bodies: None,
            events: Vec::new(),
            warnings: Vec::new(),
            extra: BTreeMap::new(),
        }
    }

    /// (column name, has a dictionary page, has statistics) for every column of a Parquet
    /// buffer.
    fn dictionary_pages(buf: Vec<u8>) -> Vec<(String, bool, bool)> {
        let mut f = tempfile::tempfile().unwrap();
        f.write_all(&buf).unwrap();
        column_chunks(f)
    }

    /// [`dictionary_pages`] of a Parquet file's first row group.
    fn column_chunks(f: std::fs::File) -> Vec<(String, bool, bool)> {
        let r = SerializedFileReader::new(f).unwrap();
        let rg = r.metadata().row_group(0);
        rg.columns()
            .iter()
            .map(|c| {
                let stats = c.statistics().is_some_and(|s| s.min_bytes_opt().is_some());
                let dict = c.dictionary_page_offset().is_some();
                (c.column_path().string(), dict, stats)
            })
            .collect()
    }

    #[test]
    fn dictionary_and_statistics_only_where_they_help() {
        let rec = recording();
        let check = |buf: Vec<u8>, dictionary: &[&str]| {
            for (col, dict, stats) in dictionary_pages(buf) {
                assert_eq!(dict, dictionary.contains(&col.as_str()), "{col}");
                assert_eq!(
                    stats,
                    !NO_STATISTICS_COLUMNS.contains(&col.as_str()),
                    "{col}"
                );
            }
        };
        let mut buf = Vec::new();
        write_markers_to(&rec, &mut buf, &WriteOptions::new(), Path::new("m")).unwrap();
        check(buf, &MARKER_DICTIONARY_COLUMNS);
        let mut buf = Vec::new();
        write_analog_to(&rec, &mut buf, &WriteOptions::new(), Path::new("a")).unwrap();
        check(buf, &ANALOG_DICTIONARY_COLUMNS);
    }

    #[test]
    fn a_partial_analog_sample_is_an_error_not_a_silent_drop() {
        let mut rec = recording();
        let a = rec.analog.as_mut().unwrap();
        a.labels.push("Mx".into());
        a.units.push("N.mm".into());
        a.samples.push(1.0); // 501 values for 2 channels
        let e = write_analog_to(&rec, Vec::new(), &WriteOptions::new(), Path::new("t.c3d"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("t.c3d") && e.contains("analog samples"), "{e}");
    }

    #[test]
    fn fsync_and_uncompressed_files_read_back_the_same() {
        let rec = recording();
        let dir = tempfile::tempdir().unwrap();
        let (a, b) = (dir.path().join("a.parquet"), dir.path().join("b.parquet"));
        write_markers(&rec, &a, &WriteOptions::new().fsync(true)).unwrap();
        write_markers(&rec, &b, &WriteOptions::new().uncompressed()).unwrap();
        let (ra, rb) = (read_markers(&a).unwrap(), read_markers(&b).unwrap());
        for r in [&ra, &rb] {
            assert_eq!(r.n_frames, rec.n_frames);
            for (p, q) in r.positions_m.iter().zip(&rec.positions_m) {
                assert!(
                    p.iter()
                        .zip(q)
                        .all(|(x, y)| x == y || (x.is_nan() && y.is_nan()))
                );
            }
            // Residuals survive where the sample is valid, and are null (NaN) at gaps.
            let res = r.residuals.as_ref().unwrap();
            assert!(res[3].is_nan() && res[4] == 4.0);
        }
        assert!(std::fs::metadata(&b).unwrap().len() > std::fs::metadata(&a).unwrap().len());
        let c = dir.path().join("c.analog.parquet");
        assert!(write_analog(&rec, &c, &WriteOptions::new().fsync(true)).unwrap());
        let an = read_analog(&c).unwrap();
        assert_eq!(an.samples, rec.analog.as_ref().unwrap().samples);
    }
}
