//! What a model supplies to the one FMI layer (after Reference-FMUs' per-model `config.h` +
//! `model.c`): a static [`Spec`] (identity, variable table, resources, documentation) and an
//! implementation of [`Model`] (build from the parameters and resources, step, state).
//!
//! Everything else — the exported `fmi2*` functions, the state machine, value storage and the
//! get/set checks, step arithmetic, FMU state get/set/serialise and logging — is generic
//! ([`crate::instance::Instance`], `ffi/`) and written once. The models this binary serves are
//! listed in [`crate::models`]; `fmi2Instantiate` picks one by its GUID.

use std::path::Path;

use serde::Serialize;
use serde::de::DeserializeOwned;

use crate::log::{Log, Status};
use crate::values::Values;
use crate::vars::Variable;

/// The static description of one model (one FMU).
#[derive(Debug)]
pub struct Spec {
    /// `modelIdentifier`: the shared library's file stem inside the FMU
    /// (`binaries/<platform>/<model_identifier>.so|dll`) and the `.fmu`'s file stem.
    pub model_identifier: &'static str,
    /// `modelName` in the XML.
    pub model_name: &'static str,
    /// The GUID written into the XML; `fmi2Instantiate` picks the model by it. Change it
    /// whenever the model's variable table changes incompatibly.
    pub guid: &'static str,
    /// One-line description (the XML's `description`).
    pub description: &'static str,
    /// Heading of `documentation/index.html`.
    pub title: &'static str,
    /// The variable table (built once, lazily).
    pub table: fn() -> &'static [Variable],
    /// Path of the committed, rendered model description relative to the workspace root
    /// (checked against the table by a unit test; `cargo xtask render` refreshes it).
    pub model_description_path: &'static str,
    /// The default files of the FMU's `resources/` folder: `(file name, contents)`.
    pub resources: fn() -> Vec<(String, String)>,
    /// The model-specific sections of `documentation/index.html` (HTML: what one tick does,
    /// input handling); the generic step semantics, licences and variable table are added by
    /// [`crate::docs::render_documentation`].
    pub documentation_html: &'static str,
}

/// A model behind the generic FMI layer: the engine built when initialisation ends.
///
/// The generic [`crate::instance::Instance`] owns the variable storage ([`Values`], one slot per
/// table row, start values first), the FMI time, the parameter freeze and the FMU state; a model
/// reads its parameters and inputs from the storage and writes its outputs into it.
pub trait Model: Sized + Send + 'static {
    /// Everything of the engine that evolves over a run, so that a restored instance resumes
    /// bit-exactly (the parameters and the resources are restored by rebuilding).
    type State: Clone + Serialize + DeserializeOwned;

    /// The model's static description.
    fn spec() -> &'static Spec;

    /// Builds the engine from the parameters in `values` and the files in `resource_dir` (at
    /// `fmi2ExitInitializationMode`, and on state restore when the parameters differ from the
    /// ones it was built from). An error names the parameter or file and the value.
    fn build(values: &Values, resource_dir: &Path) -> Result<Self, String>;

    /// Writes the outputs that are known when initialisation ends (the calculated outputs of
    /// the table); called right after a successful [`Model::build`] at initialisation.
    fn initialise_outputs(&self, _values: &mut Values) {}

    /// One communication step of `ticks` ticks of [`crate::vars::TICK_S`] from `now_s`: reads
    /// the inputs (held over the step) from `values`, advances, writes the outputs. Invalid
    /// inputs are the model's to handle (it logs and returns [`Status::Warning`] or
    /// [`Status::Error`]).
    fn step(&mut self, values: &mut Values, ticks: u64, now_s: f64, log: &dyn Log) -> Status;

    /// The engine's evolving state.
    fn state(&self) -> Self::State;

    /// Restores an engine state taken from an instance built from the same parameters.
    fn set_state(&mut self, state: Self::State) -> Result<(), String>;
}
