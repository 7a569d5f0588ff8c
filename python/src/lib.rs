//! `freexo._native`: the Python binding of `freexo-pipeline` (PyO3, abi3, CPython ≥ 3.9).
//!
//! Thin by design: each `#[pyfunction]` converts its arguments, releases the GIL, calls the
//! library function the `freexo` command calls, and converts the result (Arrow through the
//! C data interface / PyCapsule protocol, `pyo3-arrow`: no copy, no per-row Python object) or
//! the error (a `freexo.FreexoError` subclass carrying the library's message, which names the
//! file, the field and the value). The Python package `freexo` (`python/freexo/`) re-exports
//! these names with their documentation and type stubs.
//!
//! Warnings (`freexo_study::warnings`: every fallback or degraded method) reach Python
//! twice: in each returned table's schema metadata under `freexo.warnings` (a JSON array, as
//! in the files the command writes), and as one `freexo.FreexoWarning` (a `UserWarning`) per
//! warning, issued when the function returns, message `<source>: <warning>`.

use arrow_array::cast::AsArray;
use arrow_array::types::Float64Type;
use arrow_array::{Array, ArrayRef, RecordBatch};
use arrow_schema::{DataType, SchemaRef};
use freexo_io::convert::{self, ConvertSettings};
use freexo_io::presets::Preset;
use freexo_io::text::motive::MotiveUp;
use freexo_io::{Error, Recording, parquet_io, sniff};
use freexo_study::angles::inputs::{compute_inputs, read_input};
use freexo_study::angles::{AnglesOptions, GhMethod};
use freexo_study::engine;
use freexo_study::experiment::angles::AnglesTrial;
use freexo_study::experiment::frames::IkFrames;
use freexo_study::experiment::ik_run::{SolverChoice, kinematic_model, run_trial};
use freexo_study::experiment::model_file::{GirdleModel as Model, Predictor};
use numpy::{PyArray1, PyReadonlyArray1};
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyBytes, PyTuple};
use pyo3_arrow::input::AnyRecordBatch;
use pyo3_arrow::{PyArray, PyRecordBatch, PyTable};
use std::collections::HashMap;
use std::path::PathBuf;

/// Two equal-length float64 numpy arrays (φed, φpr), rad.
type ArrayPair<'py> = (Bound<'py, PyArray1<f64>>, Bound<'py, PyArray1<f64>>);

pyo3::create_exception!(
    freexo,
    FreexoError,
    pyo3::exceptions::PyException,
    "Base class of every error freexo raises; the message names the file, the field and the value."
);
pyo3::create_exception!(
    freexo,
    FormatError,
    FreexoError,
    "A file's content is not what its format requires (or no supported format was recognised)."
);
pyo3::create_exception!(
    freexo,
    FileError,
    FreexoError,
    "An I/O error on a named file (missing, unreadable)."
);
pyo3::create_exception!(
    freexo,
    ParquetError,
    FreexoError,
    "A Parquet or Arrow error on a named file or table."
);
pyo3::create_exception!(
    freexo,
    MissingMarkerError,
    FreexoError,
    "A landmark the angles need is not in the recording under any accepted label."
);
pyo3::create_exception!(
    freexo,
    NoUsableFramesError,
    FreexoError,
    "A trial has no frame where every required landmark is present."
);
pyo3::create_exception!(
    freexo,
    ComputeError,
    FreexoError,
    "An error from the kinematics / model core (with the file it concerns)."
);

pyo3::create_exception!(
    freexo,
    FreexoWarning,
    pyo3::exceptions::PyUserWarning,
    "A fallback or degraded method freexo took for a file (the message names the file and what was done); the same text is in the result's `freexo.warnings` metadata."
);

/// Issues one [`FreexoWarning`] per warning, message `<source>: <warning>` (stack level 1:
/// the Python line that called the function). Errs when a filter turns warnings into errors.
fn warn_all(py: Python<'_>, source: &str, warnings: &[String]) -> PyResult<()> {
    let category = py.get_type::<FreexoWarning>();
    for w in warnings {
        let text = format!("{source}: {w}").replace('\0', "\\0");
        let msg = std::ffi::CString::new(text).map_err(|e| PyValueError::new_err(e.to_string()))?;
        PyErr::warn(py, category.as_any(), &msg, 1)?;
    }
    Ok(())
}

/// The warnings a table's schema metadata holds (`freexo.warnings`, a JSON array; none when
/// absent), and its source (`freexo.source_path`, else `default`).
fn table_warnings(schema: &arrow_schema::Schema, default: &str) -> (String, Vec<String>) {
    let meta = schema.metadata();
    let warnings = meta
        .get(freexo_io::schema::keys::WARNINGS)
        .and_then(|w| serde_json::from_str(w).ok())
        .unwrap_or_default();
    let source = meta
        .get(freexo_io::schema::keys::SOURCE_PATH)
        .cloned()
        .unwrap_or_else(|| default.to_string());
    (source, warnings)
}

/// A table to pyarrow after issuing the [`FreexoWarning`]s of its metadata.
fn warned_pyarrow(
    py: Python<'_>,
    schema: SchemaRef,
    batches: Vec<RecordBatch>,
    default_source: &str,
) -> PyResult<Py<PyAny>> {
    let (source, warnings) = table_warnings(&schema, default_source);
    warn_all(py, &source, &warnings)?;
    to_pyarrow(py, schema, batches)
}

/// The library error as the matching Python exception, with the library's message.
fn py_err(e: Error) -> PyErr {
    let msg = e.to_string();
    match e {
        Error::Malformed { .. } => FormatError::new_err(msg),
        Error::Io { .. } => FileError::new_err(msg),
        Error::Parquet { .. } => ParquetError::new_err(msg),
        Error::MissingMarker { .. } => MissingMarkerError::new_err(msg),
        Error::NoUsableFrames { .. } => NoUsableFramesError::new_err(msg),
        Error::Core { .. } => ComputeError::new_err(msg),
        _ => FreexoError::new_err(msg),
    }
}

/// A source argument: a path (`str` / `os.PathLike`) or the file's bytes.
enum SourceArg {
    Path(PathBuf),
    Bytes(Vec<u8>),
}

fn source_arg(source: &Bound<'_, PyAny>) -> PyResult<SourceArg> {
    if let Ok(b) = source.cast::<PyBytes>() {
        return Ok(SourceArg::Bytes(b.as_bytes().to_vec()));
    }
    if let Ok(b) = source.cast::<pyo3::types::PyByteArray>() {
        return Ok(SourceArg::Bytes(b.to_vec()));
    }
    source
        .extract::<PathBuf>()
        .map(SourceArg::Path)
        .map_err(|_| {
            PyTypeError::new_err(format!(
                "source: expected a path (str or os.PathLike) or bytes, got {}",
                type_name(source)
            ))
        })
}

fn type_name(o: &Bound<'_, PyAny>) -> String {
    o.get_type()
        .name()
        .map(|n| n.to_string())
        .unwrap_or_else(|_| "?".into())
}

fn parse<T: std::str::FromStr<Err = String>>(v: &str) -> PyResult<T> {
    v.parse().map_err(PyValueError::new_err)
}

/// Reads and parses one source as `freexo convert` does (bytes read, sha256, settings).
fn parse_source(
    source: SourceArg,
    name: Option<PathBuf>,
    format: Option<&str>,
    settings: &ConvertSettings,
) -> Result<convert::Source, Error> {
    let (path, bytes) = match source {
        SourceArg::Path(p) => {
            let bytes = std::fs::read(&p).map_err(|source| Error::Io {
                path: p.clone(),
                source,
            })?;
            (name.unwrap_or(p), bytes)
        }
        SourceArg::Bytes(b) => (name.unwrap_or_else(|| PathBuf::from("<bytes>")), b),
    };
    if let Some(f) = format {
        sniff::expect_format(&bytes, &path, f)?;
    }
    convert::parse_source(&bytes, &path, settings)
}

fn settings(markers: Option<&str>, motive_up: &str) -> PyResult<ConvertSettings> {
    ConvertSettings::new(parse::<MotiveUp>(motive_up)?, markers).map_err(py_err)
}

fn to_pyarrow(py: Python<'_>, schema: SchemaRef, batches: Vec<RecordBatch>) -> PyResult<Py<PyAny>> {
    Ok(PyTable::try_new(batches, schema)?
        .into_pyarrow(py)?
        .unbind())
}

/// read(source, *, format=None, markers=None, motive_up="y", name=None) -> pyarrow.Table
///
/// The long marker table of one recording (C3D, Vicon Nexus CSV, TRC, Motive CSV, Qualisys
/// TSV; format detected by content), exactly as `freexo convert` writes it: the same columns
/// (frame, time_s [s], marker, x_m/y_m/z_m [m, lab frame, Z up; null = missing], residual)
/// and the same `freexo.*` key/value schema metadata.
#[pyfunction]
#[pyo3(signature = (source, *, format=None, markers=None, motive_up="y", name=None))]
fn read(
    py: Python<'_>,
    source: &Bound<'_, PyAny>,
    format: Option<&str>,
    markers: Option<&str>,
    motive_up: &str,
    name: Option<PathBuf>,
) -> PyResult<Py<PyAny>> {
    let source = source_arg(source)?;
    let settings = settings(markers, motive_up)?;
    let (schema, batches) = py
        .detach(|| {
            let src = parse_source(source, name, format, &settings)?;
            convert::markers_table(&src)
        })
        .map_err(py_err)?;
    warned_pyarrow(py, schema, batches, "<bytes>")
}

/// read_analog(source, *, format=None, markers=None, motive_up="y", name=None) -> pyarrow.Table | None
///
/// The long analog table of one recording as `freexo convert` writes `<trial>.analog.parquet`
/// (sample, time_s [s], channel, value [column `unit`], unit; the same metadata plus
/// `freexo.analog_rate_hz`); `None` when the recording has no analog channel.
#[pyfunction]
#[pyo3(signature = (source, *, format=None, markers=None, motive_up="y", name=None))]
fn read_analog(
    py: Python<'_>,
    source: &Bound<'_, PyAny>,
    format: Option<&str>,
    markers: Option<&str>,
    motive_up: &str,
    name: Option<PathBuf>,
) -> PyResult<Option<Py<PyAny>>> {
    let source = source_arg(source)?;
    let settings = settings(markers, motive_up)?;
    optional_table(py, convert::analog_table, source, name, format, &settings)
}

/// read_rigid_bodies(source, *, format=None, markers=None, motive_up="y", name=None) -> pyarrow.Table | None
///
/// The long rigid-body table of one recording (QTM 6D, Motive rigid bodies) as
/// `freexo convert` writes `<trial>.rigid_bodies.parquet` (frame, time_s [s], body, unit
/// quaternion qw qx qy qz (scalar first, lab frame), position x_m/y_m/z_m [m, lab frame],
/// mean_error_m [m]; null = not tracked; the same metadata plus `freexo.body_names`); `None` when the recording has no rigid body.
#[pyfunction]
#[pyo3(signature = (source, *, format=None, markers=None, motive_up="y", name=None))]
fn read_rigid_bodies(
    py: Python<'_>,
    source: &Bound<'_, PyAny>,
    format: Option<&str>,
    markers: Option<&str>,
    motive_up: &str,
    name: Option<PathBuf>,
) -> PyResult<Option<Py<PyAny>>> {
    let source = source_arg(source)?;
    let settings = settings(markers, motive_up)?;
    optional_table(
        py,
        convert::rigid_bodies_table,
        source,
        name,
        format,
        &settings,
    )
}

/// A table that a recording may lack (`table` of the parsed source), as pyarrow or `None`;
/// the parsing and `table` run with the GIL released.
type OptionalTable = freexo_io::Result<Option<(SchemaRef, Vec<RecordBatch>)>>;
fn optional_table(
    py: Python<'_>,
    table: fn(&convert::Source) -> OptionalTable,
    source: SourceArg,
    name: Option<PathBuf>,
    format: Option<&str>,
    settings: &ConvertSettings,
) -> PyResult<Option<Py<PyAny>>> {
    let t = py
        .detach(|| table(&parse_source(source, name, format, settings)?))
        .map_err(py_err)?;
    t.map(|(schema, batches)| warned_pyarrow(py, schema, batches, "<bytes>"))
        .transpose()
}

/// One input of `angles`: a path, `(path, bytes)`, or a marker table from `read`.
enum AnglesInput {
    Path(PathBuf),
    Bytes(PathBuf, Vec<u8>),
    Table(PathBuf, HashMap<String, String>, i64, Vec<RecordBatch>),
}

fn angles_input(o: &Bound<'_, PyAny>) -> PyResult<AnglesInput> {
    if let Ok(t) = o.cast::<PyTuple>()
        && t.len() == 2
    {
        let path: PathBuf = t.get_item(0)?.extract()?;
        let bytes = t.get_item(1)?;
        let bytes = match source_arg(&bytes)? {
            SourceArg::Bytes(b) => b,
            SourceArg::Path(_) => {
                return Err(PyTypeError::new_err(
                    "a (path, content) source needs bytes as its content",
                ));
            }
        };
        return Ok(AnglesInput::Bytes(path, bytes));
    }
    if o.hasattr("__arrow_c_stream__")? || o.hasattr("__arrow_c_array__")? {
        let table = o.extract::<AnyRecordBatch>()?.into_table()?;
        let (batches, schema) = table.into_inner();
        let meta: HashMap<String, String> = schema.metadata().into();
        let path = PathBuf::from(
            meta.get(freexo_io::schema::keys::SOURCE_PATH)
                .cloned()
                .unwrap_or_else(|| "<table>".into()),
        );
        let rows = batches.iter().map(|b| b.num_rows() as i64).sum();
        return Ok(AnglesInput::Table(path, meta, rows, batches));
    }
    match source_arg(o) {
        Ok(SourceArg::Path(p)) => Ok(AnglesInput::Path(p)),
        _ => Err(PyTypeError::new_err(format!(
            "angles: each source is a path, a (path, bytes) tuple or an Arrow marker table \
             from freexo.read, got {}",
            type_name(o)
        ))),
    }
}

/// The settings of `freexo angles`, converted from Python arguments.
struct AnglesArgs {
    markers: Option<String>,
    side: freexo_core::human::Side,
    oc: Option<[f64; 3]>,
    model: Option<PathBuf>,
    gh: GhMethod,
    fill_gaps: Option<usize>,
}

impl AnglesArgs {
    fn new(
        markers: Option<&str>,
        side: &str,
        oc: Option<[f64; 3]>,
        model: Option<PathBuf>,
        gh: &str,
        fill_gaps: Option<usize>,
    ) -> PyResult<Self> {
        Ok(Self {
            markers: markers.map(str::to_owned),
            side: side
                .parse()
                .map_err(|e: freexo_core::Error| PyValueError::new_err(e.to_string()))?,
            oc,
            model,
            gh: parse(gh)?,
            fill_gaps,
        })
    }

    /// The preset and the options (the files they name are read here, without the GIL).
    fn options(&self) -> Result<(Option<Preset>, AnglesOptions), Error> {
        let preset = self.markers.as_deref().map(Preset::from_spec).transpose()?;
        let base = AnglesOptions {
            side: self.side,
            oc_m: self.oc,
            model: kinematic_model(self.model.as_deref())?,
            gh_method: self.gh,
            fill_gaps_max_frames: self.fill_gaps,
            ..AnglesOptions::default()
        };
        Ok((preset, base))
    }
}

/// angles(sources, *, markers=None, side="right", oc=None, model=None, gh="auto", fill_gaps=None, motive_up="y") -> list[pyarrow.Table]
///
/// What `freexo angles` computes for the same inputs, one table per source in input order
/// (the columns of `<stem>.angles.parquet`: humerus/girdle angles and θb1…θb7 [rad], wrist
/// target [m, unit quaternion; thorax frame], quality flags; its `freexo.angles` metadata).
/// `Oc` is fitted once per subject and session (the calibration trial when present). A
/// source is a path (mocap file or marker Parquet), a `(path, bytes)` tuple, or a marker
/// table from `freexo.read`. The first source that fails raises its error.
#[pyfunction]
#[pyo3(signature = (sources, *, markers=None, side="right", oc=None, model=None, gh="auto", fill_gaps=None, motive_up="y"))]
#[allow(clippy::too_many_arguments)]
fn angles(
    py: Python<'_>,
    sources: &Bound<'_, PyAny>,
    markers: Option<&str>,
    side: &str,
    oc: Option<[f64; 3]>,
    model: Option<PathBuf>,
    gh: &str,
    fill_gaps: Option<usize>,
    motive_up: &str,
) -> PyResult<Vec<Py<PyAny>>> {
    let inputs: Vec<AnglesInput> = sources
        .try_iter()
        .map_err(|_| PyTypeError::new_err("sources: expected an iterable of sources"))?
        .map(|o| angles_input(&o?))
        .collect::<PyResult<_>>()?;
    let read = settings(None, motive_up)?.read_options();
    let opts = AnglesArgs::new(markers, side, oc, model, gh, fill_gaps)?;
    let tables = py
        .detach(|| -> Result<Vec<(String, RecordBatch)>, Error> {
            let (preset, base) = opts.options()?;
            let recs: Vec<(PathBuf, Result<Recording, Error>)> = inputs
                .into_iter()
                .map(|i| match i {
                    AnglesInput::Path(p) => {
                        let r = read_input(&p, &read);
                        (p, r)
                    }
                    AnglesInput::Bytes(p, b) => {
                        let r = sniff::parse_bytes_with(&b, &p, &read);
                        (p, r)
                    }
                    AnglesInput::Table(p, meta, rows, batches) => {
                        let r = parquet_io::recording_from_table(
                            &meta,
                            rows,
                            batches.into_iter().map(Ok),
                            &p,
                        );
                        (p, r)
                    }
                })
                .collect();
            compute_inputs(recs, preset.as_ref(), &base)
                .into_iter()
                .map(|t| {
                    let t = t?;
                    Ok((t.meta.source.clone(), t.to_arrow()?))
                })
                .collect()
        })
        .map_err(py_err)?;
    tables
        .into_iter()
        .map(|(source, b)| warned_pyarrow(py, b.schema(), vec![b], &source))
        .collect()
}

/// An angles argument: a path to an angles Parquet file or an angles table.
fn angles_trial(py: Python<'_>, o: &Bound<'_, PyAny>) -> PyResult<AnglesTrial> {
    if o.hasattr("__arrow_c_stream__")? || o.hasattr("__arrow_c_array__")? {
        let table = o.extract::<AnyRecordBatch>()?.into_table()?;
        let (batches, schema) = table.into_inner();
        return py
            .detach(|| {
                let batch =
                    arrow_select::concat::concat_batches(&schema, &batches).map_err(|e| {
                        Error::Parquet {
                            path: "<table>".into(),
                            message: e.to_string(),
                        }
                    })?;
                AnglesTrial::from_batch(batch)
            })
            .map_err(py_err);
    }
    match source_arg(o) {
        Ok(SourceArg::Path(p)) => py.detach(|| AnglesTrial::read(&p)).map_err(py_err),
        _ => Err(PyTypeError::new_err(format!(
            "angles: expected a path to an angles Parquet file or an Arrow table from \
             freexo.angles, got {}",
            type_name(o)
        ))),
    }
}

/// The girdle-rhythm model written by `freexo train` (MLS-SVR predictor, polynomial
/// baseline, offline filter settings).
#[pyclass(module = "freexo", name = "GirdleModel", frozen)]
struct GirdleModel {
    inner: Model,
    path: PathBuf,
}

/// A 1-D float64 input: a numpy array (anything `numpy.asarray` would give float64 from is
/// not accepted: pass float64) or an Arrow float64 array.
fn f64_column(o: &Bound<'_, PyAny>, what: &str) -> PyResult<Vec<f64>> {
    if let Ok(a) = o.extract::<PyReadonlyArray1<'_, f64>>() {
        return Ok(a.as_array().iter().copied().collect());
    }
    if o.hasattr("__arrow_c_array__")? {
        let a = o.extract::<PyArray>()?;
        let a = a.array();
        if a.data_type() == &DataType::Float64 {
            let a = a.as_primitive::<Float64Type>();
            return Ok((0..a.len())
                .map(|i| if a.is_valid(i) { a.value(i) } else { f64::NAN })
                .collect());
        }
        return Err(PyTypeError::new_err(format!(
            "{what}: expected a float64 array, got Arrow {}",
            a.data_type()
        )));
    }
    Err(PyTypeError::new_err(format!(
        "{what}: expected a 1-D float64 numpy array or an Arrow float64 array, got {}",
        type_name(o)
    )))
}

#[pymethods]
impl GirdleModel {
    /// GirdleModel.load(path) -> GirdleModel
    ///
    /// Reads a model file written by `freexo train` (checks its format and version).
    #[staticmethod]
    fn load(py: Python<'_>, path: PathBuf) -> PyResult<Self> {
        let inner = py.detach(|| Model::read(&path)).map_err(py_err)?;
        Ok(Self { inner, path })
    }

    /// predict(phi_po, phi_az, *, predictor="mlssvr") -> (phi_ed, phi_pr)
    ///
    /// Girdle angles (elevation/depression φed, protraction/retraction φpr, rad) predicted
    /// from the humerus angles (polar φpo: 0 hanging, π/2 horizontal; azimuth φaz: 0
    /// abduction, +π/2 flexion; rad, thorax frame), vectorised over
    /// equal-length 1-D float64 arrays (numpy or Arrow); NaN in → NaN out. `predictor` is
    /// `"mlssvr"` (the paper's model) or `"polynomial"` (the baseline). Equal to
    /// `freexo evaluate --no-filter`'s `mlssvr_phi_*` / `poly_phi_*` columns.
    #[pyo3(signature = (phi_po, phi_az, *, predictor="mlssvr"))]
    fn predict<'py>(
        &self,
        py: Python<'py>,
        phi_po: &Bound<'py, PyAny>,
        phi_az: &Bound<'py, PyAny>,
        predictor: &str,
    ) -> PyResult<ArrayPair<'py>> {
        let po = f64_column(phi_po, "phi_po")?;
        let az = f64_column(phi_az, "phi_az")?;
        if po.len() != az.len() {
            return Err(PyValueError::new_err(format!(
                "phi_po has {} values, phi_az {}: expected equal lengths",
                po.len(),
                az.len()
            )));
        }
        let predictor: Predictor = parse(predictor)?;
        let humerus: Vec<[f64; 2]> = po.into_iter().zip(az).map(|(a, b)| [a, b]).collect();
        let out = py
            .detach(|| self.inner.predict(predictor, &humerus, &self.path))
            .map_err(py_err)?;
        let col = |k: usize| PyArray1::from_iter(py, out.iter().map(|r| r[k]));
        Ok((col(0), col(1)))
    }

    /// The offline low-pass cutoff of `freexo evaluate`, Hz (`None` = off).
    #[getter]
    fn filter_hz(&self) -> Option<f64> {
        self.inner.doc.filter_hz
    }

    /// The training's fallbacks and degraded methods (subsampling, a reduced grid, an optimum
    /// on the grid's edge, the fold scheme), as `freexo train` recorded them.
    #[getter]
    fn warnings(&self) -> Vec<String> {
        self.inner.doc.warnings.clone()
    }

    /// The model document as JSON (what `freexo train` wrote).
    fn to_json(&self) -> String {
        self.inner.to_json()
    }

    fn __repr__(&self) -> String {
        format!("GirdleModel.load({:?})", self.path.display().to_string())
    }
}

/// ik(angles, model, *, solver="both", kinematic_model=None) -> pyarrow.Table
///
/// `freexo ik` on one trial: CTPPG-IK and/or J-IK along the trial's baseline wrist
/// trajectory at the FMU's 1 ms tick, the table of `<trial>.ik.parquet` (θ1…θ7 [rad],
/// errors [rad, m], iterations, convergence per frame and solver). `angles` is an angles
/// Parquet path or a table from `freexo.angles`; `model` a `GirdleModel` or a model path.
#[pyfunction]
#[pyo3(signature = (angles, model, *, solver="both", kinematic_model=None))]
fn ik(
    py: Python<'_>,
    angles: &Bound<'_, PyAny>,
    model: &Bound<'_, PyAny>,
    solver: &str,
    kinematic_model: Option<PathBuf>,
) -> PyResult<Py<PyAny>> {
    let trial = angles_trial(py, angles)?;
    let solver: SolverChoice = parse(solver)?;
    let loaded;
    let model: &Model = if let Ok(m) = model.cast::<GirdleModel>() {
        loaded = m.get().inner.clone();
        &loaded
    } else if let Ok(p) = model.extract::<PathBuf>() {
        loaded = py.detach(|| Model::read(&p)).map_err(py_err)?;
        &loaded
    } else {
        return Err(PyTypeError::new_err(format!(
            "model: expected a GirdleModel or a path, got {}",
            type_name(model)
        )));
    };
    let batch = py
        .detach(|| -> Result<RecordBatch, Error> {
            let kin =
                freexo_study::experiment::ik_run::kinematic_model(kinematic_model.as_deref())?;
            let runs: Vec<IkFrames> = run_trial(model, &kin, &trial, solver)?;
            Ok(IkFrames::to_batch(&runs))
        })
        .map_err(py_err)?;
    let source = trial.path.display().to_string();
    warned_pyarrow(py, batch.schema(), vec![batch], &source)
}

/// Runs one of the engines' map steps (`freexo_study::engine`) on the (path, content)
/// columns with the GIL released; its error as the matching Python exception.
fn map_step<T: Send>(
    py: Python<'_>,
    paths: PyArray,
    contents: PyArray,
    settings: &ConvertSettings,
    step: fn(&ArrayRef, &ArrayRef, &ConvertSettings) -> freexo_io::Result<T>,
) -> PyResult<T> {
    let (paths, contents) = (paths.into_inner().0, contents.into_inner().0);
    py.detach(|| step(&paths, &contents, settings))
        .map_err(py_err)
}

/// engine_convert(paths, contents, *, markers=None, motive_up="y") -> (pyarrow.Table, pyarrow.RecordBatch)
///
/// The map step of the Spark and Ray conversions, each file parsed once. First the marker
/// rows of every file that converts, with its `path` (the source: with `frame` and `marker` a
/// row's unique key) and its `subject` and `trial` partition values (those of `freexo convert
/// --partition`); `path`, `subject` and `trial` are dictionary-encoded. Then one row per file:
/// what `freexo convert` keeps in a marker file's metadata (path, sha256, format, rate, units,
/// first frame, subject, trial, labels, events, warnings) and `error`, the message `freexo
/// convert` reports for a file that fails (null when it converts; such a file has no marker
/// row). Files that are not recordings by their first bytes give neither.
#[pyfunction]
#[pyo3(signature = (paths, contents, *, markers=None, motive_up="y"))]
fn engine_convert(
    py: Python<'_>,
    paths: PyArray,
    contents: PyArray,
    markers: Option<&str>,
    motive_up: &str,
) -> PyResult<(Py<PyAny>, Py<PyAny>)> {
    let settings = settings(markers, motive_up)?;
    let (markers, files) = map_step(py, paths, contents, &settings, engine::convert_batches)?;
    Ok((
        to_pyarrow(py, freexo_io::schema::engine_markers(), markers)?,
        PyRecordBatch::new(files).into_pyarrow(py)?.unbind(),
    ))
}

/// engine_session_keys(paths, contents, *, motive_up="y") -> pyarrow.RecordBatch
///
/// The (subject, session) of every row, aligned with the input (null for a file that fails
/// or is not a recording): the grouping key of `--angles` on Spark and Ray.
#[pyfunction]
#[pyo3(signature = (paths, contents, *, motive_up="y"))]
fn engine_session_keys(
    py: Python<'_>,
    paths: PyArray,
    contents: PyArray,
    motive_up: &str,
) -> PyResult<Py<PyAny>> {
    let settings = settings(None, motive_up)?;
    let batch = map_step(py, paths, contents, &settings, engine::session_keys)?;
    Ok(PyRecordBatch::new(batch).into_pyarrow(py)?.unbind())
}

/// engine_angles(paths, contents, *, markers=None, side="right", oc=None, model=None, gh="auto", fill_gaps=None, motive_up="y") -> pyarrow.Table
///
/// `freexo angles` over whole sessions on Spark and Ray: per file its angles rows with
/// `path`, `subject`, `trial` and `warnings` (the file's `freexo.warnings` JSON array), or
/// one row with its `error`.
#[pyfunction]
#[pyo3(signature = (paths, contents, *, markers=None, side="right", oc=None, model=None, gh="auto", fill_gaps=None, motive_up="y"))]
#[allow(clippy::too_many_arguments)]
fn engine_angles(
    py: Python<'_>,
    paths: PyArray,
    contents: PyArray,
    markers: Option<&str>,
    side: &str,
    oc: Option<[f64; 3]>,
    model: Option<PathBuf>,
    gh: &str,
    fill_gaps: Option<usize>,
    motive_up: &str,
) -> PyResult<Py<PyAny>> {
    let settings = settings(None, motive_up)?;
    let opts = AnglesArgs::new(markers, side, oc, model, gh, fill_gaps)?;
    let (paths, contents) = (paths.into_inner().0, contents.into_inner().0);
    let batches = py
        .detach(|| {
            let (preset, base) = opts.options()?;
            engine::angles_batches(&paths, &contents, &settings, preset.as_ref(), &base)
        })
        .map_err(py_err)?;
    to_pyarrow(py, freexo_io::schema::engine_angles(), batches)
}

/// exit_status(max_failed, inputs, failed) -> (int, str | None)
///
/// The exit rule of `freexo convert` and `freexo angles` (`--max-failed N|P%`,
/// `freexo_io::batch::MaxFailed`) for the Spark and Ray conversions: (0 when the
/// `failed` files among the `inputs` handled are within `max_failed`, else 3; the line to
/// print after the summary, None when no file failed). Raises `ValueError` naming a bad
/// `max_failed` (`-1`, `abc`, `150%`).
#[pyfunction]
fn exit_status(max_failed: &str, inputs: usize, failed: usize) -> PyResult<(u8, Option<String>)> {
    let m: freexo_io::batch::MaxFailed = max_failed.parse().map_err(PyValueError::new_err)?;
    Ok((m.exit_code(failed, inputs), m.verdict(failed, inputs)))
}

/// The version of the Rust library (`freexo-pipeline`).
#[pyfunction]
fn version() -> &'static str {
    parquet_io::READER_VERSION
}

/// The `freexo._native` module.
#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add_function(wrap_pyfunction!(read, m)?)?;
    m.add_function(wrap_pyfunction!(read_analog, m)?)?;
    m.add_function(wrap_pyfunction!(read_rigid_bodies, m)?)?;
    m.add_function(wrap_pyfunction!(angles, m)?)?;
    m.add_function(wrap_pyfunction!(ik, m)?)?;
    m.add_function(wrap_pyfunction!(engine_convert, m)?)?;
    m.add_function(wrap_pyfunction!(engine_session_keys, m)?)?;
    m.add_function(wrap_pyfunction!(engine_angles, m)?)?;
    m.add_function(wrap_pyfunction!(exit_status, m)?)?;
    m.add_function(wrap_pyfunction!(version, m)?)?;
    m.add_class::<GirdleModel>()?;
    for (name, ty) in [
        ("FreexoError", py.get_type::<FreexoError>()),
        ("FormatError", py.get_type::<FormatError>()),
        ("FileError", py.get_type::<FileError>()),
        ("ParquetError", py.get_type::<ParquetError>()),
        ("MissingMarkerError", py.get_type::<MissingMarkerError>()),
        ("NoUsableFramesError", py.get_type::<NoUsableFramesError>()),
        ("ComputeError", py.get_type::<ComputeError>()),
        ("FreexoWarning", py.get_type::<FreexoWarning>()),
    ] {
        m.add(name, ty)?;
    }
    Ok(())
}
