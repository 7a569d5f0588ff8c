//! Every Arrow schema the pipeline writes, each defined once, with units in field metadata
//! (key [`UNIT`]) and the file-level key-value metadata keys.
//!
//! **Markers** (long layout, one row per frame × marker, a missing sample is a row with null
//! coordinates — never zeros, never an absent row):
//!
//! | column | type | unit | null |
//! |---|---|---|---|
//! | `frame` | u32 | — source frame number | no |
//! | `time_s` | f64 | s, `(frame − first_frame) / rate` | no |
//! | `marker` | dictionary<i32, utf8> | — label without subject prefix | no |
//! | `x_m`, `y_m`, `z_m` | f64 | m, lab frame (Z up) | yes: missing |
//! | `residual` | f32 | source units (usually mm) | yes: unknown or missing |
//!
//! **Analog** (long layout, one row per sample × channel):
//!
//! | column | type | unit | null |
//! |---|---|---|---|
//! | `sample` | u32 | — 0-based sample index | no |
//! | `time_s` | f64 | s, `sample / analog rate` | no |
//! | `channel` | dictionary<i32, utf8> | — | no |
//! | `value` | f64 | the channel's unit (column `unit`) | yes: NaN in source |
//! | `unit` | dictionary<i32, utf8> | — | no |
//!
//! **Rigid bodies** (long layout, one row per frame × body, on the marker table's frames; a
//! missing sample is a row with nulls):
//!
//! | column | type | unit | null |
//! |---|---|---|---|
//! | `frame` | u32 | — source frame number | no |
//! | `time_s` | f64 | s, `(frame − first_frame) / rate` | no |
//! | `body` | dictionary<i32, utf8> | — body name | no |
//! | `qw`, `qx`, `qy`, `qz` | f64 | 1, unit quaternion body → lab (Z up), scalar first | yes: not tracked, or no quaternion in the source |
//! | `x_m`, `y_m`, `z_m` | f64 | m, body origin in the lab frame (Z up) | yes: not tracked |
//! | `mean_error_m` | f64 | m, mean marker error of the body's fit | yes: unknown or not tracked |

use arrow_schema::{DataType, Field, Schema, SchemaRef};
use std::collections::HashMap;
use std::sync::{Arc, OnceLock};

/// Field-metadata key holding a column's physical unit.
pub const UNIT: &str = "unit";

/// File key-value metadata keys, all prefixed `freexo.`.
pub mod keys {
    /// Source file path as given to the converter.
    pub const SOURCE_PATH: &str = "freexo.source_path";
    /// Hex sha256 of the source file's bytes (resumable batches compare it).
    pub const SOURCE_SHA256: &str = "freexo.source_sha256";
    /// Detected source format (`c3d`, `nexus_csv`, `trc`, `motive_csv`, `qualisys_tsv`, `synthetic`).
    pub const FORMAT: &str = "freexo.format";
    /// The source's length unit before conversion to metres.
    pub const ORIGINAL_UNITS: &str = "freexo.original_units";
    /// Point rate, Hz.
    pub const RATE_HZ: &str = "freexo.rate_hz";
    /// The source's first frame number.
    pub const FIRST_FRAME: &str = "freexo.first_frame";
    /// Number of frames.
    pub const N_FRAMES: &str = "freexo.n_frames";
    /// Subject name (empty when unknown).
    pub const SUBJECT: &str = "freexo.subject";
    /// Trial name (empty when unknown).
    pub const TRIAL: &str = "freexo.trial";
    /// JSON array of marker labels in storage order.
    pub const MARKER_LABELS: &str = "freexo.marker_labels";
    /// JSON array of events `{label, context, time_s}`.
    pub const EVENTS: &str = "freexo.events";
    /// JSON array of reader warnings.
    pub const WARNINGS: &str = "freexo.warnings";
    /// JSON object of format-specific extras.
    pub const EXTRA: &str = "freexo.extra";
    /// JSON object `{name, roles: {role: label}, missing: [role]}` when a preset was given.
    pub const PRESET: &str = "freexo.preset";
    /// `freexo-pipeline <version>` of the writer.
    pub const READER_VERSION: &str = "freexo.reader_version";
    /// JSON object of the `freexo convert` options that change its output (`motive_up`, the
    /// `--markers` preset); a resumable batch redoes a file when they differ.
    pub const CONVERT_SETTINGS: &str = "freexo.convert_settings";
    /// Analog rate, Hz (analog file only).
    pub const ANALOG_RATE_HZ: &str = "freexo.analog_rate_hz";
    /// JSON array of rigid-body names in storage order (rigid-body file only).
    pub const BODY_NAMES: &str = "freexo.body_names";
}

fn with_unit(field: Field, unit: &str) -> Field {
    field.with_metadata(HashMap::from([(UNIT.to_string(), unit.to_string())]))
}

/// The type of the engines' columns whose value is the same on every row of a file (`path`,
/// `subject`, `trial`): a dictionary (int32 keys, utf8 values), so that millions of marker
/// rows do not each carry a copy of the path. Spark, which has no dictionary type, gets them
/// as plain strings (`freexo.spark`).
pub fn per_file() -> DataType {
    dictionary()
}

fn dictionary() -> DataType {
    DataType::Dictionary(Box::new(DataType::Int32), Box::new(DataType::Utf8))
}

/// The long marker schema (see the module docs).
pub fn markers() -> SchemaRef {
    static S: OnceLock<SchemaRef> = OnceLock::new();
    S.get_or_init(|| {
        Arc::new(Schema::new(vec![
            Field::new("frame", DataType::UInt32, false),
            with_unit(Field::new("time_s", DataType::Float64, false), "s"),
            Field::new("marker", dictionary(), false),
            with_unit(Field::new("x_m", DataType::Float64, true), "m"),
            with_unit(Field::new("y_m", DataType::Float64, true), "m"),
            with_unit(Field::new("z_m", DataType::Float64, true), "m"),
            with_unit(
                Field::new("residual", DataType::Float32, true),
                "source units (mm)",
            ),
        ]))
    })
    .clone()
}

/// The long analog schema (see the module docs).
pub fn analog() -> SchemaRef {
    static S: OnceLock<SchemaRef> = OnceLock::new();
    S.get_or_init(|| {
        Arc::new(Schema::new(vec![
            Field::new("sample", DataType::UInt32, false),
            with_unit(Field::new("time_s", DataType::Float64, false), "s"),
            Field::new("channel", dictionary(), false),
            with_unit(
                Field::new("value", DataType::Float64, true),
                "column `unit`",
            ),
            Field::new("unit", dictionary(), false),
        ]))
    })
    .clone()
}

/// Quaternion columns of the rigid-body table, scalar first.
pub const QUATERNION_COLUMNS: [&str; 4] = ["qw", "qx", "qy", "qz"];

/// The long rigid-body schema (see the module docs).
pub fn rigid_bodies() -> SchemaRef {
    static S: OnceLock<SchemaRef> = OnceLock::new();
    S.get_or_init(|| {
        let mut f = vec![
            Field::new("frame", DataType::UInt32, false),
            with_unit(Field::new("time_s", DataType::Float64, false), "s"),
            Field::new("body", dictionary(), false),
        ];
        for c in QUATERNION_COLUMNS {
            f.push(with_unit(Field::new(c, DataType::Float64, true), "1"));
        }
        for c in ["x_m", "y_m", "z_m", "mean_error_m"] {
            f.push(with_unit(Field::new(c, DataType::Float64, true), "m"));
        }
        Arc::new(Schema::new(f))
    })
    .clone()
}

// --- angles schema (issue 5) ---

/// File key-value metadata key of the angles and ground-truth files: a JSON object with the
/// methods, `Oc` (fit, radius, SC distance), subject scaling and warnings.
pub const ANGLES_METADATA_KEY: &str = "freexo.angles";

/// Angle columns of the **angles** file, in order (rad, nullable: null = not computable).
pub const ANGLE_COLUMNS: [&str; 11] = [
    "phi_po", "phi_az", "phi_ed", "phi_pr", "theta_b1", "theta_b2", "theta_b3", "theta_b4",
    "theta_b5", "theta_b6", "theta_b7",
];

/// Wrist target pose columns of the angles file (thorax/base frame; m, then a unit quaternion).
pub const WRIST_COLUMNS: [&str; 7] = [
    "wrist_x_m",
    "wrist_y_m",
    "wrist_z_m",
    "wrist_qw",
    "wrist_qx",
    "wrist_qy",
    "wrist_qz",
];

/// Quality-flag columns of the angles file (bool, never null).
pub const FLAG_COLUMNS: [&str; 4] = [
    "missing_landmarks",
    "azimuth_ill_defined",
    "low_quality",
    "gap_filled",
];

/// The **angles** schema (one row per frame; `freexo angles`):
///
/// | column | type | unit | null |
/// |---|---|---|---|
/// | `frame`, `time_s` | u32, f64 | —, s | no |
/// | `phi_po`, `phi_az`, `phi_ed`, `phi_pr` | f64 | rad (CONVENTIONS.md) | yes: missing landmarks |
/// | `theta_b1` … `theta_b7` | f64 | rad, baseline joint angles (paper Eq. 16–18) | yes |
/// | `wrist_x_m`, `wrist_y_m`, `wrist_z_m` | f64 | m, thorax frame | yes |
/// | `wrist_qw`, `wrist_qx`, `wrist_qy`, `wrist_qz` | f64 | unit quaternion, thorax frame | yes |
/// | `missing_landmarks`, `azimuth_ill_defined`, `low_quality`, `gap_filled` | bool | — | no |
pub fn angles() -> SchemaRef {
    static S: OnceLock<SchemaRef> = OnceLock::new();
    S.get_or_init(|| {
        let mut f = vec![
            Field::new("frame", DataType::UInt32, false),
            with_unit(Field::new("time_s", DataType::Float64, false), "s"),
        ];
        for c in ANGLE_COLUMNS {
            f.push(with_unit(Field::new(c, DataType::Float64, true), "rad"));
        }
        for (i, c) in WRIST_COLUMNS.iter().enumerate() {
            let unit = if i < 3 { "m" } else { "1" };
            f.push(with_unit(Field::new(*c, DataType::Float64, true), unit));
        }
        for c in FLAG_COLUMNS {
            f.push(Field::new(c, DataType::Boolean, false));
        }
        Arc::new(Schema::new(f))
    })
    .clone()
}

/// Ground-truth columns of the synthetic generator's `*.truth.parquet` (rad; after `frame`,
/// `time_s`, `repetition`): the humerus and girdle angles and the generator's arm joints.
pub const TRUTH_COLUMNS: [&str; 7] = [
    "phi_po",
    "phi_az",
    "phi_ed",
    "phi_pr",
    "humeral_rotation",
    "elbow_flexion",
    "pronation",
];

/// The synthetic **ground-truth** schema (one row per frame; `freexo synth`): `frame` u32,
/// `time_s` f64 (s), `repetition` u32, [`TRUTH_COLUMNS`] f64 (rad), then the exact wrist centre
/// `wrist_x_m`, `wrist_y_m`, `wrist_z_m` (m, thorax frame). Nothing is null.
pub fn synth_truth() -> SchemaRef {
    static S: OnceLock<SchemaRef> = OnceLock::new();
    S.get_or_init(|| {
        let mut f = vec![
            Field::new("frame", DataType::UInt32, false),
            with_unit(Field::new("time_s", DataType::Float64, false), "s"),
            Field::new("repetition", DataType::UInt32, false),
        ];
        for c in TRUTH_COLUMNS {
            f.push(with_unit(Field::new(c, DataType::Float64, false), "rad"));
        }
        for c in &WRIST_COLUMNS[..3] {
            f.push(with_unit(Field::new(*c, DataType::Float64, false), "m"));
        }
        Arc::new(Schema::new(f))
    })
    .clone()
}

// --- evaluate / ik schemas (issue 6) ---
// `freexo evaluate`'s per-frame predictions and `freexo ik`'s per-frame joint angles; the
// file-level key [`KIND_KEY`] tells `freexo report` and `freexo mcap` which table a file holds.

/// Schema metadata key naming the table kind (`"predictions"` or `"ik"`).
pub const KIND_KEY: &str = "freexo.kind";
/// [`KIND_KEY`] value of `freexo evaluate`'s per-frame predictions.
pub const KIND_PREDICTIONS: &str = "predictions";
/// [`KIND_KEY`] value of `freexo ik`'s per-frame joint angles.
pub const KIND_IK: &str = "ik";
/// Schema metadata key of the output format version.
pub const VERSION_KEY: &str = "freexo.version";
/// Current version of both tables.
pub const TABLE_VERSION: &str = "1";

fn field(name: &str, dt: DataType, nullable: bool, unit: &str, doc: &str) -> Field {
    let mut md = HashMap::new();
    if !unit.is_empty() {
        md.insert(UNIT.to_string(), unit.to_string());
    }
    md.insert("description".to_string(), doc.to_string());
    Field::new(name, dt, nullable).with_metadata(md)
}

fn rad(name: &str, doc: &str) -> Field {
    field(name, DataType::Float64, true, "rad", doc)
}

fn common(kind: &str) -> (Vec<Field>, HashMap<String, String>) {
    let fields = vec![
        field(
            "frame",
            DataType::Int64,
            false,
            "",
            "source frame number (counted from the file's first frame)",
        ),
        field(
            "time_s",
            DataType::Float64,
            false,
            "s",
            "(frame - first frame) / rate",
        ),
        field("trial", DataType::Utf8, false, "", "trial name"),
        field(
            "motion",
            DataType::Utf8,
            false,
            "",
            "ADL motion (reach_to_mouth, clean_table, touch_head, arm_cycling, or the trial name)",
        ),
    ];
    let md = HashMap::from([
        (KIND_KEY.to_string(), kind.to_string()),
        (VERSION_KEY.to_string(), TABLE_VERSION.to_string()),
    ]);
    (fields, md)
}

/// Names of the prediction columns: measured and predicted girdle angles for both models.
pub mod predictions {
    /// Measured humerus polar angle φpo (input), rad.
    pub const PHI_PO: &str = "phi_po";
    /// Measured humerus azimuth φaz (input), rad.
    pub const PHI_AZ: &str = "phi_az";
    /// Measured girdle elevation φed (θ1 target), rad.
    pub const PHI_ED: &str = "phi_ed";
    /// Measured girdle protraction φpr (θ2 target), rad.
    pub const PHI_PR: &str = "phi_pr";
    /// MLS-SVR predicted φed, rad (low-passed when the filter is on).
    pub const MLS_ED: &str = "mlssvr_phi_ed";
    /// MLS-SVR predicted φpr, rad.
    pub const MLS_PR: &str = "mlssvr_phi_pr";
    /// Polynomial (Eq. 19) predicted φed, rad.
    pub const POLY_ED: &str = "poly_phi_ed";
    /// Polynomial (Eq. 20) predicted φpr, rad.
    pub const POLY_PR: &str = "poly_phi_pr";
}

/// The per-frame predictions table (`freexo evaluate -o DIR` → `DIR/<trial>.predictions.parquet`).
pub fn predictions_schema() -> SchemaRef {
    static S: OnceLock<SchemaRef> = OnceLock::new();
    S.get_or_init(|| {
        use predictions::*;
        let (mut f, md) = common(KIND_PREDICTIONS);
        f.extend([
            rad(PHI_PO, "measured humerus polar angle (input)"),
            rad(PHI_AZ, "measured humerus azimuth (input)"),
            rad(PHI_ED, "measured girdle elevation/depression"),
            rad(PHI_PR, "measured girdle protraction/retraction"),
            rad(
                MLS_ED,
                "MLS-SVR predicted elevation (zero-phase low-passed if the filter is on)",
            ),
            rad(
                MLS_PR,
                "MLS-SVR predicted protraction (zero-phase low-passed if the filter is on)",
            ),
            rad(
                POLY_ED,
                "polynomial baseline predicted elevation (same filter)",
            ),
            rad(
                POLY_PR,
                "polynomial baseline predicted protraction (same filter)",
            ),
        ]);
        Arc::new(Schema::new_with_metadata(f, md))
    })
    .clone()
}

/// Name of the column holding solver joint angle `k` (1-based): `theta_k`.
pub fn theta_col(k: usize) -> String {
    format!("theta_{k}")
}

/// Name of the column holding baseline joint angle `k` (1-based): `theta_bk`.
pub fn theta_b_col(k: usize) -> String {
    format!("theta_b{k}")
}

/// Names of the scalar IK columns.
pub mod ik {
    /// Solver name: `ctppg` or `jik`.
    pub const SOLVER: &str = "solver";
    /// Girdle target θ̂1 given to the solver (the predictor's φed; J-IK: same value, unused), rad.
    pub const TARGET_1: &str = "target_theta_1";
    /// Girdle target θ̂2 (the predictor's φpr), rad.
    pub const TARGET_2: &str = "target_theta_2";
    /// Eθ1 = |θ̂1 − θ1|, rad (Table 2).
    pub const E_THETA1: &str = "e_theta1_rad";
    /// Eθ2 = |θ̂2 − θ2|, rad (Table 2).
    pub const E_THETA2: &str = "e_theta2_rad";
    /// Eω = |rotation vector of R_target·R_currentᵀ|, rad (Table 2).
    pub const E_OMEGA: &str = "e_omega_rad";
    /// |p_target − p_current| at the wrist centre, m.
    pub const E_POS: &str = "e_pos_m";
    /// Solver iterations used for this frame (summed over its ticks).
    pub const ITERATIONS: &str = "iterations";
    /// Whether the solver met its tolerances at this frame.
    pub const CONVERGED: &str = "converged";
}

/// The per-frame IK table (`freexo ik -o DIR` → `DIR/<trial>.ik.parquet`), long by solver: one
/// row per (frame, solver) with θ1…θ7, the baseline θb1…θb7, the girdle targets and errors.
pub fn ik_schema() -> SchemaRef {
    static S: OnceLock<SchemaRef> = OnceLock::new();
    S.get_or_init(|| {
        use ik::*;
        let (mut f, md) = common(KIND_IK);
        f.push(field(SOLVER, DataType::Utf8, false, "", "ctppg or jik"));
        for k in 1..=7 {
            f.push(rad(&theta_col(k), "solver joint angle"));
        }
        for k in 1..=7 {
            f.push(rad(&theta_b_col(k), "baseline joint angle θb (paper §3.3)"));
        }
        f.extend([
            rad(TARGET_1, "girdle target θ̂1 from the predictor"),
            rad(TARGET_2, "girdle target θ̂2 from the predictor"),
            rad(E_THETA1, "|θ̂1 − θ1|"),
            rad(E_THETA2, "|θ̂2 − θ2|"),
            rad(E_OMEGA, "orientation error norm"),
            field(
                E_POS,
                DataType::Float64,
                true,
                "m",
                "wrist position error norm",
            ),
            field(ITERATIONS, DataType::UInt32, false, "", "solver iterations"),
            field(CONVERGED, DataType::Boolean, false, "", "tolerances met"),
        ]);
        Arc::new(Schema::new_with_metadata(f, md))
    })
    .clone()
}

// --- distributed engines (issue 13) ---

/// The two Hive partition columns of `freexo convert --partition` (values by
/// [`crate::convert::partition_value`]), carried as columns by the engines' map steps.
pub const PARTITION_COLUMNS: [&str; 2] = ["subject", "trial"];

/// The marker rows of the Spark and Ray map steps (`freexo_study::engine::convert_batches`):
/// `path` (the source file, the key of the `recordings` table), the [`markers`] columns, then
/// `subject` and `trial` (the partition values; all three [`per_file`]). The engines write these two as
/// `subject=…/trial=…` folders, which gives the dataset of `freexo convert --partition`; the
/// `path` column keeps apart what the command keeps apart by file name (two sources of one
/// subject and trial, e.g. the same trial exported as C3D and CSV).
pub fn engine_markers() -> SchemaRef {
    static S: OnceLock<SchemaRef> = OnceLock::new();
    S.get_or_init(|| {
        let mut fields = vec![Field::new("path", per_file(), false)];
        fields.extend(markers().fields().iter().map(|f| f.as_ref().clone()));
        for c in PARTITION_COLUMNS {
            fields.push(Field::new(c, per_file(), false));
        }
        Arc::new(Schema::new(fields))
    })
    .clone()
}

/// One row per input file of the Spark and Ray conversions (`freexo_study::engine::convert_batches`):
/// `path`, `error` (the message `freexo convert` reports for a file that fails, null when it
/// converts) and, for a file that converts, what its marker file's metadata holds
/// ([`keys`]): `sha256`, `format`, `rate_hz` (Hz), `original_units`, `first_frame`,
/// `n_frames`, `subject`, `trial` (the partition values), `labels`, `events`, `warnings`
/// (JSON, as in the metadata). Split by the engines into a `recordings` and an `errors`
/// table.
pub fn engine_files() -> SchemaRef {
    static S: OnceLock<SchemaRef> = OnceLock::new();
    S.get_or_init(|| {
        let s = |n: &str| Field::new(n, DataType::Utf8, true);
        Arc::new(Schema::new(vec![
            Field::new("path", DataType::Utf8, false),
            s("error"),
            s("sha256"),
            s("format"),
            with_unit(Field::new("rate_hz", DataType::Float64, true), "Hz"),
            s("original_units"),
            Field::new("first_frame", DataType::Int64, true),
            Field::new("n_frames", DataType::Int64, true),
            s("subject"),
            s("trial"),
            s("labels"),
            s("events"),
            s("warnings"),
        ]))
    })
    .clone()
}

/// The angles rows of the Spark and Ray map steps (`freexo_study::engine::angles_batches`):
/// `path` (the source), `error` (null, or the message `freexo angles` reports for the file,
/// whose other columns are then null), the [`angles`] columns (nullable here), then
/// `subject` and `trial` (the partition values of the file's markers), then `warnings` (per
/// file, as [`engine_files`]' column: the JSON array the file's top-level
/// [`keys::WARNINGS`] holds in `freexo angles`' output; null on error rows). The engines
/// write the angles dataset without it and keep one row per file in `angles_recordings`.
pub fn engine_angles() -> SchemaRef {
    static S: OnceLock<SchemaRef> = OnceLock::new();
    S.get_or_init(|| {
        let mut fields = vec![
            Field::new("path", per_file(), false),
            Field::new("error", DataType::Utf8, true),
        ];
        fields.extend(
            angles()
                .fields()
                .iter()
                .map(|f| f.as_ref().clone().with_nullable(true)),
        );
        for c in PARTITION_COLUMNS {
            fields.push(Field::new(c, per_file(), true));
        }
        fields.push(Field::new("warnings", per_file(), true));
        Arc::new(Schema::new(fields))
    })
    .clone()
}
