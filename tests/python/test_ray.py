"""freexo.ray locally (2 CPUs, one ray.init for the module): the synthetic sample converted
with --angles, then the real set and the synthetic sample into the same folder, against
`freexo convert --partition` and `freexo angles` of the same files (see engine_checks.py)."""
import time

import pytest

ray = pytest.importorskip("ray", reason="ray: run scripts/setup.sh")
import ray.data  # noqa: E402
import engine_checks as ec  # noqa: E402
from engine_checks import (  # noqa: E402,F401  (the tests, run with this module's `run`)
    test_angles_equal_freexo_angles,
    test_marker_files_have_the_writers_types,
    test_markers_equal_convert_partition,
    test_recordings_and_errors,
)
from freexo import ray as fray  # noqa: E402
from freexo._engines import Options  # noqa: E402


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    ref = tmp_path_factory.mktemp("cli")
    reports = ec.cli_reference(ref)
    out = tmp_path_factory.mktemp("ray")
    t0 = time.perf_counter()
    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False, configure_logging=False)
    t1 = time.perf_counter()
    try:
        context = ray.data.DataContext.get_current()
        before = vars(context).copy()
        summary = ec.convert_twice(
            lambda inputs, out: fray.convert([str(p) for p in inputs], str(out), Options(angles=True)),
            out,
        )
        # freexo tunes its own datasets' copies of the context, never the user's.
        assert vars(context) == before
    finally:
        ray.shutdown()
    t2 = time.perf_counter()
    print(f"\nray: init {t1 - t0:.1f} s, convert + angles twice {t2 - t1:.1f} s")
    return out, ref, reports, summary, "freexo"
