"""The cluster recipes of docs/cluster.md ("On a real cluster") run as the page writes them
(clusters.py reads its `sh cluster-*` blocks), on a Spark standalone cluster (a master, two
one-core workers) and a Ray cluster (a head and one more node, one CPU each) that the page's
`sh cluster-start` block starts on this machine's loopback; every process is stopped by its
pid when the module ends, pass or fail.

The study: the real files of ../shared/datasets/real and adl, read in place, and
`freexo synth --seed 1..3` generated here: 114 files, 2 of them malformed. Every run is
compared with `freexo convert --partition` of the same study (engine_checks.py): every marker
row, keys unique, the recordings and errors tables. Order: the whole Spark recipe; its
spark-submit again while a busy Python worker is SIGKILLed; the Ray recipe; again while the
Ray worker running ReadBinary->Write is SIGKILLed. Each ends with exit 0 under the recipes'
`--max-failed 5%` (Ray: status SUCCEEDED). Skipped with a message without ../shared or
without target/wheelhouse (the wheels the recipe's pip install takes offline).
"""
import json
import subprocess
import threading
import time
from pathlib import Path

import pyarrow.parquet as pq
import pytest

pytest.importorskip("pyspark", reason="pyspark: run scripts/setup.sh")
pytest.importorskip("ray", reason="ray: run scripts/setup.sh")
import clusters  # noqa: E402
import engine_checks as ec  # noqa: E402

if not clusters.SHARED.is_dir():
    pytest.skip(f"{clusters.SHARED} absent: the cluster test's study is its real files", allow_module_level=True)
if not any(clusters.WHEELHOUSE.glob("venv_pack-*.whl")):
    pytest.skip(f"{clusters.WHEELHOUSE} has no wheels: scripts/setup.sh fills it from "
                "tests/wheelhouse.txt (the recipe's pip install, offline)", allow_module_level=True)

BLOCKS = clusters.page_blocks()
#: Seconds one recipe run may take here (2 cores shared with other jobs).
RUN_TIMEOUT_S = 600
#: Seconds after the start of a run within which the kill must land.
KILL_WINDOW_S = 400


@pytest.fixture(scope="module")
def study(tmp_path_factory):
    root = tmp_path_factory.mktemp("study")
    s = clusters.study(root)
    ref = root / "cli"
    r = subprocess.run(
        [str(clusters.BIN), "convert", str(s), "-o", str(ref / "convert"), "--partition", "--quiet",
         "--max-failed", "5%"], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    report = json.loads((ref / "convert" / "convert-report.json").read_text())
    assert len(report["files"]) >= 100 and report["n_failed"] >= 1, report["n_failed"]
    return s, ref, report


@pytest.fixture(scope="module")
def cluster():
    c = clusters.Cluster(BLOCKS["start"])
    try:
        c.start()
        print(f"\ncluster: {c.workers()} Spark workers and 2 Ray nodes up in {c.started_s:.1f} s")
        yield c
    finally:
        t0 = time.monotonic()
        killed = c.stop()
        print(f"\ncluster stopped in {time.monotonic() - t0:.1f} s"
              + (f"; SIGKILLed after {clusters.STOP_TIMEOUT_S} s: {len(killed)} processes, "
                 + ", ".join(f"{pid} {line[:40].strip()}" for pid, line in killed[:3]) if killed else ""))


def run_recipe(block, cluster, study, out, cwd, kill=None):
    """``block`` run in ``cwd`` with the page's variables (``OUT`` = ``out``); with ``kill``
    (a process matcher of clusters.py), the first busy matching process of the cluster is
    SIGKILLed during the run. Returns (the run, the kill or None)."""
    cwd.mkdir(exist_ok=True)
    env = clusters.recipe_env(cluster, study, out)
    t0 = time.monotonic()
    proc = clusters.start_block(block, env, cwd)
    killed = []
    if kill:
        t = threading.Thread(
            target=lambda: killed.append(clusters.kill_busy(cluster.pids, kill, t0 + KILL_WINDOW_S)),
            daemon=True)
        t.start()
    run = clusters.finish_block(proc, t0, RUN_TIMEOUT_S)
    if kill:
        t.join(timeout=5)
    return run, (killed[0] if killed else None)


def check_output(out: Path, study):
    """Rows, files and tables of one run against the CLI's; every Parquet file complete."""
    s, ref, report = study
    for f in out.rglob("*"):
        if f.is_file():
            assert f.suffix == ".parquet", f"stray file {f}"
            pq.read_metadata(f)  # a partial file has no footer
    n = ec.check_markers(out, ref)
    ok, failed = ec.check_recordings_and_errors(out, report)
    assert (ok, failed) == (report["n_ok"], report["n_failed"])
    return n


@pytest.fixture(scope="module")
def spark_runs(cluster, study, tmp_path_factory):
    """The whole Spark recipe, then its spark-submit again in the same folder (the packed
    venv of the first) while a busy Python worker is killed."""
    base = tmp_path_factory.mktemp("spark")
    first = run_recipe(BLOCKS["spark"], cluster, study[0], base / "out", base / "submit")
    submit = clusters.last_command(BLOCKS["spark"])
    again = run_recipe(submit, cluster, study[0], base / "out-kill", base / "submit",
                       kill=clusters.spark_python_worker)
    print(f"\nspark recipe: {first[0].seconds:.1f} s; spark-submit with a worker killed: {again[0].seconds:.1f} s")
    return base, first, again


@pytest.fixture(scope="module")
def ray_runs(cluster, study, tmp_path_factory):
    base = tmp_path_factory.mktemp("ray")
    first = run_recipe(BLOCKS["ray"], cluster, study[0], base / "out", base / "submit")
    again = run_recipe(BLOCKS["ray"], cluster, study[0], base / "out-kill", base / "submit",
                       kill=clusters.ray_conversion_task)
    print(f"\nray recipe: {first[0].seconds:.1f} s; with the conversion's worker killed: {again[0].seconds:.1f} s")
    return base, first, again


def test_cluster_blocks_are_on_the_page():
    assert set(BLOCKS) >= {"start", "spark", "ray"}, sorted(BLOCKS)
    assert "--max-failed" in BLOCKS["spark"] and "--max-failed" in BLOCKS["ray"]


def verdict(study) -> str:
    """The line the recipes' `--max-failed 5%` prints for the study (the CLI's counts)."""
    report = study[2]
    return f"{report['n_failed']} of {len(report['files'])} files failed, within --max-failed 5%: exit 0"


def test_spark_recipe_rows_equal_the_cli(spark_runs, study):
    base, (run, _), _ = spark_runs
    assert run.returncode == 0, run
    assert verdict(study) in run.stdout + run.stderr, run
    assert check_output(base / "out", study) > 0


def test_spark_survives_a_killed_python_worker(spark_runs, study):
    base, _, (run, killed) = spark_runs
    assert killed, f"no busy Python worker of an executor found to kill\n{run!r}"
    pid, line, _ = killed
    assert run.returncode == 0, run
    # The task the worker ran failed and was retried.
    assert "Lost task" in run.stderr and "Python worker exited unexpectedly" in run.stderr, run
    assert check_output(base / "out-kill", study) > 0


def test_ray_recipe_rows_equal_the_cli_and_the_job_succeeds(ray_runs, study):
    base, (run, _), _ = ray_runs
    assert run.returncode == 0, run
    assert "succeeded" in run.stdout + run.stderr, run
    assert verdict(study) in run.stdout + run.stderr, run
    assert check_output(base / "out", study) > 0


def test_ray_survives_a_killed_conversion_worker(ray_runs, study):
    base, _, (run, killed) = ray_runs
    assert killed, f"no busy ray::ReadBinary->Write process found to kill\n{run!r}"
    assert run.returncode == 0 and "succeeded" in run.stdout + run.stderr, run
    # Every row is there once: the killed task was run again, and replaced its own files.
    assert check_output(base / "out-kill", study) > 0
