"""No heap allocation in the steady-state cycle of either packed FMU (issue 32), counted through
the real C ABI of the binary in target/fmu/*.fmu (run by scripts/test.sh after `cargo xtask fmu`).

The C importer tests/c_importer/fmu_cycle.c, built here with the system `cc` by
scripts/fmu_cycle.py (the bench uses the same harness), defines malloc & co. itself, so every
heap call of the process — the dlopen'ed FMU binary's included — is counted (docs/fmu.md, "Hard
real time", says why this method). It instantiates and initialises an FMU, then counts over
10 000 cycles of fmi2SetReal/Integer/Boolean (every input), fmi2DoStep and
fmi2GetReal/Integer/Boolean (every output) along the ADL trajectory, then over 1 000 cycles of
the warning path with logging off. One heap call fails the test. Two self-checks keep a zero
from being vacuous: the harness's own deliberate malloc + free are counted as one each, and the
library's instantiation and initialisation are counted as more than zero calls.
"""
import sys

import pytest
from fmpy import read_model_description

from conftest import ROOT

sys.path.insert(0, str(ROOT / "scripts"))
import fmu_cycle as fc  # noqa: E402

STEADY_CYCLES = 10_000
WARNING_CYCLES = 1_000  # the harness's min(cycles, 1000)


@pytest.fixture(scope="module")
def harness(tmp_path_factory):
    return fc.build(tmp_path_factory.mktemp("fmu_cycle"))


@pytest.fixture(scope="module", params=list(fc.MODELS))
def counted(request, harness, tmp_path_factory):
    """(model, harness output, parsed output) of the `alloc` mode on one FMU."""
    model = request.param
    fmu, trajectory = fc.MODELS[model]
    assert fmu.exists(), f"{fmu} is missing: run `cargo xtask fmu` first (scripts/test.sh does)"
    assert trajectory.exists(), f"{trajectory} is missing: `cargo xtask fmu` writes it"
    unzipped, config = fc.prepare(model, tmp_path_factory.mktemp(f"alloc-{model}"), fmu)
    rc, text, res = fc.run(harness, model, unzipped, config, "alloc", STEADY_CYCLES,
                           trajectory=trajectory)
    assert rc == 0 and not res["fail"], f"fmu_cycle failed ({rc}):\n{text}"
    return model, text, res


def test_the_cycle_sets_and_gets_every_type(counted):
    """The harness sets every input of the model description and reads every output (the
    parameters of a type without outputs), through all three Set* and Get* functions."""
    model, text, _ = counted
    md = read_model_description(str(fc.MODELS[model][0]))

    def count(causality, kind):
        return sum(1 for v in md.modelVariables if v.causality == causality and v.type == kind)

    kinds = ("Real", "Integer", "Boolean")
    sets = {k: count("input", k) for k in kinds}
    gets = {k: count("output", k) or count("parameter", k) for k in kinds}
    plan = next(line for line in text.splitlines() if line.startswith("INFO cycle:"))
    assert plan == (
        f"INFO cycle: set Real {sets['Real']} (7 from the trajectory), Integer "
        f"{sets['Integer']}, Boolean {sets['Boolean']}; get Real {gets['Real']}, Integer "
        f"{gets['Integer']}, Boolean {gets['Boolean']}"), plan
    # A type without inputs is still called, with nvr = 0; every type is read.
    assert sets["Real"] >= 7 and all(gets[k] > 0 for k in kinds), (sets, gets)


def test_the_counter_sees_the_harness_and_the_library(counted):
    model, text, res = counted
    harness = res["alloc"]["self_check_harness"]
    assert (harness["malloc"], harness["free"], harness["total"]) == (1, 1, 2), text
    init = res["alloc"]["self_check_library_initialisation"]
    assert init["total"] > 0, f"{model}: the library's initialisation showed no heap call:\n{text}"
    freed = res["alloc"]["free_instance"]
    assert freed["free"] > 0, f"{model}: fmi2FreeInstance showed no free:\n{text}"


def test_the_steady_cycle_allocates_nothing(counted):
    model, text, res = counted
    steady = res["alloc"]["steady_cycle"]
    assert steady["cycles"] == STEADY_CYCLES, text
    assert steady["total"] == 0, (
        f"{model}: {steady['total']} heap calls over {STEADY_CYCLES} steady cycles "
        f"({steady['bytes']} bytes); the first: {steady.get('first')}\n{text}")


def test_a_disabled_log_category_allocates_nothing(counted):
    model, text, res = counted
    warn = res["alloc"]["warning_logging_off"]
    assert warn["cycles"] == WARNING_CYCLES, text
    assert warn["total"] == 0, (
        f"{model}: the warning path with logging off made {warn['total']} heap calls over "
        f"{WARNING_CYCLES} cycles; the first: {warn.get('first')}\n{text}")
