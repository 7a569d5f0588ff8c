"""freexo on Ray Data: a whole study converted by the Rust reader inside ``map_batches``.

    python -m freexo.ray convert INPUT... -o OUT [--num-cpus 2] [--angles]

or :func:`convert` from a driver that called ``ray.init``. Files are read with
``ray.data.read_binary_files(..., include_paths=True)`` (every file; recognised by content as
``freexo convert`` does, other files ignored), converted with
``map_batches(..., batch_format="pyarrow")`` and written with ``write_parquet``; the layout is in
:mod:`freexo._engines`. One corrupt file never fails the job: it lands in ``errors``. With
``--angles`` the files are grouped by (subject, session) (``groupby(...).map_groups``) and
``freexo angles`` runs per group.
"""

from __future__ import annotations

import os
import sys
from typing import Optional, Sequence

import pyarrow as pa
import pyarrow.compute as pc

from . import _engines
from ._engines import PARTITION, Options, Summary


def _batch_fn(fn):
    """A ``map_batches`` function (pyarrow.Table → pyarrow.Table) from an Arrow map step over
    (path, content) record batches; Ray's column is ``bytes``."""

    def wrapped(table: pa.Table) -> pa.Table:
        t = table.rename_columns(["content" if c == "bytes" else c for c in table.column_names])
        out = list(fn(iter(t.combine_chunks().to_batches())))
        return pa.Table.from_batches(out) if out else _empty(fn)

    return wrapped


def _recordings_keyed(opts: Options):
    """(path, bytes) → (path, content, subject, session) of the recordings (files that are
    no recording or fail to parse have no session and are dropped: they are in ``errors``)."""
    keys_fn = _batch_fn(_engines.session_keys_fn(opts))

    def fn(table: pa.Table) -> pa.Table:
        k = keys_fn(table)
        return k.filter(pc.is_valid(k["session"]))

    return fn


def _empty(fn):
    empty = pa.RecordBatch.from_arrays(
        [pa.array([], pa.string()), pa.array([], pa.binary())], names=["path", "content"]
    )
    out = list(fn(iter([empty])))
    return pa.Table.from_batches(out) if out and out[0].schema else pa.table({})


def _plain(table: pa.Table) -> pa.Table:
    """Dictionary columns decoded (blocks from different files carry different
    dictionaries; the Parquet writer re-encodes anyway)."""
    cols = [
        pc.cast(c, c.type.value_type) if pa.types.is_dictionary(c.type) else c
        for c in table.columns
    ]
    return pa.table(cols, names=table.column_names)


def convert(inputs: Sequence[str], out: str, opts: Optional[Options] = None) -> Summary:
    """Converts the recordings under ``inputs`` into ``out`` (see :mod:`freexo._engines`) on
    the running Ray cluster (``ray.init`` first); returns how many files converted and
    failed."""
    _engines.check_workers_can_import()
    import ray.data

    opts = opts or Options()
    files = ray.data.read_binary_files([os.path.abspath(p) for p in inputs], include_paths=True)
    markers_fn = _batch_fn(_engines.markers_fn(opts))
    (
        files.map_batches(lambda t: _plain(markers_fn(t)), batch_format="pyarrow")
        .write_parquet(os.path.join(out, "markers"), partition_cols=PARTITION)
    )
    per_file = files.map_batches(_batch_fn(_engines.files_fn(opts)), batch_format="pyarrow")
    table = pa.concat_tables(
        [pa.Table.from_batches([b]) if isinstance(b, pa.RecordBatch) else b
         for b in ray.get(per_file.to_arrow_refs())]
    )
    ok = table.filter(pc.is_null(table["error"])).drop_columns(["error"])
    bad = table.filter(pc.is_valid(table["error"])).select(["path", "error"])
    bad = bad.rename_columns(["path", "message"])
    ray.data.from_arrow(ok).write_parquet(os.path.join(out, "recordings"))
    ray.data.from_arrow(bad).write_parquet(os.path.join(out, "errors"))
    summary = Summary(converted=ok.num_rows, failed=bad.num_rows)
    if opts.angles:
        keyed = files.map_batches(_recordings_keyed(opts), batch_format="pyarrow")
        rows = keyed.groupby(["subject", "session"]).map_groups(
            lambda t: _engines.angles_table(t.select(["path", "content"]), opts),
            batch_format="pyarrow",
        )
        t = pa.concat_tables(ray.get(rows.to_arrow_refs()))
        good = t.filter(pc.is_null(t["error"])).drop_columns(["error"])
        ray.data.from_arrow(good).write_parquet(os.path.join(out, "angles"), partition_cols=PARTITION)
        errs = t.filter(pc.is_valid(t["error"])).select(["path", "error"])
        errs = errs.rename_columns(["path", "message"])
        ray.data.from_arrow(errs).write_parquet(os.path.join(out, "angles_errors"))
        summary.angles_failed = errs.num_rows
    return summary


def main(argv: Optional[Sequence[str]] = None) -> int:
    def extra(c):
        c.add_argument("--num-cpus", type=int, default=None, help="CPUs of a local Ray (default: all)")
        c.add_argument("--address", default=None, help="a running cluster (default: local)")

    args = _engines.parser("ray", extra).parse_args(argv)
    import ray

    ray.init(
        address=args.address,
        num_cpus=args.num_cpus,
        include_dashboard=False,
        log_to_driver=False,
        configure_logging=False,
    )
    try:
        summary = convert(args.inputs, args.out, _engines.options(args))
    finally:
        ray.shutdown()
    return _engines.report(summary)


if __name__ == "__main__":
    sys.exit(main())
