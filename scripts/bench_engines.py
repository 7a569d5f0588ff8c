"""The same study converted by `freexo convert -j 2`, by Spark local[2] and by Ray with 2 CPUs.

    .venv/bin/python scripts/bench_engines.py [--seeds 20] [--work DIR] [--warmup 5]
        [--repeat 5] [--engines cli,spark,spark-writer,ray]

The study: `freexo synth --seed k` for k = 1..SEEDS, its C3D trials only (10 per seed: 2
sessions × 5 trials; 20 seeds = 200 trials). Each engine converts it from scratch into its own
folder, 1 + WARMUP + REPEAT times in one session. The table gives the engine start-up
(SparkSession / ray.init); the first run (which also starts the workers: Python processes,
imports); the median of the next WARMUP runs ("warming": the JVM's JIT compiler is still
busy, about 1 core-second per Spark run, measured with per-thread CPU in docs/cluster.md); the
median of the last REPEAT runs ("steady": what a running cluster pays per study); files/s and
frames/s of the steady median; and the ratios of the steady, warming and first runs to the
CLI's steady median (the overhead ratio, start-up excluded). `spark` is freexo.spark's default
(each task reads and writes its files), `spark-writer` its `--writer spark` (binaryFile reads
the bytes, Spark's own Parquet writer writes). Then the extrapolation to a 100-node cluster
from the per-core throughput.
Prints; asserts nothing (timings belong in benches, not tests). Note the load (`uptime`).
"""
from __future__ import annotations

import argparse
import json
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
BIN = Path(os.environ.get("FREEXO_BIN", ROOT / "target" / "release" / "freexo"))
CORES = 2


def sh(*args):
    r = subprocess.run([str(a) for a in args], capture_output=True, text=True)
    if r.returncode not in (0, 1):
        sys.exit(f"{' '.join(map(str, args))} failed:\n{r.stderr}")
    return r


def study(work: Path, seeds: int) -> Path:
    """`freexo synth` for each seed, C3D trials kept under work/study/seed<k>/."""
    root = work / "study"
    for k in range(1, seeds + 1):
        dest = root / f"seed{k}"
        if dest.is_dir():
            continue
        tmp = work / f"synth{k}"
        sh(BIN, "synth", "--seed", k, "-o", tmp)
        shutil.move(str(tmp / "c3d"), str(dest))
        shutil.rmtree(tmp)
    return root


def timed(fn):
    t0 = time.perf_counter()
    v = fn()
    return time.perf_counter() - t0, v


def runs(convert, out: Path, warmup: int, repeat: int):
    """(first run s, the `warmup` runs after it, the last `repeat` runs, files converted):
    each run from scratch into `out`."""
    times = []
    for _ in range(1 + warmup + repeat):
        shutil.rmtree(out, ignore_errors=True)
        dt, n_ok = timed(convert)
        times.append(dt)
    return times[0], times[1 : 1 + warmup], times[1 + warmup :], n_ok


def run_cli(study_dir: Path, out: Path, warmup: int, repeat: int):
    def convert():
        sh(BIN, "convert", study_dir, "-o", out, "-j", CORES, "--quiet", "--overwrite")
        return json.loads((out / "convert-report.json").read_text())["n_ok"]

    return (0.0, *runs(convert, out, warmup, repeat))


def run_spark(writer: str):
    def run(study_dir: Path, out: Path, warmup: int, repeat: int):
        from freexo import spark as fspark

        t_start, spark = timed(lambda: fspark.session(f"local[{CORES}]"))
        try:
            convert = lambda: fspark.convert(spark, [str(study_dir)], str(out), writer=writer).converted  # noqa: E731
            return (t_start, *runs(convert, out, warmup, repeat))
        finally:
            spark.stop()

    return run


def run_ray(study_dir: Path, out: Path, warmup: int, repeat: int):
    import ray

    from freexo import ray as fray

    t_start, _ = timed(
        lambda: ray.init(num_cpus=CORES, include_dashboard=False, log_to_driver=False, configure_logging=False)
    )
    try:
        convert = lambda: fray.convert([str(study_dir)], str(out)).converted  # noqa: E731
        return (t_start, *runs(convert, out, warmup, repeat))
    finally:
        ray.shutdown()


RUNNERS = {
    "cli": (f"cli -j {CORES}", run_cli),
    "spark": (f"spark local[{CORES}]", run_spark("freexo")),
    "spark-writer": ("spark, its writer", run_spark("spark")),
    "ray": (f"ray {CORES} CPUs", run_ray),
}


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=20, help="synth seeds (10 C3D trials each)")
    ap.add_argument("--work", type=Path, default=None, help="work folder (default: a temp dir)")
    ap.add_argument("--engines", default=",".join(RUNNERS))
    ap.add_argument("--warmup", type=int, default=5, help="runs after the first, while the engine warms")
    ap.add_argument("--repeat", type=int, default=5, help="steady runs after those (median)")
    ap.add_argument("--only", choices=RUNNERS, help=argparse.SUPPRESS)
    args = ap.parse_args()
    os.environ.setdefault("PYSPARK_PYTHON", sys.executable)
    work = args.work or Path(tempfile.mkdtemp(prefix="freexo-bench-"))
    work.mkdir(parents=True, exist_ok=True)
    print(f"load before: {os.getloadavg()[0]:.2f} (1-min average, {os.cpu_count()} CPUs)")
    study_dir = study(work, args.seeds)
    n_files = len(list(study_dir.rglob("*.c3d")))
    size_mb = sum(p.stat().st_size for p in study_dir.rglob("*.c3d")) / 1e6
    print(f"study: {n_files} C3D trials, {size_mb:.1f} MB, in {study_dir}")
    if args.only:
        # One engine in this process (the parent runs each engine in its own process, so
        # that no engine's leftover threads or JVM share the cores with the next one).
        label, runner = RUNNERS[args.only]
        print(json.dumps(runner(study_dir, work / f"out-{args.only}", args.warmup, args.repeat)))
        return
    rows = []
    for name in args.engines.split(","):
        r = subprocess.run(
            [sys.executable, __file__, "--work", str(work), "--seeds", str(args.seeds),
             "--warmup", str(args.warmup), "--repeat", str(args.repeat), "--only", name],
            capture_output=True, text=True,
        )
        if r.returncode != 0:
            sys.exit(f"{name} failed:\n{r.stderr[-4000:]}")
        start, first, warming, steady, n_ok = json.loads(r.stdout.strip().splitlines()[-1])
        rows.append((name, RUNNERS[name][0], start, first, warming, steady, n_ok))
    report = work / "out-cli" / "convert-report.json"
    frames = json.loads(report.read_text())["frames"] if report.is_file() else None
    cli = next((statistics.median(steady) for name, *_, steady, _ in rows if name == "cli"), None)

    def med(ts):
        return statistics.median(ts) if ts else float("nan")

    def x(t):
        return f"{t / cli:6.2f}x" if cli else "      -"

    print()
    print(
        f"{'engine':<18} {'start-up s':>10} {'1st run s':>9} {'warming s':>9} {'steady s':>8}"
        f" {'files':>6} {'files/s':>8} {'frames/s':>9}  {'vs CLI: steady':>14} {'warming':>7} {'1st':>7}"
    )
    for name, label, start, first, warming, steady, n_ok in rows:
        st = med(steady)
        fps = f"{frames / st:9.0f}" if frames else f"{'?':>9}"
        print(
            f"{label:<18} {start:10.1f} {first:9.2f} {med(warming):9.2f} {st:8.2f} {n_ok:6d}"
            f" {n_ok / st:8.1f} {fps}  {x(st):>14} {x(med(warming))} {x(first)}"
        )
    print(
        f"\nwarming s: median of the {args.warmup} runs after the first; steady s: median of the"
        f" {args.repeat} runs after those. Each run from scratch; each engine in its own process."
    )
    for name, label, _, first, warming, steady, _ in rows:
        runs_s = ", ".join(f"{t:.2f}" for t in [first, *warming, *steady])
        print(f"  {label:<18} runs: {runs_s} s")
    print(f"\nload after: {os.getloadavg()[0]:.2f}")
    print("\nExtrapolation (per-core throughput of the run above, start-up excluded):")
    trials = 100_000
    for name, label, start, first, warming, steady, n_ok in rows:
        per_core = n_ok / statistics.median(steady) / CORES
        cluster_s = trials / (per_core * 100 * CORES)
        print(
            f"  {label:<18} {per_core:6.1f} files/s/core -> 100 nodes x {CORES} cores: "
            f"{trials} trials in {cluster_s / 60:5.1f} min (+ start-up)"
        )
    print(
        "  Limits: listing 100 000 objects happens on the driver before any task (an object\n"
        "  store lists ~1 000 keys per request: ~100 sequential requests); small files cost a\n"
        "  task-scheduling and open each (binaryFile packs them into partitions by\n"
        "  spark.sql.files.maxPartitionBytes / openCostInBytes); the recordings and errors\n"
        "  tables are small (one row per file) but Ray's driver collects them; a 100-node\n"
        "  cluster also reads ~100 000 x the mean file size from storage, which, not the CPU,\n"
        "  bounds the run once per-core throughput x cores exceeds the storage bandwidth."
    )


if __name__ == "__main__":
    main()
