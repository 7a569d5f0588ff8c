//! The model description: `modelDescription.xml` rendered from a model's [`Spec`] and its
//! variable table ([`crate::vars`]), deterministic and checked against the committed files by
//! the tests below. Above `vars` and `model` (issue 33: it was in `vars`, which then needed
//! `model`'s `Spec` while `model` needed `vars`).

use std::fmt::Write as _;

use crate::model::Spec;
use crate::vars::{Causality, Kind, LOG_CATEGORIES, Start, TICK_S, UNITS, Variable, xml_index};

fn xml_escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

fn fmt_real(x: f64) -> String {
    // Shortest representation that round-trips (Rust's `{:?}` for f64), as XML wants it.
    let s = format!("{x:?}");
    s.replace("inf", "INF")
}

/// Renders a model's `modelDescription.xml` from its table. Deterministic: no timestamps.
pub fn render_model_description(spec: &Spec) -> String {
    let table = (spec.table)();
    let mut x = String::new();
    let _ = writeln!(x, r#"<?xml version="1.0" encoding="UTF-8"?>"#);
    let _ = writeln!(
        x,
        r#"<!-- Rendered by freexo-fmu (fmu/src/vars.rs) from the variable table; do not edit by hand: run `cargo xtask fmu` or `cargo xtask render`. -->"#
    );
    let _ = writeln!(
        x,
        r#"<fmiModelDescription fmiVersion="2.0" modelName="{}" guid="{}" description="{}" generationTool="freexo-fmu {}" variableNamingConvention="flat" numberOfEventIndicators="0">"#,
        spec.model_name,
        spec.guid,
        xml_escape(spec.description),
        env!("CARGO_PKG_VERSION")
    );
    let _ = writeln!(
        x,
        r#"  <CoSimulation modelIdentifier="{}" needsExecutionTool="false" canHandleVariableCommunicationStepSize="true" canInterpolateInputs="false" maxOutputDerivativeOrder="0" canRunAsynchronuously="false" canBeInstantiatedOnlyOncePerProcess="false" canNotUseMemoryManagementFunctions="true" canGetAndSetFMUstate="true" canSerializeFMUstate="true" providesDirectionalDerivative="false"/>"#,
        spec.model_identifier
    );
    x.push_str("  <UnitDefinitions>\n");
    for (name, base) in UNITS {
        if table.iter().any(|v| v.unit == Some(*name)) {
            let _ = writeln!(x, r#"    <Unit name="{name}"><BaseUnit {base}/></Unit>"#);
        }
    }
    x.push_str("  </UnitDefinitions>\n");
    x.push_str("  <LogCategories>\n");
    for (name, desc) in LOG_CATEGORIES {
        let _ = writeln!(
            x,
            r#"    <Category name="{name}" description="{}"/>"#,
            xml_escape(desc)
        );
    }
    x.push_str("  </LogCategories>\n");
    let _ = writeln!(
        x,
        r#"  <DefaultExperiment startTime="0.0" stopTime="10.0" stepSize="{}"/>"#,
        fmt_real(TICK_S)
    );
    x.push_str("  <ModelVariables>\n");
    for v in table {
        let (caus, variability, initial) = match (v.causality, v.kind()) {
            (Causality::Input, Kind::Real) => ("input", "continuous", None),
            (Causality::Input, _) => ("input", "discrete", None),
            (Causality::Output, Kind::Real) => ("output", "continuous", Some("exact")),
            (Causality::Output, _) => ("output", "discrete", Some("exact")),
            (Causality::CalculatedOutput, Kind::Real) => {
                ("output", "continuous", Some("calculated"))
            }
            (Causality::CalculatedOutput, _) => ("output", "discrete", Some("calculated")),
            (Causality::Parameter, _) => ("parameter", "fixed", None),
        };
        let _ = writeln!(x, r#"    <!-- index {} -->"#, xml_index(v.vr));
        let _ = write!(
            x,
            r#"    <ScalarVariable name="{}" valueReference="{}" description="{}" causality="{caus}" variability="{variability}""#,
            v.name,
            v.vr,
            xml_escape(v.description)
        );
        if let Some(i) = initial {
            let _ = write!(x, r#" initial="{i}""#);
        }
        x.push_str(">\n");
        // A calculated output carries no start value (FMI 2.0 §2.2.7).
        let start = |s: String| {
            if v.causality == Causality::CalculatedOutput {
                String::new()
            } else {
                format!(r#" start="{s}""#)
            }
        };
        let elem = match &v.start {
            Start::Real(s) => match v.unit {
                Some(u) => format!(r#"<Real unit="{u}"{}/>"#, start(fmt_real(*s))),
                None => format!(r#"<Real{}/>"#, start(fmt_real(*s))),
            },
            Start::Integer(s) => format!(r#"<Integer{}/>"#, start(s.to_string())),
            Start::Boolean(s) => format!(r#"<Boolean{}/>"#, start(s.to_string())),
            Start::String(s) => format!(r#"<String{}/>"#, start(xml_escape(s))),
        };
        let _ = writeln!(x, "      {elem}");
        x.push_str("    </ScalarVariable>\n");
    }
    x.push_str("  </ModelVariables>\n");
    x.push_str("  <ModelStructure>\n");
    x.push_str("    <Outputs>\n");
    // `dependencies=""` (FMI 2.0 §2.2.8): no output depends on an input at the same
    // communication point. Every model writes its outputs only in a step or when
    // initialisation ends ([`crate::model::Model`]), so an input set at t reaches an output only
    // through the next `fmi2DoStep`: a loop through these FMUs is never algebraic, and importers
    // (Simulink's FMU block, SSP tools) may say so.
    for v in table.iter().filter(|v| v.causality.is_output()) {
        let _ = writeln!(
            x,
            r#"      <Unknown index="{}" dependencies=""/>"#,
            xml_index(v.vr)
        );
    }
    x.push_str("    </Outputs>\n");
    // FMI 2.0 §2.2.8: the initial unknowns of co-simulation are the outputs with
    // initial="approx"/"calculated"; outputs with initial="exact" are not listed, so a table
    // without calculated outputs has no InitialUnknowns element.
    let calculated: Vec<&Variable> = table
        .iter()
        .filter(|v| v.causality == Causality::CalculatedOutput)
        .collect();
    if !calculated.is_empty() {
        x.push_str("    <InitialUnknowns>\n");
        for v in calculated {
            let _ = writeln!(x, r#"      <Unknown index="{}"/>"#, xml_index(v.vr));
        }
        x.push_str("    </InitialUnknowns>\n");
    }
    x.push_str("  </ModelStructure>\n");
    x.push_str("</fmiModelDescription>\n");
    x
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::models::SPECS;
    use crate::vars::{Vr, lookup};

    #[test]
    fn value_references_are_positions_and_names_unique() {
        for spec in SPECS {
            let t = (spec.table)();
            let mut names = std::collections::HashSet::new();
            for (i, v) in t.iter().enumerate() {
                let who = format!("{}: {}", spec.model_identifier, v.name);
                assert_eq!(v.vr as usize, i, "{who}");
                assert!(names.insert(v.name), "duplicate name {who}");
                assert!(!v.description.is_empty(), "{who} has no description");
                if let Some(u) = v.unit {
                    assert!(
                        UNITS.iter().any(|(n, _)| *n == u),
                        "{who}: undeclared unit {u}"
                    );
                    assert_eq!(v.kind(), Kind::Real, "{who}: unit on a non-Real");
                }
            }
            assert!(lookup(t, t.len() as Vr).is_none());
        }
    }

    #[test]
    fn models_have_distinct_guids_and_identifiers() {
        for (i, a) in SPECS.iter().enumerate() {
            for b in &SPECS[i + 1..] {
                assert_ne!(a.guid, b.guid);
                assert_ne!(a.model_identifier, b.model_identifier);
                assert_ne!(a.model_description_path, b.model_description_path);
            }
        }
    }

    #[test]
    fn committed_model_descriptions_equal_rendered() {
        for spec in SPECS {
            let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
                .join("..")
                .join(spec.model_description_path);
            let committed = std::fs::read_to_string(&path).unwrap_or_default();
            let rendered = render_model_description(spec);
            assert!(
                committed == rendered,
                "{} differs from the table: run `cargo xtask render` and commit it",
                path.display()
            );
        }
    }

    #[test]
    fn model_structure_indices_are_one_based_positions() {
        for spec in SPECS {
            let xml = render_model_description(spec);
            // Every `Unknown index` must point at an output ScalarVariable: find the n-th
            // ScalarVariable element by counting, independently of the table.
            let vars: Vec<&str> = xml
                .split("<ScalarVariable ")
                .skip(1)
                .map(|s| s.split('>').next().unwrap_or(""))
                .collect();
            let (outputs, initial) = xml
                .split_once("<InitialUnknowns>")
                .unwrap_or((xml.as_str(), ""));
            let mut n_unknown = 0;
            for part in outputs.split(r#"<Unknown index=""#).skip(1) {
                let idx: usize = part.split('"').next().unwrap().parse().unwrap();
                assert!(idx >= 1 && idx <= vars.len());
                assert!(
                    vars[idx - 1].contains(r#"causality="output""#),
                    "{}: index {idx} is not an output",
                    spec.model_identifier
                );
                n_unknown += 1;
            }
            let table = (spec.table)();
            let n_out = table.iter().filter(|v| v.causality.is_output()).count();
            assert_eq!(n_unknown, n_out);
            // InitialUnknowns: exactly the calculated outputs, which carry no start value.
            let mut n_initial = 0;
            for part in initial.split(r#"<Unknown index=""#).skip(1) {
                let idx: usize = part.split('"').next().unwrap().parse().unwrap();
                assert!(vars[idx - 1].contains(r#"initial="calculated""#));
                n_initial += 1;
            }
            let n_calc = table
                .iter()
                .filter(|v| v.causality == Causality::CalculatedOutput)
                .count();
            assert_eq!(n_initial, n_calc);
            for block in xml.split("<ScalarVariable ").skip(1) {
                let block = block.split("</ScalarVariable>").next().unwrap_or("");
                assert_eq!(
                    block.contains(r#"initial="calculated""#),
                    !block.contains("start="),
                    "{}: {block}",
                    spec.model_identifier
                );
            }
        }
    }
}
