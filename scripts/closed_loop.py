"""Build the closed loop of issue 15 from the two FMUs: an SSP file and an fmpy container FMU.

DRAFT (part C of issue 15, not finished): tests/python/test_closed_loop.py checks both files on
stand-in FMUs (fmpy's SSP schema, the wiring, the typed parameters; the container's components,
connections, parameters and value references). Neither has been simulated yet: the plant FMU
(target/fmu/freexo_plant.fmu) was not packed when this was written. See docs/closed-loop.md.

    python scripts/closed_loop.py ssp target/fmu/freexo.fmu target/fmu/freexo_plant.fmu \
        -o target/fmu/freexo_closed_loop.ssp [--set plant.bandwidth_hz=10 ...]
    python scripts/closed_loop.py container target/fmu/freexo_closed_loop.ssp \
        -o target/fmu/freexo_closed_loop.fmu

The loop: system inputs target_px..target_qz → controller (freexo, use_measured_theta = true)
→ theta_1..7 → plant (freexo_plant) theta_cmd_1..7 → measured_theta_1..7 → controller
measured_theta_1..7. System outputs: the controller's theta_1..7 (the command), the plant's
measured_theta_1..7, torque_1..7 and the controller's position_error and orientation_error.
"""
import argparse
import zipfile
from pathlib import Path
from xml.etree import ElementTree
from xml.sax.saxutils import quoteattr

TARGETS = ["target_px", "target_py", "target_pz", "target_qw", "target_qx", "target_qy", "target_qz"]
JOINTS = range(1, 8)
# (component, variable) pairs wired component to component: controller θ → plant command,
# plant measurement → controller warm start.
LOOP = [(("controller", f"theta_{i}"), ("plant", f"theta_cmd_{i}")) for i in JOINTS] + [
    (("plant", f"measured_theta_{i}"), ("controller", f"measured_theta_{i}")) for i in JOINTS
]
# System outputs: (system connector name, component, variable).
OUTPUTS = (
    [(f"theta_{i}", "controller", f"theta_{i}") for i in JOINTS]
    + [(f"measured_theta_{i}", "plant", f"measured_theta_{i}") for i in JOINTS]
    + [(f"torque_{i}", "plant", f"torque_{i}") for i in JOINTS]
    + [(n, "controller", n) for n in ("position_error", "orientation_error")]
)
# The loop's parameter values (component.variable → value; types from the FMUs). Booleans: only
# `true` (fmpy 0.3.32's simulate_ssp turns every Boolean string, "false" included, into true;
# docs/closed-loop.md).
PARAMETERS = {"controller.use_measured_theta": True}
SOURCES = {"controller": "resources/freexo.fmu", "plant": "resources/freexo_plant.fmu"}


def variable_types(fmu):
    """name → FMI 2 type (Real, Integer, Boolean, String) of every variable of an FMU file."""
    with zipfile.ZipFile(fmu) as z:
        root = ElementTree.fromstring(z.read("modelDescription.xml"))
    return {v.get("name"): next(iter(v)).tag for v in root.iter("ScalarVariable")}


def typed_parameters(values, types):
    """[(name, type, text)] for `values` (component.variable → value) checked against `types`
    (component → variable_types): unknown names and untrue Booleans are errors naming them."""
    out = []
    for name, value in values.items():
        comp, _, var = name.partition(".")
        kind = types.get(comp, {}).get(var)
        if kind is None:
            raise ValueError(f"parameter {name!r}: no variable {var!r} in component {comp!r}")
        if kind == "Boolean":
            if value not in (True, "true"):
                raise ValueError(f"parameter {name!r} = {value!r}: write only true Booleans "
                                 "(fmpy 0.3.32 reads every Boolean string as true)")
            text = "true"
        elif kind == "Integer":
            text = str(int(value))
        else:
            text = repr(float(value))
        out.append((name, kind, text))
    return out


def ssd_xml(parameters):
    """SystemStructure.ssd (SSP 1.0) of the loop, with `parameters` ([(name, type, text)] from
    typed_parameters) bound."""
    comp_inputs = {"controller": TARGETS + [f"measured_theta_{i}" for i in JOINTS],
                   "plant": [f"theta_cmd_{i}" for i in JOINTS]}
    comp_outputs = {"controller": [f"theta_{i}" for i in JOINTS] + ["position_error", "orientation_error"],
                    "plant": [f"measured_theta_{i}" for i in JOINTS] + [f"torque_{i}" for i in JOINTS]}

    def connector(name, kind):
        return f'<ssd:Connector name={quoteattr(name)} kind="{kind}"><ssc:Real/></ssd:Connector>'

    system_connectors = [connector(n, "input") for n in TARGETS] + [
        connector(n, "output") for n, _, _ in OUTPUTS]
    params = "".join(
        f'<ssv:Parameter name={quoteattr(n)}><ssv:{k} value="{t}"/></ssv:Parameter>'
        for n, k, t in parameters)
    components = "".join(
        f'<ssd:Component name="{c}" source="{SOURCES[c]}" type="application/x-fmu-sharedlibrary">'
        "<ssd:Connectors>"
        + "".join(connector(n, "input") for n in comp_inputs[c])
        + "".join(connector(n, "output") for n in comp_outputs[c])
        + "</ssd:Connectors></ssd:Component>"
        for c in SOURCES)
    connections = (
        [f'<ssd:Connection startConnector="{n}" endElement="controller" endConnector="{n}"/>'
         for n in TARGETS]
        + [f'<ssd:Connection startElement="{a}" startConnector="{av}" endElement="{b}" endConnector="{bv}"/>'
           for (a, av), (b, bv) in LOOP]
        + [f'<ssd:Connection startElement="{c}" startConnector="{v}" endConnector="{n}"/>'
           for n, c, v in OUTPUTS])
    return (
        '<?xml version="1.0" encoding="UTF-8"?>\n'
        '<ssd:SystemStructureDescription version="1.0" name="freexo_closed_loop" '
        'xmlns:ssc="http://ssp-standard.org/SSP1/SystemStructureCommon" '
        'xmlns:ssd="http://ssp-standard.org/SSP1/SystemStructureDescription" '
        'xmlns:ssv="http://ssp-standard.org/SSP1/SystemStructureParameterValues">\n'
        '<ssd:System name="freexo_closed_loop">\n'
        f'<ssd:Connectors>{"".join(system_connectors)}</ssd:Connectors>\n'
        '<ssd:ParameterBindings><ssd:ParameterBinding><ssd:ParameterValues>'
        f'<ssv:ParameterSet version="1.0" name="closed_loop"><ssv:Parameters>{params}'
        '</ssv:Parameters></ssv:ParameterSet>'
        '</ssd:ParameterValues></ssd:ParameterBinding></ssd:ParameterBindings>\n'
        f'<ssd:Elements>{components}</ssd:Elements>\n'
        f'<ssd:Connections>{"".join(connections)}</ssd:Connections>\n'
        '</ssd:System>\n</ssd:SystemStructureDescription>\n')


def write_ssp(controller_fmu, plant_fmu, out, parameters):
    """The SSP zip: SystemStructure.ssd plus both FMUs under resources/."""
    out = Path(out)
    types = {"controller": variable_types(controller_fmu), "plant": variable_types(plant_fmu)}
    for comp, var in [a for pair in LOOP for a in pair]:
        if var not in types[comp]:
            raise ValueError(f"{comp} FMU has no variable {var!r}")
    typed = typed_parameters(parameters, types)
    out.parent.mkdir(parents=True, exist_ok=True)
    with zipfile.ZipFile(out, "w", zipfile.ZIP_DEFLATED) as z:
        z.writestr("SystemStructure.ssd", ssd_xml(typed))
        z.write(controller_fmu, SOURCES["controller"])
        z.write(plant_fmu, SOURCES["plant"])
    return out


def parameter_set(ssp):
    """The SSD's bound parameter set, for fmpy.ssp.simulation.simulate_ssp(parameter_set=...)."""
    from fmpy.ssp.ssd import read_ssd

    ssd = read_ssd(str(ssp))
    return ssd.system.parameterBindings[0].parameterValues[0]


def parse_set(items):
    """PARAMETERS updated by `component.variable=value` strings (types come from the FMUs)."""
    values = dict(PARAMETERS)
    for item in items:
        name, _, text = item.partition("=")
        if not text:
            raise SystemExit(f"--set {item!r}: expected component.variable=value")
        values[name] = text
    return values


def write_container(ssp, out, step_s=1e-3):
    """The container FMU (fmpy.container_fmu) of an SSP written by write_ssp: the same two FMUs,
    the 14 loop connections, the system inputs and outputs as the container's, and the SSP's
    parameter set as the container's parameters (start values = the SSP's values).

    Two adjustments for fmpy 0.3.32's container binary (docs/closed-loop.md): its value
    references are 1-based (0 is time), and its connections name the FMI 3 type (Float64)."""
    import json
    import tempfile
    import uuid

    from fmpy import read_model_description
    from fmpy.container_fmu.cli import create_container_fmu
    from fmpy.container_fmu.config import Component, Configuration, Connection
    from fmpy.model_description import (CoSimulation, DefaultExperiment, ModelDescription,
                                        ModelVariable, Unknown)

    out = Path(out).resolve()
    cl_params = parameter_set(ssp).parameters
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        with zipfile.ZipFile(ssp) as z:
            z.extractall(tmp / "ssp")
        comps, md_vars = {}, {}
        for name, source in SOURCES.items():
            path = tmp / f"{Path(source).stem}.fmu"
            path.write_bytes((tmp / "ssp" / source).read_bytes())
            md = read_model_description(str(path))
            comps[name] = Component(name=name, filename=path, modelDescription=md)
            md_vars[name] = {v.name: v for v in md.modelVariables}
        mappings = {}
        for n in TARGETS:
            start = md_vars["controller"][n].start
            v = ModelVariable(name=n, type="Real", causality="input", variability="continuous",
                              start=start)
            mappings[v] = [(comps["controller"], md_vars["controller"][n])]
        for n, c, var in OUTPUTS:
            v = ModelVariable(name=n, type="Real", causality="output", variability="continuous",
                              initial="calculated")
            mappings[v] = [(comps[c], md_vars[c][var])]
        for p in cl_params:
            c, _, var = p.name.partition(".")
            target = md_vars[c][var]
            v = ModelVariable(name=p.name, type=target.type, causality="parameter",
                              variability="fixed", start=p.value)
            mappings[v] = [(comps[c], target)]
        connections = [Connection(startElement=comps[a], startConnectors=[md_vars[a][av]],
                                  endElement=comps[b], endConnectors=[md_vars[b][bv]])
                       for (a, av), (b, bv) in LOOP]
        guid = uuid.uuid5(uuid.NAMESPACE_URL, "freexo_closed_loop:" + ":".join(
            comps[c].modelDescription.guid for c in SOURCES))
        md = ModelDescription(
            fmiVersion="2.0", modelName="freexo_closed_loop", instantiationToken=f"{{{guid}}}",
            generationTool="freexo scripts/closed_loop.py (fmpy.container_fmu)",
            defaultExperiment=DefaultExperiment(stepSize=str(step_s)),
            coSimulation=CoSimulation(fixedInternalStepSize=step_s,
                                      canHandleVariableCommunicationStepSize=True),
            modelVariables=list(mappings))
        for v in md.modelVariables:
            if v.causality == "output":
                md.outputs.append(Unknown(variable=v))
                md.initialUnknowns.append(Unknown(variable=v))
        config = Configuration(parallelDoStep=False, modelDescription=md,
                               components=list(comps.values()), connections=connections,
                               variableMappings=mappings)
        build = tmp / "build"
        build.mkdir()
        raw = tmp / "raw.fmu"
        create_container_fmu(config, build, raw)
        out.parent.mkdir(parents=True, exist_ok=True)
        fmi3_type = {"Real": "Float64", "Integer": "Int32"}
        with zipfile.ZipFile(raw) as src, zipfile.ZipFile(out, "w", zipfile.ZIP_DEFLATED) as dst:
            for item in src.infolist():
                data = src.read(item.filename)
                if item.filename == "resources/container.json":
                    doc = json.loads(data)
                    for c in doc["connections"]:
                        c["variableType"] = fmi3_type.get(c["variableType"], c["variableType"])
                    data = json.dumps(doc, indent=2).encode()
                elif item.filename == "modelDescription.xml":
                    root = ElementTree.fromstring(data)
                    for k, v in enumerate(root.iter("ScalarVariable"), start=1):
                        v.set("valueReference", str(k))
                    data = ElementTree.tostring(root, encoding="utf-8", xml_declaration=True)
                dst.writestr(item, data)
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = ap.add_subparsers(dest="cmd", required=True)
    s = sub.add_parser("ssp")
    s.add_argument("controller_fmu")
    s.add_argument("plant_fmu")
    s.add_argument("-o", "--output", required=True)
    s.add_argument("--set", action="append", default=[], help="component.variable=value")
    c = sub.add_parser("container")
    c.add_argument("ssp")
    c.add_argument("-o", "--output", required=True)
    args = ap.parse_args()
    if args.cmd == "ssp":
        print(write_ssp(args.controller_fmu, args.plant_fmu, args.output, parse_set(args.set)))
    else:
        print(write_container(args.ssp, args.output))


if __name__ == "__main__":
    main()
