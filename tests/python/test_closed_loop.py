"""The closed loop of issue 15 (docs/closed-loop.md): the SSP that scripts/closed_loop.py writes.

So far (part C in progress) this checks the system file itself, on stand-in FMUs that carry
only a modelDescription.xml with the two FMUs' variable names: it passes fmpy's SSP schema
check, fmpy reads back the loop's connections (controller θ → plant command, plant measurement
→ controller warm start, the targets in, the outputs out) and the bound, typed parameter set,
and bad parameters are refused with their names. Simulating the SSP and the container FMU needs
the packed plant FMU and is not written yet.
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
              + [("position_error", "Real"), ("orientation_error", "Real"),
                 ("use_measured_theta", "Boolean")])
PLANT = ([(f"theta_cmd_{i}", "Real") for i in J] + [(f"measured_theta_{i}", "Real") for i in J]
         + [(f"torque_{i}", "Real") for i in J]
         + [("bandwidth_hz", "Real"), ("seed", "Integer"), ("ideal", "Boolean")])


def stand_in(path, variables):
    body = "".join(f'<ScalarVariable name="{n}" valueReference="{k}"><{t}/></ScalarVariable>'
                   for k, (n, t) in enumerate(variables))
    with zipfile.ZipFile(path, "w") as z:
        z.writestr("modelDescription.xml", '<?xml version="1.0"?><fmiModelDescription>'
                   f"<ModelVariables>{body}</ModelVariables></fmiModelDescription>")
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
