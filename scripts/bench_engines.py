"""The same study converted by `freexo convert -j 2`, by Spark local[2] and by Ray with 2 CPUs.

    .venv/bin/python scripts/bench_engines.py [--seeds 20] [--work DIR] [--engines cli,spark,ray]

The study: `freexo synth --seed k` for k = 1..SEEDS, its C3D trials only (10 per seed: 2
sessions × 5 trials; 20 seeds = 200 trials). Each engine converts it from scratch into its own
folder; the table gives the engine start-up (SparkSession / ray.init) apart from the run, files/s
and frames/s of the run, and the run's time over the CLI's (the overhead ratio, start-up
excluded). Then the extrapolation to a 100-node cluster from the per-core throughput.
Prints; asserts nothing (timings belong in benches, not tests). Note the load (`uptime`).
"""
from __future__ import annotations

import argparse
import json
import os
import shutil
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


def run_cli(study_dir: Path, out: Path):
    dt, _ = timed(lambda: sh(BIN, "convert", study_dir, "-o", out, "-j", CORES, "--quiet", "--overwrite"))
    report = json.loads((out / "convert-report.json").read_text())
    return 0.0, dt, report["n_ok"], report["frames"]


def run_spark(study_dir: Path, out: Path):
    from freexo import spark as fspark

    t_start, spark = timed(lambda: fspark.session(f"local[{CORES}]"))
    try:
        dt, s = timed(lambda: fspark.convert(spark, [str(study_dir)], str(out)))
    finally:
        spark.stop()
    return t_start, dt, s.converted, None


def run_ray(study_dir: Path, out: Path):
    import ray

    from freexo import ray as fray

    t_start, _ = timed(
        lambda: ray.init(num_cpus=CORES, include_dashboard=False, log_to_driver=False, configure_logging=False)
    )
    try:
        dt, s = timed(lambda: fray.convert([str(study_dir)], str(out)))
    finally:
        ray.shutdown()
    return t_start, dt, s.converted, None


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=20, help="synth seeds (10 C3D trials each)")
    ap.add_argument("--work", type=Path, default=None, help="work folder (default: a temp dir)")
    ap.add_argument("--engines", default="cli,spark,ray")
    args = ap.parse_args()
    os.environ.setdefault("PYSPARK_PYTHON", sys.executable)
    work = args.work or Path(tempfile.mkdtemp(prefix="freexo-bench-"))
    work.mkdir(parents=True, exist_ok=True)
    print(f"load before: {os.getloadavg()[0]:.2f} (1-min average, {os.cpu_count()} CPUs)")
    study_dir = study(work, args.seeds)
    n_files = len(list(study_dir.rglob("*.c3d")))
    size_mb = sum(p.stat().st_size for p in study_dir.rglob("*.c3d")) / 1e6
    print(f"study: {n_files} C3D trials, {size_mb:.1f} MB, in {study_dir}")
    runners = {"cli": run_cli, "spark": run_spark, "ray": run_ray}
    rows = []
    frames = None
    for name in args.engines.split(","):
        out = work / f"out-{name}"
        shutil.rmtree(out, ignore_errors=True)
        start, dt, n_ok, fr = runners[name](study_dir, out)
        frames = fr if fr is not None else frames
        rows.append((name, start, dt, n_ok))
    cli_dt = next((dt for n, _, dt, _ in rows if n == "cli"), None)
    print()
    print(f"{'engine':<14} {'start-up s':>10} {'run s':>8} {'files':>6} {'files/s':>8} {'frames/s':>10} {'vs CLI':>7}")
    label = {"cli": f"cli -j {CORES}", "spark": f"spark local[{CORES}]", "ray": f"ray {CORES} CPUs"}
    for name, start, dt, n_ok in rows:
        fps = f"{frames / dt:10.0f}" if frames else f"{'?':>10}"
        ratio = f"{dt / cli_dt:6.2f}x" if cli_dt else "      -"
        print(f"{label[name]:<14} {start:10.1f} {dt:8.2f} {n_ok:6d} {n_ok / dt:8.1f} {fps} {ratio}")
    print(f"\nload after: {os.getloadavg()[0]:.2f}")
    print("\nExtrapolation (per-core throughput of the run above, start-up excluded):")
    trials = 100_000
    for name, start, dt, n_ok in rows:
        per_core = n_ok / dt / CORES
        cluster_s = trials / (per_core * 100 * CORES)
        print(
            f"  {label[name]:<14} {per_core:6.1f} files/s/core -> 100 nodes x {CORES} cores: "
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
