"""Where a warm Spark local[2] run spends its CPU: `freexo.spark.convert` of one study, run
RUNS times in one SparkSession, with the CPU time of the JVM's threads (by thread name) and
of the Python workers read from /proc before and after each run (Linux only).

    .venv/bin/python scripts/spark_cpu.py STUDY [--runs 8] [--writer freexo|spark]

Prints one line per run: wall time, the JVM's CPU by thread group (`JIT compilers`: the C1
and C2 compiler threads; `task threads`: the tasks' JVM side; `GC`; others by name) and the
Python workers' CPU. Asserts
nothing (timings belong in benches).
"""
from __future__ import annotations

import argparse
import collections
import os
import re
import shutil
import sys
import tempfile
import time

TICK = os.sysconf("SC_CLK_TCK")


def _cpu_s(stat_path: str) -> float:
    fields = open(stat_path).read().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / TICK  # utime + stime


def _group(thread: str) -> str:
    """A JVM thread's group by its (15-character) Linux name."""
    if "CompilerThre" in thread:
        return "JIT compilers"
    if thread.startswith("Executor task"):
        return "task threads"
    if thread.startswith("GC Thread") or re.match(r"G1 ", thread):
        return "GC"
    return re.sub(r"\d+", "N", thread)


def snapshot() -> dict:
    """(kind, thread name) → CPU s of the JVM's threads and the Python workers' processes."""
    cpu = collections.defaultdict(float)
    for pid in filter(str.isdigit, os.listdir("/proc")):
        try:
            cmd = open(f"/proc/{pid}/cmdline", "rb").read().replace(b"\0", b" ").decode()
            if "SparkSubmit" in cmd:
                for tid in os.listdir(f"/proc/{pid}/task"):
                    name = open(f"/proc/{pid}/task/{tid}/comm").read().strip()
                    cpu[("jvm", _group(name))] += _cpu_s(f"/proc/{pid}/task/{tid}/stat")
            elif "pyspark.daemon" in cmd or "pyspark.worker" in cmd:
                cpu[("python", "workers")] += _cpu_s(f"/proc/{pid}/stat")
        except OSError:
            continue
    return cpu


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("study")
    ap.add_argument("--runs", type=int, default=8)
    ap.add_argument("--writer", default="freexo")
    args = ap.parse_args()
    from freexo import spark as fspark

    spark = fspark.session("local[2]")
    out = tempfile.mkdtemp(prefix="freexo-spark-cpu-")
    try:
        for i in range(args.runs):
            shutil.rmtree(out, ignore_errors=True)
            before, t0 = snapshot(), time.perf_counter()
            fspark.convert(spark, [args.study], out, writer=args.writer)
            wall, after = time.perf_counter() - t0, snapshot()
            delta = {k: after[k] - before.get(k, 0.0) for k in after}
            jvm = sum(v for (kind, _), v in delta.items() if kind == "jvm")
            top = sorted(((v, n) for (kind, n), v in delta.items() if kind == "jvm"), reverse=True)[:4]
            groups = ", ".join(f"{n} {v:.2f}" for v, n in top if v >= 0.02)
            py = delta.get(("python", "workers"), 0.0)
            print(f"run {i + 1}: wall {wall:.2f} s | JVM {jvm:.2f} core-s ({groups}) | Python workers {py:.2f} core-s",
                  flush=True)
    finally:
        spark.stop()
        shutil.rmtree(out, ignore_errors=True)


if __name__ == "__main__":
    sys.exit(main())
