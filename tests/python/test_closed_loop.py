"""The closed loop of issue 15 (docs/closed-loop.md): the SSP that scripts/closed_loop.py writes.

So far (part C in progress) this checks the system file itself, on stand-in FMUs that carry
only a modelDescription.xml with the two FMUs' variable names: it passes fmpy's SSP schema
check, fmpy reads back the loop's connections (controller θ → plant command, plant measurement
→ controller warm start, the targets in, the outputs out) and the bound, typed parameter set,
and bad parameters are refused with their names; the container FMU built from it carries the two
components, the 14 connections and the parameters. Simulating the SSP and the container needs the
packed plant FMU and is not written yet.
"""
import sys
import zipfile
from pathlib import Path

import pytest
from fmpy.ssp.ssd import get_connections, read_ssd

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "scripts"))
import closed_loop as cl  # noqa: E402

J = range(1, 8)
CONTROLLER = ([(n, "Real") for n in cl.TARGETS] + [(f"measured_theta_{i}", "Real") for i in J]
              + [(f"theta_{i}", "Real") for i in J]
              + [("phi_ed", "Real"), ("phi_pr", "Real"),
                 ("position_error", "Real"), ("orientation_error", "Real"),
                 ("use_measured_theta", "Boolean")])
PLANT = ([(f"theta_cmd_{i}", "Real") for i in J] + [(f"measured_theta_{i}", "Real") for i in J]
         + [(f"torque_{i}", "Real") for i in J]
         + [("bandwidth_hz", "Real"), ("seed", "Integer"), ("ideal", "Boolean")])


INPUTS = {*cl.TARGETS, *(f"measured_theta_{i}" for i in J), *(f"theta_cmd_{i}" for i in J)}
PARAMS = {"use_measured_theta", "bandwidth_hz", "seed", "ideal"}
START = {"Real": "0.5", "Integer": "0", "Boolean": "false"}


def stand_in(path, variables):
    """An FMI 2 co-simulation FMU with only a (schema-valid) modelDescription.xml."""
    rows, outputs = [], []
    for k, (n, t) in enumerate(variables):
        if n in INPUTS or n in PARAMS:
            kind = 'causality="input" variability="continuous"' if n in INPUTS else \
                'causality="parameter" variability="fixed"'
            rows.append(f'<ScalarVariable name="{n}" valueReference="{k}" {kind}>'
                        f'<{t} start="{START[t]}"/></ScalarVariable>')
        else:
            rows.append(f'<ScalarVariable name="{n}" valueReference="{k}" causality="output" '
                        f'variability="continuous" initial="calculated"><{t}/></ScalarVariable>')
            outputs.append(f'<Unknown index="{k + 1}"/>')
    with zipfile.ZipFile(path, "w") as z:
        z.writestr("modelDescription.xml", (
            f'<?xml version="1.0"?><fmiModelDescription fmiVersion="2.0" modelName="{path.stem}" '
            f'guid="{{{path.stem}-0000}}"><CoSimulation modelIdentifier="{path.stem}"/>'
            f'<ModelVariables>{"".join(rows)}</ModelVariables><ModelStructure><Outputs>'
            f'{"".join(outputs)}</Outputs><InitialUnknowns>{"".join(outputs)}</InitialUnknowns>'
            '</ModelStructure></fmiModelDescription>'))
    return path


@pytest.fixture
def fmus(tmp_path):
    return stand_in(tmp_path / "c.fmu", CONTROLLER), stand_in(tmp_path / "p.fmu", PLANT)


def test_ssp_is_valid_and_wires_the_loop(fmus, tmp_path):
    ssp = cl.write_ssp(*fmus, tmp_path / "loop.ssp",
                       cl.parse_set(["plant.bandwidth_hz=5", "plant.seed=3", "plant.ideal=true"]))
    ssd = read_ssd(str(ssp), validate=True)  # raises on a schema violation
    wires = {(c.startElement, c.startConnector, c.endElement, c.endConnector)
             for c in ssd.system.connections}
    for i in J:
        assert ("controller", f"theta_{i}", "plant", f"theta_cmd_{i}") in wires
        assert ("plant", f"measured_theta_{i}", "controller", f"measured_theta_{i}") in wires
    for n in cl.TARGETS:
        assert (None, n, "controller", n) in wires
    assert len(get_connections(ssd.system)) == len(cl.TARGETS) + 14 + len(cl.OUTPUTS)
    params = {(p.name, p.type, p.value) for p in cl.parameter_set(ssp).parameters}
    assert params == {("controller.use_measured_theta", "Boolean", "true"),
                      ("plant.bandwidth_hz", "Real", "5.0"), ("plant.seed", "Integer", "3"),
                      ("plant.ideal", "Boolean", "true")}
    with zipfile.ZipFile(ssp) as z:
        assert set(z.namelist()) == {"SystemStructure.ssd", *cl.SOURCES.values()}


@pytest.mark.parametrize("bad, says", [
    ("plant.nope=1", "no variable 'nope' in component 'plant'"),
    ("plant.ideal=false", "write only true Booleans"),
])
def test_bad_parameters_are_refused_by_name(fmus, tmp_path, bad, says):
    with pytest.raises(ValueError, match=says):
        cl.write_ssp(*fmus, tmp_path / "x.ssp", cl.parse_set([bad]))


def test_container_carries_the_loop_and_the_parameters(fmus, tmp_path):
    import json

    from fmpy import read_model_description

    ssp = cl.write_ssp(*fmus, tmp_path / "loop.ssp", cl.parse_set(["plant.bandwidth_hz=5"]))
    fmu = cl.write_container(ssp, tmp_path / "loop.fmu")
    md = read_model_description(str(fmu))  # schema-valid
    names = [v.name for v in md.modelVariables]
    assert names[:len(cl.TARGETS)] == cl.TARGETS
    assert [v.valueReference for v in md.modelVariables] == list(range(1, len(names) + 1))
    starts = {v.name: v.start for v in md.modelVariables if v.causality == "parameter"}
    assert starts == {"controller.use_measured_theta": "true", "plant.bandwidth_hz": "5.0"}
    with zipfile.ZipFile(fmu) as z:
        doc = json.loads(z.read("resources/container.json"))
        assert any(n.startswith("binaries/linux64/") for n in z.namelist())
    assert [c["name"] for c in doc["components"]] == ["controller", "plant"]
    assert len(doc["connections"]) == 14
    assert {c["variableType"] for c in doc["connections"]} == {"Float64"}
    assert doc["fixedStepSize"] == 1e-3
