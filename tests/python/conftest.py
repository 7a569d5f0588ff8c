"""Shared fixtures: a dataset trial replayed through `freexo ik` and through the packed FMU.

The trial is session 2 "reach to mouth" of the committed synthetic sample
(datasets/synthetic/c3d/session2, converted and turned into angles here with the release
`freexo` binary: target/release/freexo, override FREEXO_BIN). `freexo ik --fmu-inputs` with the
shipped model file (fmu/resources/girdle-model.json, the demo's trained model) writes the wrist
target table the FMU is fed: FK(θb) of the trial's baseline joint angles, one row per 60 Hz
frame, linearly interpolated to the 1 ms ticks by both fmpy and `freexo ik`. The packed FMU
(target/fmu/freexo.fmu, override FREEXO_FMU; it ships the same model) is simulated by fmpy for
10 s at 1 ms steps and 1 ms output interval. The plant FMU target/fmu/freexo_plant.fmu
(FREEXO_PLANT_FMU) is packed beside it.
"""
import json
import os
import subprocess
from pathlib import Path

import numpy as np
import pyarrow.parquet as pq
import pytest
from fmpy import simulate_fmu

ROOT = Path(__file__).resolve().parents[2]
FMU = Path(os.environ.get("FREEXO_FMU", ROOT / "target" / "fmu" / "freexo.fmu"))
# The plant FMU `cargo xtask fmu` packs beside freexo.fmu (the same shared library, its own
# model description and GUID); override with FREEXO_PLANT_FMU.
PLANT_FMU = Path(os.environ.get("FREEXO_PLANT_FMU", FMU.parent / "freexo_plant.fmu"))
BIN = Path(os.environ.get("FREEXO_BIN", ROOT / "target" / "release" / "freexo"))
SHIPPED_MODEL = ROOT / "fmu" / "resources" / "girdle-model.json"
SESSION2 = ROOT / "datasets" / "synthetic" / "c3d" / "session2"
TRIAL = "session2_reach_to_mouth"
INPUTS = ["target_px", "target_py", "target_pz", "target_qw", "target_qx", "target_qy", "target_qz"]
THETAS = [f"theta_{i}" for i in range(1, 8)]
OUTPUTS = THETAS + [
    "phi_ed", "phi_pr", "phi_po", "phi_az", "orientation_error", "position_error",
    "girdle_error_1", "girdle_error_2", "iterations", "status", "converged",
]
PLANT_INPUTS = [f"theta_cmd_{i}" for i in range(1, 8)]
PLANT_MEASURED = [f"measured_theta_{i}" for i in range(1, 8)]
PLANT_OUTPUTS = (
    PLANT_MEASURED + [f"velocity_{i}" for i in range(1, 8)] + [f"torque_{i}" for i in range(1, 8)]
    + ["status"]
)
TICK_S = 1e-3
DURATION_S = 10.0



@pytest.fixture(autouse=True)
def same_working_directory():
    """Fails a test that leaves the process in another directory (and moves it back): Ray and
    Spark workers put the driver's current directory on sys.path, so a stray cwd (e.g. fmpy's
    library loading, which chdirs into binaries/linux64, interleaved in threads) makes a later
    `import freexo` find an unpacked FMU's freexo.so instead of the package."""
    before = os.getcwd()
    yield
    after = os.getcwd()
    if after != before:
        os.chdir(before)
        pytest.fail(f"the test left the working directory at {after} (was {before})")

def run(args):
    r = subprocess.run([str(BIN), *map(str, args)], capture_output=True, text=True)
    assert r.returncode == 0, f"freexo {' '.join(map(str, args))}\n{r.stderr}"
    return r


@pytest.fixture(scope="session")
def dataset_angles(tmp_path_factory):
    """Angles files of the committed synthetic session 2 (calibration trial included: Oc)."""
    assert BIN.exists(), f"{BIN} missing: `cargo test --workspace --release` builds it"
    assert SESSION2.is_dir(), f"{SESSION2} missing: the synthetic sample is committed"
    d = tmp_path_factory.mktemp("dataset")
    run(["convert", SESSION2, "-o", d / "markers"])
    run(["angles", d / "markers", "-o", d / "angles"])
    return d / "angles"


@pytest.fixture(scope="session")
def dataset_replay(dataset_angles, tmp_path_factory):
    """(ik frames dict, ik summary, fmpy result, t0, number of ticks) of the trial's first 10 s."""
    assert FMU.exists(), f"{FMU} missing: run `cargo xtask fmu` (scripts/test.sh does)"
    trial = dataset_angles / f"{TRIAL}.angles.parquet"
    assert trial.exists(), sorted(p.name for p in dataset_angles.iterdir())
    out = tmp_path_factory.mktemp("ik")
    run(["ik", "--model", SHIPPED_MODEL, "--solver", "ctppg", "--fmu-inputs", "-o", out, trial])
    ik = pq.read_table(out / f"{TRIAL}.ik.parquet").to_pydict()
    summary = json.loads((out / "ik.json").read_text())
    doc = json.loads(SHIPPED_MODEL.read_text())

    table = np.genfromtxt(out / f"{TRIAL}.fmu_inputs.csv", delimiter=",", names=True)
    inp = np.zeros(len(table), dtype=[("time", np.float64)] + [(n, np.float64) for n in INPUTS])
    for n in ("time", *INPUTS):
        inp[n] = table[n]
    t0 = float(table["time"][0])
    assert table["time"][-1] - t0 >= DURATION_S, "the trial is shorter than 10 s"
    n_ticks = int(round(DURATION_S / TICK_S))
    res = simulate_fmu(
        str(FMU),
        start_time=t0,
        stop_time=t0 + n_ticks * TICK_S,
        step_size=TICK_S,
        output_interval=TICK_S,
        input=inp,
        output=OUTPUTS,
        # The model file's offline filter setting, applied causally by the FMU (erratum 7);
        # `freexo ik` uses the same causal filter on its 1 ms ticks.
        start_values={
            "filter_cutoff": doc["filter_hz"] if doc["filter_hz"] is not None else 0.0,
            "filter_order": doc["filter_order"],
        },
    )
    return ik, summary, res, t0, n_ticks


# Time per test file (setup + call + teardown of its tests), printed at the end of the run:
# what docs/contributing.md#what-ci-runs reports as "pytest by file".
_FILE_SECONDS: dict = {}


def pytest_runtest_logreport(report):
    path = report.nodeid.split("::", 1)[0]
    _FILE_SECONDS[path] = _FILE_SECONDS.get(path, 0.0) + report.duration


def pytest_terminal_summary(terminalreporter):
    if not _FILE_SECONDS:
        return
    terminalreporter.section("time per test file (s)")
    for path, s in sorted(_FILE_SECONDS.items(), key=lambda kv: -kv[1]):
        terminalreporter.write_line(f"{s:8.1f}  {path}")
    terminalreporter.write_line(f"{sum(_FILE_SECONDS.values()):8.1f}  total")
