"""The closed loop of issue 15 from the two FMUs: the system files and three co-simulation masters.

    python scripts/closed_loop.py build target/fmu
        # target/fmu/freexo_closed_loop.ssp and .fmu from freexo.fmu, freexo_plant.fmu and the
        # plant's initial pose for target/fmu/adl_wrist.csv (`cargo xtask fmu` runs this)
    python scripts/closed_loop.py ssp target/fmu/freexo.fmu target/fmu/freexo_plant.fmu \
        -o LOOP.ssp [--initial-pose-from TRAJECTORY.csv] [--set plant.bandwidth_hz=10 ...]
    python scripts/closed_loop.py container LOOP.ssp -o LOOP.fmu
    python scripts/closed_loop.py simulate target/fmu/freexo_closed_loop.ssp \
        --trajectory target/fmu/adl_wrist.csv --stop-time 10 \
        [--master sequential|ssp|container] [--set plant.noise_std_rad=1e-3 ...] \
        [--start-at-home] -o RUN.csv

The loop: system inputs target_px..target_qz → controller (freexo, use_measured_theta = true)
→ theta_1..7 → plant (freexo_plant) theta_cmd_1..7 → measured_theta_1..7 → controller
measured_theta_1..7. System outputs: the controller's theta_1..7 (the command), phi_ed, phi_pr,
position_error and orientation_error, the plant's measured_theta_1..7 and torque_1..7.

The plant starts at rest at the controller's first solution for the trajectory's first target
(`--initial-pose-from`: one tick of the controller FMU itself, written as plant.theta0_1..7), so
the loop has no start-up jump. Masters (docs/closed-loop.md): `sequential` (Gauss–Seidel, on
fmpy's FMU2Slave: each 1 ms step the controller first, on the plant's current measurement, then
the plant on the controller's fresh θ; any variable can be --set), `ssp` (fmpy.ssp's runner) and
`container` (the container FMU under fmpy's simulate_fmu); the last two are parallel (Jacobi)
masters: both FMUs step on the values of the step before, a two-step round trip.
"""
import argparse
import zipfile
from pathlib import Path
from xml.etree import ElementTree
from xml.sax.saxutils import quoteattr

import numpy as np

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
    + [(n, "controller", n) for n in ("phi_ed", "phi_pr", "position_error", "orientation_error")]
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
    comp_outputs = {"controller": [f"theta_{i}" for i in JOINTS]
                    + ["phi_ed", "phi_pr", "position_error", "orientation_error"],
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


STEP_S = 1e-3  # the communication step of both FMUs, s
# Columns of a run (simulate -o): time, the wrist target at that time, then these values as
# they stand at that time (OUTPUTS' system names; the sequential master adds the statuses).
RUN_VALUES = [n for n, _, _ in OUTPUTS]
STATUSES = [("controller_status", "controller", "status"), ("plant_status", "plant", "status")]


def read_trajectory(csv):
    """The wrist target table (time + TARGETS per row, as `cargo xtask fmu` writes
    target/fmu/adl_wrist.csv) as a structured array; a missing column is an error naming it."""
    from fmpy.util import read_csv

    table = read_csv(str(csv))
    missing = [n for n in ["time", *TARGETS] if n not in table.dtype.names]
    if missing:
        raise ValueError(f"{csv}: columns {missing} missing (has {list(table.dtype.names)})")
    return table


def targets_at(trajectory, times):
    """The targets linearly interpolated at `times` (as fmpy's input tables are)."""
    return {n: np.interp(times, trajectory["time"], trajectory[n]) for n in TARGETS}


class Slave:
    """One FMU instance on fmpy's FMU2Slave, with its variables by name."""

    def __init__(self, fmu, name, start_time, values):
        from fmpy import extract, read_model_description
        from fmpy.fmi2 import FMU2Slave

        self.md = read_model_description(str(fmu))
        self.vars = {v.name: v for v in self.md.modelVariables}
        self.dir = extract(str(fmu))
        self.fmu = FMU2Slave(guid=self.md.guid, unzipDirectory=self.dir,
                             modelIdentifier=self.md.coSimulation.modelIdentifier,
                             instanceName=name)
        self.fmu.instantiate()
        self.fmu.setupExperiment(startTime=start_time)
        for var, value in values.items():
            self.set(var, value)
        self.fmu.enterInitializationMode()
        self.fmu.exitInitializationMode()

    def vr(self, names):
        missing = [n for n in names if n not in self.vars]
        if missing:
            raise ValueError(f"{self.md.modelName}: no variables {missing}")
        return [self.vars[n].valueReference for n in names]

    def set(self, name, value):
        kind = self.vars[name].type if name in self.vars else None
        if kind == "Real":
            self.fmu.setReal(self.vr([name]), [float(value)])
        elif kind == "Integer":
            self.fmu.setInteger(self.vr([name]), [int(value)])
        elif kind == "Boolean":
            self.fmu.setBoolean(self.vr([name]), [value in (True, "true", 1, "1")])
        else:
            raise ValueError(f"{self.md.modelName}: no Real, Integer or Boolean variable {name!r}")

    def set_reals(self, names, values):
        self.fmu.setReal(self.vr(names), list(map(float, values)))

    def reals(self, names):
        return self.fmu.getReal(self.vr(names))

    def integer(self, name):
        return self.fmu.getInteger(self.vr([name]))[0]

    def step(self, t, h):
        """One doStep; anything but fmi2OK is an error naming the FMU and the time."""
        status = self.fmu.fmi2DoStep(self.fmu.component, t, h, 1)
        if status != 0:
            raise RuntimeError(f"{self.md.modelName}: doStep at t = {t} s returned status {status}")

    def free(self):
        import shutil

        self.fmu.terminate()
        self.fmu.freeInstance()
        shutil.rmtree(self.dir, ignore_errors=True)


def by_component(values):
    """{component: {variable: value}} of component.variable → value pairs."""
    out = {c: {} for c in SOURCES}
    for name, value in values.items():
        comp, _, var = name.partition(".")
        if comp not in out or not var:
            raise ValueError(f"parameter {name!r}: expected one of {list(SOURCES)} + '.variable'")
        out[comp][var] = value
    return out


def initial_pose(controller_fmu, trajectory, parameters=PARAMETERS):
    """plant.theta0_1..7 = the controller's first command for the trajectory: its solution of
    the first tick (from its home pose) for the first target, computed by the packed controller
    FMU itself (one 1 ms step, the loop's controller parameters). A plant started there at rest
    is where the controller first sends it, so the loop has no start-up jump from the home
    pose (docs/closed-loop.md). A first tick that does not converge is an error."""
    t0 = float(trajectory["time"][0])
    s = Slave(controller_fmu, "initial_pose", t0, by_component(parameters)["controller"])
    try:
        first = targets_at(trajectory, [t0])
        s.set_reals(TARGETS, [first[n][0] for n in TARGETS])
        s.step(t0, STEP_S)
        if s.integer("status") != 1:
            raise RuntimeError(f"initial pose: the controller's first tick on the trajectory's "
                               f"first target did not converge (status {s.integer('status')})")
        theta = s.reals([f"theta_{i}" for i in JOINTS])
    finally:
        s.free()
    return {f"plant.theta0_{i}": float(x) for i, x in zip(JOINTS, theta)}


def ssp_parameters(ssp):
    """component.variable → value text of the SSP's bound parameter set."""
    return {p.name: p.value for p in parameter_set(ssp).parameters}


def extracted_fmus(ssp, tmp):
    """{component: path} of the two FMUs inside an SSP, extracted under `tmp`."""
    with zipfile.ZipFile(ssp) as z:
        z.extractall(tmp)
    return {c: Path(tmp) / src for c, src in SOURCES.items()}


def run_array(times, columns):
    """A run as a structured array: time, the targets, then `columns` (name → values)."""
    names = ["time", *TARGETS, *columns]
    out = np.zeros(len(times), dtype=[(n, np.float64) for n in names])
    out["time"] = times
    for n, v in columns.items():
        out[n] = v
    return out


def simulate_sequential(ssp, trajectory, stop_time, overrides=None, start_at_home=False):
    """The sequential (Gauss–Seidel) master on fmpy's FMU2Slave. Each step [t, t + h]: the
    controller gets the target at t and the plant's measurement at t and steps; the plant gets
    the controller's fresh θ and steps. Parameters: the SSP's set updated by `overrides`
    (component.variable → value, any variable of the two FMUs); `start_at_home` drops the SSP's
    initial pose (the plant starts at its default, the controller's home pose). Rows: t0 (after
    initialisation) and the end of every step; every doStep must return fmi2OK."""
    import tempfile

    values = {k: v for k, v in ssp_parameters(ssp).items()
              if not (start_at_home and k.startswith("plant.theta0_"))}
    values.update(overrides or {})
    params = by_component(values)
    t0 = float(trajectory["time"][0])
    n = int(round((stop_time - t0) / STEP_S))
    times = t0 + STEP_S * np.arange(n + 1)
    targets = targets_at(trajectory, times)
    loop_ctl = [(a, b) for a, b in LOOP if a[0] == "controller"]
    loop_plant = [(a, b) for a, b in LOOP if a[0] == "plant"]
    by_comp = {c: [(name, var) for name, comp, var in OUTPUTS if comp == c] for c in SOURCES}
    cols = {name: np.zeros(n + 1) for name in RUN_VALUES + [s for s, _, _ in STATUSES]}
    with tempfile.TemporaryDirectory() as tmp:
        fmus = extracted_fmus(ssp, tmp)
        comps = {c: Slave(fmus[c], c, t0, params[c]) for c in SOURCES}
        try:
            def record(k):
                for c, pairs in by_comp.items():
                    got = comps[c].reals([v for _, v in pairs])
                    for (name, _), x in zip(pairs, got):
                        cols[name][k] = x
                for name, c, var in STATUSES:
                    cols[name][k] = comps[c].integer(var)

            record(0)
            ctl, plant = comps["controller"], comps["plant"]
            for k in range(n):
                t = times[k]
                ctl.set_reals(TARGETS, [targets[m][k] for m in TARGETS])
                ctl.set_reals([b[1] for _, b in loop_plant],
                              plant.reals([a[1] for a, _ in loop_plant]))
                ctl.step(t, STEP_S)
                plant.set_reals([b[1] for _, b in loop_ctl], ctl.reals([a[1] for a, _ in loop_ctl]))
                plant.step(t, STEP_S)
                record(k + 1)
        finally:
            for c in comps.values():
                c.free()
    return run_array(times, cols)


def simulate_parallel_ssp(ssp, trajectory, stop_time):
    """fmpy.ssp's simulate_ssp (a Jacobi master) with the SSP's bound parameter set. Its row at t
    holds the values after the step [t, t + h]; here they are labelled t + h."""
    from fmpy.ssp.simulation import simulate_ssp

    t0 = float(trajectory["time"][0])
    inputs = {n: (lambda t, n=n: float(np.interp(t, trajectory["time"], trajectory[n])))
              for n in TARGETS}
    res = simulate_ssp(str(ssp), start_time=t0, stop_time=stop_time - STEP_S / 2,
                       step_size=STEP_S, parameter_set=parameter_set(ssp), input=inputs)
    return run_array(res["time"] + STEP_S, {n: res[n] for n in RUN_VALUES})


def simulate_container(fmu, trajectory, stop_time):
    """The container FMU under fmpy's simulate_fmu (its parameters at their start values)."""
    from fmpy import simulate_fmu

    t0 = float(trajectory["time"][0])
    inputs = np.zeros(len(trajectory), dtype=[("time", np.float64)] + [(n, np.float64) for n in TARGETS])
    for n in ("time", *TARGETS):
        inputs[n] = trajectory[n]
    res = simulate_fmu(str(fmu), start_time=t0, stop_time=stop_time, step_size=STEP_S,
                       output_interval=STEP_S, input=inputs, output=RUN_VALUES)
    return run_array(res["time"], {n: res[n] for n in RUN_VALUES})


def with_targets(run, trajectory):
    """The run with its target columns = the trajectory at each row's time."""
    t = targets_at(trajectory, run["time"])
    for n in TARGETS:
        run[n] = t[n]
    return run


def write_run(run, path):
    """A run as CSV (the input of `freexo tracking`), every number in full precision."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    np.savetxt(path, np.column_stack([run[n] for n in run.dtype.names]), delimiter=",",
               header=",".join(run.dtype.names), comments="", fmt="%.17g")
    return path


def build(fmu_dir):
    """DIR/freexo_closed_loop.ssp and DIR/freexo_closed_loop.fmu from DIR/freexo.fmu,
    DIR/freexo_plant.fmu and the initial pose for DIR/adl_wrist.csv."""
    d = Path(fmu_dir)
    ctl, plant, csv = d / "freexo.fmu", d / "freexo_plant.fmu", d / "adl_wrist.csv"
    for f in (ctl, plant, csv):
        if not f.exists():
            raise SystemExit(f"{f} is missing: run `cargo xtask fmu` first")
    values = dict(PARAMETERS)
    values.update(initial_pose(ctl, read_trajectory(csv)))
    ssp = write_ssp(ctl, plant, d / "freexo_closed_loop.ssp", values)
    return ssp, write_container(ssp, d / "freexo_closed_loop.fmu")


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = ap.add_subparsers(dest="cmd", required=True)
    b = sub.add_parser("build", help="the SSP and the container FMU in DIR (target/fmu)")
    b.add_argument("dir")
    s = sub.add_parser("ssp")
    s.add_argument("controller_fmu")
    s.add_argument("plant_fmu")
    s.add_argument("-o", "--output", required=True)
    s.add_argument("--initial-pose-from", metavar="TRAJECTORY.csv",
                   help="start the plant at the controller's first solution for this trajectory")
    s.add_argument("--set", action="append", default=[], help="component.variable=value")
    c = sub.add_parser("container")
    c.add_argument("ssp")
    c.add_argument("-o", "--output", required=True)
    m = sub.add_parser("simulate")
    m.add_argument("system", help="the SSP (sequential, ssp) or the container FMU (container)")
    m.add_argument("--trajectory", required=True, help="wrist target CSV (time, target_px..qz)")
    m.add_argument("--stop-time", type=float, default=10.0, help="s")
    m.add_argument("--master", choices=["sequential", "ssp", "container"], default="sequential")
    m.add_argument("--set", action="append", default=[],
                   help="component.variable=value (sequential master only)")
    m.add_argument("--start-at-home", action="store_true",
                   help="the plant starts at the controller's home pose, not the SSP's initial pose "
                        "(sequential master only)")
    m.add_argument("-o", "--output", required=True, help="the run CSV (freexo tracking reads it)")
    args = ap.parse_args()
    if args.cmd == "build":
        for f in build(args.dir):
            print(f)
    elif args.cmd == "ssp":
        values = parse_set(args.set)
        if args.initial_pose_from:
            values.update(initial_pose(args.controller_fmu, read_trajectory(args.initial_pose_from),
                                       values))
        print(write_ssp(args.controller_fmu, args.plant_fmu, args.output, values))
    elif args.cmd == "container":
        print(write_container(args.ssp, args.output))
    else:
        import time

        traj = read_trajectory(args.trajectory)
        if (args.set or args.start_at_home) and args.master != "sequential":
            raise SystemExit("--set and --start-at-home work with --master sequential only (the "
                             "SSP runner and the container take the system file's parameter values)")
        wall = time.perf_counter()
        if args.master == "sequential":
            overrides = {k: v for k, v in parse_set(args.set).items() if k not in PARAMETERS}
            run = simulate_sequential(args.system, traj, args.stop_time, overrides,
                                      args.start_at_home)
        elif args.master == "ssp":
            run = simulate_parallel_ssp(args.system, traj, args.stop_time)
        else:
            run = simulate_container(args.system, traj, args.stop_time)
        wall = time.perf_counter() - wall
        run = with_targets(run, traj)
        stepped = run["time"] > run["time"][0] if args.master != "ssp" else slice(None)
        lag = np.max(np.abs(np.column_stack(
            [run[f"theta_{i}"][stepped] - run[f"measured_theta_{i}"][stepped] for i in JOINTS])))
        print(f"{args.master}: {len(run)} rows, t = {run['time'][0]:.3f} … {run['time'][-1]:.3f} s, "
              f"{wall:.1f} s wall; max |theta - measured_theta| after the first step = {lag:.3e} rad; "
              f"all finite: {all(np.all(np.isfinite(run[n])) for n in run.dtype.names)}")
        print(write_run(run, args.output))


if __name__ == "__main__":
    main()
