#!/usr/bin/env python3
"""The steady-state FMI cycle of the packed FMUs through their C ABI: heap calls and worst-case
timing, with the C importer tests/c_importer/fmu_cycle.c (docs/fmu.md, "Hard real time";
figures in docs/benchmarks.md).

    .venv/bin/python scripts/fmu_cycle.py                    # 2 runs x 100 000 cycles per FMU
    .venv/bin/python scripts/fmu_cycle.py --cpu 1 --mlock    # pinned to CPU 1, memory locked

Builds the harness with the system `cc` into target/fmu_cycle/, unpacks each FMU
(target/fmu/freexo.fmu and freexo_plant.fmu, from `cargo xtask fmu`; FREEXO_FMU and
FREEXO_PLANT_FMU override them, as for the tests) there, writes the harness's config from the
FMU's modelDescription.xml, and prints for each FMU and run the median, p99, p99.9 and max of
the whole cycle (Set* + fmi2DoStep + Get*) and of fmi2DoStep alone along the ADL trajectory the
FMU is packed with (adl_wrist.csv for the controller, adl_theta.csv for the plant), then what an
enabled logging call costs. The machine's load average is printed before and after each run.
tests/python/test_fmu_alloc.py builds and runs the same harness in its `alloc` mode.
"""
import argparse
import datetime
import os
import platform
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SRC = ROOT / "tests" / "c_importer"
FMU = Path(os.environ.get("FREEXO_FMU", ROOT / "target" / "fmu" / "freexo.fmu"))
PLANT_FMU = Path(os.environ.get("FREEXO_PLANT_FMU", FMU.parent / "freexo_plant.fmu"))
# model identifier -> (packed FMU, the trajectory that drives its inputs)
MODELS = {
    "freexo": (FMU, FMU.parent / "adl_wrist.csv"),
    "freexo_plant": (PLANT_FMU, FMU.parent / "adl_theta.csv"),
}
CFLAGS = ["-std=c11", "-O2", "-Wall", "-Wextra", "-Werror"]


def build(out_dir: Path) -> Path:
    """Compiles fmu_cycle.c with the system `cc` into `out_dir`; returns the executable."""
    cc = shutil.which("cc")
    if cc is None:
        raise RuntimeError("no C compiler `cc` on PATH (Debian: apt-get install gcc)")
    out_dir.mkdir(parents=True, exist_ok=True)
    exe = out_dir / "fmu_cycle"
    # -rdynamic: the harness's malloc & co. interpose on every object of the process.
    cmd = [cc, *CFLAGS, "-rdynamic", "-o", str(exe), str(SRC / "fmu_cycle.c"), "-ldl", "-lm"]
    r = subprocess.run(cmd, capture_output=True, text=True)
    if r.returncode != 0:
        raise RuntimeError(f"{' '.join(cmd)} failed:\n{r.stdout}{r.stderr}")
    return exe


def config_lines(fmu: Path, model: str) -> list:
    """`model`, `guid` and `var <name> <vr> <type> <causality> <start|->` lines for the harness,
    from the FMU's modelDescription.xml."""
    from fmpy import read_model_description

    md = read_model_description(str(fmu))
    lines = [f"model {model}", f"guid {md.guid}"]
    for v in md.modelVariables:
        start = v.start
        if start is None:
            start = "-"
        elif v.type == "Boolean":
            start = "1" if str(start).lower() in ("true", "1") else "0"
        elif v.type == "String":
            start = "-"
        lines.append(f"var {v.name} {v.valueReference} {v.type} {v.causality} {start}")
    return lines


def prepare(model: str, out_dir: Path, fmu: Path = None) -> tuple:
    """Unpacks the FMU of `model` into `out_dir` and writes its config; returns (folder, config)."""
    fmu = fmu or MODELS[model][0]
    if not fmu.exists():
        raise FileNotFoundError(f"{fmu} is missing: run `cargo xtask fmu` first")
    unzipped = out_dir / f"{model} unpacked"
    if unzipped.exists():
        shutil.rmtree(unzipped)
    with zipfile.ZipFile(fmu) as z:
        z.extractall(unzipped)
    config = out_dir / f"{model}.cfg"
    config.write_text("\n".join(config_lines(fmu, model)) + "\n")
    return unzipped, config


def parse(stdout: str) -> dict:
    """The harness's `ALLOC`, `TIME` and `LOG` lines as {"alloc": {phase: {key: value}}, "time":
    {what: {key: value}}, "log": {phase: {key: value}}, "fail": [...], "info": [...]}."""
    out = {"alloc": {}, "time": {}, "log": {}, "fail": [], "info": []}
    for line in stdout.splitlines():
        kind, _, rest = line.partition(" ")
        if kind in ("FAIL", "SETUP"):
            out["fail"].append(rest)
        elif kind == "INFO":
            out["info"].append(rest)
        elif kind == "ALLOC":
            phase, *kv = rest.split()
            first = kv.index("first") if "first" in kv else len(kv)
            d = {kv[i]: int(kv[i + 1]) for i in range(0, first, 2)}
            if first < len(kv):
                fn, size, call, cycle = kv[first + 1:first + 5]
                d["first"] = f"{fn} of {size} bytes in {call} (cycle {cycle})"
            out["alloc"][phase] = d
        elif kind == "TIME" and rest.startswith("first_cycle"):
            out["time"]["first_cycle_us"] = float(rest.split()[1])
        elif kind == "TIME":
            what, *kv = rest.split()
            out["time"][what] = {kv[i]: float(kv[i + 1]) for i in range(0, len(kv), 2)}
        elif kind == "LOG":
            phase, *kv = rest.split(maxsplit=6)
            d = {"messages": int(kv[1])}
            if len(kv) >= 4:
                d["last_message_bytes"] = int(kv[3])
            if len(kv) >= 6:
                d["last_message"] = kv[5]
            out["log"][phase] = d
    return out


def run(exe: Path, model: str, unzipped: Path, config: Path, mode: str, cycles: int,
        options=(), trajectory: Path = None, timeout=600) -> tuple:
    """Runs the harness; returns (return code, stdout, parse(stdout))."""
    trajectory = trajectory or MODELS[model][1]
    # The harness builds the resource URI from the folder: an absolute path.
    cmd = [str(exe), str(Path(unzipped).resolve()), str(config), str(trajectory), mode,
           str(cycles), *map(str, options)]
    r = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout)
    return r.returncode, r.stdout + r.stderr, parse(r.stdout)


def load_average() -> str:
    return " ".join(Path("/proc/loadavg").read_text().split()[:3])


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cycles", type=int, default=100_000, help="timed cycles per run")
    ap.add_argument("--warmup", type=int, default=200, help="untimed cycles first")
    ap.add_argument("--runs", type=int, default=2, help="runs per FMU")
    ap.add_argument("--log-cycles", type=int, default=10_000,
                    help="cycles of the logging-cost measurement (0: skip it)")
    ap.add_argument("--cpu", type=int, help="pin the harness to this CPU")
    ap.add_argument("--mlock", action="store_true", help="mlockall(MCL_CURRENT | MCL_FUTURE)")
    ap.add_argument("--fifo", type=int, help="SCHED_FIFO with this priority (needs privilege)")
    ap.add_argument("--models", nargs="+", default=list(MODELS), choices=list(MODELS))
    a = ap.parse_args(argv)
    options = ["--warmup", a.warmup]
    if a.cpu is not None:
        options += ["--cpu", a.cpu]
    if a.mlock:
        options += ["--mlock"]
    if a.fifo is not None:
        options += ["--fifo", a.fifo]

    out_dir = ROOT / "target" / "fmu_cycle"
    exe = build(out_dir)
    now = datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%d %H:%M UTC")
    print(f"fmu_cycle: {now}, {platform.node()}, {os.cpu_count()} CPUs, {platform.platform()}")
    print(f"{a.cycles} timed cycles after {a.warmup} warm-up cycles per run; options: "
          f"{' '.join(map(str, options))}")
    print(f"{'FMU':13} {'run':>3} {'what':8} {'median us':>9} {'p99 us':>8} {'p99.9 us':>8} "
          f"{'max us':>8}  {'1st cycle us':>12}  load before -> after")
    failed = 0
    for model in a.models:
        unzipped, config = prepare(model, out_dir)
        for k in range(1, a.runs + 1):
            before = load_average()
            rc, text, res = run(exe, model, unzipped, config, "time", a.cycles, options)
            after = load_average()
            if rc != 0:
                print(f"{model}: the harness failed ({rc}):\n{text}")
                failed += 1
                continue
            for what in ("cycle", "do_step"):
                t = res["time"][what]
                first = f"{res['time']['first_cycle_us']:12.1f}" if what == "cycle" else " " * 12
                load = f"{before} -> {after}" if what == "cycle" else ""
                print(f"{model:13} {k:3} {what:8} {t['median_us']:9.2f} {t['p99_us']:8.2f} "
                      f"{t['p99_9_us']:8.2f} {t['max_us']:8.2f}  {first}  {load}")
        for line in res["info"]:
            if line.startswith(("pinned", "mlockall", "SCHED_FIFO", "cycle:")):
                print(f"  {model}: {line}")
        if a.log_cycles:
            rc, text, res = run(exe, model, unzipped, config, "log", a.log_cycles, options)
            if rc != 0:
                print(f"{model}: the logging measurement failed ({rc}):\n{text}")
                failed += 1
                continue
            on = res["time"]["warning_logging_on_do_step"]
            off = res["time"]["warning_logging_off_do_step"]
            log_on, heap = res["log"]["warning_logging_on"], res["alloc"]
            print(f"  {model}: logging on: {log_on['messages']} warnings of "
                  f"{log_on['last_message_bytes']} bytes logged in {a.log_cycles} cycles, "
                  f"{heap['warning_logging_on']['total']} heap calls; logging off: "
                  f"{res['log']['warning_logging_off']['messages']} logged, "
                  f"{heap['warning_logging_off']['total']} heap calls")
            if model == "freexo":
                # The controller's warning path skips the tick, so fmi2DoStep is the logging
                # call and little else; the plant's still integrates (tens of µs, whose noise
                # drowns the difference), so its time is not printed.
                print(f"  {model}: an enabled logging call costs +"
                      f"{on['median_us'] - off['median_us']:.2f} us median, +"
                      f"{on['p99_us'] - off['p99_us']:.2f} us p99 (fmi2DoStep on the warning "
                      f"path: {on['median_us']:.2f} / {on['p99_us']:.2f} us logging on, "
                      f"{off['median_us']:.2f} / {off['p99_us']:.2f} us off)")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
