"""freexo.spark in local mode (local[2], one SparkSession for the module): the real set and
the synthetic sample converted with --angles, against `freexo convert --partition` and
`freexo angles` of the same files (see engine_checks.py)."""
import time

import pytest

pytest.importorskip("pyspark", reason="pyspark: run scripts/setup.sh")
import engine_checks as ec  # noqa: E402
from engine_checks import (  # noqa: E402,F401  (the tests, run with this module's `run`)
    test_angles_equal_freexo_angles,
    test_markers_equal_convert_partition,
    test_recordings_and_errors,
)
from freexo import spark as fspark  # noqa: E402
from freexo._engines import Options  # noqa: E402


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    ref = tmp_path_factory.mktemp("cli")
    reports = ec.cli_reference(ref)
    out = tmp_path_factory.mktemp("spark")
    t0 = time.perf_counter()
    spark = fspark.session("local[2]")
    t1 = time.perf_counter()
    try:
        summary = fspark.convert(spark, [str(p) for p in ec.inputs()], str(out), Options(angles=True))
    finally:
        spark.stop()
    t2 = time.perf_counter()
    print(f"\nspark: session {t1 - t0:.1f} s, convert + angles {t2 - t1:.1f} s")
    return out, ref, reports, summary
