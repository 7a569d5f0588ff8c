"""The win64 binary of the packed FMUs, checked on Linux: its import and export tables, and a C
importer (tests/c_importer/fmu_check.c) that loads it under Wine and runs the replay, misuse
and state checks of test_fmu.py. The same importer source built for Linux loads the linux64
binary of the same FMU, and the two platforms' θ are compared on the same inputs; the Linux
importer's θ are in turn checked against fmpy stepping the linux64 binary. Both FMUs are
checked (`[freexo]`, the controller, and `[freexo_plant]`, the plant: the same shared library
under the two model identifiers, asserted byte-identical below).

Needs `x86_64-w64-mingw32-gcc` (+ objdump) and `wine` (scripts/setup.sh installs them) and an
FMU with binaries/win64 (`cargo xtask fmu`). Without them the tests skip and say why, except
with CI=true, where they fail. Wine runs quietly in its own prefix, target/wine/prefix
(WINEDEBUG=-all; created once with `wineboot -i`, timed; Mono and Gecko disabled, so nothing is
downloaded or prompted for; no display). Its wineserver is stopped when the session ends.

Wine 8 (Debian 12) has no bcryptprimitives.dll, whose ProcessPrng Rust's std calls; when the
prefix lacks it, a test-only shim (tests/c_importer/bcryptprimitives_shim.c) is built beside
the importer. It is never packed into the FMU (asserted below).
"""

import os
import sys
import shutil
import subprocess
import time
import zipfile
from pathlib import Path

import numpy as np
import pytest
from fmpy import read_model_description, supported_platforms
from fmpy.fmi2 import FMU2Slave

from conftest import FMU, INPUTS, PLANT_FMU, PLANT_INPUTS, PLANT_MEASURED, ROOT, THETAS

CI = os.environ.get("CI") in ("true", "1")
SRC = ROOT / "tests" / "c_importer"
WINE_PREFIX = ROOT / "target" / "wine" / "prefix"
TRAJECTORY = FMU.parent / "adl_wrist.csv"
MINGW_GCC = "x86_64-w64-mingw32-gcc"
MINGW_OBJDUMP = "x86_64-w64-mingw32-objdump"
WIN64_DLL = "binaries/win64/freexo.dll"
LINUX64_SO = "binaries/linux64/freexo.so"
# model identifier -> (FMU, input CSV, inputs, the 7 outputs the importer writes per step).
MODELS = {
    "freexo": (FMU, TRAJECTORY, INPUTS, THETAS),
    "freexo_plant": (PLANT_FMU, FMU.parent / "adl_theta.csv", PLANT_INPUTS, PLANT_MEASURED),
}
# θ of the two platforms on the same inputs: the C libraries' sin/cos may differ in the last
# bit, so the bound is not 0.
THETA_TOL_RAD = 1e-9
# What fmu_check.c runs, in order (it prints PASS/FAIL per name).
CHECKS = [
    "exports",
    "replay_2000_steps",
    "do_step_before_initialisation_is_an_error",
    "step_size_must_be_a_multiple_of_1ms",
    "communication_point_must_match_instance_time",
    "unknown_value_reference_and_setting_an_output_are_errors",
    "nan_and_non_unit_quaternion_hold_last_output_with_warning",
    "disabled_holds_outputs",
    "non_finite_command_holds_the_last_one_with_warning",
    "wrong_guid_and_null_resource_location_fail_instantiation",
    "resource_uri_forms",
    "logger_is_called_with_percent_s_and_own_name",
    "set_debug_logging_accepts_declared_categories_only",
    "get_set_fmu_state_reproduces_outputs",
    "serialized_state_restores_into_a_fresh_instance",
    "reset_returns_to_just_instantiated",
    "two_instances_do_not_interfere",
    "instances_in_threads_are_independent",
    "missing_resource_file_fails_initialisation_naming_it",
    "multi_tick_step_equals_single_ticks_with_held_input",
]
# The checks of one model only (the importer prints SKIP for them on the other).
ONLY = {
    "freexo": {
        "nan_and_non_unit_quaternion_hold_last_output_with_warning", "disabled_holds_outputs",
    },
    "freexo_plant": {"non_finite_command_holds_the_last_one_with_warning"},
}
CHECKS_OF = {
    model: [c for c in CHECKS if not any(c in only for m, only in ONLY.items() if m != model)]
    for model in MODELS
}
# Windows' own DLLs (and the API sets that map onto them); anything else, in particular the
# mingw runtime (libgcc_s_seh-1.dll, libwinpthread-1.dll, libstdc++-6.dll), fails the test.
SYSTEM_DLLS = {
    "kernel32.dll", "ntdll.dll", "msvcrt.dll", "ucrtbase.dll", "advapi32.dll", "bcrypt.dll",
    "bcryptprimitives.dll", "userenv.dll", "ws2_32.dll", "user32.dll", "shell32.dll",
    "ole32.dll", "oleaut32.dll", "secur32.dll", "crypt32.dll", "synchronization.dll",
}
MINGW_RUNTIME = {"libgcc_s_seh-1.dll", "libwinpthread-1.dll", "libstdc++-6.dll"}
# The FMI 2.0 co-simulation API (fmi2Functions.h): every one is exported.
FMI2_FUNCTIONS = {
    "fmi2GetTypesPlatform", "fmi2GetVersion", "fmi2SetDebugLogging", "fmi2Instantiate",
    "fmi2FreeInstance", "fmi2SetupExperiment", "fmi2EnterInitializationMode",
    "fmi2ExitInitializationMode", "fmi2Terminate", "fmi2Reset", "fmi2GetReal",
    "fmi2GetInteger", "fmi2GetBoolean", "fmi2GetString", "fmi2SetReal", "fmi2SetInteger",
    "fmi2SetBoolean", "fmi2SetString", "fmi2GetFMUstate", "fmi2SetFMUstate",
    "fmi2FreeFMUstate", "fmi2SerializedFMUstateSize", "fmi2SerializeFMUstate",
    "fmi2DeSerializeFMUstate", "fmi2GetDirectionalDerivative", "fmi2SetRealInputDerivatives",
    "fmi2GetRealOutputDerivatives", "fmi2DoStep", "fmi2CancelStep", "fmi2GetStatus",
    "fmi2GetRealStatus", "fmi2GetIntegerStatus", "fmi2GetBooleanStatus", "fmi2GetStringStatus",
}


def need(ok, why):
    """Skips (locally) or fails (CI=true) when a prerequisite is missing."""
    if not ok:
        if CI:
            pytest.fail(f"{why} (CI=true requires the win64 tests)")
        pytest.skip(why)


def entries(path=FMU):
    assert path.exists(), f"{path} is missing: run `cargo xtask fmu` first (scripts/test.sh does)"
    with zipfile.ZipFile(path) as z:
        return z.namelist()


def need_win64(model="freexo"):
    path = MODELS[model][0]
    dll = f"binaries/win64/{model}.dll"
    need(dll in entries(path), f"{path} has no {dll}: `cargo xtask fmu` said why")


def tool(name):
    path = shutil.which(name)
    need(path, f"`{name}` not found: run `bash scripts/setup.sh`")
    return path


def sh(args, timeout=600, **kw):
    r = subprocess.run([str(a) for a in args], capture_output=True, text=True, timeout=timeout, **kw)
    assert r.returncode == 0, f"{' '.join(map(str, args))} failed ({r.returncode}):\n{r.stdout}\n{r.stderr}"
    return r.stdout


# ------------------------------------------------------------------------- the archive --

@pytest.mark.parametrize("model", MODELS)
def test_fmu_carries_linux64_and_win64(model):
    path = MODELS[model][0]
    names = entries(path)
    assert f"binaries/linux64/{model}.so" in names, names
    need_win64(model)
    platforms = supported_platforms(str(path))
    print(f"platforms: {platforms}")
    assert {"linux64", "win64"} <= set(platforms), platforms


def test_both_fmus_carry_the_same_shared_library():
    """One cdylib serves both models: the plant FMU's binaries are the controller's, renamed."""
    need_win64("freexo")
    need_win64("freexo_plant")
    with zipfile.ZipFile(FMU) as a, zipfile.ZipFile(PLANT_FMU) as b:
        for folder, ext in (("linux64", "so"), ("win64", "dll")):
            x = a.read(f"binaries/{folder}/freexo.{ext}")
            y = b.read(f"binaries/{folder}/freexo_plant.{ext}")
            assert x == y, f"{folder}: the two FMUs carry different binaries"


@pytest.mark.parametrize("model", MODELS)
def test_fmpy_cli_validates_and_lists_both_platforms(model):
    path = MODELS[model][0]
    need_win64(model)
    fmpy = Path(sys.executable).with_name("fmpy")
    assert fmpy.exists(), f"{fmpy} missing (tests/requirements.txt installs fmpy)"
    assert "No problems found" in sh([fmpy, "validate", path])
    info = sh([fmpy, "info", path])
    line = next((l for l in info.splitlines() if l.strip().startswith("Platforms")), "")
    print(line.strip())
    assert {"linux64", "win64"} <= {p.strip() for p in line.split(None, 1)[-1].split(",")}, info


@pytest.mark.parametrize("model", MODELS)
def test_test_only_shim_is_not_in_the_fmu(model):
    names = entries(MODELS[model][0])
    assert not [n for n in names if "bcryptprimitives" in n.lower()], names
    binaries = sorted(n for n in names if n.startswith("binaries/") and not n.endswith("/"))
    assert set(binaries) <= {f"binaries/linux64/{model}.so", f"binaries/win64/{model}.dll"}, binaries


@pytest.fixture(scope="session")
def win64_dll(tmp_path_factory):
    need_win64()
    d = tmp_path_factory.mktemp("dll")
    with zipfile.ZipFile(FMU) as z:
        z.extract(WIN64_DLL, d)
    return d / WIN64_DLL


@pytest.fixture(scope="session")
def pe_tables(win64_dll):
    return sh([tool(MINGW_OBJDUMP), "-p", win64_dll])


def test_win64_dll_imports_only_system_dlls(pe_tables):
    imported = sorted({
        line.split("DLL Name:")[1].strip().lower()
        for line in pe_tables.splitlines()
        if "DLL Name:" in line
    })
    print(f"win64 imports: {imported}")
    assert imported, "objdump found no import table"
    assert not set(imported) & MINGW_RUNTIME, f"mingw runtime DLLs imported: {imported}"
    others = [d for d in imported if d not in SYSTEM_DLLS and not d.startswith("api-ms-win-")]
    assert not others, f"non-system DLLs imported: {others}"


def test_win64_dll_exports_every_fmi2_function(pe_tables):
    # The export table section: "[Ordinal/Name Pointer] Table" lines "\t[   0] fmi2…".
    section = pe_tables.split("[Ordinal/Name Pointer] Table", 1)
    assert len(section) == 2, "objdump found no export name table"
    names = {
        line.split("]", 1)[1].strip()
        for line in section[1].splitlines()
        if line.strip().startswith("[") and "]" in line
    }
    fmi2 = {n for n in names if n.startswith("fmi2")}
    assert len(FMI2_FUNCTIONS) == 34
    assert fmi2 == FMI2_FUNCTIONS, (
        f"missing {sorted(FMI2_FUNCTIONS - fmi2)}, unexpected {sorted(fmi2 - FMI2_FUNCTIONS)}"
    )


# ------------------------------------------------------------- the importer, both sides --

_UNZIPPED = {}


def unzipped_of(model, tmp_path_factory):
    """The packed FMU of `model` extracted into a folder whose name has a space
    (percent-encoded URIs), once per session."""
    if model not in _UNZIPPED:
        need_win64(model)
        d = tmp_path_factory.mktemp(f"wine-{model}") / "fmu dir"
        with zipfile.ZipFile(MODELS[model][0]) as z:
            z.extractall(d)
        _UNZIPPED[model] = d
    return _UNZIPPED[model]


def config_of(model, unzipped):
    """`model`, `guid` and `vr <name> <value reference>` lines for fmu_check.c."""
    md = read_model_description(str(MODELS[model][0]))
    lines = [f"model {model}", f"guid {md.guid}"] + [
        f"vr {v.name} {v.valueReference}" for v in md.modelVariables
    ]
    path = unzipped.parent / "fmu_check.cfg"
    path.write_text("\n".join(lines) + "\n")
    return path


CFLAGS = ["-std=c11", "-O2", "-Wall", "-Wextra", "-Werror"]


@pytest.fixture(scope="session")
def importers(tmp_path_factory):
    """The importer for Linux (cc) and for Windows (mingw, static C runtime), built from the one
    source, plus the ProcessPrng shim when the Wine prefix needs it (wine_env)."""
    need_win64()
    out = tmp_path_factory.mktemp("importers") / "bin"
    out.mkdir()
    sh([tool("cc"), *CFLAGS, "-pthread", "-o", out / "fmu_check", SRC / "fmu_check.c", "-ldl",
        "-lm"])
    sh([tool(MINGW_GCC), *CFLAGS, "-static", "-o", out / "fmu_check.exe", SRC / "fmu_check.c"])
    return out


@pytest.fixture(scope="session")
def wine_env(importers):
    """Environment for a quiet, non-interactive Wine in target/wine/prefix (made once), and
    whether the test-only ProcessPrng shim was put beside the importer (the prefix lacks
    bcryptprimitives.dll, as Wine 8 does). Stops the prefix's wineserver at the end."""
    wine = tool("wine")
    wineserver = tool("wineserver")
    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY")}
    env.update(
        WINEPREFIX=str(WINE_PREFIX),
        WINEDEBUG="-all",
        WINEARCH="win64",
        WINEDLLOVERRIDES="mscoree,mshtml=",  # no Mono / Gecko: nothing to download or prompt for
    )
    if not (WINE_PREFIX / "system.reg").exists():
        WINE_PREFIX.parent.mkdir(parents=True, exist_ok=True)
        t = time.perf_counter()
        sh([wine, "wineboot", "-i"], env=env)
        sh([wineserver, "-w"], env=env)
        print(f"wineboot -i (new prefix {WINE_PREFIX}): {time.perf_counter() - t:.1f} s")
    # windows_path() relies on drive Z: being the Linux root, as in every new prefix.
    z = WINE_PREFIX / "dosdevices" / "z:"
    assert z.is_symlink() and os.readlink(z) == "/", f"{z} is not a link to /"
    system32 = WINE_PREFIX / "drive_c" / "windows" / "system32"
    shim = not (system32 / "bcryptprimitives.dll").exists()
    if shim:
        sh([tool(MINGW_GCC), *CFLAGS, "-shared", "-o", importers / "bcryptprimitives.dll",
            SRC / "bcryptprimitives_shim.c", "-lbcrypt"])
    yield wine, env, shim
    subprocess.run([wineserver, "-k"], env=env, capture_output=True, timeout=60)


def parse(stdout):
    results = {}
    for line in stdout.splitlines():
        if line.startswith("SKIP "):
            continue
        if line.startswith("PASS "):
            results[line[5:].strip()] = None
        elif line.startswith("FAIL "):
            name, _, why = line[5:].partition(": ")
            results[name] = why
    return results


def run_importer(cmd, unzipped_arg, config, trajectory, theta, **kw):
    t = time.perf_counter()
    r = subprocess.run(
        [*cmd, unzipped_arg, str(config), str(trajectory), str(theta)],
        capture_output=True, text=True, timeout=600, **kw,
    )
    seconds = time.perf_counter() - t
    assert "SETUP" not in r.stdout, f"{cmd}: set-up failed:\n{r.stdout}\n{r.stderr}"
    return parse(r.stdout), r, seconds


def windows_path(p):
    """The path Wine sees for a Linux path (drive Z: is the root in a fresh prefix)."""
    return "Z:" + str(p).replace("/", "\\")


@pytest.fixture(scope="session")
def runs(importers, wine_env, tmp_path_factory):
    """{model: {platform: (results by check, completed process, seconds, θ table)}}."""
    wine, env, _ = wine_env
    out = {}
    for model, (_, trajectory, _, _) in MODELS.items():
        assert trajectory.exists(), f"{trajectory} is missing: `cargo xtask fmu` writes it"
        unzipped = unzipped_of(model, tmp_path_factory)
        config = config_of(model, unzipped)
        out[model] = {}
        for platform, cmd, arg, kw in [
            ("linux64", [str(importers / "fmu_check")], str(unzipped), {}),
            ("win64", [wine, str(importers / "fmu_check.exe")], windows_path(unzipped),
             {"env": env}),
        ]:
            theta = unzipped.parent / f"theta_{platform}.csv"
            results, proc, seconds = run_importer(cmd, arg, config, trajectory, theta, **kw)
            table = np.genfromtxt(theta, delimiter=",", names=True) if theta.exists() else None
            out[model][platform] = (results, proc, seconds, table)
            print(f"{model} {platform}: {len(results)} checks in {seconds:.2f} s")
    return out


@pytest.mark.parametrize("platform", ["linux64", "win64"])
@pytest.mark.parametrize("model", MODELS)
def test_importer_runs_every_check(runs, model, platform):
    results, proc, _, _ = runs[model][platform]
    assert list(results) == CHECKS_OF[model], f"{model} {platform}:\n{proc.stdout}\n{proc.stderr}"
    assert proc.returncode == sum(w is not None for w in results.values()), proc.stdout


@pytest.mark.parametrize("check", CHECKS)
@pytest.mark.parametrize("platform", ["linux64", "win64"])
@pytest.mark.parametrize("model", MODELS)
def test_importer_check_passes(runs, model, platform, check):
    if check not in CHECKS_OF[model]:
        pytest.skip(f"{check} is a check of the other model")
    results, proc, _, _ = runs[model][platform]
    assert check in results, f"{model} {platform}: {check} did not run:\n{proc.stdout}\n{proc.stderr}"
    assert results[check] is None, f"{model} {platform}: {check}: {results[check]}"


def test_without_the_shim_wine_cannot_load_the_dll(runs, importers, wine_env, tmp_path_factory):
    """Why the shim exists: in a prefix without bcryptprimitives.dll the DLL does not load."""
    wine, env, shim = wine_env
    if not shim:
        pytest.skip("this Wine prefix has bcryptprimitives.dll: no shim was needed")
    unzipped = unzipped_of("freexo", tmp_path_factory)
    config = unzipped.parent / "fmu_check.cfg"
    bare = importers.parent / "bin-no-shim"
    bare.mkdir(exist_ok=True)
    shutil.copy2(importers / "fmu_check.exe", bare / "fmu_check.exe")
    r = subprocess.run(
        [wine, str(bare / "fmu_check.exe"), windows_path(unzipped), str(config), str(TRAJECTORY),
         str(bare / "theta.csv")],
        capture_output=True, text=True, timeout=600, env=env,
    )
    print(r.stdout.strip().splitlines()[-1] if r.stdout.strip() else r.stderr[-300:])
    assert "SETUP LoadLibrary" in r.stdout and r.returncode == 2, f"{r.stdout}\n{r.stderr}"


@pytest.mark.parametrize("model", MODELS)
def test_linux_importer_theta_equal_fmpy_on_linux64(runs, model, tmp_path_factory):
    """The reference side of the platform comparison: the C importer drives the linux64 binary
    exactly as fmpy does (same inputs, same steps, same θ)."""
    path, trajectory, inputs, thetas = MODELS[model]
    table = runs[model]["linux64"][3]
    assert table is not None and len(table) == 2000
    md = read_model_description(str(path))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    traj = np.genfromtxt(trajectory, delimiter=",", names=True)
    s = FMU2Slave(guid=md.guid, unzipDirectory=str(unzipped_of(model, tmp_path_factory)),
                  modelIdentifier=model, instanceName="fmpy")
    s.instantiate()
    s.setupExperiment(startTime=0.0)
    s.enterInitializationMode()
    s.exitInitializationMode()
    theta = np.empty((2000, 7))
    for k in range(2000):
        s.setReal([vr[n] for n in inputs], [float(traj[n][k]) for n in inputs])
        s.doStep(k * 0.001, 0.001)
        theta[k] = s.getReal([vr[n] for n in thetas])
    s.terminate()
    s.freeInstance()
    c = np.column_stack([table[n] for n in THETAS])
    print(f"{model}: max |θ_C importer − θ_fmpy| on linux64 = {float(np.abs(c - theta).max()):.3e} rad")
    assert np.array_equal(c, theta)


@pytest.mark.parametrize("model", MODELS)
def test_theta_win64_equals_linux64_on_the_same_inputs(runs, model):
    tables = {p: runs[model][p][3] for p in ("linux64", "win64")}
    for p, t in tables.items():
        assert t is not None and len(t) == 2000, f"{model} {p}: no θ table of 2000 steps"
    a = np.column_stack([tables["linux64"][n] for n in THETAS])
    b = np.column_stack([tables["win64"][n] for n in THETAS])
    assert np.all(np.isfinite(a)) and np.all(np.isfinite(b))
    diff = np.abs(a - b)
    worst = float(diff.max())
    print(
        f"{model}: max |θ_win64 − θ_linux64| = {worst:.3e} rad over {a.shape[0]} steps × 7 joints "
        f"({int(np.count_nonzero(diff))} values differ at all); statuses equal: "
        f"{bool(np.array_equal(tables['linux64']['status'], tables['win64']['status']))}"
    )
    assert worst <= THETA_TOL_RAD, f"θ differ by {worst:.3e} rad > {THETA_TOL_RAD}"
    # The replay moved: a constant θ would make the comparison empty.
    assert float(np.ptp(a, axis=0).max()) > 0.1


def test_the_input_trajectory_has_the_fmu_input_columns():
    assert TRAJECTORY.exists(), f"{TRAJECTORY} is missing: `cargo xtask fmu` writes it"
    header = TRAJECTORY.read_text().split("\n", 1)[0].split(",")
    assert header == ["time", *INPUTS], header
