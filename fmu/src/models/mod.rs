//! The models this one shared library serves, each an FMU of its own: `fmi2Instantiate` picks
//! one by the `fmuGUID` argument ([`instantiate`]), and `cargo xtask fmu` packs the same binary
//! once per model, named after the model's identifier.
//!
//! - [`controller`]: `freexo`, the FREE controller (MLS-SVR + CTPPG-IK, 1 ms tick);
//! - [`plant`]: `freexo_plant`, the exoskeleton with the wearer's arm (joint position servos on
//!   the rigid-body dynamics of `freexo_core::plant`).

use std::path::PathBuf;

use crate::instance::{Fmu, Instance};
use crate::model::{Model, Spec};

pub mod controller;
pub mod plant;

/// The specs of every model, the controller first.
pub static SPECS: &[&Spec] = &[&controller::SPEC, &plant::SPEC];

fn boxed<M: Model>(resource_dir: Result<PathBuf, String>) -> Box<dyn Fmu> {
    Box::new(Instance::<M>::new(resource_dir))
}

/// Makes a just-instantiated instance from the parsed resource location.
type Constructor = fn(Result<PathBuf, String>) -> Box<dyn Fmu>;

/// `(GUID, constructor)` of every model.
static CONSTRUCTORS: &[(&str, Constructor)] = &[
    (controller::GUID, boxed::<controller::ControllerFmu>),
    (plant::GUID, boxed::<plant::PlantFmu>),
];

/// A new instance of the model whose GUID is `guid`, or an error naming the GUID and the ones
/// this binary serves.
pub fn instantiate(
    guid: Option<&str>,
    resource_dir: Result<PathBuf, String>,
) -> Result<Box<dyn Fmu>, String> {
    match CONSTRUCTORS.iter().find(|(g, _)| Some(*g) == guid) {
        Some((_, new)) => Ok(new(resource_dir)),
        None => Err(format!(
            "GUID {guid:?} is not one of this binary's models: {}",
            SPECS
                .iter()
                .map(|s| format!("{} {}", s.model_identifier, s.guid))
                .collect::<Vec<_>>()
                .join(", ")
        )),
    }
}

/// The spec of the model named `model_identifier`.
pub fn spec(model_identifier: &str) -> Option<&'static Spec> {
    SPECS
        .iter()
        .copied()
        .find(|s| s.model_identifier == model_identifier)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_spec_has_a_constructor_with_its_guid() {
        assert_eq!(SPECS.len(), CONSTRUCTORS.len());
        for s in SPECS {
            let inst = instantiate(Some(s.guid), Err("none".into())).unwrap();
            assert_eq!(inst.spec().guid, s.guid);
            assert_eq!(spec(s.model_identifier).map(|x| x.guid), Some(s.guid));
        }
    }

    #[test]
    fn an_unknown_guid_is_an_error_naming_it_and_the_known_ones() {
        let e = instantiate(Some("{wrong}"), Err("none".into()))
            .err()
            .unwrap();
        assert!(e.contains("{wrong}") && e.contains(controller::GUID), "{e}");
        assert!(e.contains(plant::GUID), "{e}");
        assert!(instantiate(None, Err("none".into())).is_err());
    }
}
