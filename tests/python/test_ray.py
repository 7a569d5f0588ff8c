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
    test_exit_rule_is_the_clis,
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


def test_bad_max_failed_values_are_usage_errors(tmp_path, capsys):
    ec.check_bad_max_failed(fray.main, tmp_path / "out", capsys)


def test_exit_3_when_more_files_fail_than_allowed(tmp_path, capsys):
    """`python -m freexo.ray convert`'s main end to end (one ray.init): one malformed file of
    two is more than `--max-failed 0` allows: exit 3, and `errors` names it."""
    study = tmp_path / "study"
    study.mkdir()
    (study / "good.c3d").write_bytes(next(ec.SYNTHETIC.rglob("*.c3d")).read_bytes())
    (study / "broken.trc").write_text("PathFileType\t4\nDataRate\n")
    assert fray.main(["convert", str(study), "-o", str(tmp_path / "out"), "--num-cpus", "1"]) == 3
    assert "1 of 2 files failed, more than --max-failed 0 allows: exit 3" in capsys.readouterr().err
    errors = ec.pq.read_table(tmp_path / "out" / "errors").to_pylist()
    assert [ec.local(e["path"]) for e in errors] == [str(study / "broken.trc")]
