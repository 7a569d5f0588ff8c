"""The same study converted by `freexo convert -j 2`, by Spark local[2] and by Ray with 2 CPUs.

    .venv/bin/python scripts/bench_engines.py [--seeds 20] [--work DIR] [--repeat 5]
        [--engines cli,spark,spark-writer,ray]

The study: `freexo synth --seed k` for k = 1..SEEDS, its C3D trials only (10 per seed: 2
sessions × 5 trials; 20 seeds = 200 trials). Each engine converts it from scratch into its own
folder, 1 + REPEAT times in one session. The table gives the engine start-up (SparkSession /
ray.init), the first run (which also starts the workers: Python processes, imports, the JVM's
JIT), the median of the later runs (what a running cluster pays per study), files/s and
frames/s of that median, and its ratio to the CLI's median (the overhead ratio, start-up
excluded), with the first run's ratio beside it. `spark` is freexo.spark's default (each task
writes its marker rows), `spark-writer` its `--writer spark` (Spark's own Parquet writer). Then the extrapolation to a 100-node cluster from the per-core throughput.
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


def runs(convert, out: Path, repeat: int):
    """(first run s, median of the next `repeat` runs s, files converted): each run from
    scratch into `out`. The first run also starts the engine's workers (Python processes,
    imports, the JVM's JIT); the later ones are what a running cluster pays per study."""
    times = []
    for _ in range(1 + repeat):
        shutil.rmtree(out, ignore_errors=True)
        dt, n_ok = timed(convert)
        times.append(dt)
    return times[0], times[1:], n_ok


def run_cli(study_dir: Path, out: Path, repeat: int):
    def convert():
        sh(BIN, "convert", study_dir, "-o", out, "-j", CORES, "--quiet", "--overwrite")
        return json.loads((out / "convert-report.json").read_text())["n_ok"]

    first, warm, n_ok = runs(convert, out, repeat)
    return 0.0, first, warm, n_ok


def run_spark(writer: str):
    def run(study_dir: Path, out: Path, repeat: int):
        from freexo import spark as fspark

        t_start, spark = timed(lambda: fspark.session(f"local[{CORES}]"))
        try:
            convert = lambda: fspark.convert(spark, [str(study_dir)], str(out), writer=writer).converted  # noqa: E731
            first, warm, n_ok = runs(convert, out, repeat)
        finally:
            spark.stop()
        return t_start, first, warm, n_ok

    return run


def run_ray(study_dir: Path, out: Path, repeat: int):
    import ray

    from freexo import ray as fray

    t_start, _ = timed(
        lambda: ray.init(num_cpus=CORES, include_dashboard=False, log_to_driver=False, configure_logging=False)
    )
    try:
        first, warm, n_ok = runs(lambda: fray.convert([str(study_dir)], str(out)).converted, out, repeat)
    finally:
        ray.shutdown()
    return t_start, first, warm, n_ok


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
    ap.add_argument("--repeat", type=int, default=5, help="warm runs per engine (median)")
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
        print(json.dumps(runner(study_dir, work / f"out-{args.only}", args.repeat)))
        return
    rows = []
    for name in args.engines.split(","):
        r = subprocess.run(
            [sys.executable, __file__, "--work", str(work), "--seeds", str(args.seeds),
             "--repeat", str(args.repeat), "--only", name],
            capture_output=True, text=True,
        )
        if r.returncode != 0:
            sys.exit(f"{name} failed:\n{r.stderr[-4000:]}")
        start, first, warm, n_ok = json.loads(r.stdout.strip().splitlines()[-1])
        rows.append((name, RUNNERS[name][0], start, first, statistics.median(warm), n_ok, warm))
    report = work / "out-cli" / "convert-report.json"
    frames = json.loads(report.read_text())["frames"] if report.is_file() else None
    cli = next((r for r in rows if r[0] == "cli"), None)
    print()
    print(
        f"{'engine':<18} {'start-up s':>10} {'1st run s':>9} {'run s':>7} {'files':>6} {'files/s':>8}"
        f" {'frames/s':>10} {'vs CLI':>7} {'1st vs CLI':>10}"
    )
    for name, label, start, first, warm, n_ok, _ in rows:
        fps = f"{frames / warm:10.0f}" if frames else f"{'?':>10}"
        ratio = f"{warm / cli[4]:6.2f}x" if cli else "      -"
        ratio1 = f"{first / cli[4]:9.2f}x" if cli else "         -"
        print(
            f"{label:<18} {start:10.1f} {first:9.2f} {warm:7.2f} {n_ok:6d} {n_ok / warm:8.1f} {fps}"
            f" {ratio} {ratio1}"
        )
    print(
        f"\nrun s: median of {args.repeat} runs after the first, each from scratch; the first run"
        " also starts the workers (Python processes, imports, JIT). Each engine in its own process."
    )
    for name, label, *_, warm in rows:
        print(f"  {label:<18} runs: {', '.join(f'{t:.2f}' for t in warm)} s")
    print(f"\nload after: {os.getloadavg()[0]:.2f}")
    print("\nExtrapolation (per-core throughput of the run above, start-up excluded):")
    trials = 100_000
    for name, label, start, first, dt, n_ok, _ in rows:
        per_core = n_ok / dt / CORES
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
