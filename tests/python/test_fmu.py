"""Co-simulation tests of the packed FMUs (run by scripts/test.sh after `cargo xtask fmu`).

The controller FMU is target/fmu/freexo.fmu (override with FREEXO_FMU), the plant FMU
target/fmu/freexo_plant.fmu beside it (FREEXO_PLANT_FMU): one shared library, two models. The
10 s `simulate_fmu` run of the controller is the dataset trial replay of conftest.py (session 2
reach to mouth of the committed synthetic sample, wrist targets written by `freexo ik
--fmu-inputs`). The misuse and state tests run on both FMUs (parametrised: `[freexo]`,
`[freexo_plant]`) and step instances by hand along the synthetic ADL motion `cargo xtask fmu`
writes beside the FMUs: the controller along its wrist targets (target/fmu/adl_wrist.csv: time
+ wrist target pose per 1 ms, FK of the shipped kinematic model along smooth joint motions),
the plant along the joint angles of the same motion as its commands (target/fmu/adl_theta.csv).
"""

import ctypes
import shutil
import threading
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest
from fmpy import extract, read_model_description, simulate_fmu
from fmpy.fmi2 import (
    FMU2Slave,
    fmi2CallbackFunctions,
    fmi2CallbackLoggerTYPE,
    fmi2CallbackAllocateMemoryTYPE,
    fmi2CallbackFreeMemoryTYPE,
)
from fmpy.fmi1 import FMICallException
from fmpy.validation import validate_fmu

from conftest import (
    FMU, INPUTS, OUTPUTS, PLANT_FMU, PLANT_INPUTS, PLANT_MEASURED, PLANT_OUTPUTS, THETAS,
)

CSV = FMU.parent / "adl_wrist.csv"
PLANT_CSV = FMU.parent / "adl_theta.csv"
OK, WARNING, DISCARD, ERROR, FATAL = 0, 1, 2, 3, 4


@pytest.fixture(scope="session")
def fmu_path():
    assert FMU.exists(), f"{FMU} is missing: run `cargo xtask fmu` first (scripts/test.sh does)"
    return str(FMU)


@pytest.fixture(scope="session")
def md(fmu_path):
    return read_model_description(fmu_path)


@pytest.fixture(scope="session")
def vr(md):
    return {v.name: v.valueReference for v in md.modelVariables}


@pytest.fixture(scope="session")
def unzipped(fmu_path, tmp_path_factory):
    d = tmp_path_factory.mktemp("fmu")
    return extract(fmu_path, unzipdir=str(d))


@pytest.fixture(scope="session")
def trajectory():
    assert CSV.exists(), f"{CSV} is missing: `cargo xtask fmu` writes it"
    data = np.genfromtxt(CSV, delimiter=",", names=True)
    return data


@dataclass(frozen=True)
class Case:
    """What the tests that run on every FMU need to know about one of them."""

    path: Path
    csv: Path
    inputs: list  # Real inputs, set from the CSV's columns of the same names each step
    compared: list  # Real outputs compared between runs
    an_output: str  # setting it is an error
    a_parameter: tuple  # (name, valid value): fixed after initialisation
    resource_parameter: str  # names a file in resources/
    resource_defaults: dict  # String parameters and their start values


CASES = {
    "freexo": Case(
        FMU, CSV, INPUTS, THETAS + ["orientation_error", "girdle_error_1"], "theta_1",
        ("damping_position", 0.01), "model_file",
        {"model_file": b"mlssvr.json", "kinematics_file": b"kinematics.toml"},
    ),
    "freexo_plant": Case(
        PLANT_FMU, PLANT_CSV, PLANT_INPUTS, PLANT_MEASURED + ["velocity_6", "torque_6"],
        "measured_theta_1", ("bandwidth_hz", 5.0), "kinematics_file",
        {"kinematics_file": b"kinematics.toml"},
    ),
}


@dataclass
class Fmu:
    """One packed FMU, read and unzipped once per session."""

    case: Case
    md: object
    vr: dict
    unzipped: str
    rows: np.ndarray

    @property
    def identifier(self):
        return self.md.coSimulation.modelIdentifier


_FMUS = {}


@pytest.fixture(scope="session", params=list(CASES))
def fmu(request, tmp_path_factory):
    """Each packed FMU in turn (the tests that take it run once per FMU)."""
    if request.param not in _FMUS:
        case = CASES[request.param]
        assert case.path.exists(), f"{case.path} is missing: run `cargo xtask fmu` first"
        assert case.csv.exists(), f"{case.csv} is missing: `cargo xtask fmu` writes it"
        md = read_model_description(str(case.path))
        d = tmp_path_factory.mktemp(request.param)
        _FMUS[request.param] = Fmu(
            case, md, {v.name: v.valueReference for v in md.modelVariables},
            extract(str(case.path), unzipdir=str(d)),
            np.genfromtxt(case.csv, delimiter=",", names=True),
        )
    return _FMUS[request.param]


class Log:
    """A logger callback struct that records (status, category, formatted message)."""

    def __init__(self, raw=False):
        from fmpy.logging import addLoggerProxy

        self.messages = []

        def logger(env, name, status, category, message):
            self.messages.append((status, category.decode(), message.decode(), name.decode()))

        self._cb = fmi2CallbackLoggerTYPE(logger)
        libc = ctypes.CDLL(None)
        self._calloc = fmi2CallbackAllocateMemoryTYPE(libc.calloc)
        self._free = fmi2CallbackFreeMemoryTYPE(libc.free)
        self.callbacks = fmi2CallbackFunctions()
        self.callbacks.logger = self._cb
        self.callbacks.allocateMemory = self._calloc
        self.callbacks.freeMemory = self._free
        if not raw:
            addLoggerProxy(ctypes.byref(self.callbacks))

    def errors(self):
        return [m for m in self.messages if m[0] >= ERROR]


def slave(md, unzipped, name="a", log=None, logging_on=False):
    s = FMU2Slave(
        guid=md.guid,
        unzipDirectory=unzipped,
        modelIdentifier=md.coSimulation.modelIdentifier,
        instanceName=name,
    )
    s.instantiate(callbacks=log.callbacks if log else None, loggingOn=logging_on)
    return s


def start(s, t0=0.0):
    s.setupExperiment(startTime=t0)
    s.enterInitializationMode()
    s.exitInitializationMode()


def set_target(s, vr, row):
    s.setReal([vr[n] for n in INPUTS], [float(row[n]) for n in INPUTS])


def outputs(s, vr):
    return np.array(s.getReal([vr[n] for n in THETAS + ["orientation_error", "girdle_error_1"]]))


# ------------------------------------------------------------------------------- validate --

def test_fmpy_validate_reports_no_problem(fmu):
    problems = validate_fmu(str(fmu.case.path))
    assert problems == [], problems


def test_model_description_declares_what_the_issue_asks(md):
    assert md.defaultExperiment.stepSize == "0.001" or float(md.defaultExperiment.stepSize) == 0.001
    cs = md.coSimulation
    assert cs.canGetAndSetFMUstate and cs.canSerializeFMUstate
    assert not cs.canBeInstantiatedOnlyOncePerProcess
    names = {v.name for v in md.modelVariables}
    assert set(INPUTS + OUTPUTS) <= names
    assert {u.name for u in md.unitDefinitions} >= {"m", "rad", "Hz"}
    assert all(v.description for v in md.modelVariables)
    assert {c.name for c in md.logCategories} == {
        "logEvents", "logStatusWarning", "logStatusError", "logStatusFatal"
    }


# ------------------------------------------------------------------------------- simulate --

@pytest.fixture(scope="session")
def simulated(dataset_replay):
    """The 10 s fmpy simulation of a dataset trial's wrist trajectory (conftest.py)."""
    return dataset_replay[2]


def test_simulate_10s_gives_finite_outputs(simulated):
    assert len(simulated) >= 10000
    for n in OUTPUTS:
        assert np.all(np.isfinite(simulated[n].astype(float))), n
    # Every tick ran the solver: status 1 (converged) or 2 (cap), never held.
    st = simulated["status"][1:]
    assert set(np.unique(st)) <= {1, 2}, np.unique(st)


def test_simulate_girdle_error_within_paper_tolerance_on_99_percent(simulated):
    g = np.maximum(np.abs(simulated["girdle_error_1"][1:]), np.abs(simulated["girdle_error_2"][1:]))
    frac = np.mean(g <= 3.5e-3)
    print(f"girdle error <= 3.5e-3 rad on {100 * frac:.2f} % of {len(g)} steps (max {g.max():.2e})")
    assert frac >= 0.99, f"girdle error <= 3.5e-3 rad on {frac:.4f} of steps"


def test_simulate_orientation_error_small(simulated):
    e = simulated["orientation_error"][1:]
    p = simulated["position_error"][1:]
    print(
        f"orientation error p99 {np.percentile(e, 99):.2e} rad, max {e.max():.2e}; position "
        f"error median {1e3 * np.median(p):.2f} mm, p99 {1e3 * np.percentile(p, 99):.2f} mm; "
        f"iterations median {np.median(simulated['iterations'][1:]):.0f}"
    )
    assert np.percentile(e, 99) < 1e-3, np.percentile(e, 99)
    assert np.max(e) < 1e-2, np.max(e)


def test_simulated_girdle_joints_follow_prediction(simulated):
    # θ1 ≡ φed and θ2 ≡ φpr up to the girdle error (one code path inside the FMU).
    d1 = simulated["theta_1"][1:] - simulated["phi_ed"][1:]
    assert np.allclose(d1, -simulated["girdle_error_1"][1:], atol=1e-12) or np.allclose(
        d1, simulated["girdle_error_1"][1:], atol=1e-12
    )


# ------------------------------------------------------------------------------- misuse --
# Every test that takes `fmu` runs on both FMUs.

def f_slave(f, name="a", log=None, logging_on=False):
    return slave(f.md, f.unzipped, name=name, log=log, logging_on=logging_on)


def set_inputs(s, f, k):
    """Sets the inputs of row k of the FMU's CSV."""
    row = f.rows[k % len(f.rows)]
    s.setReal([f.vr[n] for n in f.case.inputs], [float(row[n]) for n in f.case.inputs])


def read(s, f):
    return np.array(s.getReal([f.vr[n] for n in f.case.compared]))


def test_do_step_before_initialisation_is_an_error(fmu):
    log = Log()
    s = f_slave(fmu, log=log)
    with pytest.raises(FMICallException):
        s.doStep(0.0, 0.001)
    assert any("not allowed" in m[2] for m in log.errors())
    s.freeInstance()


def test_step_size_must_be_a_multiple_of_1ms(fmu):
    log = Log()
    s = f_slave(fmu, log=log)
    start(s)
    s.doStep(0.0, 0.0010000000000000009)  # fmpy-style jitter: one tick
    s.doStep(0.001, 0.002)  # two ticks
    with pytest.raises(FMICallException):
        s.doStep(0.003, 0.0015)
    assert any("multiple" in m[2] for m in log.errors()), log.messages
    s.reset()
    start(s)
    with pytest.raises(FMICallException):
        s.doStep(0.0, -0.001)
    s.freeInstance()


def test_communication_point_must_match_instance_time(fmu):
    log = Log()
    s = f_slave(fmu, log=log)
    start(s, 1.0)
    s.doStep(1.0, 0.001)
    with pytest.raises(FMICallException):
        s.doStep(1.5, 0.001)
    assert any("currentCommunicationPoint" in m[2] for m in log.errors())
    s.freeInstance()


def test_unknown_value_reference_and_setting_an_output_are_errors(fmu):
    log = Log()
    s = f_slave(fmu, log=log)
    start(s)
    with pytest.raises(FMICallException):
        s.getReal([100000])
    s.reset()
    start(s)
    with pytest.raises(FMICallException):
        s.setReal([fmu.vr[fmu.case.an_output]], [0.0])
    s.reset()
    start(s)
    name, value = fmu.case.a_parameter
    with pytest.raises(FMICallException):
        s.setReal([fmu.vr[name]], [value])  # parameters are fixed after initialisation
    msgs = " | ".join(m[2] for m in log.errors())
    assert "100000" in msgs and "output" in msgs and "fixed" in msgs, msgs
    s.freeInstance()


def test_nan_and_non_unit_quaternion_hold_last_output_with_warning(md, unzipped, vr, trajectory):
    log = Log()
    s = slave(md, unzipped, log=log, logging_on=True)
    start(s)
    set_target(s, vr, trajectory[0])
    s.doStep(0.0, 0.001)
    good = outputs(s, vr)
    s.setReal([vr["target_px"]], [float("nan")])
    st = s.fmi2DoStep(s.component, 0.001, 0.001, 0)
    assert st == WARNING
    assert np.array_equal(outputs(s, vr), good)
    assert s.getInteger([vr["status"]]) == [3]
    set_target(s, vr, trajectory[1])
    s.setReal([vr["target_qw"]], [2.0])
    st = s.fmi2DoStep(s.component, 0.002, 0.001, 0)
    assert st == WARNING
    assert np.array_equal(outputs(s, vr), good)
    assert any("norm" in m[2] for m in log.messages if m[0] == WARNING), log.messages
    set_target(s, vr, trajectory[3])
    s.doStep(0.003, 0.001)
    assert s.getInteger([vr["status"]])[0] in (1, 2)
    s.freeInstance()


def test_disabled_holds_outputs(md, unzipped, vr, trajectory):
    s = slave(md, unzipped)
    start(s)
    set_target(s, vr, trajectory[0])
    s.doStep(0.0, 0.001)
    good = outputs(s, vr)
    s.setBoolean([vr["enable"]], [False])
    set_target(s, vr, trajectory[500])
    s.doStep(0.001, 0.001)
    assert np.array_equal(outputs(s, vr), good)
    assert s.getInteger([vr["status"]]) == [4]
    s.freeInstance()


def test_wrong_guid_and_null_resource_location_fail_instantiation(fmu):
    log = Log()
    s = FMU2Slave(guid="{wrong}", unzipDirectory=fmu.unzipped, modelIdentifier=fmu.identifier,
                  instanceName="g")
    with pytest.raises(Exception):
        s.instantiate(callbacks=log.callbacks)
    assert any("GUID" in m[2] and "{wrong}" in m[2] for m in log.errors()), log.messages
    log2 = Log()
    s2 = FMU2Slave(guid=fmu.md.guid, unzipDirectory=fmu.unzipped,
                   modelIdentifier=fmu.identifier, instanceName="n")
    c = s2.fmi2Instantiate(b"n", 1, fmu.md.guid.encode(), None, ctypes.byref(log2.callbacks), 0, 0)
    assert not c
    assert any("NULL" in m[2] for m in log2.errors()), log2.messages


def test_one_binary_serves_both_models_by_guid(fmu):
    """One binary serves both models: each FMU's binary instantiates the other model too when
    asked for its GUID, and names both GUIDs when asked for an unknown one."""
    other = next(c for n, c in CASES.items() if n != fmu.identifier)
    other_md = read_model_description(str(other.path))
    s = FMU2Slave(guid=other_md.guid, unzipDirectory=fmu.unzipped,
                  modelIdentifier=fmu.identifier, instanceName="o")
    s.instantiate()
    s.freeInstance()
    log = Log()
    s = FMU2Slave(guid="{0}", unzipDirectory=fmu.unzipped, modelIdentifier=fmu.identifier,
                  instanceName="u")
    with pytest.raises(Exception):
        s.instantiate(callbacks=log.callbacks)
    msg = " ".join(m[2] for m in log.errors())
    assert fmu.md.guid in msg and other_md.guid in msg, msg


def test_resource_uri_with_spaces_and_percent_encoding(fmu, tmp_path):
    d = tmp_path / "dir with space"
    shutil.copytree(fmu.unzipped, d)
    s = FMU2Slave(guid=fmu.md.guid, unzipDirectory=str(d), modelIdentifier=fmu.identifier,
                  instanceName="sp")
    s.instantiate()  # fmpy passes file:///…/dir%20with%20space/resources
    start(s)
    set_inputs(s, fmu, 0)
    s.doStep(0.0, 0.001)
    assert s.getInteger([fmu.vr["status"]])[0] in (1, 2)
    s.freeInstance()


def test_logger_is_called_with_percent_s_and_own_name(fmu):
    raw = Log(raw=True)
    s = f_slave(fmu, name="who%d", log=raw)
    with pytest.raises(FMICallException):
        s.doStep(0.0, 0.001)
    assert raw.messages and all(m[2] == "%s" for m in raw.messages), raw.messages
    assert all(m[3] == "who%d" for m in raw.messages)
    s.freeInstance()


def test_set_debug_logging_accepts_declared_categories_only(fmu):
    log = Log()
    s = f_slave(fmu, log=log)
    s.setDebugLogging(True, ["logEvents", "logStatusWarning"])
    with pytest.raises(FMICallException):
        s.setDebugLogging(True, ["noSuchCategory"])
    assert any("noSuchCategory" in m[2] for m in log.errors())
    s.freeInstance()


# ------------------------------------------------------------------------------- state --

def run(s, f, t0, n):
    out = []
    for k in range(n):
        set_inputs(s, f, t0 + k)
        s.doStep((t0 + k) * 0.001, 0.001)
        out.append(read(s, f))
    return np.array(out)


def test_get_set_fmu_state_reproduces_outputs(fmu):
    s = f_slave(fmu)
    start(s)
    run(s, fmu, 0, 200)
    state = s.getFMUstate()
    a = run(s, fmu, 200, 300)
    s.setFMUstate(state)
    b = run(s, fmu, 200, 300)
    assert np.array_equal(a, b)
    s.freeFMUstate(state)
    s.freeInstance()


def test_serialized_state_restores_into_a_fresh_instance(fmu):
    s = f_slave(fmu, "s1")
    start(s)
    run(s, fmu, 0, 150)
    state = s.getFMUstate()
    blob = s.serializeFMUstate(state)
    a = run(s, fmu, 150, 200)
    t = f_slave(fmu, "s2")
    st = t.deSerializeFMUstate(blob)
    t.setFMUstate(st)
    b = run(t, fmu, 150, 200)
    assert np.array_equal(a, b)
    for x, y in ((s, state), (t, st)):
        x.freeFMUstate(y)
        x.freeInstance()


def test_a_state_of_the_other_model_is_refused(fmu):
    other = next(c for n, c in CASES.items() if n != fmu.identifier)
    other_md = read_model_description(str(other.path))
    o = FMU2Slave(guid=other_md.guid, unzipDirectory=fmu.unzipped,
                  modelIdentifier=fmu.identifier, instanceName="other")
    o.instantiate()
    blob = o.serializeFMUstate(o.getFMUstate())
    log = Log()
    s = f_slave(fmu, "me", log=log)
    st = s.deSerializeFMUstate(blob)
    with pytest.raises(FMICallException):
        s.setFMUstate(st)
    assert any("GUID" in m[2] for m in log.errors()), log.messages
    o.freeInstance()
    s.freeInstance()


def test_reset_returns_to_just_instantiated(fmu):
    s = f_slave(fmu)
    start(s)
    a = run(s, fmu, 0, 100)
    s.reset()
    start(s)
    b = run(s, fmu, 0, 100)
    assert np.array_equal(a, b)
    s.freeInstance()


def test_two_instances_do_not_interfere(fmu):
    alone = f_slave(fmu, "alone")
    start(alone)
    ref = run(alone, fmu, 0, 300)
    alone.freeInstance()

    a = f_slave(fmu, "a")
    b = f_slave(fmu, "b")
    start(a)
    start(b)
    out_a = []
    for k in range(300):
        set_inputs(a, fmu, k)
        set_inputs(b, fmu, 5000 + 7 * k)
        b.doStep(k * 0.001, 0.001)
        a.doStep(k * 0.001, 0.001)
        out_a.append(read(a, fmu))
    assert np.array_equal(np.array(out_a), ref)
    a.freeInstance()
    b.freeInstance()



def test_no_output_depends_on_an_input_at_the_same_communication_point(fmu):
    """Both model descriptions declare dependencies="" on every output (no direct
    feedthrough, so a loop through the FMUs is not algebraic). That must be true: after some
    steps, changing every input (Reals by 0.1, Integers by 1, Booleans flipped) changes no
    output until the next doStep, which does change some."""
    import xml.etree.ElementTree as ET

    root = ET.parse(Path(fmu.unzipped) / "modelDescription.xml").getroot()
    unknowns = root.findall("ModelStructure/Outputs/Unknown")
    assert unknowns and all(u.get("dependencies") == "" for u in unknowns)
    by_type = {}
    for v in fmu.md.modelVariables:
        by_type.setdefault((v.causality, v.type), []).append(v.valueReference)
    get = {"Real": "getReal", "Integer": "getInteger", "Boolean": "getBoolean"}

    def outputs(s):
        return {t: list(getattr(s, get[t])(by_type[("output", t)]))
                for t in get if ("output", t) in by_type}

    s = f_slave(fmu)
    start(s)
    for k in range(5):
        set_inputs(s, fmu, k)
        s.doStep(k * 0.001, 0.001)
    before = outputs(s)
    for t, setter in (("Real", "setReal"), ("Integer", "setInteger"), ("Boolean", "setBoolean")):
        vrs = by_type.get(("input", t), [])
        if vrs:
            now = getattr(s, get[t])(vrs)
            new = [not v for v in now] if t == "Boolean" else [v + (0.1 if t == "Real" else 1)
                                                               for v in now]
            getattr(s, setter)(vrs, new)
    assert outputs(s) == before
    s.doStep(5 * 0.001, 0.001)
    assert outputs(s) != before
    s.freeInstance()

def test_instances_in_threads_are_independent(fmu):
    ref = f_slave(fmu, "ref")
    start(ref)
    expected = run(ref, fmu, 0, 400)
    ref.freeInstance()
    results = {}
    # fmpy's FMU2Slave() loads the shared library between os.chdir(binaries/linux64) and a
    # chdir back (fmpy/fmi1.py): two threads doing it at once can leave the whole process in
    # binaries/linux64, where a later `import freexo` (Ray and Spark workers put the current
    # directory on sys.path) finds the FMU's freexo.so. So the library is loaded here; each
    # thread instantiates, runs and frees its own instance.
    slaves = [FMU2Slave(guid=fmu.md.guid, unzipDirectory=fmu.unzipped,
                        modelIdentifier=fmu.identifier, instanceName=f"t{i}") for i in range(4)]

    def worker(i):
        s = slaves[i]
        s.instantiate()
        start(s)
        results[i] = run(s, fmu, 0, 400)
        s.freeInstance()

    threads = [threading.Thread(target=worker, args=(i,)) for i in range(4)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    for i in range(4):
        assert np.array_equal(results[i], expected), i


def test_missing_resource_file_fails_initialisation_naming_it(fmu):
    log = Log()
    s = f_slave(fmu, log=log)
    param = fmu.case.resource_parameter
    s.setString([fmu.vr[param]], ["no_such_file.txt"])
    s.setupExperiment(startTime=0.0)
    s.enterInitializationMode()
    names = list(fmu.case.resource_defaults)
    expected = [b"no_such_file.txt" if n == param else fmu.case.resource_defaults[n] for n in names]
    assert s.getString([fmu.vr[n] for n in names]) == expected
    with pytest.raises(FMICallException):
        s.exitInitializationMode()
    assert any("no_such_file.txt" in m[2] for m in log.errors()), log.messages
    s.reset()  # recovers from the error state
    start(s)
    s.freeInstance()


def test_multi_tick_step_equals_single_ticks_with_held_input(fmu):
    a = f_slave(fmu, "m1")
    b = f_slave(fmu, "m2")
    start(a)
    start(b)
    set_inputs(a, fmu, 0)
    set_inputs(b, fmu, 0)
    a.doStep(0.0, 0.010)  # ten ticks in one call
    for k in range(10):
        b.doStep(k * 0.001, 0.001)
    assert np.array_equal(read(a, fmu), read(b, fmu))
    a.freeInstance()
    b.freeInstance()


# ------------------------------------------------------------------------- the plant alone --

@pytest.fixture(scope="session")
def plant(tmp_path_factory):
    assert PLANT_FMU.exists(), f"{PLANT_FMU} is missing: run `cargo xtask fmu` first"
    md = read_model_description(str(PLANT_FMU))
    d = tmp_path_factory.mktemp("plant")
    vr = {v.name: v.valueReference for v in md.modelVariables}
    return md, vr, extract(str(PLANT_FMU), unzipdir=str(d))


def test_plant_model_description_declares_what_the_issue_asks(plant, md):
    pmd, _, _ = plant
    assert pmd.coSimulation.modelIdentifier == "freexo_plant"
    assert pmd.guid != md.guid
    assert float(pmd.defaultExperiment.stepSize) == 0.001
    cs = pmd.coSimulation
    assert cs.canGetAndSetFMUstate and cs.canSerializeFMUstate
    assert not cs.canBeInstantiatedOnlyOncePerProcess
    by_name = {v.name: v for v in pmd.modelVariables}
    assert set(PLANT_INPUTS + PLANT_OUTPUTS) <= set(by_name)
    assert all(by_name[n].causality == "input" and by_name[n].unit == "rad" for n in PLANT_INPUTS)
    for prefix, unit in (("measured_theta_", "rad"), ("velocity_", "rad/s"), ("torque_", "N.m")):
        for i in range(1, 8):
            v = by_name[f"{prefix}{i}"]
            assert v.causality == "output" and v.initial == "calculated" and v.unit == unit, v
    params = {v.name for v in pmd.modelVariables if v.causality == "parameter"}
    assert {
        "height_m", "mass_kg", "bandwidth_hz", "damping_ratio", "torque_limit_n_m",
        "velocity_limit_scale", "end_stop_stiffness_n_m_per_rad", "substep_s", "noise_std_rad",
        "quantisation_rad", "seed", "ideal", "kinematics_file",
    } | {f"theta0_{i}" for i in range(1, 8)} <= params
    # The controller's measured-θ inputs and the plant's outputs share names and units, and the
    # controller's θ outputs match the plant's commands: the loop connects name by name.
    ctl = {v.name: v for v in md.modelVariables}
    for i in range(1, 8):
        assert ctl[f"measured_theta_{i}"].causality == "input"
        assert ctl[f"theta_{i}"].unit == by_name[f"theta_cmd_{i}"].unit == "rad"
    assert all(v.description for v in pmd.modelVariables)


# No measurement noise and no quantisation: measured θ is the plant's θ.
EXACT = {"noise_std_rad": 0.0, "quantisation_rad": 0.0}


def plant_start(vr, md, unzipped, name="p", start_values=None, log=None):
    s = FMU2Slave(guid=md.guid, unzipDirectory=unzipped, modelIdentifier="freexo_plant",
                  instanceName=name)
    s.instantiate(callbacks=log.callbacks if log else None)
    s.setupExperiment(startTime=0.0)
    s.enterInitializationMode()
    for n, x in (start_values or {}).items():
        if isinstance(x, bool):
            s.setBoolean([vr[n]], [x])
        elif isinstance(x, int):
            s.setInteger([vr[n]], [x])
        else:
            s.setReal([vr[n]], [x])
    s.exitInitializationMode()
    return s


def measured(s, vr):
    return np.array(s.getReal([vr[n] for n in PLANT_MEASURED]))


def test_plant_simulate_10s_on_the_adl_commands_is_finite_and_follows(plant):
    """fmpy's simulate_fmu on the plant alone: 10 s at 1 ms fed the ADL joint motion as θ_cmd."""
    pmd, _, _ = plant
    cmd = np.genfromtxt(PLANT_CSV, delimiter=",", names=True)
    res = simulate_fmu(str(PLANT_FMU), stop_time=10.0, step_size=0.001, output_interval=0.001,
                       input=cmd, output=PLANT_OUTPUTS)
    assert len(res) >= 10000
    for n in PLANT_OUTPUTS:
        assert np.all(np.isfinite(res[n].astype(float))), n
    assert set(np.unique(res["status"][1:])) == {1}
    # After the first second (the jump from the home pose to the motion's start), measured θ
    # follows the command: the output at t is the plant after the step from t - 1 ms, so it is
    # compared with the command of t - 1 ms.
    # The bound: a second-order servo of natural frequency ω = 2π·bandwidth_hz / β(ζ) (its −3 dB
    # bandwidth is bandwidth_hz; core/src/plant/mod.rs) and damping ratio ζ follows a ramp of
    # speed v with the lag error 2ζ·v/ω; v is the command's speed after 1 s (99.9th percentile).
    start = {v.name: float(v.start) for v in pmd.modelVariables
             if v.name in ("bandwidth_hz", "damping_ratio")}
    z = start["damping_ratio"]
    beta = np.sqrt(1 - 2 * z**2 + np.sqrt(4 * z**4 - 4 * z**2 + 2))  # −3 dB bandwidth / ωn
    omega = 2 * np.pi * start["bandwidth_hz"] / beta
    late = res["time"] >= 1.0
    cmd_late = cmd["time"] >= 1.0 - 0.001
    worst, bound = 0.0, 0.0
    for i, n in enumerate(PLANT_MEASURED):
        c = np.interp(res["time"][late] - 0.001, cmd["time"], cmd[PLANT_INPUTS[i]])
        worst = max(worst, float(np.max(np.abs(res[n][late] - c))))
        d = np.abs(np.diff(cmd[PLANT_INPUTS[i]][cmd_late]))
        speed = float(np.percentile(d, 99.9)) / 0.001
        # plus the largest one-sample jump of the command (θ2 of the synthetic rhythm has one
        # of 8.6 mrad at 6.66 s), which no servo follows within a step
        bound = max(bound, 2 * z * speed / omega + float(d.max()))
    print(f"plant alone on the ADL commands: max |measured θ − θ_cmd(t − 1 ms)| = {worst:.3e} rad"
          f" after 1 s; ramp lag 2ζv/ω + largest jump = {bound:.3e} rad")
    # 1.5 times that: the motion's acceleration and the coupling of the joints add to it.
    assert worst < 1.5 * bound, (worst, bound)


def test_plant_step_command_is_followed_and_settles(plant):
    """A 0.2 rad step of the elbow command from rest: measured θ rises, settles at the command
    and the other joints stay where they were."""
    pmd, vr, unzipped = plant
    s = plant_start(vr, pmd, unzipped)
    home = measured(s, vr)
    cmd = home.copy()
    cmd[5] += 0.2
    s.setReal([vr[n] for n in PLANT_INPUTS], list(cmd))
    trace = []
    for k in range(2000):
        s.doStep(k * 0.001, 0.001)
        trace.append(measured(s, vr))
    trace = np.array(trace)
    elbow = trace[:, 5] - home[5]
    t90 = int(np.argmax(elbow >= 0.9 * 0.2)) + 1
    print(f"elbow 0.2 rad step: 90 % after {t90} ms, final error {abs(elbow[-1] - 0.2):.2e} rad, "
          f"overshoot {max(0.0, elbow.max() - 0.2):.2e} rad")
    assert elbow[0] < 0.1, "the plant jumped to the command in one step"
    assert 0 < t90 < 1000, t90
    assert abs(elbow[-1] - 0.2) < 5e-3, elbow[-1]
    others = np.delete(np.arange(7), 5)
    assert np.max(np.abs(trace[-1, others] - home[others])) < 5e-3
    s.freeInstance()


def test_plant_ideal_mode_is_at_the_command_after_each_step(plant):
    pmd, vr, unzipped = plant
    s = plant_start(vr, pmd, unzipped, start_values=EXACT | {"ideal": True})
    rows = np.genfromtxt(PLANT_CSV, delimiter=",", names=True)
    for k in range(50):
        cmd = [float(rows[n][k]) for n in PLANT_INPUTS]
        s.setReal([vr[n] for n in PLANT_INPUTS], cmd)
        s.doStep(k * 0.001, 0.001)
        assert np.array_equal(measured(s, vr), np.array(cmd)), k
    s.freeInstance()


def test_plant_noise_is_seeded(plant):
    pmd, vr, unzipped = plant

    def trace(seed):
        s = plant_start(vr, pmd, unzipped, start_values={"noise_std_rad": 1e-3, "seed": seed})
        out = []
        for k in range(100):
            s.doStep(k * 0.001, 0.001)
            out.append(measured(s, vr))
        s.freeInstance()
        return np.array(out)

    a, b, c = trace(1), trace(1), trace(2)
    assert np.array_equal(a, b)
    assert not np.array_equal(a, c)
    assert np.all(np.isfinite(a))


def test_plant_initial_outputs_are_theta0_before_any_step(plant):
    pmd, vr, unzipped = plant
    s = plant_start(vr, pmd, unzipped, start_values=EXACT | {"theta0_6": 1.0})
    m = measured(s, vr)
    assert abs(m[5] - 1.0) < 1e-12, m
    s.freeInstance()


def test_plant_non_finite_command_holds_the_last_one_with_warning(plant):
    pmd, vr, unzipped = plant
    log = Log()
    s = plant_start(vr, pmd, unzipped, log=log)
    s.doStep(0.0, 0.001)
    s.setReal([vr["theta_cmd_6"]], [float("nan")])
    st = s.fmi2DoStep(s.component, 0.001, 0.001, 0)
    assert st == WARNING
    assert s.getInteger([vr["status"]]) == [3]
    assert np.all(np.isfinite(measured(s, vr)))
    s.freeInstance()


def test_plant_bad_parameter_fails_initialisation_naming_it(plant):
    pmd, vr, unzipped = plant
    log = Log()
    s = FMU2Slave(guid=pmd.guid, unzipDirectory=unzipped, modelIdentifier="freexo_plant",
                  instanceName="bad")
    s.instantiate(callbacks=log.callbacks)
    s.setupExperiment(startTime=0.0)
    s.enterInitializationMode()
    s.setReal([vr["substep_s"]], [-1.0])
    with pytest.raises(FMICallException):
        s.exitInitializationMode()
    assert any("substep_s" in m[2] for m in log.errors()), log.messages
    s.freeInstance()
