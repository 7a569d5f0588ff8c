//! The map steps that Spark (`mapInArrow`) and Ray Data (`map_batches`) run over a batch of
//! files read by their binary-file sources (one path column, one content column): Arrow in,
//! Arrow out, per file exactly what `freexo convert` does ([`freexo_io::convert`]).
//!
//! - [`convert_batches`]: each file parsed once into its marker rows, with its `path` and its
//!   `subject` and `trial` partition values ([`schema::engine_markers`]), and its row of the
//!   per-file table, its recording metadata or its error message ([`schema::engine_files`]);
//! - [`session_keys`] and [`angles_batches`]: the `--angles` grouping key and `freexo angles`
//!   per session.
//!
//! One bad file never fails the batch: it gives no marker row and an `error` row.

use crate::{Error, Result};
use arrow_array::builder::{Float64Builder, Int64Builder, StringBuilder};
use arrow_array::cast::AsArray;
use arrow_array::types::Int32Type;
use arrow_array::{Array, ArrayRef, DictionaryArray, Int32Array, RecordBatch, StringArray};
use arrow_schema::DataType;
use freexo_io::batch;
use freexo_io::convert::{self, ConvertSettings, Source};
use freexo_io::schema::{self, keys};
use std::path::Path;
use std::sync::Arc;

/// The path and the bytes of each input row (`None` for a null).
type InputRows<'a> = (Vec<Option<&'a str>>, Vec<Option<&'a [u8]>>);

/// The two input columns row by row: `paths` utf8 (or large utf8), `contents` binary (or large
/// binary) of the same length, a null row as `None`; errors name the column and its type.
fn columns<'a>(paths: &'a ArrayRef, contents: &'a ArrayRef) -> Result<InputRows<'a>> {
    let bad = |field: &str, dt: &DataType, want: &str| Error::Malformed {
        path: "<batch>".into(),
        field: field.into(),
        value: dt.to_string(),
        reason: format!("expected {want}"),
    };
    if !matches!(paths.data_type(), DataType::Utf8 | DataType::LargeUtf8) {
        return Err(bad("path column", paths.data_type(), "utf8"));
    }
    if !matches!(
        contents.data_type(),
        DataType::Binary | DataType::LargeBinary
    ) {
        return Err(bad("content column", contents.data_type(), "binary"));
    }
    if paths.len() != contents.len() {
        return Err(bad(
            "content column",
            contents.data_type(),
            &format!("{} rows, as many as the path column", paths.len()),
        ));
    }
    let paths = match paths.data_type() {
        DataType::Utf8 => paths.as_string::<i32>().iter().collect(),
        _ => paths.as_string::<i64>().iter().collect(),
    };
    let contents = match contents.data_type() {
        DataType::Binary => contents.as_binary::<i32>().iter().collect(),
        _ => contents.as_binary::<i64>().iter().collect(),
    };
    Ok((paths, contents))
}

/// A column of `n` rows that all hold `value` (null when `None`), dictionary-encoded
/// ([`schema::per_file`]): one dictionary entry and `n` zero keys, so a file's path and
/// partition values cost 4 bytes per row, not their length, in flight and in the engines'
/// partitioning.
fn constant(value: Option<&str>, n: usize) -> ArrayRef {
    let values: ArrayRef = Arc::new(StringArray::from_iter_values(value));
    let keys = match value {
        Some(_) => Int32Array::from(vec![0; n]),
        None => Int32Array::new_null(n),
    };
    Arc::new(DictionaryArray::<Int32Type>::new(keys, values))
}

/// Parses every row: `(path, result)` in row order; `Ok(None)` for a file that is not a
/// recording by its first bytes ([`convert::is_mocap`]: `freexo convert` does not take it
/// as an input either).
fn parse_all(
    paths: &ArrayRef,
    contents: &ArrayRef,
    settings: &ConvertSettings,
) -> Result<Vec<(String, Result<Option<Source>>)>> {
    let (p, c) = columns(paths, contents)?;
    Ok(p.iter()
        .zip(c)
        .map(|(path, content)| {
            let path = path.unwrap_or("").to_string();
            let res = if let Some(bytes) = content {
                if !convert::is_mocap(bytes) {
                    Ok(None)
                } else {
                    convert::parse_source(bytes, Path::new(&path), settings).map(Some)
                }
            } else {
                Err(Error::Malformed {
                    path: path.clone().into(),
                    field: "content".into(),
                    value: "null".into(),
                    reason: "the engine passed no bytes for this file".into(),
                })
            };
            (path, res)
        })
        .collect())
}

/// Converts every file of the batch, each parsed once: its marker rows
/// ([`schema::engine_markers`], one Arrow batch per source batch of about 64 Ki rows) and its
/// row of the per-file table ([`schema::engine_files`]).
///
/// - A file that converts gives the rows and order of the file `freexo convert` writes, with
///   `subject` and `trial` its `--partition` values, and a per-file row with the values
///   `freexo convert` writes under [`keys`] (error null).
/// - A file that fails gives no marker row and a per-file row with only `path` and `error`,
///   the message of the command's report ([`batch::file_message`]).
/// - A file that is not a recording by its first bytes ([`convert::is_mocap`]) gives
///   neither, as `freexo convert` does not take it as an input.
pub fn convert_batches(
    paths: &ArrayRef,
    contents: &ArrayRef,
    settings: &ConvertSettings,
) -> Result<(Vec<RecordBatch>, RecordBatch)> {
    let parsed = parse_all(paths, contents, settings)?;
    let mut markers = Vec::new();
    let mut files = FileRows::with_capacity(parsed.len());
    for (path, res) in &parsed {
        match res {
            Ok(None) => {}
            Err(e) => files.push_error(path, batch::file_message(e, Path::new(path))),
            Ok(Some(src)) => {
                markers.extend(marker_batches(path, src)?);
                files.push(path, src);
            }
        }
    }
    Ok((markers, files.finish()?))
}

/// One recording's marker rows with its `path`, `subject` and `trial` columns.
fn marker_batches(path: &str, src: &Source) -> Result<Vec<RecordBatch>> {
    let (_, batches) = convert::markers_table(src)?;
    let part = |v: Option<&str>| convert::partition_value(v);
    let (subject, trial) = (
        part(src.rec.subject.as_deref()),
        part(src.rec.trial.as_deref()),
    );
    batches
        .into_iter()
        .map(|b| {
            let n = b.num_rows();
            let mut cols = vec![constant(Some(path), n)];
            cols.extend(b.columns().iter().cloned());
            cols.push(constant(Some(&subject), n));
            cols.push(constant(Some(&trial), n));
            RecordBatch::try_new(schema::engine_markers(), cols)
                .map_err(|e| freexo_io::parquet_io::pq_err(&src.path, e))
        })
        .collect()
}

/// The builders of the per-file table ([`schema::engine_files`]), one row per input file.
struct FileRows {
    path: StringBuilder,
    error: StringBuilder,
    /// sha256, format, original_units, subject, trial, labels, events, warnings
    strings: [StringBuilder; 8],
    rate: Float64Builder,
    first: Int64Builder,
    frames: Int64Builder,
}

impl FileRows {
    fn with_capacity(n: usize) -> Self {
        Self {
            path: StringBuilder::new(),
            error: StringBuilder::new(),
            strings: std::array::from_fn(|_| StringBuilder::new()),
            rate: Float64Builder::with_capacity(n),
            first: Int64Builder::with_capacity(n),
            frames: Int64Builder::with_capacity(n),
        }
    }

    /// A file that failed: its path and message, every other column null.
    fn push_error(&mut self, path: &str, message: String) {
        self.path.append_value(path);
        self.error.append_value(message);
        self.strings.iter_mut().for_each(|s| s.append_null());
        self.rate.append_null();
        self.first.append_null();
        self.frames.append_null();
    }

    /// A file that converts: what its marker file's metadata holds.
    fn push(&mut self, path: &str, src: &Source) {
        self.path.append_value(path);
        self.error.append_null();
        let kv = freexo_io::parquet_io::kv_map(&freexo_io::parquet_io::markers_metadata(
            &src.rec, &src.write,
        ));
        let get = |k: &str| kv.get(k).cloned().unwrap_or_default();
        let part = |v: Option<&str>| convert::partition_value(v);
        let values = [
            get(keys::SOURCE_SHA256),
            get(keys::FORMAT),
            get(keys::ORIGINAL_UNITS),
            part(src.rec.subject.as_deref()),
            part(src.rec.trial.as_deref()),
            get(keys::MARKER_LABELS),
            get(keys::EVENTS),
            get(keys::WARNINGS),
        ];
        for (s, v) in self.strings.iter_mut().zip(values) {
            s.append_value(v);
        }
        self.rate.append_value(src.rec.rate_hz);
        self.first.append_value(i64::from(src.rec.first_frame));
        self.frames.append_value(src.rec.n_frames as i64);
    }

    fn finish(mut self) -> Result<RecordBatch> {
        let [sha, format, units, subject, trial, labels, events, warnings] =
            self.strings.map(|mut b| Arc::new(b.finish()) as ArrayRef);
        let cols: Vec<ArrayRef> = vec![
            Arc::new(self.path.finish()),
            Arc::new(self.error.finish()),
            sha,
            format,
            Arc::new(self.rate.finish()),
            units,
            Arc::new(self.first.finish()),
            Arc::new(self.frames.finish()),
            subject,
            trial,
            labels,
            events,
            warnings,
        ];
        RecordBatch::try_new(schema::engine_files(), cols)
            .map_err(|e| freexo_io::parquet_io::pq_err(Path::new("<batch>"), e))
    }
}

/// The (subject, session) of every row that converts, aligned with the input rows (null
/// for a file that fails or is not a recording): the key by which the engines group files
/// before [`angles_batches`], the same by which `freexo angles` fits `Oc`
/// ([`crate::angles::session_key`]).
pub fn session_keys(
    paths: &ArrayRef,
    contents: &ArrayRef,
    settings: &ConvertSettings,
) -> Result<RecordBatch> {
    let mut subject = StringBuilder::new();
    let mut session = StringBuilder::new();
    for (p, res) in parse_all(paths, contents, settings)? {
        match res {
            Ok(Some(src)) => {
                let (s, k) = crate::angles::session_key(&src.rec, Path::new(&p));
                subject.append_value(s);
                session.append_value(k);
            }
            _ => {
                subject.append_null();
                session.append_null();
            }
        }
    }
    RecordBatch::try_from_iter([
        ("subject", Arc::new(subject.finish()) as ArrayRef),
        ("session", Arc::new(session.finish()) as ArrayRef),
    ])
    .map_err(|e| freexo_io::parquet_io::pq_err(Path::new("<batch>"), e))
}

/// `freexo angles` on the files of one or more whole sessions (all of a session's files must
/// be in the batch: `Oc` is fitted over them): rows of [`schema::engine_angles`], per file
/// its angles table (error null) or one row with its error message (as the command's report
/// gives it) and null angles. `preset` and `base` are the command's settings.
pub fn angles_batches(
    paths: &ArrayRef,
    contents: &ArrayRef,
    settings: &ConvertSettings,
    preset: Option<&freexo_io::presets::Preset>,
    base: &crate::angles::AnglesOptions,
) -> Result<Vec<RecordBatch>> {
    let parsed = parse_all(paths, contents, settings)?;
    let mut parts = Vec::new();
    let mut inputs: Vec<(std::path::PathBuf, Result<freexo_io::Recording>)> = Vec::new();
    for (p, res) in parsed {
        let Some(res) = res.transpose() else { continue };
        let part = res.as_ref().ok().map(|s| {
            let v = |v: Option<&str>| convert::partition_value(v);
            (v(s.rec.subject.as_deref()), v(s.rec.trial.as_deref()))
        });
        parts.push(part);
        inputs.push((p.clone().into(), res.map(|s| s.rec)));
    }
    let names: Vec<std::path::PathBuf> = inputs.iter().map(|(p, _)| p).cloned().collect();
    let tables = crate::angles::inputs::compute_inputs(inputs, preset, base);
    let schema = schema::engine_angles();
    let err = |p: &Path, e| freexo_io::parquet_io::pq_err(p, e);
    let mut out = Vec::new();
    for ((path, table), part) in names.iter().zip(tables).zip(parts) {
        let path_s = path.display().to_string();
        let batch = match (table, part) {
            (Ok(t), Some((subject, trial))) => {
                let b = t.to_record_batch()?;
                let n = b.num_rows();
                let mut cols: Vec<ArrayRef> = vec![
                    constant(Some(&path_s), n),
                    arrow_array::new_null_array(&DataType::Utf8, n),
                ];
                cols.extend(b.columns().iter().cloned());
                cols.push(constant(Some(&subject), n));
                cols.push(constant(Some(&trial), n));
                // A list of strings always serialises; "[]" as in the file's metadata.
                let warnings =
                    serde_json::to_string(&t.meta.warnings).unwrap_or_else(|_| "[]".into());
                cols.push(constant(Some(&warnings), n));
                RecordBatch::try_new(schema.clone(), cols).map_err(|e| err(path, e))?
            }
            (res, part) => {
                let message = match res {
                    Err(e) => batch::file_message(&e, path),
                    Ok(_) => "no partition values".into(),
                };
                let mut cols: Vec<ArrayRef> = vec![
                    constant(Some(&path_s), 1),
                    Arc::new(StringArray::from(vec![message])),
                ];
                for f in &schema.fields()[2..schema.fields().len() - 3] {
                    cols.push(arrow_array::new_null_array(f.data_type(), 1));
                }
                let (s, t) = part.unzip();
                cols.push(constant(s.as_deref(), 1));
                cols.push(constant(t.as_deref(), 1));
                cols.push(constant(None, 1));
                RecordBatch::try_new(schema.clone(), cols).map_err(|e| err(path, e))?
            }
        };
        out.push(batch);
    }
    Ok(out)
}
