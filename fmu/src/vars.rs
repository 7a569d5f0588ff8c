//! Variable tables: the types every model's table is made of and the `variables!` macro that
//! declares a table (the `modelDescription.xml` renderer reads them: [`crate::model_description`]).
//!
//! Each model ([`crate::models`]) declares its variables once with `variables!`. From that single
//! list come
//! - the model's value-reference constants (its `vr` module; value reference = 0-based position
//!   in the table),
//! - the table ([`crate::model::Spec::table`]) used by the generic get/set dispatch in
//!   `instance.rs`,
//! - the rendered `modelDescription.xml` ([`crate::model_description`]), whose `ModelStructure`
//!   indices are derived as 1-based positions in the table (the order of `ScalarVariable`
//!   elements), never value references.

/// FMI value reference (index into a model's table).
pub type Vr = u32;

/// The internal tick length of every model, seconds (also `DefaultExperiment stepSize`).
pub const TICK_S: f64 = 0.001;

/// The FMI base type of a variable.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kind {
    /// `fmi2Real` (f64).
    Real,
    /// `fmi2Integer` (i32).
    Integer,
    /// `fmi2Boolean`.
    Boolean,
    /// `fmi2String`.
    String,
}

/// FMI causality, with the `initial` attribute of outputs folded in.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Causality {
    /// Set by the environment every communication step.
    Input,
    /// Computed by the FMU; `initial="exact"`: its start value holds until the first step.
    Output,
    /// Computed by the FMU; `initial="calculated"`: no start value in the XML, computed from the
    /// parameters when initialisation ends (listed in `InitialUnknowns`).
    CalculatedOutput,
    /// Set before initialisation ends, then frozen (`variability="fixed"`).
    Parameter,
}

impl Causality {
    /// Whether the FMU computes it (an output of either kind).
    pub fn is_output(self) -> bool {
        matches!(self, Causality::Output | Causality::CalculatedOutput)
    }
}

/// Start value of a variable.
#[derive(Debug, Clone, PartialEq)]
pub enum Start {
    /// Real start value.
    Real(f64),
    /// Integer start value.
    Integer(i32),
    /// Boolean start value.
    Boolean(bool),
    /// String start value.
    String(&'static str),
}

impl Start {
    fn kind(&self) -> Kind {
        match self {
            Start::Real(_) => Kind::Real,
            Start::Integer(_) => Kind::Integer,
            Start::Boolean(_) => Kind::Boolean,
            Start::String(_) => Kind::String,
        }
    }
}

/// One row of a variable table.
#[derive(Debug, Clone)]
pub struct Variable {
    /// FMI variable name (also the column name in fmpy input/output CSVs).
    pub name: &'static str,
    /// Value reference (= 0-based position in the table).
    pub vr: Vr,
    /// Causality.
    pub causality: Causality,
    /// Unit name (one of [`UNITS`]) for Real variables, `None` when dimensionless.
    pub unit: Option<&'static str>,
    /// Start value (its variant fixes the [`Kind`]; for a [`Causality::CalculatedOutput`] it is
    /// only the value before initialisation ends and is not written to the XML).
    pub start: Start,
    /// Human description (goes into the XML).
    pub description: &'static str,
}

impl Variable {
    /// The FMI base type.
    pub fn kind(&self) -> Kind {
        self.start.kind()
    }
}

/// Units a table may use: (name, SI base-unit exponents as `(kg, m, s, A, K, mol, cd, rad)`
/// written as XML attributes). A model's `UnitDefinitions` declare the ones its table uses.
pub const UNITS: &[(&str, &str)] = &[
    ("m", r#"m="1""#),
    ("rad", r#"rad="1""#),
    ("rad/s", r#"s="-1" rad="1""#),
    ("N.m", r#"kg="1" m="2" s="-2""#),
    ("N.m/rad", r#"kg="1" m="2" s="-2" rad="-1""#),
    ("kg", r#"kg="1""#),
    ("Hz", r#"s="-1""#),
    ("s", r#"s="1""#),
];

/// Log categories declared in every model's XML (`fmi2SetDebugLogging` accepts exactly these).
pub const LOG_CATEGORIES: [(&str, &str); 4] = [
    (
        "logEvents",
        "Initialisation, resets, state save/restore, resource loading",
    ),
    (
        "logStatusWarning",
        "Calls that returned fmi2Warning (e.g. held output on invalid input)",
    ),
    (
        "logStatusError",
        "Calls that returned fmi2Error (misuse, bad arguments, bad resources)",
    ),
    (
        "logStatusFatal",
        "Calls that returned fmi2Fatal (internal panic caught at the FFI boundary)",
    ),
];

/// Declares a model's variable table: `variables! { d = defaults_expr; ROWS }`, one row per
/// variable: `CONST = "name", Causality, unit, start, "description";`. Generates the module
/// `vr` (one value-reference constant per row, value reference = position) and
/// `fn build_table() -> Vec<Variable>`, in which `d` is bound to `defaults_expr` (what the start
/// values are computed from).
macro_rules! variables {
    ($d:ident = $defaults:expr; $( $konst:ident = $name:literal, $caus:ident, $unit:expr, $start:expr, $desc:literal; )*) => {
        #[allow(non_camel_case_types, clippy::upper_case_acronyms, dead_code)]
        #[repr(u32)]
        enum Position { $($konst),* }

        /// Value-reference constants, one per row of the table (generated).
        pub mod vr {
            $(
                #[doc = $desc]
                pub const $konst: $crate::vars::Vr = super::Position::$konst as $crate::vars::Vr;
            )*
        }

        fn build_table() -> Vec<$crate::vars::Variable> {
            let $d = $defaults;
            vec![$(
                $crate::vars::Variable {
                    name: $name,
                    vr: vr::$konst,
                    causality: $crate::vars::Causality::$caus,
                    unit: $unit,
                    start: $start,
                    description: $desc,
                },
            )*]
        }
    };
}
pub(crate) use variables;

/// The row of `vr` in `table`, or `None` when it is unknown.
pub fn lookup(table: &[Variable], vr: Vr) -> Option<&Variable> {
    table.get(vr as usize)
}

/// 1-based index of a variable in the XML's `ModelVariables` (its position + 1).
pub fn xml_index(vr: Vr) -> usize {
    vr as usize + 1
}
