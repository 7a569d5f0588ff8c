"""Wall times of the test study (tests/python/test_clusters.py's: ../shared/datasets/real and adl
in place + `freexo synth --seed 1..3`, 114 files) on the loopback clusters of docs/cluster.md,
next to the local runs, all in one run of this script:

    .venv/bin/python scripts/bench_clusters.py

Rows, in the order run: `freexo convert --partition -j 2`, `python -m freexo.spark convert
--master local[2]`, `python -m freexo.ray convert --num-cpus 2` (each a whole command: engine
start-up included), then the page's `sh cluster-start` cluster (a Spark master with 2 one-core
workers, a Ray head and a second node, one CPU each), its `sh cluster-spark` recipe (the packed
venv apart from the `spark-submit`) and its `sh cluster-ray` recipe, each run twice (the second
Spark run repeats only the `spark-submit`, with the first run's archive, as the test does).
Every command with `--max-failed 5%`, each from scratch into its own folder. Prints; asserts
only that each command exited 0 (timings belong in benches, not tests). Note the load.
"""
from __future__ import annotations

import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests" / "python"))
import clusters  # noqa: E402


def timed(label, cmd, env, cwd, rows, timeout_s=900):
    r = clusters.run_block(cmd, env, cwd, timeout_s)
    if r.returncode != 0:
        sys.exit(f"{label} failed:\n{r!r}")
    rows.append((label, r.seconds))
    print(f"  {label:<44} {r.seconds:7.1f} s", flush=True)
    return r


def versions() -> str:
    out = subprocess.run(
        [sys.executable, "-c", "import pyspark, ray, pyarrow, pandas, numpy, sys; print("
         "f'Python {sys.version.split()[0]}, pyspark {pyspark.__version__}, ray {ray.__version__}, "
         "pyarrow {pyarrow.__version__}, pandas {pandas.__version__}, numpy {numpy.__version__}')"],
        capture_output=True, text=True).stdout.strip()
    java = subprocess.run(["java", "-version"], capture_output=True, text=True).stderr.splitlines()[0]
    return f"{out}, {java}"


def main():
    work = Path(tempfile.mkdtemp(prefix="freexo-bench-clusters-"))
    print(f"load before: {os.getloadavg()[0]:.2f} (1-min average, {os.cpu_count()} CPUs)")
    print(versions())
    study = clusters.study(work)
    env = clusters.base_env(work)
    rows = []
    flags = f'"{study}" -o "{work}/%s" --max-failed 5%%'
    print("local runs:")
    timed("cli: freexo convert --partition -j 2", f"freexo convert {flags % 'cli'} --partition -j 2 --quiet",
          env, work, rows)
    report = json.loads((work / "cli" / "convert-report.json").read_text())
    print(f"  study: {study}: {len(report['files'])} recordings, {report['n_failed']} failed, "
          f"{report['frames']} frames")
    timed("spark local[2]: python -m freexo.spark", f"python -m freexo.spark convert {flags % 'spark-local'} "
          "--master 'local[2]' 2>/dev/null", env, work, rows)
    timed("ray --num-cpus 2: python -m freexo.ray", f"python -m freexo.ray convert {flags % 'ray-local'} "
          "--num-cpus 2", env, work, rows)
    blocks = clusters.page_blocks()
    cluster = clusters.Cluster(blocks["start"])
    try:
        cluster.start()
        print(f"clusters (docs/cluster.md's sh cluster-start): up in {cluster.started_s:.1f} s")
        rows.append(("clusters up (cluster-start)", cluster.started_s))
        spark = blocks["spark"]
        submit = clusters.last_command(spark)
        setup = spark[: spark.rindex(submit)]
        renv = clusters.recipe_env(cluster, study, work / "spark-cluster")
        (work / "submit").mkdir()
        timed("spark recipe: venv + pip + venv-pack", setup, renv, work / "submit", rows)
        for k in (1, 2):
            renv = clusters.recipe_env(cluster, study, work / f"spark-cluster-{k}")
            timed(f"spark standalone, 2 workers: spark-submit #{k}", submit, renv, work / "submit", rows)
        for k in (1, 2):
            renv = clusters.recipe_env(cluster, study, work / f"ray-cluster-{k}")
            timed(f"ray 2 nodes: ray job submit #{k}", blocks["ray"], renv, work / "submit", rows)
    finally:
        killed = cluster.stop()
        if killed:
            print(f"SIGKILLed after {clusters.STOP_TIMEOUT_S} s of SIGTERM: {len(killed)} processes, "
                  + ", ".join(f"{pid} {line[:40].strip()}" for pid, line in killed[:3]) + ", …")
    print(f"\nload after: {os.getloadavg()[0]:.2f}")
    print(f"\n| run | wall s |\n|---|---|")
    for label, s in rows:
        print(f"| {label} | {s:.1f} |")


if __name__ == "__main__":
    main()
