"""freexo.spark in local mode (local[2], one SparkSession for the module), once per marker
writer: the synthetic sample converted with --angles, then the real set and the synthetic
sample into the same folder, against `freexo convert --partition` and `freexo angles` of the
same files (see engine_checks.py)."""
import time

import pytest

pytest.importorskip("pyspark", reason="pyspark: run scripts/setup.sh")
import engine_checks as ec  # noqa: E402
from engine_checks import (  # noqa: E402,F401  (the tests, run with this module's `run`)
    test_angles_equal_freexo_angles,
    test_exit_rule_is_the_clis,
    test_marker_files_have_the_writers_types,
    test_markers_equal_convert_partition,
    test_recordings_and_errors,
)
from freexo import spark as fspark  # noqa: E402
from freexo._engines import Options  # noqa: E402


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    ref = tmp_path_factory.mktemp("cli")
    return ref, ec.cli_reference(ref)


@pytest.fixture(scope="module")
def spark():
    t0 = time.perf_counter()
    session = fspark.session("local[2]")
    print(f"\nspark: session {time.perf_counter() - t0:.1f} s")
    yield session
    session.stop()


@pytest.fixture(scope="module", params=fspark.WRITERS)
def run(request, spark, reference, tmp_path_factory):
    ref, reports = reference
    out = tmp_path_factory.mktemp(f"spark-{request.param}")

    def convert(inputs, out):
        opts = Options(angles=True)
        return fspark.convert(spark, [str(p) for p in inputs], str(out), opts, request.param)

    t0 = time.perf_counter()
    summary = ec.convert_twice(convert, out)
    print(f"\nspark ({request.param} writer): convert + angles twice {time.perf_counter() - t0:.1f} s")
    return out, ref, reports, summary, request.param


def test_bad_max_failed_values_are_usage_errors(tmp_path, capsys):
    ec.check_bad_max_failed(fspark.main, tmp_path / "out", capsys)


def test_exit_3_when_more_files_fail_than_allowed(tmp_path):
    """`python -m freexo.spark convert` end to end (one local[1] run: Spark's start-up is the
    cost): one malformed file of two is more than `--max-failed 0` allows, exit 3, and
    `errors` names it. (Within a tolerance, exit 0: the cluster recipes, test_clusters.py.)"""
    import subprocess
    import sys

    study = tmp_path / "study"
    study.mkdir()
    (study / "good.c3d").write_bytes(next(ec.SYNTHETIC.rglob("*.c3d")).read_bytes())
    (study / "broken.trc").write_text("PathFileType\t4\nDataRate\n")
    r = subprocess.run(
        [sys.executable, "-m", "freexo.spark", "convert", str(study), "-o", str(tmp_path / "out"),
         "--master", "local[1]"],
        capture_output=True, text=True, timeout=300,
    )
    assert r.returncode == 3, r.stderr[-3000:]
    assert "1 of 2 files failed, more than --max-failed 0 allows: exit 3" in r.stderr, r.stderr[-3000:]
    errors = ec.pq.read_table(tmp_path / "out" / "errors").to_pylist()
    assert [ec.local(e["path"]) for e in errors] == [str(study / "broken.trc")]
