"""Build the closed loop of issue 15 from the two FMUs as an SSP file.

DRAFT (part C of issue 15, not finished): the SSD it writes passes fmpy's SSP schema check
(read_ssd with validation) and fmpy reads back its 14 loop connections and parameter set; it has
not been simulated yet, because the plant FMU (target/fmu/freexo_plant.fmu) was not packed when
this was written, and the container FMU builder (fmpy.container_fmu) is not written. See
docs/closed-loop.md.

    python scripts/closed_loop.py ssp target/fmu/freexo.fmu target/fmu/freexo_plant.fmu \
        -o target/fmu/freexo_closed_loop.ssp [--set plant.bandwidth_hz=10 ...]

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


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = ap.add_subparsers(dest="cmd", required=True)
    s = sub.add_parser("ssp")
    s.add_argument("controller_fmu")
    s.add_argument("plant_fmu")
    s.add_argument("-o", "--output", required=True)
    s.add_argument("--set", action="append", default=[], help="component.variable=value")
    args = ap.parse_args()
    if args.cmd == "ssp":
        print(write_ssp(args.controller_fmu, args.plant_fmu, args.output, parse_set(args.set)))


if __name__ == "__main__":
    main()
