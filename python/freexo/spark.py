"""freexo on Apache Spark: a whole study converted by the Rust reader inside ``mapInArrow``.

    python -m freexo.spark convert INPUT... -o OUT [--master local[2]] [--writer freexo|spark]
        [--angles] [--max-failed N|P%]
    spark-submit [OPTIONS] "$(python -m freexo.spark driver-path)" convert INPUT... -o OUT ...

or, from a job that has a session, :func:`convert`. ``driver-path`` prints the file
spark-submit runs (:data:`DRIVER`, shipped in the wheel). Spark's ``binaryFile`` source lists the
files (recursive; every file, recognised by content as ``freexo convert`` does: other files
are ignored) and splits them into tasks; each partition is converted with ``mapInArrow``,
each file parsed once. By default (``--writer freexo``) each task reads its files and writes
its marker rows itself, through pyarrow's filesystems (the CLI's column types and Parquet
settings), and returns the per-file rows, which the driver writes as ``recordings`` and
``errors``. With ``--writer spark`` Spark does the I/O: ``binaryFile`` reads the bytes, Spark's
own Parquet writer writes the marker rows (its commit protocol, any Hadoop filesystem) and a
second pass gives the per-file rows; Spark has no unsigned or dictionary type, so there
``frame`` is a 64-bit integer (u32 in ``freexo convert``'s files) and ``marker`` a plain
string, with the same values. The layout is in :mod:`freexo._engines`. One corrupt file never
fails the job: it lands in ``errors``. With ``--angles`` the files are grouped by (subject,
session) and ``freexo angles`` runs per group in ``groupBy(...).applyInArrow``.
"""

from __future__ import annotations

import os
import sys
from pathlib import Path
from typing import Optional, Sequence

import pyarrow as pa

from . import _engines
from ._engines import PARTITION, Options, Summary


#: The driver script for ``spark-submit`` (``from freexo.spark import main``), alone in its
#: folder so that the folder Python puts first on ``sys.path`` shadows no package; printed by
#: ``python -m freexo.spark driver-path``.
DRIVER = Path(__file__).resolve().parent / "submit" / "spark_driver.py"


def _spark_schema(schema: pa.Schema):
    """The Spark schema of an Arrow schema (u32 → long, dictionary → its value type)."""
    from pyspark.sql.pandas.types import from_arrow_schema

    return from_arrow_schema(_spark_arrow(schema))


def _spark_arrow(schema: pa.Schema) -> pa.Schema:
    """An Arrow schema Spark accepts: u32 → int64, dictionary → its values."""
    fields = []
    for f in schema:
        t = f.type
        if pa.types.is_dictionary(t):
            t = t.value_type
        elif pa.types.is_uint32(t):
            t = pa.int64()
        fields.append(pa.field(f.name, t, True))
    return pa.schema(fields)


def _cast(fn, schema: pa.Schema):
    target = _spark_arrow(schema)

    def wrapped(batches):
        for b in fn(batches):
            yield b.cast(target)

    return wrapped


#: Who reads the files and writes the marker rows: ``"freexo"`` (the default: each task
#: reads its files with :func:`freexo._engines.read` and writes its rows with
#: :func:`freexo._engines.write_markers`, the files and types of ``freexo convert
#: --partition``, each file parsed once) or ``"spark"`` (``binaryFile`` reads the bytes and
#: Spark's own Parquet writer writes, through its commit protocol and any Hadoop filesystem;
#: ``frame`` int64, ``marker`` plain; each file parsed twice). Measured side by side in
#: docs/cluster.md#throughput.
WRITERS = ("freexo", "spark")


def convert(
    spark, inputs: Sequence[str], out: str, opts: Optional[Options] = None, writer: str = "freexo"
) -> Summary:
    """Converts the recordings under ``inputs`` (local paths or URIs: ``s3a://…``,
    ``file:///…``) into ``out`` (see :mod:`freexo._engines`) with the given SparkSession, the
    files read and the marker rows written by ``writer`` (:data:`WRITERS`); returns how many
    files converted and failed."""
    _engines.check_workers_can_import()
    if writer not in WRITERS:
        raise ValueError(f"writer: {writer!r} is not one of {', '.join(WRITERS)}")
    from pyspark import StorageLevel
    from pyspark.sql import functions as F

    opts = opts or Options()
    out = _engines.task_path(out)
    markers_schema, files_schema, angles_schema = _engines.schemas()
    listing = (
        spark.read.format("binaryFile")
        .option("recursiveFileLookup", "true")
        .load([_engines.task_path(p) for p in inputs])
    )
    files = listing.select("path", "content")
    if writer == "freexo":
        # The tasks read the bytes themselves: without `content`, binaryFile only lists.
        summary = _convert_map_side(listing.select("path"), out, opts, files_schema)
    else:
        summary = _convert_spark_writer(files, out, opts, markers_schema, files_schema)
    if opts.angles:
        keyed = files.mapInArrow(
            _engines.session_keys_fn(opts),
            _spark_schema(_engines.KEYED),
        ).where(F.col("session").isNotNull())
        target = _spark_arrow(angles_schema)
        rows = keyed.groupBy("subject", "session").applyInArrow(
            lambda t: _engines.angles_table(t.select(["path", "content"]), opts).cast(target),
            _spark_schema(angles_schema),
        ).persist(StorageLevel.MEMORY_AND_DISK)
        good = rows.where(F.col("error").isNull()).drop("error")
        (
            good.drop("warnings")
            .write.mode("overwrite")
            .partitionBy(*PARTITION)
            .parquet(os.path.join(out, "angles"))
        )
        (
            good.select(*_engines.ANGLES_FILE_COLUMNS)
            .distinct()
            .coalesce(1)
            .write.mode("overwrite")
            .parquet(os.path.join(out, "angles_recordings"))
        )
        angle_errors = rows.where(F.col("error").isNotNull()).select(
            "path", F.col("error").alias("message")
        )
        angle_errors.write.mode("overwrite").parquet(os.path.join(out, "angles_errors"))
        summary.angles_failed = angle_errors.count()
        rows.unpersist()
    return summary


def _convert_map_side(paths, out: str, opts: Options, files_schema: pa.Schema) -> Summary:
    """One ``mapInArrow`` pass over binaryFile's listing (``path`` only, so the JVM reads no
    file): each task reads its files (:func:`freexo._engines.read`), converts them, writes
    their marker rows (named by run, partition and batch, so a retried task replaces its
    files) and gives back the per-file rows, which the driver writes as ``recordings`` and
    ``errors``."""
    import uuid

    run = uuid.uuid4().hex
    _engines.clear(out, "markers")

    def convert_and_write(batches):
        from pyspark import TaskContext

        part = TaskContext.get().partitionId()
        for i, b in enumerate(batches):
            files, unread = _engines.read(b.column("path"))
            markers, per_file = _engines.convert(files, opts)
            _engines.write_markers(markers, out, f"{run}-{part:06d}-{i:04d}")
            yield per_file
            yield unread

    table = paths.mapInArrow(
        _cast(convert_and_write, files_schema), _spark_schema(files_schema)
    ).toArrow()
    ok, bad = _engines.split_files(table)
    _engines.write_small(ok, out, "recordings")
    _engines.write_small(bad, out, "errors")
    return Summary(converted=ok.num_rows, failed=bad.num_rows)


def _convert_spark_writer(
    files, out: str, opts: Options, markers_schema: pa.Schema, files_schema: pa.Schema
) -> Summary:
    """The marker rows through Spark's Parquet writer (``partitionBy``), then a second pass
    for the per-file rows (``mapInArrow`` has one output)."""
    from pyspark import StorageLevel
    from pyspark.sql import functions as F

    def markers(batches):
        for b in batches:
            yield from _engines.convert(b, opts)[0].to_batches()

    def per_file_rows(batches):
        for b in batches:
            yield _engines.convert(b, opts)[1]

    (
        files.mapInArrow(_cast(markers, markers_schema), _spark_schema(markers_schema))
        .write.mode("overwrite")
        .partitionBy(*PARTITION)
        .parquet(os.path.join(out, "markers"))
    )
    per_file = files.mapInArrow(
        _cast(per_file_rows, files_schema), _spark_schema(files_schema)
    ).persist(StorageLevel.MEMORY_AND_DISK)
    ok = per_file.where(F.col("error").isNull()).drop("error")
    bad = per_file.where(F.col("error").isNotNull()).select("path", F.col("error").alias("message"))
    ok.write.mode("overwrite").parquet(os.path.join(out, "recordings"))
    bad.write.mode("overwrite").parquet(os.path.join(out, "errors"))
    summary = Summary(converted=ok.count(), failed=bad.count())
    per_file.unpersist()
    return summary


def session(master: Optional[str] = "local[2]", app: str = "freexo"):
    """A SparkSession: ``master`` (None = the one spark-submit gave), no UI, the running
    Python (the venv's) for the workers of a local run."""
    from pyspark.sql import SparkSession

    os.environ.setdefault("PYSPARK_PYTHON", sys.executable)
    os.environ.setdefault("PYSPARK_DRIVER_PYTHON", sys.executable)
    b = (
        SparkSession.builder.appName(app)
        .config("spark.ui.enabled", "false")
        .config("spark.ui.showConsoleProgress", "false")
    )
    if master:
        b = b.master(master)
    return b.config("spark.sql.shuffle.partitions", "4").getOrCreate()


def main(argv: Optional[Sequence[str]] = None) -> int:
    def extra(c):
        c.add_argument(
            "--master",
            default=None,
            help="Spark master (default: spark-submit's when run by it, else local[2])",
        )
        c.add_argument(
            "--writer",
            default="freexo",
            choices=WRITERS,
            help="who reads the files and writes the marker rows: each task through pyarrow "
            "(freexo, default) or Spark (binaryFile's bytes, Spark's Parquet writer)",
        )

    def more(sub):
        sub.add_parser("driver-path", help="print the path of the driver script for spark-submit")

    args = _engines.parser("spark", extra, more).parse_args(argv)
    if args.command == "driver-path":
        print(DRIVER)
        return 0
    # Under spark-submit the JVM is already up (and its master set): keep it.
    under_submit = "PYSPARK_GATEWAY_PORT" in os.environ
    spark = session(args.master or (None if under_submit else "local[2]"))
    try:
        summary = convert(spark, args.inputs, args.out, _engines.options(args), args.writer)
    finally:
        spark.stop()
    return _engines.report(summary, args.max_failed)


if __name__ == "__main__":
    sys.exit(main())
