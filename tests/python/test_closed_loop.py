"""The closed loop of issue 15 (docs/closed-loop.md): the system files scripts/closed_loop.py
writes, and the loop of the packed FMUs under its three masters.

On stand-in FMUs (a modelDescription.xml with the two FMUs' variable names): the SSP passes
fmpy's schema check, fmpy reads back the loop's connections and the bound, typed parameter set,
bad parameters are refused by name, and the container FMU carries the two components, the 14
connections and the parameters. On the packed FMUs (target/fmu/freexo_closed_loop.ssp and .fmu,
which `cargo xtask fmu` builds), 10 s of the synthetic ADL trajectory at 1 ms: every step OK and
every output finite; the wrist and girdle tracking errors (from `freexo tracking`) bounded by the
servo's bandwidth where the servo is linear; the ideal plant under the sequential master equal
to the open-loop FMU; noise and a torque limit degrading tracking without a NaN; the SSP runner
equal to the container one step later. Run with -s to see the figures and the wall times.
"""
import sys
import zipfile
from pathlib import Path

import pytest
from fmpy.ssp.ssd import get_connections, read_ssd

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "scripts"))
import closed_loop as cl  # noqa: E402

J = range(1, 8)
CONTROLLER = ([(n, "Real") for n in cl.TARGETS] + [(f"measured_theta_{i}", "Real") for i in J]
              + [(f"theta_{i}", "Real") for i in J]
              + [("phi_ed", "Real"), ("phi_pr", "Real"),
                 ("position_error", "Real"), ("orientation_error", "Real"),
                 ("use_measured_theta", "Boolean")])
PLANT = ([(f"theta_cmd_{i}", "Real") for i in J] + [(f"measured_theta_{i}", "Real") for i in J]
         + [(f"torque_{i}", "Real") for i in J]
         + [("bandwidth_hz", "Real"), ("seed", "Integer"), ("ideal", "Boolean")])


INPUTS = {*cl.TARGETS, *(f"measured_theta_{i}" for i in J), *(f"theta_cmd_{i}" for i in J)}
PARAMS = {"use_measured_theta", "bandwidth_hz", "seed", "ideal"}
START = {"Real": "0.5", "Integer": "0", "Boolean": "false"}


def stand_in(path, variables):
    """An FMI 2 co-simulation FMU with only a (schema-valid) modelDescription.xml."""
    rows, outputs = [], []
    for k, (n, t) in enumerate(variables):
        if n in INPUTS or n in PARAMS:
            kind = 'causality="input" variability="continuous"' if n in INPUTS else \
                'causality="parameter" variability="fixed"'
            rows.append(f'<ScalarVariable name="{n}" valueReference="{k}" {kind}>'
                        f'<{t} start="{START[t]}"/></ScalarVariable>')
        else:
            rows.append(f'<ScalarVariable name="{n}" valueReference="{k}" causality="output" '
                        f'variability="continuous" initial="calculated"><{t}/></ScalarVariable>')
            outputs.append(f'<Unknown index="{k + 1}"/>')
    with zipfile.ZipFile(path, "w") as z:
        z.writestr("modelDescription.xml", (
            f'<?xml version="1.0"?><fmiModelDescription fmiVersion="2.0" modelName="{path.stem}" '
            f'guid="{{{path.stem}-0000}}"><CoSimulation modelIdentifier="{path.stem}"/>'
            f'<ModelVariables>{"".join(rows)}</ModelVariables><ModelStructure><Outputs>'
            f'{"".join(outputs)}</Outputs><InitialUnknowns>{"".join(outputs)}</InitialUnknowns>'
            '</ModelStructure></fmiModelDescription>'))
    return path


@pytest.fixture
def fmus(tmp_path):
    return stand_in(tmp_path / "c.fmu", CONTROLLER), stand_in(tmp_path / "p.fmu", PLANT)


def test_ssp_is_valid_and_wires_the_loop(fmus, tmp_path):
    ssp = cl.write_ssp(*fmus, tmp_path / "loop.ssp",
                       cl.parse_set(["plant.bandwidth_hz=5", "plant.seed=3", "plant.ideal=true"]))
    ssd = read_ssd(str(ssp), validate=True)  # raises on a schema violation
    wires = {(c.startElement, c.startConnector, c.endElement, c.endConnector)
             for c in ssd.system.connections}
    for i in J:
        assert ("controller", f"theta_{i}", "plant", f"theta_cmd_{i}") in wires
        assert ("plant", f"measured_theta_{i}", "controller", f"measured_theta_{i}") in wires
    for n in cl.TARGETS:
        assert (None, n, "controller", n) in wires
    assert len(get_connections(ssd.system)) == len(cl.TARGETS) + 14 + len(cl.OUTPUTS)
    params = {(p.name, p.type, p.value) for p in cl.parameter_set(ssp).parameters}
    assert params == {("controller.use_measured_theta", "Boolean", "true"),
                      ("plant.bandwidth_hz", "Real", "5.0"), ("plant.seed", "Integer", "3"),
                      ("plant.ideal", "Boolean", "true")}
    with zipfile.ZipFile(ssp) as z:
        assert set(z.namelist()) == {"SystemStructure.ssd", *cl.SOURCES.values()}


@pytest.mark.parametrize("bad, says", [
    ("plant.nope=1", "no variable 'nope' in component 'plant'"),
    ("plant.ideal=false", "write only true Booleans"),
])
def test_bad_parameters_are_refused_by_name(fmus, tmp_path, bad, says):
    with pytest.raises(ValueError, match=says):
        cl.write_ssp(*fmus, tmp_path / "x.ssp", cl.parse_set([bad]))


def test_container_carries_the_loop_and_the_parameters(fmus, tmp_path):
    import json

    from fmpy import read_model_description

    ssp = cl.write_ssp(*fmus, tmp_path / "loop.ssp", cl.parse_set(["plant.bandwidth_hz=5"]))
    fmu = cl.write_container(ssp, tmp_path / "loop.fmu")
    md = read_model_description(str(fmu))  # schema-valid
    names = [v.name for v in md.modelVariables]
    assert names[:len(cl.TARGETS)] == cl.TARGETS
    assert [v.valueReference for v in md.modelVariables] == list(range(1, len(names) + 1))
    starts = {v.name: v.start for v in md.modelVariables if v.causality == "parameter"}
    assert starts == {"controller.use_measured_theta": "true", "plant.bandwidth_hz": "5.0"}
    with zipfile.ZipFile(fmu) as z:
        doc = json.loads(z.read("resources/container.json"))
        assert any(n.startswith("binaries/linux64/") for n in z.namelist())
    assert [c["name"] for c in doc["components"]] == ["controller", "plant"]
    assert len(doc["connections"]) == 14
    assert {c["variableType"] for c in doc["connections"]} == {"Float64"}
    assert doc["fixedStepSize"] == 1e-3


# ------------------------------------------------------ the loop of the packed FMUs --
# The system files `cargo xtask fmu` builds (scripts/closed_loop.py build) from the packed
# freexo.fmu and freexo_plant.fmu, on the synthetic ADL wrist trajectory the FMU tests use
# (target/fmu/adl_wrist.csv). Tracking errors come from `freexo tracking` (forward kinematics of
# the measured θ in Rust), never from FK written here.

import json  # noqa: E402
import subprocess  # noqa: E402
import time  # noqa: E402
import tomllib  # noqa: E402

import numpy as np  # noqa: E402
from fmpy import read_model_description, simulate_fmu  # noqa: E402

from conftest import BIN, FMU, PLANT_FMU  # noqa: E402

SSP = FMU.parent / "freexo_closed_loop.ssp"
CONTAINER = FMU.parent / "freexo_closed_loop.fmu"
ADL = FMU.parent / "adl_wrist.csv"
KINEMATICS = ROOT / "core" / "models" / "free.toml"  # the FMUs' default kinematics_file
LOOP_S = 10.0  # the clean and the ideal loop: the 10 s at 1 ms
DEGRADED_S = 5.0  # noise and torque limit (about 4 s wall each)
PARALLEL_S = 10.0  # SSP runner and container: the 10 s as well
NOISE = {"plant.noise_std_rad": 5e-3}
# Below the clean loop's demand: its largest |torque| after the start-up is 6.8 N·m (joint 1;
# 5.5 on joint 3), so 5 N·m binds (the test checks that it does).
TORQUE = {"plant.torque_limit_n_m": 5.0}
H = cl.STEP_S
THETA = [f"theta_{i}" for i in J]
MEASURED = [f"measured_theta_{i}" for i in J]


@pytest.fixture(scope="session")
def adl():
    for f in (FMU, PLANT_FMU, ADL, SSP, CONTAINER):
        assert f.exists(), (f"{f} is missing: `cargo xtask fmu` packs it (the loop's files "
                            "with scripts/closed_loop.py build)")
    with zipfile.ZipFile(SSP) as z:
        for comp, packed in (("controller", FMU), ("plant", PLANT_FMU)):
            assert z.read(cl.SOURCES[comp]) == packed.read_bytes(), (
                f"{SSP} holds an older {packed.name}: rerun `cargo xtask fmu`")
    return cl.read_trajectory(ADL)


@pytest.fixture(scope="session")
def runs(adl, tmp_path_factory):
    """runs(name, master, stop_s, overrides, system) → the run (cached by name), its CSV in
    runs.dir; prints the wall time each run takes."""
    d = tmp_path_factory.mktemp("loop")
    cache = {}

    def get(name, master="sequential", stop=LOOP_S, overrides=None, system=SSP):
        if name not in cache:
            wall = time.perf_counter()
            if master == "sequential":
                r = cl.simulate_sequential(system, adl, stop, overrides)
            elif master == "ssp":
                r = cl.simulate_parallel_ssp(system, adl, stop)
            else:
                r = cl.simulate_container(system, adl, stop)
            wall = time.perf_counter() - wall
            r = cl.with_targets(r, adl)
            cache[name] = (r, cl.write_run(r, d / f"{name}.csv"))
            print(f"\n{name}: {master} master, {stop} s simulated in {wall:.1f} s wall")
        return cache[name][0]

    get.dir, get.cache = d, cache
    return get


def tracking(runs, names):
    """`freexo tracking` on the runs' CSVs: {name: errors per row (time, position_error_m,
    orientation_error_rad, girdle_error_rad)}; prints its table."""
    assert BIN.exists(), f"{BIN} missing: `cargo build --release` builds it"
    out = runs.dir / "tracking"
    r = subprocess.run([str(BIN), "tracking", *[runs.cache[n][1] for n in names], "-o", str(out)],
                       capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    print(r.stdout)
    summary = {s["run"]: s for s in json.loads((out / "tracking.json").read_text())}
    assert set(summary) == set(names)
    return {n: np.genfromtxt(out / f"{n}.tracking.csv", delimiter=",", names=True) for n in names}


def plant_value(name):
    """A plant parameter of the shipped loop: the SSP's value, else the FMU's start value."""
    start = {v.name: v.start for v in read_model_description(str(PLANT_FMU)).modelVariables}
    return float(cl.ssp_parameters(SSP).get(f"plant.{name}", start[name]))


def servo():
    """(ζ, ωn in rad/s) of the loop's plant: ωn = 2π·bandwidth_hz/β(ζ) as in
    core/src/plant/mod.rs (β: the −3 dB bandwidth of the second-order system over ωn)."""
    z = plant_value("damping_ratio")
    beta = np.sqrt(1 - 2 * z**2 + np.sqrt(4 * z**4 - 4 * z**2 + 2))
    return z, 2 * np.pi * plant_value("bandwidth_hz") / beta


def linear_regime(run):
    """Rows where the servo has been linear for the last 5 time constants 5/(ζωn): on no joint
    was its velocity reference ωn/(2ζ)·(θ_cmd − θ) at the joint's velocity limit (the kinematic
    model's × velocity_limit_scale) nor its torque at torque_limit_n_m (the servo clamps both,
    core/src/plant/mod.rs), and not the first two rows (no command yet; the first command).
    Needs a noise-free run (measured θ = θ). Where the servo saturates no bandwidth bound
    applies: it slews at its limits whatever its bandwidth."""
    vmax = plant_value("velocity_limit_scale") * np.array(
        [j["velocity_rad_s"] for j in tomllib.loads(KINEMATICS.read_text())["joint"]])
    tmax = plant_value("torque_limit_n_m")
    z, omega = servo()
    gap = np.column_stack([run[a] - run[b] for a, b in zip(THETA, MEASURED)])
    torque = np.column_stack([run[f"torque_{i}"] for i in J])
    saturated = np.any(np.abs(gap) * omega / (2 * z) >= vmax, axis=1) | np.any(
        np.abs(torque) >= tmax * (1 - 1e-9), axis=1)
    saturated[:2] = True
    settle = int(np.ceil(5 / (z * omega) / H))
    return np.convolve(saturated, np.ones(settle + 1), mode="full")[:len(run)] == 0


def speeds(adl, t):
    """Wrist target speed (m/s) and angular speed (rad/s) along the trajectory at times t (the
    largest of the two neighbouring samples' differences)."""
    p = np.column_stack([adl[n] for n in cl.TARGETS[:3]])
    q = np.column_stack([adl[n] for n in cl.TARGETS[3:]])
    dt = np.diff(adl["time"])
    v = np.linalg.norm(np.diff(p, axis=0), axis=1) / dt
    w = 2 * np.arccos(np.clip(np.abs(np.sum(q[1:] * q[:-1], axis=1)), 0, 1)) / dt
    k = np.clip(np.searchsorted(adl["time"], t), 1, len(dt))
    return np.maximum(v[k - 1], v[np.minimum(k, len(dt) - 1)]), np.maximum(w[k - 1], w[np.minimum(k, len(dt) - 1)])


def test_closed_loop_10s_every_step_ok_and_finite(runs):
    run = runs("clean")
    assert len(run) == int(round(LOOP_S / H)) + 1
    # simulate_sequential raises unless every doStep of both FMUs returned fmi2OK
    assert set(np.unique(run["controller_status"][1:])) <= {1, 2}
    assert set(np.unique(run["plant_status"][1:])) == {1}
    for n in run.dtype.names:
        assert np.all(np.isfinite(run[n])), n
    # the plant starts at rest at the SSP's initial pose (the controller's first command)
    theta0 = [float(cl.ssp_parameters(SSP)[f"plant.theta0_{i}"]) for i in J]
    assert np.allclose([run[n][0] for n in MEASURED], theta0, atol=1e-12)


def test_tracking_is_bounded_by_the_servo_bandwidth_in_its_linear_regime(runs, adl):
    """Bounds, where the servo is linear (linear_regime): a second-order servo of natural
    frequency ωn and damping ratio ζ follows a ramp of speed v with the lag 2ζ/ωn, and the
    command reaches the plant one step after the target it was computed for (sequential
    master), so the measured pose lags the target by T = 2ζ/ωn + h and the loop adds at most
    v·T to the controller's own IK residual (its position_error/orientation_error outputs,
    the IK's least-squares position and tolerances): |e_wrist| ≤ e_IK + 1.5·v·T, with v the
    wrist target's speed from the trajectory (1.5: the motion's acceleration and the joints'
    coupling add to the pure ramp lag, as in test_fmu.py's plant bound). The girdle joints
    follow the controller's girdle target within its tolerance plus the same lag of the girdle
    target's own speed."""
    run = runs("clean")
    err = tracking(runs, ["clean"])["clean"]
    assert np.array_equal(err["time"], run["time"])
    z, omega = servo()
    lag_s = 2 * z / omega + H
    ok = linear_regime(run)
    v, w = speeds(adl, run["time"])
    tol_girdle = float(next(v.start for v in read_model_description(str(FMU)).modelVariables
                            if v.name == "tol_girdle"))
    phi = np.column_stack([run["phi_ed"], run["phi_pr"]])
    vg = np.zeros(len(run))
    vg[1:] = np.max(np.abs(np.diff(phi, axis=0)), axis=1) / H
    window = int(np.ceil(lag_s / H))  # the girdle target's largest speed over the lag
    vg = np.array([vg[max(0, k - window):k + 1].max() for k in range(len(run))])
    bounds = {
        "position_error_m": run["position_error"] + 1.5 * v * lag_s,
        "orientation_error_rad": run["orientation_error"] + 1.5 * w * lag_s,
        "girdle_error_rad": tol_girdle + 1.5 * vg * lag_s,
    }
    print(f"servo ζ = {z}, ωn = {omega:.1f} rad/s: lag T = 2ζ/ωn + h = {1e3 * lag_s:.1f} ms; "
          f"linear regime on {100 * ok.mean():.1f} % of {len(run)} rows")
    for n, b in bounds.items():
        print(f"  {n}: linear regime max {err[n][ok].max():.3e} (bound there: max "
              f"{b[ok].max():.3e}, worst ratio {np.max(err[n][ok] / b[ok]):.2f}); whole run max "
              f"{err[n].max():.3e}, p99 {np.percentile(err[n], 99):.3e}")
    # the linear regime is the whole run after the start-up (the first two rows and the
    # servo's settling, 5 time constants): the servo saturates nowhere else
    start = 2 + int(np.ceil(5 / (z * omega) / H))
    assert ok[start:].all(), np.flatnonzero(~ok[start:])[:10] + start
    for n, b in bounds.items():
        assert np.all(err[n][ok] <= b[ok]), (n, np.max(err[n][ok] - b[ok]))


def test_ideal_plant_with_the_sequential_master_equals_the_open_loop_fmu(runs, adl):
    """ideal = true, no noise, the plant starting where the controller starts (its home pose,
    the start values of its θ outputs): each step the plant is exactly at the controller's
    last solution, so the warm start from measured θ is the open-loop warm start."""
    md = read_model_description(str(FMU))
    home = {v.name: float(v.start) for v in md.modelVariables if v.name in THETA}
    ideal = {"plant.ideal": "true", "plant.noise_std_rad": 0.0, "plant.quantisation_rad": 0.0,
             **{f"plant.theta0_{i}": home[f"theta_{i}"] for i in J}}
    run = runs("ideal", overrides=ideal)
    inp = np.zeros(len(adl), dtype=[("time", np.float64)] + [(n, np.float64) for n in cl.TARGETS])
    for n in ("time", *cl.TARGETS):
        inp[n] = adl[n]
    wall = time.perf_counter()
    open_loop = simulate_fmu(str(FMU), stop_time=LOOP_S, step_size=H, output_interval=H,
                             input=inp, output=THETA)
    print(f"open loop: {LOOP_S} s in {time.perf_counter() - wall:.1f} s wall")
    assert np.allclose(open_loop["time"], run["time"], atol=1e-12)
    d_cmd = max(np.max(np.abs(run[n] - open_loop[n])) for n in THETA)
    d_meas = max(np.max(np.abs(run[m][1:] - open_loop[n][1:])) for m, n in zip(MEASURED, THETA))
    print(f"ideal loop vs open loop over {LOOP_S} s: max |Δθ| = {d_cmd:.2e} rad, max "
          f"|measured θ − open-loop θ| = {d_meas:.2e} rad")
    assert d_cmd <= 1e-9 and d_meas <= 1e-9


@pytest.mark.parametrize("name, overrides", [("noise", NOISE), ("torque_limit", TORQUE)])
def test_noise_and_a_torque_limit_degrade_tracking_without_nan(runs, name, overrides):
    degraded = runs(name, stop=DEGRADED_S, overrides=overrides)
    assert set(np.unique(degraded["plant_status"][1:])) == {1}
    assert set(np.unique(degraded["controller_status"][1:])) <= {1, 2}
    for n in degraded.dtype.names:
        assert np.all(np.isfinite(degraded[n])), n
    if name == "torque_limit":
        limit = overrides["plant.torque_limit_n_m"]
        torque = np.column_stack([degraded[f"torque_{i}"] for i in J])
        assert np.any(np.abs(torque) >= limit * (1 - 1e-9)), "the torque limit never binds"
    clean = runs("clean")
    err = tracking(runs, ["clean", name])
    rows = len(degraded)
    ok = linear_regime(clean)[:rows]  # the clean loop's linear regime in the same time span
    for n in ("position_error_m", "girdle_error_rad"):
        rms = [float(np.sqrt(np.mean(err[r][n][:rows][ok] ** 2))) for r in ("clean", name)]
        print(f"{name}: {n} RMS over the clean loop's linear regime of the first {DEGRADED_S} s: "
              f"clean {rms[0]:.3e}, {name} {rms[1]:.3e}")
    joint = [float(np.sqrt(np.mean(np.column_stack(
        [r[a][:rows][ok] - r[b][:rows][ok] for a, b in zip(THETA, MEASURED)]) ** 2)))
        for r in (clean, degraded)]
    print(f"{name}: RMS |θ_cmd − measured θ| there: clean {joint[0]:.3e}, {name} {joint[1]:.3e} rad")
    # the measurement noise adds its variance to the joints' mean-square error (it is in the
    # measured θ, independent of the servo's lag); a torque limit below the servo's demand
    # makes the joints lag more
    added = NOISE["plant.noise_std_rad"] ** 2 / 2 if name == "noise" else 0.0
    assert joint[1] ** 2 > joint[0] ** 2 + added, (joint, added)
    rms = [float(np.sqrt(np.mean(err[r]["position_error_m"][:rows][ok] ** 2))) for r in ("clean", name)]
    assert rms[1] > rms[0], rms


def test_ssp_runner_and_container_give_the_same_trajectories(runs, adl, tmp_path):
    """fmpy's SSP runner starts every connector at 0.0 and hands the system inputs on after a
    step, so its trajectory is the container's one step later (docs/closed-loop.md); its first
    step also commands the plant to 0.0, the home pose. With the plant starting at home (the
    shipped files' parameters without the initial pose) that first step changes nothing, and
    the two agree to round-off."""
    params = {k: v for k, v in cl.ssp_parameters(SSP).items() if not k.startswith("plant.theta0_")}
    ssp = cl.write_ssp(FMU, PLANT_FMU, tmp_path / "home.ssp", params)
    fmu = cl.write_container(ssp, tmp_path / "home.fmu")
    a = runs("ssp_home", master="ssp", stop=PARALLEL_S, system=ssp)
    b = runs("container_home", master="container", stop=PARALLEL_S, system=fmu)
    # a[k] holds the values at t_k + h, one step later than b[k] at t_k (k >= 1; a[0] is the
    # runner's first step, on connectors at 0.0)
    n_rows = len(a)
    assert np.allclose(a["time"][1:] - H, b["time"][1:n_rows], atol=1e-9)
    for n in cl.RUN_VALUES:
        assert np.all(np.isfinite(a[n])) and np.all(np.isfinite(b[n])), n
    d = {n: float(np.max(np.abs(a[n][1:] - b[n][1:n_rows]))) for n in cl.RUN_VALUES}
    worst = max(d, key=d.get)
    print(f"SSP (one step later) vs container over {PARALLEL_S} s: max difference {d[worst]:.2e} "
          f"({worst}); joint angles {max(d[n] for n in THETA + MEASURED):.2e} rad")
    assert max(d[n] for n in THETA + MEASURED) <= 1e-9
    assert max(d[n] for n in cl.RUN_VALUES if n.startswith("torque_")) <= 1e-6
    # the shipped container starts the plant at the initial pose and runs
    shipped = runs("container", master="container", stop=PARALLEL_S, system=CONTAINER)
    theta0 = [float(cl.ssp_parameters(SSP)[f"plant.theta0_{i}"]) for i in J]
    assert np.allclose([shipped[n][0] for n in MEASURED], theta0, atol=1e-12)
    assert all(np.all(np.isfinite(shipped[n])) for n in cl.RUN_VALUES)
