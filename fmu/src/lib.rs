//! # freexo-fmu
//!
//! FMI 2.0 co-simulation FMUs of the FREE exoskeleton, all served by this one shared library:
//! `freexo`, the controller (MLS-SVR girdle prediction + CTPPG-IK, one solve per 1 ms tick), and
//! `freexo_plant`, the exoskeleton with the wearer's arm that the controller drives in a closed
//! loop. `fmi2Instantiate` picks the model by the GUID of the FMU's `modelDescription.xml`.
//!
//! User guide: `docs/fmu.md` in the repository (variables, step semantics, parameters,
//! shipping another model, state, logging, adding a model).
//!
//! - [`model`]: what a model supplies: its [`model::Spec`] (identity, variable table,
//!   resources, documentation) and the [`model::Model`] trait (build, step, state);
//! - [`models`]: the models (`controller`, `plant`) and the GUID → model registry;
//! - [`vars`]: the variable-table types and the `variables!` macro;
//! - [`model_description`]: `modelDescription.xml` rendered from a model's table;
//! - [`log`] and [`values`]: what a model's step sees: the status and log sink, the variable
//!   storage;
//! - [`instance`]: the generic instance (safe code, no FMI type): storage, parameter freezing,
//!   get/set checks, step arithmetic, FMU state, for any model;
//! - [`state_machine`]: which call is allowed in which state, as data;
//! - [`resources`]: parsing the resource-location URI, reading resource files;
//! - [`engine`]: the seam to `freexo-core`'s controller;
//! - `ffi`: the only unsafe code of the project, the 34 exported `fmi2*` functions, each a thin
//!   body under `catch_unwind`, generic over the model (`Box<dyn Fmu>`).
//!
//! No global state: every instance owns its data, so many instances can live in one process
//! and be driven from different threads (one thread per instance at a time, as FMI requires).

pub mod docs;
pub mod engine;
mod ffi;
pub mod instance;
pub mod log;
pub mod model;
pub mod model_description;
pub mod models;
pub mod resources;
pub mod state_machine;
pub mod values;
pub mod vars;

pub use docs::render_documentation;
pub use model_description::render_model_description;
