"""Checks shared by test_spark.py and test_ray.py: an engine's output of
`convert REAL SYNTHETIC -o OUT --angles` against `freexo convert --partition` and
`freexo angles` of the same files. The `test_*` functions at the end are imported by both
modules, each of which defines the `run` fixture (its engine's output, the CLI's, the
reports and the engine's summary)."""
import json
import os
import subprocess
from pathlib import Path

import numpy as np
import pyarrow as pa
import pyarrow.compute as pc
import pyarrow.dataset as ds
import pyarrow.parquet as pq

ROOT = Path(__file__).resolve().parents[2]
BIN = Path(os.environ.get("FREEXO_BIN", ROOT / "target" / "release" / "freexo"))
REAL = ROOT.parent / "shared" / "datasets" / "real"
SYNTHETIC = ROOT / "datasets" / "synthetic"
HIVE = ds.partitioning(pa.schema([("subject", pa.string()), ("trial", pa.string())]), flavor="hive")
SORT = ["subject", "trial", "frame", "marker"]


def inputs():
    return [p for p in (REAL, SYNTHETIC) if p.is_dir()]


def local(path: str) -> str:
    """An engine's `file:` URI as the plain path the CLI reports."""
    for prefix in ("file://", "file:"):
        if path.startswith(prefix):
            return path[len(prefix):]
    return path


def cli_reference(out: Path):
    """`freexo convert --partition` and `freexo angles` of the inputs, into `out`."""
    for args in (
        ["convert", *inputs(), "-o", out / "convert", "--partition", "--quiet"],
        ["angles", *inputs(), "-o", out / "angles", "--quiet"],
    ):
        r = subprocess.run([str(BIN), *map(str, args)], capture_output=True, text=True)
        assert r.returncode in (0, 3), r.stderr  # 3: some file failed (--max-failed 0)
    return {
        "convert": json.loads((out / "convert" / "convert-report.json").read_text()),
        "angles": json.loads((out / "angles" / "angles-report.json").read_text()),
    }


def hive(path: Path) -> pa.Table:
    return ds.dataset(path, format="parquet", partitioning=HIVE).to_table()


def plain(t: pa.Table) -> pa.Table:
    """Engine-neutral types: frame int64, dictionaries decoded."""
    cols = []
    for name in t.column_names:
        c = t[name]
        if pa.types.is_dictionary(c.type):
            c = pc.cast(c, c.type.value_type)
        if name == "frame":
            c = pc.cast(c, pa.int64())
        cols.append(c)
    return pa.table(cols, names=t.column_names)


def sorted_rows(t: pa.Table, columns) -> pa.Table:
    t = plain(t).select(columns)
    keys = SORT + [c for c in columns if c not in SORT]
    return t.sort_by([(k, "ascending") for k in keys])


def cli_markers(root: Path) -> pa.Table:
    """The CLI's partitioned markers dataset with each file's source as a `path` column
    (the command keys sources by file name; the engines by this column)."""
    parts = []
    for f in sorted(root.rglob("*.parquet")):
        t = pq.read_table(f)
        source = t.schema.metadata[b"freexo.source_path"].decode()
        trial_dir, subject_dir = f.parent.name, f.parent.parent.name
        n = t.num_rows
        t = t.append_column("subject", pa.array([subject_dir.split("=", 1)[1]] * n))
        t = t.append_column("trial", pa.array([trial_dir.split("=", 1)[1]] * n))
        parts.append(plain(t).append_column("path", pa.array([source] * n)).replace_schema_metadata())
    return pa.concat_tables(parts)


def check_markers(engine_out: Path, ref_out: Path):
    """The engine's markers dataset has the CLI's columns plus `path` and, per source, its
    rows (every source's rows apart: keys (path, frame, marker) unique)."""
    ours = plain(hive(engine_out / "markers"))
    ours = ours.set_column(ours.column_names.index("path"), "path", pa.array([local(p) for p in ours["path"].to_pylist()]))
    theirs = cli_markers(ref_out / "convert" / "markers")
    assert sorted(ours.column_names) == sorted(theirs.column_names)
    cols = theirs.column_names
    keys = [("path", "ascending"), ("frame", "ascending"), ("marker", "ascending")]
    a, b = ours.select(cols).sort_by(keys), theirs.select(cols).sort_by(keys)
    assert a.num_rows == b.num_rows > 0
    n_keys = a.group_by(["path", "frame", "marker"]).aggregate([]).num_rows
    assert n_keys == a.num_rows, "(path, frame, marker) repeats"
    assert a.equals(b)
    return a.num_rows


def check_recordings_and_errors(engine_out: Path, report):
    ok = {f["input"]: f for f in report["files"] if f["status"] == "ok"}
    failed = {f["input"]: f["message"] for f in report["files"] if f["status"] == "failed"}
    errors = pq.read_table(engine_out / "errors").to_pylist()
    assert {local(e["path"]): e["message"] for e in errors} == failed
    recs = pq.read_table(engine_out / "recordings").to_pylist()
    assert sorted(local(r["path"]) for r in recs) == sorted(ok)
    for r in recs:
        meta = pq.read_schema(ok[local(r["path"])]["outputs"][0]).metadata
        for col, key in [
            ("sha256", "source_sha256"),
            ("format", "format"),
            ("labels", "marker_labels"),
            ("events", "events"),
            ("warnings", "warnings"),
            ("original_units", "original_units"),
        ]:
            assert r[col] == meta[f"freexo.{key}".encode()].decode(), (r["path"], col)
        assert r["rate_hz"] == float(meta[b"freexo.rate_hz"])
        assert r["n_frames"] == int(meta[b"freexo.n_frames"])
    return len(recs), len(errors)


def check_angles(engine_out: Path, ref_out: Path, report, convert_report):
    """Per source, the engine's angles rows equal `freexo angles`' file to 1e-12 rad; the
    files whose angles fail are in `angles_errors` with the CLI's message (those that do not
    even convert are in `errors` only)."""
    ours = plain(hive(engine_out / "angles"))
    paths = pc.cast(ours["path"], pa.string()).to_pylist()
    by_path = {}
    for i, p in enumerate(paths):
        by_path.setdefault(local(p), []).append(i)
    n = 0
    for f in (f for f in report["files"] if f["status"] == "ok"):
        theirs = pq.read_table(f["outputs"][0])
        source = json.loads(theirs.schema.metadata[b"freexo.angles"])["source"]
        mine = ours.take(by_path.pop(source)).sort_by("frame")
        assert mine.num_rows == theirs.num_rows, source
        for name in theirs.column_names:
            x, y = mine[name].to_numpy(zero_copy_only=False), theirs[name].to_numpy(zero_copy_only=False)
            if x.dtype.kind == "f" or y.dtype.kind == "f":
                np.testing.assert_allclose(
                    x.astype(float), y.astype(float), rtol=0, atol=1e-12, equal_nan=True, err_msg=f"{source} {name}"
                )
            else:
                np.testing.assert_array_equal(x, y, err_msg=f"{source} {name}")
        n += mine.num_rows
    assert not by_path, sorted(by_path)
    unreadable = {f["input"] for f in convert_report["files"] if f["status"] == "failed"}
    failed = {
        f["input"]: f["message"]
        for f in report["files"]
        if f["status"] == "failed" and f["input"] not in unreadable
    }
    errors = pq.read_table(engine_out / "angles_errors").to_pylist()
    assert {local(e["path"]): e["message"] for e in errors} == failed
    # Every file's warnings, as freexo angles keeps them in the file's freexo.warnings.
    recs = pq.read_table(engine_out / "angles_recordings").to_pylist()
    got = {local(r["path"]): json.loads(r["warnings"]) for r in recs}
    assert len(got) == len(recs), "angles_recordings: a path twice"
    want = {}
    for f in (f for f in report["files"] if f["status"] == "ok"):
        meta = pq.read_schema(f["outputs"][0]).metadata
        want[json.loads(meta[b"freexo.angles"])["source"]] = json.loads(meta[b"freexo.warnings"])
    assert got == want
    assert any(want.values()), "the study's angles have no warning: the check would not bite"
    return n


def convert_twice(convert, out: Path):
    """`convert(inputs, out)` of the synthetic sample named by a `file://` URI (inputs may be
    URIs), then of all inputs by plain path into the same folder: the output must be the
    second run's alone (the checks compare it row for row with the CLI's, so a file left by
    the first run fails them)."""
    if SYNTHETIC.is_dir():
        first = convert([SYNTHETIC.as_uri()], out)
        n = sum(1 for p in SYNTHETIC.rglob("*") if p.suffix in (".c3d", ".trc", ".csv"))
        assert (first.converted, first.failed) == (n, 0), first
    return convert(inputs(), out)


def test_markers_equal_convert_partition(run):
    out, ref, reports, summary, writer = run
    assert check_markers(out, ref) > 0


def test_marker_files_have_the_writers_types(run):
    """The map-side writer (`freexo`) writes the CLI's column types (frame u32, marker a
    dictionary); Spark's own writer has no unsigned or dictionary type."""
    out, ref, reports, summary, writer = run
    cli = pq.read_schema(next((ref / "convert" / "markers").rglob("*.parquet")))
    ours = pq.read_schema(next((out / "markers").rglob("*.parquet")))
    assert "subject" not in ours.names and "trial" not in ours.names
    for name in cli.names:
        want = cli.field(name).type
        if writer == "spark":
            want = {"frame": pa.int64(), "marker": pa.string()}.get(name, want)
        assert ours.field(name).type == want, (name, ours.field(name).type, want)


def test_recordings_and_errors(run):
    out, ref, reports, summary, writer = run
    n_ok, n_failed = check_recordings_and_errors(out, reports["convert"])
    assert (summary.converted, summary.failed) == (n_ok, n_failed)
    assert n_failed >= 1


def test_exit_rule_is_the_clis(run):
    """The engines' exit code under --max-failed is freexo convert's (docs/convert.md#exit-status):
    3 when more files failed than allowed (default 0), 0 within it; the failed files are
    those of errors and angles_errors, the inputs those of recordings and errors. On the
    conversion alone, code and verdict line equal the CLI's for the same files."""
    from freexo._engines import Summary

    out, ref, reports, summary, writer = run
    failed = summary.failed + summary.angles_failed
    inputs_n = summary.converted + summary.failed
    assert summary.exit_code() == 3
    assert summary.exit_code(str(failed)) == 0 and summary.exit_code(str(failed - 1)) == 3
    percent = 100 * failed / inputs_n
    assert summary.exit_code(f"{percent + 0.01:.2f}%") == 0
    assert summary.exit_code(f"{percent - 0.01:.2f}%") == 3
    convert_only = Summary(summary.converted, summary.failed)
    for tolerance in ("0", str(summary.failed)):
        code, verdict = convert_only.exit_status(tolerance)
        cli = subprocess.run(
            [str(BIN), "convert", *inputs(), "-o", ref / "rule", "--quiet", "--max-failed", tolerance],
            capture_output=True, text=True,
        )
        assert cli.returncode == code and verdict in cli.stderr, (tolerance, verdict, cli.stderr)


def check_bad_max_failed(main, out: Path, capsys):
    """`main([... --max-failed BAD])` is a usage error (exit 2) naming the value, before any
    engine starts or any output is written."""
    import pytest

    for bad in ["-1", "abc", "150%"]:
        with pytest.raises(SystemExit) as e:
            main(["convert", str(SYNTHETIC), "-o", str(out), "--max-failed", bad])
        assert e.value.code == 2
        assert f"`{bad}`: expected a count of files" in capsys.readouterr().err
    assert not out.exists()


def test_angles_equal_freexo_angles(run):
    out, ref, reports, summary, writer = run
    assert check_angles(out, ref, reports["angles"], reports["convert"]) > 0
