"""What the Spark and Ray conversions share: the command line, the output layout and the
Arrow map functions around the Rust map steps (``freexo._native.engine_*``).

Output of ``convert INPUT... -o OUT``:

- ``OUT/markers/subject=…/trial=…/`` — the marker rows: ``path`` (the source; with
  ``frame`` and ``marker`` the unique key of a row) and the columns of
  ``freexo convert --partition``'s ``OUT/markers`` dataset;
- ``OUT/recordings/`` — one row per recording that converted (path, sha256, format, rate_hz,
  original_units, first_frame, n_frames, subject, trial, labels, events, warnings: what the
  CLI keeps in each file's ``freexo.*`` metadata; labels/events/warnings as the same JSON);
- ``OUT/errors/`` — one row per file that failed (path, message: ``freexo convert``'s);
- with ``--angles``: ``OUT/angles/subject=…/trial=…/`` (``path`` + the angles columns of
  ``freexo angles``) and ``OUT/angles_errors/`` (path, message).
"""

from __future__ import annotations

import argparse
import importlib.machinery
import os
import sys
from dataclasses import dataclass
from typing import Iterator, Optional

import pyarrow as pa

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

    def exit_code(self) -> int:
        return 1 if self.failed or self.angles_failed else 0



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

def markers_fn(opts: Options):
    """``Iterator[RecordBatch(path, content)] → Iterator[RecordBatch]`` of marker rows."""

    def fn(batches: Iterator[pa.RecordBatch]) -> Iterator[pa.RecordBatch]:
        for b in batches:
            t = _native.engine_markers(b.column("path"), b.column("content"), **opts.read_kwargs())
            yield from t.to_batches()

    return fn


def files_fn(opts: Options):
    """``Iterator[RecordBatch(path, content)] → Iterator[RecordBatch]``: one row per file."""

    def fn(batches: Iterator[pa.RecordBatch]) -> Iterator[pa.RecordBatch]:
        for b in batches:
            yield _native.engine_files(b.column("path"), b.column("content"), **opts.read_kwargs())

    return fn


def session_keys_fn(opts: Options):
    """Adds the (subject, session) grouping key of ``--angles`` to (path, content) batches."""

    def fn(batches: Iterator[pa.RecordBatch]) -> Iterator[pa.RecordBatch]:
        for b in batches:
            k = _native.engine_session_keys(
                b.column("path"), b.column("content"), motive_up=opts.motive_up
            )
            yield pa.RecordBatch.from_arrays(
                [b.column("path"), b.column("content"), k.column(0), k.column(1)],
                names=["path", "content", "subject", "session"],
            )

    return fn


def angles_table(table: pa.Table, opts: Options) -> pa.Table:
    """``freexo angles`` on the files of whole sessions (a table of path, content)."""
    paths, contents = (table.column(c).combine_chunks() for c in ("path", "content"))
    return _native.engine_angles(paths, contents, **opts.angles_kwargs())


def parser(engine: str, extra=None) -> argparse.ArgumentParser:
    """The ``convert`` command line; ``extra(subparser)`` adds the engine's own options."""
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
    if extra:
        extra(c)
    return p


def options(args: argparse.Namespace) -> Options:
    return Options(markers=args.markers, motive_up=args.motive_up, angles=args.angles, side=args.side)


def report(summary: Summary) -> int:
    print(summary.line(), file=sys.stderr)
    return summary.exit_code()
