"""freexo on Apache Spark: a whole study converted by the Rust reader inside ``mapInArrow``.

    python -m freexo.spark convert INPUT... -o OUT [--master local[2]] [--angles]

or, from a job that has a session, :func:`convert`. Files are read with Spark's
``binaryFile`` source (recursive; every file, recognised by content as ``freexo convert``
does: other files are ignored), converted per partition with ``mapInArrow`` and written by
Spark's Parquet writer; the layout is in :mod:`freexo._engines`. One corrupt file never fails
the job: it lands in ``errors``. With ``--angles`` the files are grouped by (subject,
session) and ``freexo angles`` runs per group in ``groupBy(...).applyInArrow``.

Spark has no unsigned integer type: ``frame`` is a 64-bit integer here (u32 in
``freexo convert``'s files), ``marker`` a plain string (a dictionary there); the values are
the same.
"""

from __future__ import annotations

import os
import sys
from typing import Optional, Sequence

import pyarrow as pa

from . import _engines
from ._engines import PARTITION, Options, Summary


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


def _schemas():
    from . import _native

    empty = pa.array([], pa.string()), pa.array([], pa.binary())
    return (
        _native.engine_markers(*empty).schema,
        _native.engine_files(*empty).schema,
        _native.engine_angles(*empty).schema,
    )


def convert(spark, inputs: Sequence[str], out: str, opts: Optional[Options] = None) -> Summary:
    """Converts the recordings under ``inputs`` into ``out`` (see :mod:`freexo._engines`)
    with the given SparkSession; returns how many files converted and failed."""
    _engines.check_workers_can_import()
    from pyspark import StorageLevel
    from pyspark.sql import functions as F

    opts = opts or Options()
    markers_schema, files_schema, angles_schema = _schemas()
    files = (
        spark.read.format("binaryFile")
        .option("recursiveFileLookup", "true")
        .load([os.path.abspath(p) for p in inputs])
        .select("path", "content")
    )
    (
        files.mapInArrow(_cast(_engines.markers_fn(opts), markers_schema), _spark_schema(markers_schema))
        .write.mode("overwrite")
        .partitionBy(*PARTITION)
        .parquet(os.path.join(out, "markers"))
    )
    per_file = files.mapInArrow(
        _cast(_engines.files_fn(opts), files_schema), _spark_schema(files_schema)
    ).persist(StorageLevel.MEMORY_AND_DISK)
    ok = per_file.where(F.col("error").isNull()).drop("error")
    bad = per_file.where(F.col("error").isNotNull()).select("path", F.col("error").alias("message"))
    ok.write.mode("overwrite").parquet(os.path.join(out, "recordings"))
    bad.write.mode("overwrite").parquet(os.path.join(out, "errors"))
    summary = Summary(converted=ok.count(), failed=bad.count())
    per_file.unpersist()
    if opts.angles:
        keyed = files.mapInArrow(
            _engines.session_keys_fn(opts),
            "path string, content binary, subject string, session string",
        ).where(F.col("session").isNotNull())
        target = _spark_arrow(angles_schema)
        rows = keyed.groupBy("subject", "session").applyInArrow(
            lambda t: _engines.angles_table(t.select(["path", "content"]), opts).cast(target),
            _spark_schema(angles_schema),
        ).persist(StorageLevel.MEMORY_AND_DISK)
        (
            rows.where(F.col("error").isNull())
            .drop("error")
            .write.mode("overwrite")
            .partitionBy(*PARTITION)
            .parquet(os.path.join(out, "angles"))
        )
        angle_errors = rows.where(F.col("error").isNotNull()).select(
            "path", F.col("error").alias("message")
        )
        angle_errors.write.mode("overwrite").parquet(os.path.join(out, "angles_errors"))
        summary.angles_failed = angle_errors.count()
        rows.unpersist()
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

    args = _engines.parser("spark", extra).parse_args(argv)
    # Under spark-submit the JVM is already up (and its master set): keep it.
    under_submit = "PYSPARK_GATEWAY_PORT" in os.environ
    spark = session(args.master or (None if under_submit else "local[2]"))
    try:
        summary = convert(spark, args.inputs, args.out, _engines.options(args))
    finally:
        spark.stop()
    return _engines.report(summary)


if __name__ == "__main__":
    sys.exit(main())
