"""The `freexo` Python package (python/, built by scripts/setup.sh) against the `freexo` CLI.

- `freexo.read` / `freexo.read_analog` equal the Parquet files `freexo convert` writes (rows,
  schema with field metadata, key/value metadata) on every file of ../shared/datasets/real
  and of the committed synthetic sample (datasets/synthetic) that converts; the files that
  fail raise `FreexoError` with the CLI's message;
- `freexo.angles` equals `freexo angles` on the synthetic session 2 (tables and metadata);
- `GirdleModel.predict` equals `freexo evaluate --no-filter`; `freexo.ik` equals `freexo ik`.
"""
import json
import os
import subprocess
from pathlib import Path

import numpy as np
import pyarrow as pa
import pyarrow.compute as pc
import pyarrow.parquet as pq
import pytest

freexo = pytest.importorskip("freexo", reason="the freexo package: run scripts/setup.sh")

ROOT = Path(__file__).resolve().parents[2]
BIN = Path(os.environ.get("FREEXO_BIN", ROOT / "target" / "release" / "freexo"))
REAL = ROOT.parent / "shared" / "datasets" / "real"
SYNTHETIC = ROOT / "datasets" / "synthetic"
SESSION2 = SYNTHETIC / "c3d" / "session2"
MODEL = ROOT / "fmu" / "resources" / "girdle-model.json"


def cli(*args):
    r = subprocess.run([str(BIN), *map(str, args)], capture_output=True, text=True)
    return r


def converted(tmp_path_factory, name, inputs):
    """(output dir, convert-report.json) of `freexo convert INPUTS -o OUT`."""
    assert BIN.exists(), f"{BIN} missing: `cargo build --release -p freexo-pipeline`"
    out = tmp_path_factory.mktemp(name)
    r = cli("convert", *inputs, "-o", out, "--quiet")
    assert r.returncode in (0, 3), r.stderr  # 3: some file failed (--max-failed 0)
    return out, json.loads((out / "convert-report.json").read_text())


@pytest.fixture(scope="module")
def real(tmp_path_factory):
    if not REAL.is_dir():
        pytest.skip(f"{REAL} absent: the shared real-data set is not here")
    return converted(tmp_path_factory, "real", [REAL])


@pytest.fixture(scope="module")
def synthetic(tmp_path_factory):
    return converted(tmp_path_factory, "synthetic", [SYNTHETIC])


def decoded(t: pa.Table) -> pa.Table:
    """`t` with every dictionary column cast to its value type."""
    cols = [
        pc.cast(c, c.type.value_type) if pa.types.is_dictionary(c.type) else c for c in t.columns
    ]
    return pa.table(cols, names=t.column_names)


def same_table(ours: pa.Table, path: Path):
    """`ours` equals the CLI's Parquet file: rows, schema (with field metadata) and the
    key/value metadata."""
    theirs = pq.read_table(path)
    assert ours.schema.equals(theirs.schema, check_metadata=True), (
        f"{path}\nours:   {ours.schema}\ntheirs: {theirs.schema}"
    )
    # Dictionary columns compare by value (a dictionary may repeat a value in memory, e.g.
    # one unit per channel; the Parquet round trip merges them).
    assert decoded(ours).equals(decoded(theirs)), path
    assert ours.schema.metadata == theirs.schema.metadata, path


def check_read(out, report):
    ok = [f for f in report["files"] if f["status"] == "ok"]
    failed = [f for f in report["files"] if f["status"] == "failed"]
    assert ok, report
    for f in ok:
        markers = Path(f["outputs"][0])
        source = pq.read_schema(markers).metadata[b"freexo.source_path"].decode()
        assert source == f["input"]
        same_table(freexo.read(source), markers)
        outputs = {Path(o).name: Path(o) for o in f["outputs"][1:]}
        for kind, read in [("analog", freexo.read_analog), ("rigid_bodies", freexo.read_rigid_bodies)]:
            table = read(source)
            path = markers.with_name(markers.name.replace(".parquet", f".{kind}.parquet"))
            if path.name in outputs:
                same_table(table, outputs.pop(path.name))
            else:
                assert table is None and not path.exists(), (source, kind)
        assert not outputs, outputs
    for f in failed:
        with pytest.raises(freexo.FreexoError) as e:
            freexo.read(f["input"])
        assert str(e.value) == f"{f['input']}: {f['message']}"
    return len(ok), len(failed)


def test_read_equals_convert_on_the_real_files(real):
    n_ok, n_failed = check_read(*real)
    # The set has a malformed C3D and an empty Motive export (PROVENANCE.md; the Rust test
    # `real_set_converts_every_file_but_...` names them); every other file converts.
    failed = sorted(Path(f["input"]).name for f in real[1]["files"] if f["status"] == "failed")
    assert failed == ["golfswing.c3d", "ha5dzs_default_no_assets_v123.csv"], failed
    assert n_ok == 28, (n_ok, n_failed)


def test_read_equals_convert_on_the_synthetic_sample(synthetic):
    n_ok, n_failed = check_read(*synthetic)
    assert (n_ok, n_failed) == (20, 0)


def test_bytes_read_like_paths_and_bad_bytes_raise_the_clis_error(real):
    out, report = real
    f = next(f for f in report["files"] if f["status"] == "failed")
    data = Path(f["input"]).read_bytes()
    with pytest.raises(freexo.FormatError) as e:
        freexo.read(data, name=f["input"])
    assert str(e.value) == f"{f['input']}: {f['message']}"
    good = next(f for f in report["files"] if f["status"] == "ok")
    t = freexo.read(Path(good["input"]).read_bytes(), name=good["input"])
    same_table(t, Path(good["outputs"][0]))
    with pytest.raises(freexo.FormatError, match=r"x\.c3d: field `file content`.*not a C3D: byte 2 is 0x01"):
        freexo.read(b"\x00\x01garbage", name="x.c3d")
    with pytest.raises(freexo.FormatError, match="field `format` = trc: the content is c3d"):
        freexo.read(Path(good["input"]), format="trc")
    with pytest.raises(freexo.FileError, match="nope.c3d"):
        freexo.read("nope.c3d")
    with pytest.raises(TypeError):
        freexo.read(42)
    with pytest.raises(ValueError, match="motive_up"):
        freexo.read(Path(good["input"]), motive_up="x")
    assert issubclass(freexo.MissingMarkerError, freexo.FreexoError)



def test_engines_refuse_a_directory_whose_freexo_so_would_shadow_the_package(tmp_path,
                                                                             monkeypatch):
    """Ray and Spark workers put the current directory first on sys.path: from an unpacked
    FMU's binaries/linux64 (which holds freexo.so) they would import the FMU's library as
    `freexo`. Both engines refuse up front, naming the file, and leave no output."""
    import freexo.ray
    import freexo.spark

    (tmp_path / "freexo.so").write_bytes(b"\x7fELF")
    monkeypatch.chdir(tmp_path)
    for convert in (lambda out: freexo.ray.convert(["x"], out),
                    lambda out: freexo.spark.convert(None, ["x"], out)):
        with pytest.raises(freexo.FreexoError, match=r"freexo\.so: Ray and Spark workers"):
            convert(str(tmp_path / "out"))
    assert not (tmp_path / "out").exists()


def test_engine_tasks_read_their_files_by_the_engines_paths(tmp_path):
    """The map-side reader of Spark's default route: a `file:` path is read literally (Spark
    does not percent-encode it), a URI through pyarrow's filesystem of its folder, and a
    file that cannot be read becomes its own per-file error row, not a failed task."""
    from freexo import _engines

    weird = tmp_path / "a b%20c#d.c3d"
    weird.write_bytes(b"local bytes")
    fs, root = _engines._folder_filesystem("mock:///study")  # the one the reader will use
    fs.create_dir(root)
    with fs.open_output_stream(f"{root}/s1.c3d") as f:
        f.write(b"remote bytes")
    paths = ["file:" + str(weird), "mock:///study/s1.c3d", "file:" + str(tmp_path / "gone.c3d"),
             "mock:///study/gone.c3d"]
    files, unread = _engines.read(pa.array(paths))
    assert files.to_pydict() == {"path": paths[:2], "content": [b"local bytes", b"remote bytes"]}
    assert unread.schema == _engines.schemas()[1]
    rows = unread.to_pylist()
    assert [r["path"] for r in rows] == paths[2:]
    assert all(r["error"].startswith("cannot read: ") for r in rows), rows
    assert "gone.c3d" in rows[0]["error"]
    assert all(v is None for r in rows for k, v in r.items() if k not in ("path", "error"))


def test_engine_paths_keep_uris_and_make_local_paths_absolute(tmp_path, monkeypatch):
    from freexo import _engines

    monkeypatch.chdir(tmp_path)
    assert _engines.task_path("s3a://bucket/study") == "s3a://bucket/study"
    assert _engines.task_path("file:///data/study") == "file:///data/study"
    assert _engines.task_path("study") == str(tmp_path / "study")


def test_tables_go_to_duckdb_without_pandas():
    duckdb = pytest.importorskip("duckdb")
    t = freexo.read(SESSION2 / "session2_touch_head.c3d")
    n = duckdb.sql("select count(distinct marker) from t").fetchall()[0][0]
    assert n == len(json.loads(t.schema.metadata[b"freexo.marker_labels"]))


@pytest.fixture(scope="module")
def cli_angles(tmp_path_factory):
    out = tmp_path_factory.mktemp("angles")
    r = cli("angles", SESSION2, "-o", out, "--quiet")
    assert r.returncode == 0, r.stderr
    return out


def test_angles_equal_the_cli(cli_angles):
    paths = sorted(SESSION2.glob("*.c3d"))
    tables = freexo.angles(paths)
    assert len(tables) == len(paths)
    for p, t in zip(paths, tables):
        same_table(t, cli_angles / f"{p.stem}.angles.parquet")
    # (path, bytes) sources are read the same way.
    again = freexo.angles([(p, p.read_bytes()) for p in paths])
    assert all(a.equals(b) and a.schema.metadata == b.schema.metadata for a, b in zip(again, tables))
    with pytest.raises(TypeError):
        freexo.angles([3.5])


def test_angles_of_a_missing_landmark_raise_the_missing_marker_error():
    t = freexo.read(SESSION2 / "session2_touch_head.c3d")
    with pytest.raises(freexo.MissingMarkerError, match="marker role"):
        freexo.angles([t], markers="plug_in_gait_upper")


def test_predictions_equal_freexo_evaluate(cli_angles, tmp_path):
    files = sorted(cli_angles.glob("*.angles.parquet"))
    r = cli("evaluate", "--model", MODEL, "--no-filter", "-o", tmp_path, *files)
    assert r.returncode == 0, r.stderr
    model = freexo.GirdleModel.load(MODEL)
    for f in files:
        trial = f.name.removesuffix(".angles.parquet")
        pred = pq.read_table(tmp_path / f"{trial}.predictions.parquet")
        po, az = pred["phi_po"].to_numpy(), pred["phi_az"].to_numpy()
        ed, pr = model.predict(po, az)
        np.testing.assert_array_equal(ed, pred["mlssvr_phi_ed"].to_numpy())
        np.testing.assert_array_equal(pr, pred["mlssvr_phi_pr"].to_numpy())
        ped, ppr = model.predict(pa.array(po), pa.array(az), predictor="polynomial")
        np.testing.assert_array_equal(ped, pred["poly_phi_ed"].to_numpy())
        np.testing.assert_array_equal(ppr, pred["poly_phi_pr"].to_numpy())
    with pytest.raises(ValueError, match="equal lengths"):
        model.predict(np.zeros(3), np.zeros(2))
    with pytest.raises(TypeError):
        model.predict([0.1], [0.2])
    with pytest.raises(freexo.FormatError, match=r"angles\.parquet: field `json`"):
        freexo.GirdleModel.load(files[0])


def test_ik_equals_freexo_ik(cli_angles, tmp_path):
    trial = "session2_touch_head"
    f = cli_angles / f"{trial}.angles.parquet"
    r = cli("ik", "--model", MODEL, "--solver", "ctppg", "-o", tmp_path, f)
    assert r.returncode == 0, r.stderr
    model = freexo.GirdleModel.load(MODEL)
    same_table(freexo.ik(f, model, solver="ctppg"), tmp_path / f"{trial}.ik.parquet")
    # From the in-memory angles table: the same trial name, the same rows.
    paths = sorted(SESSION2.glob("*.c3d"))
    table = freexo.angles(paths)[paths.index(SESSION2 / f"{trial}.c3d")]
    same_table(freexo.ik(table, MODEL, solver="ctppg"), tmp_path / f"{trial}.ik.parquet")


def _freexo_warnings(record):
    return [str(w.message) for w in record if issubclass(w.category, freexo.FreexoWarning)]


def test_warnings_reach_python(tmp_path):
    """Every fallback is in the result's `freexo.warnings` schema metadata (as in the CLI's
    file) and issued as one `freexo.FreexoWarning` each, `<source>: <message>`: a reader's
    note (`read`), the Oc fallback of a session of one ADL trial (`angles`), the IK's."""
    import warnings

    assert issubclass(freexo.FreexoWarning, UserWarning)
    # read: the fixture's header says NumFrames 99, the rows win, with a warning.
    trc = ROOT / "pipeline" / "tests" / "fixtures" / "arm_comma_m.trc"
    with pytest.warns(freexo.FreexoWarning, match="NumFrames 99") as rec:
        t = freexo.read(trc)
    meta = json.loads(t.schema.metadata[b"freexo.warnings"])
    assert meta and _freexo_warnings(rec) == [f"{trc}: {m}" for m in meta]
    # angles: one ADL trial alone is a session of its own: its Oc fit covers too small a patch
    # of the sphere, is rejected, and SC is used. The CLI's file carries the same list.
    src = SESSION2 / "session2_touch_head.c3d"
    pattern = r"session2_touch_head\.c3d: Oc: sphere fit rejected \(coverage 0\.\d{4} < 0\.0100[^)]*\), SC used"
    with pytest.warns(freexo.FreexoWarning, match=pattern) as rec:
        (alone,) = freexo.angles([src])
    meta = json.loads(alone.schema.metadata[b"freexo.warnings"])
    assert _freexo_warnings(rec) == [f"{src}: {m}" for m in meta]
    assert json.loads(alone.schema.metadata[b"freexo.angles"])["warnings"] == meta
    assert json.loads(alone.schema.metadata[b"freexo.angles"])["oc"]["source"] == "sc_fallback"
    r = cli("angles", src, "-o", tmp_path / "alone")
    assert r.returncode == 0, r.stderr
    assert f"ok {src}: 1 warning: {meta[0]}" in r.stderr, r.stderr
    cli_file = pq.read_schema(tmp_path / "alone" / "session2_touch_head.angles.parquet")
    assert json.loads(cli_file.metadata[b"freexo.warnings"]) == meta
    # The whole session (calibration trial present): nothing to warn about.
    with warnings.catch_warnings():
        warnings.simplefilter("error", freexo.FreexoWarning)
        tables = freexo.angles(sorted(SESSION2.glob("*.c3d")))
    assert all(json.loads(t.schema.metadata[b"freexo.warnings"]) == [] for t in tables)
    # ik: the table's list, issued the same way (the source is the angles file).
    with warnings.catch_warnings(record=True) as rec:
        warnings.simplefilter("always")
        ik = freexo.ik(alone, MODEL, solver="both")
    meta = json.loads(ik.schema.metadata[b"freexo.warnings"])
    trial = src.with_name("session2_touch_head.angles.parquet")
    assert meta and _freexo_warnings(rec) == [f"{trial}: {m}" for m in meta], (rec, meta)
    # Filters apply: as errors, the first warning raises.
    with warnings.catch_warnings():
        warnings.simplefilter("error", freexo.FreexoWarning)
        with pytest.raises(freexo.FreexoWarning, match="Oc: sphere fit rejected"):
            freexo.angles([src])
    assert freexo.GirdleModel.load(MODEL).warnings == []


def test_errors_name_what_rules_a_file_out():
    """A committed C3D cut at test time is a truncated C3D with the byte offsets; a PNG
    renamed .c3d is named by its signature; the bytes are escaped, never raw."""
    data = (SESSION2 / "session2_touch_head.c3d").read_bytes()
    with pytest.raises(freexo.FormatError) as e:
        freexo.read(data[:300], name="cut.c3d")
    assert str(e.value) == (
        "cut.c3d: field `file length` = 300 bytes: truncated C3D: the header is the first 512 "
        f"bytes and the parameter section (block {data[0]}, header byte 1) starts at byte "
        f"offset {(data[0] - 1) * 512}, but the file ends at byte offset 300"
    )
    png = b"\x89PNG\r\n\x1a\n\x00\x00\x00\rIHDR" + bytes(range(256)) * 4
    with pytest.raises(freexo.FormatError) as e:
        freexo.read(png, name="photo.c3d")
    msg = str(e.value)
    assert msg.startswith('photo.c3d: field `file content` = "\\x89PNG\\r\\n\\x1a\\n'), msg
    assert "bytes 1–8 are the signature of a PNG image" in msg, msg
    assert not any(ord(c) < 32 or c == "\ufffd" for c in msg), repr(msg)


def test_help_shows_the_docstrings():
    assert "freexo convert" in freexo.read.__doc__
    assert "Oc" in freexo.angles.__doc__
    assert "rad" in freexo.GirdleModel.predict.__doc__
    assert (Path(freexo.__file__).parent / "py.typed").exists()
    assert (Path(freexo.__file__).parent / "_native.pyi").exists()


def test_the_wheel_declares_its_licence_and_ships_the_notices():
    """PEP 639: the SPDX expression and the licence files, byte-identical to the repository's
    (THIRD-PARTY-python.html: the Rust crates compiled into the extension), in the wheel
    scripts/setup.sh built and in the installed distribution."""
    import importlib.metadata
    import zipfile

    wheels = sorted((ROOT / "target" / "wheels").glob("freexo-*.whl"))
    assert len(wheels) == 1, wheels
    want = {
        "LICENSE-MIT": ROOT / "LICENSE-MIT",
        "LICENSE-APACHE": ROOT / "LICENSE-APACHE",
        "THIRD-PARTY-python.html": ROOT / "licenses" / "THIRD-PARTY-python.html",
    }
    with zipfile.ZipFile(wheels[0]) as z:
        info = next(n.split("/")[0] for n in z.namelist() if n.endswith(".dist-info/METADATA"))
        for name, path in want.items():
            assert z.read(f"{info}/licenses/{name}") == path.read_bytes(), name
        meta = z.read(f"{info}/METADATA").decode()
    assert "License-Expression: MIT OR Apache-2.0" in meta.splitlines()
    installed = importlib.metadata.metadata("freexo")
    assert installed["License-Expression"] == "MIT OR Apache-2.0"
    assert sorted(installed.get_all("License-File")) == sorted(want)
