"""What the Spark and Ray conversions share: the command line, the output layout, the Arrow
map functions around the Rust map steps (``freexo._native.engine_*``) and the map-side
writers.

Output of ``convert INPUT... -o OUT``:

- ``OUT/markers/subject=…/trial=…/`` — the marker rows: ``path`` (the source; with
  ``frame`` and ``marker`` the unique key of a row) and the columns of
  ``freexo convert --partition``'s ``OUT/markers`` dataset;
- ``OUT/recordings/`` — one row per recording that converted (path, sha256, format, rate_hz,
  original_units, first_frame, n_frames, subject, trial, labels, events, warnings: what the
  CLI keeps in each file's ``freexo.*`` metadata; labels/events/warnings as the same JSON);
- ``OUT/errors/`` — one row per file that failed (path, message: ``freexo convert``'s);
- with ``--angles``: ``OUT/angles/subject=…/trial=…/`` (``path`` + the angles columns of
  ``freexo angles``), ``OUT/angles_recordings/`` (one row per file whose angles were
  computed: path, subject, trial, warnings — the JSON array of the fallbacks and degraded
  methods that ``freexo angles`` keeps in the file's ``freexo.warnings``) and
  ``OUT/angles_errors/`` (path, message).

Exit status (the rule of ``freexo convert``, docs/convert.md#exit-status): 0 when every file
was handled and the failed ones are within ``--max-failed N|P%`` (default 0), 3 when more
failed (the outputs of the good files complete, every failed file in ``errors`` /
``angles_errors``), 1 when the job itself failed (an exception: the output not writable, the
engine aborted), 2 for a usage error.
"""

from __future__ import annotations

import argparse
import functools
import importlib.machinery
import os
import sys
from dataclasses import dataclass
from typing import Iterator, Optional

import pyarrow as pa
import pyarrow.compute as pc

from . import _native

#: Partition columns of the markers and angles datasets (``freexo convert --partition``).
PARTITION = ["subject", "trial"]


@dataclass
class Options:
    """Settings of ``convert`` (those of ``freexo convert`` and ``freexo angles``)."""

    markers: Optional[str] = None
    motive_up: str = "y"
    angles: bool = False
    side: str = "right"

    def read_kwargs(self) -> dict:
        return {"markers": self.markers, "motive_up": self.motive_up}

    def angles_kwargs(self) -> dict:
        return {"markers": self.markers, "motive_up": self.motive_up, "side": self.side}


@dataclass
class Summary:
    """What one conversion did."""

    converted: int
    failed: int
    angles_failed: int = 0

    def line(self) -> str:
        s = f"{self.converted} converted, {self.failed} failed"
        if self.angles_failed:
            s += f", angles failed for {self.angles_failed}"
        return s

    def exit_status(self, max_failed: str = "0"):
        """(exit code, the line to print after :meth:`line` or None) under ``--max-failed``
        (``freexo._native.exit_status``, the CLI's rule): the inputs are the files that
        converted or failed, the failed ones those in ``errors`` and in ``angles_errors``
        (a file that does not convert has no angles row, so none counts twice)."""
        return _native.exit_status(
            max_failed, self.converted + self.failed, self.failed + self.angles_failed
        )

    def exit_code(self, max_failed: str = "0") -> int:
        """0 when the failed files are within ``max_failed``, else 3 (:meth:`exit_status`)."""
        return self.exit_status(max_failed)[0]


def max_failed(value: str) -> str:
    """The argparse type of ``--max-failed``: ``value`` when it is a count (``4``) or a
    percentage of the inputs (``5%``), else a usage error naming it."""
    try:
        _native.exit_status(value, 0, 0)
    except ValueError as e:
        raise argparse.ArgumentTypeError(str(e)) from None
    return value


def check_workers_can_import(cwd: Optional[str] = None) -> None:
    """Raises :class:`freexo.FreexoError` when the current directory (``cwd``, default
    ``os.getcwd()``) holds a file that Python would import as ``freexo`` (``freexo.so``,
    ``freexo.abi3.so``, ``freexo.py``, …). Ray and Spark workers put the driver's current
    directory first on ``sys.path``, so such a file — typically an unpacked FMU's
    ``binaries/linux64/freexo.so`` — shadows the package and every task fails with
    ``dynamic module does not define module export function (PyInit_freexo)``."""
    cwd = cwd or os.getcwd()
    for suffix in importlib.machinery.all_suffixes():
        path = os.path.join(cwd, "freexo" + suffix)
        if os.path.isfile(path):
            raise _native.FreexoError(
                f"{path}: Ray and Spark workers put the current directory first on sys.path "
                "and would import this file instead of the freexo package; run from another "
                "directory")

#: The Parquet settings of ``freexo convert``'s marker files (zstd level 3, a dictionary on
#: ``marker`` and on the engines' ``path``, no statistics on ``marker``), as pyarrow writer
#: options: the engines write what the CLI writes, at the CLI's cost.
PARQUET = dict(
    compression="zstd",
    compression_level=3,
    use_dictionary=["path", "marker"],
    write_statistics=["frame", "time_s", "x_m", "y_m", "z_m", "residual"],
)


def convert(batch: pa.RecordBatch, opts: Options):
    """The Rust map step on one (path, content) batch, each file parsed once: (marker rows,
    one row per file) — see ``freexo._native.engine_convert``."""
    return _native.engine_convert(batch.column("path"), batch.column("content"), **opts.read_kwargs())


@functools.lru_cache(maxsize=None)
def schemas():
    """The Arrow schemas of the map steps' outputs: (marker rows, per-file rows, angles
    rows)."""
    empty = pa.array([], pa.string()), pa.array([], pa.binary())
    markers, files = _native.engine_convert(*empty)
    return markers.schema, files.schema, _native.engine_angles(*empty).schema


def task_path(path: str) -> str:
    """An input or output ``path`` as the tasks must see it: a URI (``s3a://…``) unchanged, a
    local path made absolute on the driver (a worker's current directory need not be the
    driver's)."""
    return path if "://" in path else os.path.abspath(path)


def filesystem(path: str):
    """(pyarrow filesystem, the path in it) of ``path``: a local path or any URI pyarrow
    knows (``s3://…``, ``gs://…``, ``hdfs://…``, ``abfs://…``); Hadoop's ``s3a://`` and
    ``s3n://`` name the same objects as ``s3://``."""
    import pyarrow.fs as pafs

    path = task_path(path)
    scheme, _, rest = path.partition("://")
    return pafs.FileSystem.from_uri(f"s3://{rest}" if scheme in ("s3a", "s3n") else path)


def read(paths: pa.Array):
    """Map-side reader: the files an engine listed, by their ``path`` (as Spark's
    ``binaryFile`` names them), read by the task. A ``file:`` path is read as the local file
    it names, literally (Spark does not percent-encode it); any other URI (``s3a://…``,
    ``hdfs://…``, …) through pyarrow's filesystem of its folder (:func:`filesystem`,
    resolved once per folder). Returns (the (path, content) batch of the files read, in
    order; the per-file rows (:func:`schemas`) of the files that could not be read: their
    path and the reader's message as ``error``), so one unreadable file fails only itself."""
    read_paths, contents, failed = [], [], []
    for path in paths.to_pylist():
        try:
            contents.append(_read_one(path))
            read_paths.append(path)
        except (OSError, pa.ArrowException) as e:
            failed.append((path, f"cannot read: {e}"))
    files = pa.RecordBatch.from_arrays(
        [pa.array(read_paths, pa.string()), pa.array(contents, pa.binary())], names=["path", "content"]
    )
    return files, error_rows(failed)


def _read_one(path: str) -> bytes:
    if path.startswith("file:"):
        with open("/" + path[len("file:"):].lstrip("/"), "rb") as f:
            return f.read()
    folder, _, name = path.rpartition("/")
    fs, root = _folder_filesystem(folder)
    with fs.open_input_stream(f"{root}/{name}") as f:
        return f.read()


@functools.lru_cache(maxsize=64)
def _folder_filesystem(folder: str):
    return filesystem(folder)


def error_rows(failed) -> pa.RecordBatch:
    """Per-file rows (:func:`schemas`) of files that failed before the Rust map step:
    (path, message) pairs as path and ``error``, every other column null."""
    schema = schemas()[1]
    n = len(failed)
    given = {"path": [p for p, _ in failed], "error": [m for _, m in failed]}
    return pa.RecordBatch.from_arrays(
        [pa.array(given.get(f.name, [None] * n), f.type) for f in schema], schema=schema
    )


def clear(out: str, name: str) -> None:
    """``out/name/`` created, or emptied when it exists (the output is overwritten, never
    mixed with an earlier run's files)."""
    fs, root = filesystem(out)
    fs.create_dir(f"{root}/{name}", recursive=True)
    fs.delete_dir_contents(f"{root}/{name}")


def write_markers(markers: pa.Table, out: str, basename: str) -> None:
    """Map-side writer: one task's marker rows into the Hive-partitioned ``out/markers``
    dataset with pyarrow's dataset writer (the one Ray's ``write_parquet`` calls), at the
    CLI's Parquet settings (:data:`PARQUET`), the partition columns dropped from the files as
    ``freexo convert --partition`` does. ``basename`` (unique per task, the same when a task is
    retried) names the files, ``{basename}-{i}.parquet`` per partition: a retried task
    replaces its files, never doubles them."""
    import pyarrow.dataset as ds

    if markers.num_rows == 0:
        return
    fs, root = filesystem(out)
    ds.write_dataset(
        markers,
        f"{root}/markers",
        filesystem=fs,
        format="parquet",
        partitioning=PARTITION,
        partitioning_flavor="hive",
        basename_template=f"{basename}-{{i}}.parquet",
        existing_data_behavior="overwrite_or_ignore",
        file_options=ds.ParquetFileFormat().make_write_options(**PARQUET),
    )


def write_small(table: pa.Table, out: str, name: str) -> None:
    """A small table (one row per file) written by the driver as
    ``out/name/part-0.parquet``, the folder replaced."""
    import pyarrow.parquet as pq

    clear(out, name)
    fs, root = filesystem(out)
    pq.write_table(table, f"{root}/{name}/part-0.parquet", filesystem=fs)


def split_files(files: pa.Table):
    """Rows with an ``error`` column (per-file or angles rows) as (the good rows without it,
    the failures as path, message): the ``recordings`` and ``errors`` tables."""
    ok = files.filter(pc.is_null(files["error"])).drop_columns(["error"])
    bad = files.filter(pc.is_valid(files["error"])).select(["path", "error"])
    return ok, bad.rename_columns(["path", "message"])


#: The per-file columns of the angles rows kept in ``angles_recordings``.
ANGLES_FILE_COLUMNS = ["path", "subject", "trial", "warnings"]


def split_angles(rows: pa.Table):
    """Angles rows (:func:`schemas`) as (the ``angles`` dataset's rows: without ``error`` and
    ``warnings``; ``angles_recordings``: one row per file, :data:`ANGLES_FILE_COLUMNS`;
    ``angles_errors``: path, message)."""
    good, bad = split_files(rows)
    files = good.select(ANGLES_FILE_COLUMNS)
    files = pa.table({c: pc.cast(files[c], pa.string()) for c in ANGLES_FILE_COLUMNS})
    files = files.group_by(ANGLES_FILE_COLUMNS).aggregate([]).sort_by("path")
    return good.drop_columns(["warnings"]), files, bad


#: The (path, content) batches with their ``--angles`` grouping key (:func:`session_keys_fn`).
KEYED = pa.schema(
    [("path", pa.string()), ("content", pa.binary()), ("subject", pa.string()), ("session", pa.string())]
)


def session_keys_fn(opts: Options):
    """Adds the (subject, session) grouping key of ``--angles`` to (path, content) batches."""

    def fn(batches: Iterator[pa.RecordBatch]) -> Iterator[pa.RecordBatch]:
        for b in batches:
            k = _native.engine_session_keys(
                b.column("path"), b.column("content"), motive_up=opts.motive_up
            )
            yield pa.RecordBatch.from_arrays(
                [b.column("path"), b.column("content"), k.column(0), k.column(1)], schema=KEYED
            )

    return fn


def angles_table(table: pa.Table, opts: Options) -> pa.Table:
    """``freexo angles`` on the files of whole sessions (a table of path, content)."""
    paths, contents = (table.column(c).combine_chunks() for c in ("path", "content"))
    return _native.engine_angles(paths, contents, **opts.angles_kwargs())


def parser(engine: str, extra=None, more=None) -> argparse.ArgumentParser:
    """The ``convert`` command line; ``extra(subparser)`` adds the engine's own options,
    ``more(subparsers)`` its other commands."""
    p = argparse.ArgumentParser(
        prog=f"python -m freexo.{engine}",
        description=f"freexo on {engine.capitalize()}: convert whole studies (see docs/cluster.md).",
    )
    sub = p.add_subparsers(dest="command", required=True)
    c = sub.add_parser("convert", help="mocap files → Hive-partitioned Parquet + recordings/errors")
    c.add_argument("inputs", nargs="+", help="files or folders (searched recursively)")
    c.add_argument("-o", "--out", required=True, help="output folder (overwritten)")
    c.add_argument("--markers", help="marker preset (isb, plug_in_gait_upper) or TOML file")
    c.add_argument("--motive-up", default="y", choices=["y", "z"])
    c.add_argument("--angles", action="store_true", help="also compute angles per session")
    c.add_argument("--side", default="right", choices=["right", "left"])
    c.add_argument(
        "--max-failed",
        type=max_failed,
        default="0",
        metavar="N|P%",
        help="how many files may fail before the exit code is 3: a count or a percentage of "
        "the inputs (default 0; docs/convert.md#exit-status)",
    )
    if extra:
        extra(c)
    if more:
        more(sub)
    return p


def options(args: argparse.Namespace) -> Options:
    return Options(markers=args.markers, motive_up=args.motive_up, angles=args.angles, side=args.side)


def report(summary: Summary, max_failed: str = "0") -> int:
    """Prints the summary (and, when files failed, the verdict under ``max_failed``) on
    stderr; returns the exit code."""
    code, verdict = summary.exit_status(max_failed)
    print(summary.line(), file=sys.stderr)
    if verdict:
        print(verdict, file=sys.stderr)
    return code
