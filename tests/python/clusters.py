"""The loopback clusters of docs/cluster.md ("On a real cluster"), started and run from the page
itself: used by test_clusters.py and scripts/bench_clusters.py, so that neither keeps a variant
of the page's commands.

- :func:`page_blocks` — the page's ``sh cluster-*`` blocks, as written.
- :class:`Cluster` — the ``sh cluster-start`` block's processes (one per line: a Spark master,
  two one-core workers, a Ray head and a second Ray node), each started in its own session and
  stopped by its pid (every process of its session), also when a test fails.
- :func:`run_block` — a recipe block run by bash with the page's variables set, in its own
  session, bounded by a timeout (on expiry every process it started is killed by pid).

The variables the page defines (``WHEEL``, ``STUDY``, ``OUT``, ``MASTER``, ``DASHBOARD``, and for
the cluster ``WORK``, ``SPARK_PORT``, ``SPARK_UI_PORT``, ``RAY_PORT``, ``DASHBOARD_PORT``) are set
in the environment; nothing in a block is rewritten. The environment also holds what the page
says the test sets: ``SPARK_LOCAL_IP=127.0.0.1``, ``RAY_AUTH_TOKEN_PATH`` (a token written here),
and pip's ``PIP_NO_INDEX`` / ``PIP_FIND_LINKS`` (target/wheelhouse: nothing downloads at test
time).
"""
from __future__ import annotations

import os
import re
import secrets
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
PAGE = ROOT / "docs" / "cluster.md"
BIN = Path(os.environ.get("FREEXO_BIN", ROOT / "target" / "release" / "freexo"))
VENV_BIN = ROOT / ".venv" / "bin"
WHEELHOUSE = Path(os.environ.get("FREEXO_WHEELHOUSE", ROOT / "target" / "wheelhouse"))
SHARED = ROOT.parent / "shared" / "datasets"
FENCE = re.compile(r"^```(\S*)[ \t]*(\S*)\s*$")
#: Seconds a cluster process may take to say it is up, and to stop after SIGTERM.
START_TIMEOUT_S, STOP_TIMEOUT_S = 180, 5


def page_blocks(page: Path = PAGE) -> dict:
    """The page's fenced blocks whose info string is ``sh cluster-NAME``: {NAME: text}."""
    blocks, name, body = {}, None, []
    for line in page.read_text(encoding="utf-8").split("\n"):
        m = FENCE.match(line)
        if name is None and m and m.group(1) == "sh" and m.group(2).startswith("cluster-"):
            name, body = m.group(2)[len("cluster-"):], []
        elif name is not None and line.startswith("```"):
            assert name not in blocks, f"{page}: two `sh cluster-{name}` blocks"
            blocks[name], name = "\n".join(body), None
        elif name is not None:
            body.append(line)
    return blocks


def free_ports(n: int) -> list:
    """``n`` distinct TCP ports free on 127.0.0.1 now."""
    socks = []
    for _ in range(n):
        s = socket.socket()
        s.bind(("127.0.0.1", 0))
        socks.append(s)
    ports = [s.getsockname()[1] for s in socks]
    for s in socks:
        s.close()
    return ports


def wheel() -> Path:
    wheels = sorted((ROOT / "target" / "wheels").glob("freexo-*.whl"))
    assert wheels, "no target/wheels/freexo-*.whl: run scripts/setup.sh"
    return wheels[-1]


def base_env(work: Path) -> dict:
    """The environment of every cluster process and recipe: the venv first on PATH (as the
    docs check has it), Spark on loopback, Ray's token, pip offline from the wheelhouse."""
    env = dict(os.environ)
    env["PATH"] = os.pathsep.join([str(BIN.parent), str(VENV_BIN), env.get("PATH", "")])
    env.pop("PYSPARK_PYTHON", None)
    env.pop("PYSPARK_DRIVER_PYTHON", None)
    env.pop("RAY_ADDRESS", None)
    token = work / "ray-token"
    if not token.exists():
        token.write_text(secrets.token_hex(32))
        token.chmod(0o600)
    env.update(
        SPARK_LOCAL_IP="127.0.0.1",
        RAY_AUTH_TOKEN_PATH=str(token),
        PIP_NO_INDEX="1",
        PIP_FIND_LINKS=str(WHEELHOUSE),
        PIP_DISABLE_PIP_VERSION_CHECK="1",
    )
    return env


def session_pids(sid: int) -> list:
    """The pids of the processes of session ``sid`` (a process started with
    ``start_new_session`` and everything it started that did not leave its session)."""
    pids = []
    for d in Path("/proc").iterdir():
        if not d.name.isdigit():
            continue
        try:
            stat = (d / "stat").read_text()
        except OSError:
            continue
        fields = stat[stat.rindex(")") + 2:].split()
        if int(fields[3]) == sid and fields[0] not in "ZX":  # state ppid pgrp session; not dead
            pids.append(int(d.name))
    return pids


def stop_session(proc: subprocess.Popen, timeout_s: float = STOP_TIMEOUT_S) -> None:
    """SIGTERM to ``proc``, then SIGKILL to every process left in its session after
    ``timeout_s`` (each by its pid)."""
    if proc.poll() is None:
        proc.send_signal(signal.SIGTERM)
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        if proc.poll() is not None and not session_pids(proc.pid):
            return
        time.sleep(0.5)
    for pid in session_pids(proc.pid):
        try:
            os.kill(pid, signal.SIGKILL)
        except ProcessLookupError:
            pass
    proc.wait(timeout=10)


def cpu_ticks(pid: int) -> int:
    """utime + stime of ``pid`` in clock ticks (0 when it is gone)."""
    try:
        stat = Path(f"/proc/{pid}/stat").read_text()
    except OSError:
        return 0
    fields = stat[stat.rindex(")") + 2:].split()
    return int(fields[11]) + int(fields[12])


def cmdline(pid: int) -> str:
    try:
        return Path(f"/proc/{pid}/cmdline").read_bytes().replace(b"\0", b" ").decode()
    except OSError:
        return ""


def parent(pid: int) -> int:
    try:
        stat = Path(f"/proc/{pid}/stat").read_text()
    except OSError:
        return 0
    return int(stat[stat.rindex(")") + 2:].split()[1])


class Cluster:
    """The ``sh cluster-start`` block's processes on this machine, in a fresh work folder.

    Each line of the block is one process, started with bash in its own session, in order;
    a ``ray start`` line waits until that node says it is up, and after the last line the
    Spark master must have registered both workers. :meth:`stop` ends them all by pid, in
    reverse order (a finalizer calls it, so a failing test stops them too)."""

    def __init__(self, block: str):
        self.work = Path(tempfile.mkdtemp(prefix="fxc"))  # short: Ray's socket paths
        ports = free_ports(4)
        self.vars = {
            "WORK": str(self.work),
            "SPARK_PORT": str(ports[0]),
            "SPARK_UI_PORT": str(ports[1]),
            "RAY_PORT": str(ports[2]),
            "DASHBOARD_PORT": str(ports[3]),
        }
        self.vars["MASTER"] = f"spark://127.0.0.1:{ports[0]}"
        self.vars["DASHBOARD"] = f"http://127.0.0.1:{ports[3]}"
        self.env = {**base_env(self.work), **self.vars}
        self.lines = [
            l for l in block.replace("\\\n", " ").split("\n") if l.strip() and not l.lstrip().startswith("#")
        ]
        self.procs: list = []
        self.logs: list = []
        self.started_s = None

    def start(self) -> "Cluster":
        t0 = time.monotonic()
        for i, line in enumerate(self.lines):
            log = self.work / f"process-{i}.log"
            self.logs.append(log)
            with open(log, "wb") as f:
                p = subprocess.Popen(
                    ["bash", "-euo", "pipefail", "-c", f"exec {line}"],
                    cwd=self.work, env=self.env, stdout=f, stderr=subprocess.STDOUT,
                    stdin=subprocess.DEVNULL, start_new_session=True,
                )
            self.procs.append(p)
            if line.split()[:2] == ["ray", "start"]:
                self._wait(log, p, "Ray runtime started")
        i = next(i for i, line in enumerate(self.lines) if "deploy.master.Master" in line)
        self._wait(self.logs[i], self.procs[i], "Registering worker", count=self.workers())
        self.started_s = time.monotonic() - t0
        return self

    def workers(self) -> int:
        return sum("deploy.worker.Worker" in line for line in self.lines)

    def _wait(self, log: Path, proc: subprocess.Popen, text: str, count: int = 1) -> None:
        deadline = time.monotonic() + START_TIMEOUT_S
        while time.monotonic() < deadline:
            if log.read_text(errors="replace").count(text) >= count:
                return
            if proc.poll() is not None:
                break
            time.sleep(0.5)
        raise RuntimeError(
            f"{log}: no {count} x {text!r} within {START_TIMEOUT_S} s "
            f"(exit {proc.poll()}):\n{log.read_text(errors='replace')[-3000:]}"
        )

    def pids(self) -> list:
        """Every pid of every session the cluster started."""
        return [pid for p in self.procs for pid in session_pids(p.pid)]

    def stop(self) -> list:
        """SIGTERM to every line's process (last first), then, after at most
        STOP_TIMEOUT_S, SIGKILL to whatever is left in their sessions, each by its pid.
        Returns the (pid, command line) of the processes that had to be killed."""
        for p in reversed(self.procs):
            if p.poll() is None:
                p.send_signal(signal.SIGTERM)
        deadline = time.monotonic() + STOP_TIMEOUT_S
        while time.monotonic() < deadline and (
            any(p.poll() is None for p in self.procs) or self.pids()
        ):
            time.sleep(0.5)
        killed = [(pid, cmdline(pid)) for pid in self.pids()]
        for pid, _ in killed:
            try:
                os.kill(pid, signal.SIGKILL)
            except ProcessLookupError:
                pass
        for p in self.procs:
            p.wait(timeout=10)
        deadline = time.monotonic() + 10
        while self.pids() and time.monotonic() < deadline:  # SIGKILL is not instant
            time.sleep(0.2)
        leftover = self.pids()
        shutil.rmtree(self.work, ignore_errors=True)
        assert not leftover, f"cluster processes still running: {leftover}"
        return killed


class Run:
    """What :func:`run_block` returns: exit code, output, wall time."""

    def __init__(self, returncode, stdout, stderr, seconds):
        self.returncode, self.stdout, self.stderr, self.seconds = returncode, stdout, stderr, seconds

    def __repr__(self):
        return (f"exit {self.returncode} after {self.seconds:.1f} s\n--- stdout\n{self.stdout[-4000:]}"
                f"\n--- stderr\n{self.stderr[-6000:]}")


def start_block(text: str, env: dict, cwd: Path) -> subprocess.Popen:
    """``text`` run by ``bash -euo pipefail`` in ``cwd`` with ``env``, in its own session."""
    return subprocess.Popen(
        ["bash", "-euo", "pipefail", "-c", text], cwd=cwd, env=env, stdout=subprocess.PIPE,
        stderr=subprocess.PIPE, stdin=subprocess.DEVNULL, text=True, start_new_session=True,
    )


def finish_block(p: subprocess.Popen, t0: float, timeout_s: float) -> Run:
    """Waits for :func:`start_block`'s process at most ``timeout_s``; on expiry kills every
    process of its session (by pid) and raises."""
    try:
        out, err = p.communicate(timeout=timeout_s)
    except subprocess.TimeoutExpired:
        for pid in session_pids(p.pid):
            os.kill(pid, signal.SIGKILL)
        out, err = p.communicate()
        raise AssertionError(f"timed out after {timeout_s} s:\n{Run(None, out, err, timeout_s)!r}")
    finally:
        for pid in session_pids(p.pid):  # nothing a recipe started outlives it
            os.kill(pid, signal.SIGKILL)
    return Run(p.returncode, out, err, time.monotonic() - t0)


def run_block(text: str, env: dict, cwd: Path, timeout_s: float = 600) -> Run:
    """:func:`start_block` then :func:`finish_block`."""
    t0 = time.monotonic()
    return finish_block(start_block(text, env, cwd), t0, timeout_s)


def study(root: Path, seeds=(1, 2, 3)) -> Path:
    """The test study: ../shared/datasets/real and adl read in place (symlinks, nothing
    copied) and `freexo synth --seed k` (C3D and Nexus CSV) generated under ``root``: 54 real
    files (2 of them malformed) + 20 per seed. A local folder every worker sees."""
    s = root / "study"
    s.mkdir(parents=True)
    for name in ("real", "adl"):
        (s / name).symlink_to(SHARED / name)
    for k in seeds:
        tmp = root / f"synth{k}"
        subprocess.run([str(BIN), "synth", "--seed", str(k), "-o", str(tmp)], check=True,
                       capture_output=True)
        dest = s / "synth" / f"seed{k}"
        dest.mkdir(parents=True)
        for fmt in ("c3d", "nexus_csv"):
            shutil.move(str(tmp / fmt), str(dest / fmt))
        shutil.rmtree(tmp)
    return s


def recipe_env(cluster: Cluster, study_dir: Path, out: Path) -> dict:
    """The page's variables for a recipe: the cluster's, ``WHEEL``, ``STUDY``, ``OUT``."""
    return {**cluster.env, "WHEEL": str(wheel()), "STUDY": str(study_dir), "OUT": str(out)}


def kill_busy(pids, match, deadline_s: float, sample_s: float = 0.3):
    """SIGKILLs the first process among ``pids()`` whose command line satisfies ``match`` and
    that is running (its CPU time grew over ``sample_s``), polling until ``deadline_s``
    (monotonic). Returns (pid, command line, monotonic time of the kill) or None."""
    while time.monotonic() < deadline_s:
        candidates = [p for p in pids() if match(p, cmdline(p))]
        before = {p: cpu_ticks(p) for p in candidates}
        time.sleep(sample_s)
        for p in candidates:
            if cpu_ticks(p) > before[p]:
                line = cmdline(p)
                os.kill(p, signal.SIGKILL)
                return p, line, time.monotonic()
    return None


def spark_python_worker(pid: int, line: str) -> bool:
    """A Python worker of a Spark executor: forked by its ``pyspark.daemon``."""
    return "pyspark.daemon" in cmdline(parent(pid)) and "pyspark.daemon" in line


def ray_conversion_task(pid: int, line: str) -> bool:
    """The Ray worker process running freexo's fused conversion operator."""
    return line.startswith("ray::ReadBinary->Write")


def last_command(block: str) -> str:
    """The last command of a block (its continuation lines joined)."""
    cmds, cur = [], []
    for line in block.split("\n"):
        if not line.strip() or line.lstrip().startswith("#"):
            continue
        cur.append(line)
        if not line.rstrip().endswith("\\"):
            cmds.append("\n".join(cur))
            cur = []
    return cmds[-1]


if __name__ == "__main__":
    print("\n\n".join(f"[{k}]\n{v}" for k, v in page_blocks().items()), file=sys.stderr)
