//! The variable storage of one instance ([`Values`]): one slot per row of the model's table,
//! start values first. The generic instance owns it; a model reads its parameters and inputs
//! from it and writes its outputs into it. Below [`crate::model`] and [`crate::instance`].

use serde::{Deserialize, Serialize};

use crate::vars::{Causality, Kind, Start, Variable, Vr};

/// Storage of every variable's current value, indexed by value reference (each vector has one
/// slot per table row; only the slots of the row's kind are used). The accessors take value
/// references of the model's own table (a wrong one panics: a bug of the model, caught at the
/// FFI boundary); the importer's value references are checked before they get here.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Values {
    /// Reals as IEEE bit patterns, so that a serialised state keeps NaN and ±inf (JSON has
    /// neither) and every value bit-exactly.
    #[serde(with = "f64_bits")]
    pub(crate) real: Vec<f64>,
    pub(crate) integer: Vec<i32>,
    pub(crate) boolean: Vec<bool>,
    pub(crate) string: Vec<String>,
}

mod f64_bits {
    use serde::{Deserialize, Deserializer, Serialize, Serializer};

    pub fn serialize<S: Serializer>(v: &[f64], s: S) -> Result<S::Ok, S::Error> {
        v.iter()
            .map(|x| x.to_bits())
            .collect::<Vec<u64>>()
            .serialize(s)
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<Vec<f64>, D::Error> {
        Ok(Vec::<u64>::deserialize(d)?
            .into_iter()
            .map(f64::from_bits)
            .collect())
    }
}

impl Values {
    /// The start values of `table`.
    pub fn start(table: &[Variable]) -> Self {
        let mut v = Values {
            real: vec![0.0; table.len()],
            integer: vec![0; table.len()],
            boolean: vec![false; table.len()],
            string: vec![String::new(); table.len()],
        };
        for row in table {
            let i = row.vr as usize;
            match &row.start {
                Start::Real(x) => v.real[i] = *x,
                Start::Integer(x) => v.integer[i] = *x,
                Start::Boolean(x) => v.boolean[i] = *x,
                Start::String(x) => v.string[i] = (*x).to_string(),
            }
        }
        v
    }

    /// Number of table rows the storage holds.
    pub fn len(&self) -> usize {
        self.real.len()
    }

    /// Whether the storage holds no row.
    pub fn is_empty(&self) -> bool {
        self.real.is_empty()
    }

    /// A Real variable.
    pub fn real(&self, vr: Vr) -> f64 {
        self.real[vr as usize]
    }

    /// `N` consecutive Real variables from `first`.
    pub fn reals<const N: usize>(&self, first: Vr) -> [f64; N] {
        std::array::from_fn(|i| self.real[first as usize + i])
    }

    /// An Integer variable.
    pub fn integer(&self, vr: Vr) -> i32 {
        self.integer[vr as usize]
    }

    /// A Boolean variable.
    pub fn boolean(&self, vr: Vr) -> bool {
        self.boolean[vr as usize]
    }

    /// A String variable.
    pub fn string(&self, vr: Vr) -> &str {
        &self.string[vr as usize]
    }

    /// Writes a Real variable (the model's outputs).
    pub fn set_real(&mut self, vr: Vr, x: f64) {
        self.real[vr as usize] = x;
    }

    /// Writes `xs.len()` consecutive Real variables from `first`.
    pub fn set_reals(&mut self, first: Vr, xs: &[f64]) {
        let i = first as usize;
        self.real[i..i + xs.len()].copy_from_slice(xs);
    }

    /// Writes an Integer variable.
    pub fn set_integer(&mut self, vr: Vr, x: i32) {
        self.integer[vr as usize] = x;
    }

    /// Writes a Boolean variable.
    pub fn set_boolean(&mut self, vr: Vr, x: bool) {
        self.boolean[vr as usize] = x;
    }

    /// Whether the parameters of `table` hold the same values in `self` and `other` (what an
    /// engine is built from).
    pub(crate) fn same_parameters(&self, other: &Values, table: &[Variable]) -> bool {
        table
            .iter()
            .filter(|v| v.causality == Causality::Parameter)
            .all(|v| {
                let i = v.vr as usize;
                match v.kind() {
                    Kind::Real => self.real[i].to_bits() == other.real[i].to_bits(),
                    Kind::Integer => self.integer[i] == other.integer[i],
                    Kind::Boolean => self.boolean[i] == other.boolean[i],
                    Kind::String => self.string[i] == other.string[i],
                }
            })
    }
}
