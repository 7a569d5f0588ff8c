//! Small Parquet helpers for the experiment stages: read a whole file into one
//! [`RecordBatch`] with typed column getters, and write one batch atomically (through the
//! crate's one Parquet writer, [`freexo_io::parquet_io`]: a failed run never leaves a partial
//! file).

use crate::{Error, Result};
use arrow_array::cast::AsArray;
use arrow_array::{Array, ArrayRef, BooleanArray, Float64Array, RecordBatch};
use arrow_schema::{DataType, SchemaRef};
use freexo_io::parquet_io::{self, pq_err};
use freexo_io::schema;
use std::path::{Path, PathBuf};

/// One Parquet file read whole: its schema (with metadata) and all rows in one batch.
#[derive(Debug, Clone)]
pub struct Table {
    /// The file it came from (for error messages).
    pub path: PathBuf,
    /// The Arrow schema, including the file's key/value metadata.
    pub schema: SchemaRef,
    /// All rows.
    pub batch: RecordBatch,
}

impl Table {
    /// Reads a Parquet file. Errors name the file.
    pub fn read(path: &Path) -> Result<Table> {
        let (builder, _) = parquet_io::open(path)?;
        let schema = builder.schema().clone();
        let reader = builder.build().map_err(|e| pq_err(path, e))?;
        let mut batches = Vec::new();
        for b in reader {
            batches.push(b.map_err(|e| pq_err(path, e))?);
        }
        let batch =
            arrow_select::concat::concat_batches(&schema, &batches).map_err(|e| pq_err(path, e))?;
        Ok(Table {
            path: path.to_path_buf(),
            schema,
            batch,
        })
    }

    /// Number of rows.
    pub fn n_rows(&self) -> usize {
        self.batch.num_rows()
    }

    /// A key of the file's schema metadata.
    pub fn metadata(&self, key: &str) -> Option<&str> {
        self.schema.metadata().get(key).map(String::as_str)
    }

    /// Whether the table has a column of that name.
    pub fn has(&self, name: &str) -> bool {
        self.schema.index_of(name).is_ok()
    }

    /// Column names, in order.
    pub fn column_names(&self) -> Vec<String> {
        self.schema
            .fields()
            .iter()
            .map(|f| f.name().clone())
            .collect()
    }

    fn column(&self, name: &str) -> Result<&ArrayRef> {
        let i = self.schema.index_of(name).map_err(|_| Error::Malformed {
            path: self.path.clone(),
            field: name.into(),
            value: "missing".into(),
            reason: format!(
                "required column is absent (columns: {})",
                self.column_names().join(", ")
            ),
        })?;
        Ok(self.batch.column(i))
    }

    fn wrong_type(&self, name: &str, dt: &DataType, want: &str) -> Error {
        Error::Malformed {
            path: self.path.clone(),
            field: name.into(),
            value: format!("{dt}"),
            reason: format!("expected {want}"),
        }
    }

    /// A numeric column as `f64`, nulls as NaN (Float64/Float32/integers accepted).
    pub fn f64(&self, name: &str) -> Result<Vec<f64>> {
        use arrow_array::types::*;
        let a = self.column(name)?;
        // The same values as arrow's cast kernel gives (an integer beyond 2^53 rounds).
        Ok(match a.data_type() {
            DataType::Float64 => primitive::<Float64Type, _>(a, |v| v),
            DataType::Float32 => primitive::<Float32Type, _>(a, f64::from),
            DataType::Int64 => primitive::<Int64Type, _>(a, |v| v as f64),
            DataType::Int32 => primitive::<Int32Type, _>(a, f64::from),
            DataType::UInt32 => primitive::<UInt32Type, _>(a, f64::from),
            DataType::UInt64 => primitive::<UInt64Type, _>(a, |v| v as f64),
            dt => return Err(self.wrong_type(name, dt, "a numeric column")),
        }
        .into_iter()
        .map(|v| v.unwrap_or(f64::NAN))
        .collect())
    }

    /// An integer column as `i64` (nulls, and values beyond i64, are an error).
    pub fn i64(&self, name: &str) -> Result<Vec<i64>> {
        use arrow_array::types::*;
        let a = self.column(name)?;
        let values = match a.data_type() {
            DataType::Int64 => primitive::<Int64Type, _>(a, Some),
            DataType::Int32 => primitive::<Int32Type, _>(a, |v| Some(i64::from(v))),
            DataType::UInt32 => primitive::<UInt32Type, _>(a, |v| Some(i64::from(v))),
            DataType::UInt64 => primitive::<UInt64Type, _>(a, |v| i64::try_from(v).ok()),
            dt => return Err(self.wrong_type(name, dt, "an integer column")),
        };
        let nulls = a.null_count();
        let missing = values
            .iter()
            .filter(|v| !matches!(v, Some(Some(_))))
            .count();
        if missing > 0 {
            return Err(Error::Malformed {
                path: self.path.clone(),
                field: name.into(),
                value: format!("{} nulls, {} out of range", nulls, missing - nulls),
                reason: "an integer column without nulls is required".into(),
            });
        }
        Ok(values.into_iter().flatten().flatten().collect())
    }

    /// A string column (nulls as empty strings; Utf8, LargeUtf8, Utf8View or dictionaries of
    /// them).
    pub fn strings(&self, name: &str) -> Result<Vec<String>> {
        let a = self.column(name)?;
        string_values(a).ok_or_else(|| self.wrong_type(name, a.data_type(), "a string column"))
    }

    /// A boolean column (nulls as `false`).
    pub fn bools(&self, name: &str) -> Result<Vec<bool>> {
        let a = self.column(name)?;
        let Some(b) = a.as_any().downcast_ref::<BooleanArray>() else {
            return Err(self.wrong_type(name, a.data_type(), "a boolean column"));
        };
        Ok((0..b.len()).map(|i| !b.is_null(i) && b.value(i)).collect())
    }
}

/// Every row of a primitive column through `f` (`None` for a null row). The column's type must
/// be `T`'s (the caller matched on it).
fn primitive<T: arrow_array::ArrowPrimitiveType, U>(
    a: &ArrayRef,
    f: impl Fn(T::Native) -> U,
) -> Vec<Option<U>> {
    a.as_primitive::<T>().iter().map(|v| v.map(&f)).collect()
}

/// Every row of a string column as an owned string (a null row as ""): Utf8, LargeUtf8,
/// Utf8View, or a dictionary of any key type over one of them; `None` for another type.
fn string_values(a: &ArrayRef) -> Option<Vec<String>> {
    let own = |v: Option<&str>| v.unwrap_or("").to_string();
    Some(match a.data_type() {
        DataType::Utf8 => a.as_string::<i32>().iter().map(own).collect(),
        DataType::LargeUtf8 => a.as_string::<i64>().iter().map(own).collect(),
        DataType::Utf8View => a.as_string_view().iter().map(own).collect(),
        DataType::Dictionary(_, _) => {
            let d = a.as_any_dictionary();
            let values = string_values(d.values())?;
            let keys = d.normalized_keys();
            (0..a.len())
                .map(|i| match a.is_null(i) {
                    true => String::new(),
                    false => values[keys[i]].clone(),
                })
                .collect()
        }
        _ => return None,
    })
}

/// A nullable `f64` Arrow column from values where NaN means missing.
pub fn nullable_f64(values: &[f64]) -> ArrayRef {
    std::sync::Arc::new(Float64Array::from_iter(
        values.iter().map(|v| v.is_finite().then_some(*v)),
    ))
}

/// A name usable in a file name: ASCII alphanumerics, `-` and `_`, others as `_`.
pub fn file_safe(s: &str) -> String {
    s.chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '-' || c == '_' {
                c
            } else {
                '_'
            }
        })
        .collect()
}

/// Writes one batch to `path` atomically as Parquet (the crate's one writer: zstd level 3,
/// temp file + rename). The table's kind ([`schema::KIND_KEY`] in the batch's schema
/// metadata) picks the dictionary-encoded columns: the label columns of the predictions and
/// IK tables ([`parquet_io::PREDICTIONS_DICTIONARY_COLUMNS`],
/// [`parquet_io::IK_DICTIONARY_COLUMNS`]); any other table is written without dictionaries.
/// No key-value metadata beyond the schema's own.
pub fn write_parquet(path: &Path, batch: &RecordBatch) -> Result<()> {
    let dictionary_columns: &[&str] = match batch
        .schema_ref()
        .metadata()
        .get(schema::KIND_KEY)
        .map(String::as_str)
    {
        Some(schema::KIND_PREDICTIONS) => &parquet_io::PREDICTIONS_DICTIONARY_COLUMNS,
        Some(schema::KIND_IK) => &parquet_io::IK_DICTIONARY_COLUMNS,
        _ => &[],
    };
    let table = parquet_io::TableSpec {
        schema: batch.schema(),
        key_values: Vec::new(),
        dictionary_columns,
    };
    let opts = parquet_io::WriteOptions::new();
    parquet_io::write_batches(path, table, [Ok(batch.clone())], &opts)
}

pub use freexo_io::batch::write_bytes;

#[cfg(test)]
mod tests {
    //! The experiment's tables and the angles files through the one Parquet writer (moved
    //! from `freexo-io`'s `parquet_io` tests in issue 33: they exercise this crate's writers).
    use super::*;
    use arrow_array::{ArrayRef, RecordBatch, StringArray, UInt32Array};
    use arrow_schema::SchemaRef;
    use freexo_io::parquet_io::{
        IK_DICTIONARY_COLUMNS, PREDICTIONS_DICTIONARY_COLUMNS, READER_VERSION,
        TRUTH_DICTIONARY_COLUMNS, read_metadata,
    };
    use freexo_io::schema::keys;
    use std::sync::Arc;

    /// Dictionary columns of the `path` file (and that it has every column of `schema`).
    fn dictionary_columns_of(path: &Path, schema: &SchemaRef) -> Vec<String> {
        use parquet::file::reader::{FileReader, SerializedFileReader};
        let r = SerializedFileReader::new(std::fs::File::open(path).unwrap()).unwrap();
        let cols = r.metadata().row_group(0).columns().to_vec();
        let names: Vec<String> = cols.iter().map(|c| c.column_path().string()).collect();
        let expected: Vec<&str> = schema.fields().iter().map(|f| f.name().as_str()).collect();
        assert_eq!(names, expected);
        cols.iter()
            .filter(|c| c.dictionary_page_offset().is_some())
            .map(|c| c.column_path().string())
            .collect()
    }

    #[test]
    fn experiment_tables_dictionary_encode_their_label_columns_only() {
        use crate::experiment::frames::{IkFrames, PredictionFrames};
        use crate::experiment::io::{Table, write_parquet};
        let dir = tempfile::tempdir().unwrap();
        let n = 30;
        let pred = PredictionFrames {
            trial: "s2_touch_head".into(),
            motion: "touch_head".into(),
            frame: (0..n as i64).collect(),
            time_s: (0..n).map(|i| i as f64 / 60.0).collect(),
            phi_po: vec![0.5; n],
            phi_az: vec![0.4; n],
            phi_ed: vec![0.1; n],
            phi_pr: vec![-0.1; n],
            mls_ed: vec![0.11; n],
            mls_pr: vec![-0.09; n],
            poly_ed: vec![0.12; n],
            poly_pr: vec![-0.08; n],
            warnings: vec![],
        };
        let p = dir.path().join("t.predictions.parquet");
        write_parquet(&p, &pred.to_batch()).unwrap();
        assert_eq!(
            dictionary_columns_of(&p, &schema::predictions_schema()),
            PREDICTIONS_DICTIONARY_COLUMNS
        );
        assert_eq!(PredictionFrames::read(&p).unwrap(), pred);

        let run = |solver: &str| IkFrames {
            trial: "s2_touch_head".into(),
            motion: "touch_head".into(),
            solver: solver.into(),
            frame: (0..n as i64).collect(),
            time_s: (0..n).map(|i| i as f64 / 60.0).collect(),
            theta: vec![[0.1; 7]; n],
            theta_b: vec![[0.2; 7]; n],
            target: vec![[0.1, -0.1]; n],
            e_theta: vec![[1e-4, 2e-4]; n],
            e_omega_rad: vec![1e-5; n],
            e_pos_m: vec![1e-6; n],
            iterations: vec![3; n],
            converged: vec![true; n],
            warnings: vec![format!(
                "IK {solver}: a joint ended on its limit in 1 of {n} solves (θ4 1): solution clamped"
            )],
        };
        let runs = [run("ctppg"), run("jik")];
        let p = dir.path().join("t.ik.parquet");
        write_parquet(&p, &IkFrames::to_batch(&runs)).unwrap();
        assert_eq!(
            dictionary_columns_of(&p, &schema::ik_schema()),
            IK_DICTIONARY_COLUMNS
        );
        assert_eq!(
            IkFrames::from_table(&Table::read(&p).unwrap()).unwrap(),
            runs
        );
        // Any other table: no dictionary, and no key-value metadata but Arrow's schema.
        let other = dir.path().join("other.parquet");
        let batch = RecordBatch::try_from_iter([(
            "trial",
            Arc::new(StringArray::from(vec!["a"; n])) as ArrayRef,
        )])
        .unwrap();
        write_parquet(&other, &batch).unwrap();
        assert!(dictionary_columns_of(&other, &batch.schema()).is_empty());
        let kv: Vec<String> = read_metadata(&other).unwrap().into_keys().collect();
        assert_eq!(kv, ["ARROW:schema"]);
    }

    #[test]
    fn angles_files_keep_their_two_metadata_keys() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("a.angles.parquet");
        let batch = RecordBatch::try_from_iter([
            (
                "frame",
                Arc::new(UInt32Array::from_iter_values(0..40)) as ArrayRef,
            ),
            (
                "repetition",
                Arc::new(UInt32Array::from_iter_values((0..40).map(|i| i / 10))),
            ),
        ])
        .unwrap();
        crate::angles::write_batch_atomic(
            &p,
            &batch,
            "freexo.angles",
            "{}".into(),
            &TRUTH_DICTIONARY_COLUMNS,
        )
        .unwrap();
        assert_eq!(
            dictionary_columns_of(&p, &batch.schema()),
            TRUTH_DICTIONARY_COLUMNS
        );
        let mut kv: Vec<(String, String)> = read_metadata(&p)
            .unwrap()
            .into_iter()
            .filter(|(k, _)| k != "ARROW:schema")
            .collect();
        kv.sort();
        assert_eq!(
            kv,
            [
                ("freexo.angles".to_string(), "{}".to_string()),
                (keys::READER_VERSION.to_string(), READER_VERSION.to_string()),
            ]
        );
    }
}
