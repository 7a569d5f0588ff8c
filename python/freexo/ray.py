"""freexo on Ray Data: a whole study converted by the Rust reader in Ray's write tasks.

    python -m freexo.ray convert INPUT... -o OUT [--num-cpus 2] [--blocks N] [--angles]
        [--max-failed N|P%]

or :func:`convert` from a driver that called ``ray.init``. Files are read with
``ray.data.read_binary_files(..., include_paths=True)`` (every file; recognised by content as
``freexo convert`` does, other files ignored) in ``--blocks`` tasks (default twice the
cluster's CPUs) and handed to a datasink (``write_datasink``) whose write tasks parse each
file once, write its marker rows with pyarrow's dataset writer (what ``write_parquet`` calls,
at the CLI's Parquet settings) and return its per-file row to the driver, which writes the
``recordings`` and ``errors`` tables; the layout is in :mod:`freexo._engines`. One corrupt
file never fails the job: it lands in ``errors``. With ``--angles`` the files are grouped by
(subject, session) (``map_batches`` → ``groupby(...).map_groups``), ``freexo angles`` runs
per group and ``write_parquet`` writes the rows.
"""

from __future__ import annotations

import os
import sys
from typing import Optional, Sequence

import pyarrow as pa
import pyarrow.compute as pc

from . import _engines
from ._engines import PARTITION, Options, Summary


def _path_content(block) -> pa.Table:
    """A block of ``read_binary_files(..., include_paths=True)`` as the (path, content)
    columns of the map steps (Ray names the bytes ``bytes``), in one chunk."""
    from ray.data.block import BlockAccessor

    t = BlockAccessor.for_block(block).to_arrow()
    return t.rename_columns(["content" if c == "bytes" else c for c in t.column_names]).combine_chunks()


class _ConvertSink:
    """The conversion as a Ray Data datasink (made one by :func:`_sink`: Ray is imported
    lazily). Each write task gets its read blocks of (path, bytes), runs the Rust map step
    once per file, writes the marker rows (:func:`freexo._engines.write_markers`: pyarrow's
    dataset writer, which Ray's ``write_parquet`` also calls) and returns the per-file rows,
    which Ray hands to :meth:`on_write_complete` on the driver. So every file is read and
    parsed once and the per-file rows need no second pass (measured against ``map_batches →
    write_parquet`` plus a per-file pass in docs/cluster.md#throughput)."""

    def __init__(self, out: str, opts: Options):
        import uuid

        self.out, self.opts = out, opts
        self.run = uuid.uuid4().hex
        self.files: list = []

    def on_write_start(self, schema=None) -> None:
        _engines.clear(self.out, "markers")

    def write(self, blocks, ctx) -> pa.Table:
        markers, files = [], []
        for block in blocks:
            for batch in _path_content(block).to_batches():
                m, f = _engines.convert(batch, self.opts)
                markers.append(m)
                files.append(f)
        schema_m, schema_f, _ = _engines.schemas()
        _engines.write_markers(
            pa.concat_tables([pa.Table.from_batches([], schema=schema_m), *markers]),
            self.out,
            f"{self.run}-{ctx.task_idx:06d}",
        )
        return pa.Table.from_batches(files, schema=schema_f)

    def on_write_complete(self, write_result) -> None:
        self.files = list(write_result.write_returns)


def _sink(out: str, opts: Options):
    """A :class:`_ConvertSink` that is a ``ray.data.Datasink``."""
    from ray.data import Datasink

    cls = type("FreexoConvertDatasink", (_ConvertSink, Datasink), {})
    return cls(out, opts)


def _blocks(override: Optional[int]) -> int:
    """Read blocks (one task each): ``override``, else twice the cluster's CPUs: enough
    for the scheduler to balance, few enough that a task's fixed cost stays small next to
    its files' conversion (measured in docs/cluster.md#throughput)."""
    import ray

    return override or max(2, 2 * int(ray.cluster_resources().get("CPU", 1)))


def convert(
    inputs: Sequence[str], out: str, opts: Optional[Options] = None, blocks: Optional[int] = None
) -> Summary:
    """Converts the recordings under ``inputs`` (local paths or URIs) into ``out`` (see
    :mod:`freexo._engines`) on the running Ray cluster (``ray.init`` first), in ``blocks``
    read tasks (default: twice the cluster's CPUs); returns how many files converted and
    failed."""
    _engines.check_workers_can_import()
    import ray
    import ray.data

    opts = opts or Options()
    out = _engines.task_path(out)

    def files():
        return ray.data.read_binary_files(
            [_engines.task_path(p) for p in inputs], include_paths=True, override_num_blocks=_blocks(blocks)
        )

    conversion = files()
    # This dataset's own copy of the DataContext (not the user's): its plan is one fused
    # operator (ReadBinary->Write), so Ray's per-operator resource reservation, meant to keep
    # the operators of a pipeline from starving each other, only held its second task back
    # until the first had finished (measured in docs/cluster.md#throughput). Ray documents
    # the switch as historical: if it goes, this line does nothing and the run is as slow
    # as Ray's default.
    conversion.context.op_resource_reservation_enabled = False
    sink = _sink(out, opts)
    conversion.write_datasink(sink)
    ok, bad = _engines.split_files(
        pa.concat_tables([pa.Table.from_batches([], schema=_engines.schemas()[1]), *sink.files])
    )
    _engines.write_small(ok, out, "recordings")
    _engines.write_small(bad, out, "errors")
    summary = Summary(converted=ok.num_rows, failed=bad.num_rows)
    if opts.angles:
        keyed = files().map_batches(_keyed(opts), batch_format="pyarrow", batch_size=None)
        rows = keyed.groupby(["subject", "session"]).map_groups(
            lambda t: _engines.angles_table(t.select(["path", "content"]), opts),
            batch_format="pyarrow",
        )
        good, recs, errs = _engines.split_angles(pa.concat_tables(ray.get(rows.to_arrow_refs())))
        ray.data.from_arrow(good).write_parquet(
            os.path.join(out, "angles"), partition_cols=PARTITION, mode="overwrite"
        )
        _engines.write_small(recs, out, "angles_recordings")
        _engines.write_small(errs, out, "angles_errors")
        summary.angles_failed = errs.num_rows
    return summary


def _keyed(opts: Options):
    """A ``map_batches`` function: (path, bytes) → (path, content, subject, session) of the
    recordings (files that are no recording or fail to parse have no session and are
    dropped: they are in ``errors``)."""
    keys = _engines.session_keys_fn(opts)

    def fn(block: pa.Table) -> pa.Table:
        t = _path_content(block)
        out = [k.filter(pc.is_valid(k.column("session"))) for k in keys(iter(t.to_batches()))]
        return pa.Table.from_batches(out, schema=_engines.KEYED)

    return fn


def main(argv: Optional[Sequence[str]] = None) -> int:
    def extra(c):
        c.add_argument("--num-cpus", type=int, default=None, help="CPUs of a local Ray (default: all)")
        c.add_argument("--address", default=None, help="a running cluster (default: local)")
        c.add_argument("--blocks", type=int, default=None, help="read tasks (default: 2 x the CPUs)")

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
        summary = convert(args.inputs, args.out, _engines.options(args), args.blocks)
    finally:
        ray.shutdown()
    return _engines.report(summary, args.max_failed)


if __name__ == "__main__":
    sys.exit(main())
