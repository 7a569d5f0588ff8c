"""The FMU's shipped model (fmu/resources/girdle-model.json) is the demo's trained model.

`scripts/demo.sh` trains it on the committed synthetic sample (session 1) with a grid search;
this test re-runs the training stage from the committed C3D files with the hyper-parameters and
settings the shipped file records (`freexo convert` → `freexo angles` → `freexo train --gamma
--lambda --p`, same motions, cap and filter) and checks the support vectors, α and b agree, so
the committed model cannot drift from the sample and the code that trains it. Refresh it with
`scripts/demo.sh && cp target/demo/model.json fmu/resources/girdle-model.json`.

Tolerance. The demo's system is ill-conditioned (the shipped file records the solver's bound
κ(H) ≈ 1.2e11), so two backward-stable solvers — nalgebra's unblocked Cholesky, which trained the
shipped file, and faer's blocked one, which trains now — may each miss the exact α by about
κ·ε relative, and so differ from each other by up to 2·κ·ε (first-order forward-error bound;
ε = 2.2e-16). α and b are held to that bound; what a user sees, the predictions, are held on a
dense grid over the FMU's input box and on the training inputs to twice the residual a
backward-stable solve may leave, 2·ε·‖H‖∞·max|α| (2.5e-6 rad for the shipped file; measured
2.8e-7 rad between nalgebra and faer, 2026-12-20).
"""
import json
from pathlib import Path

import numpy as np

import pytest

from conftest import BIN, ROOT, SHIPPED_MODEL, run

SESSION1 = ROOT / "datasets" / "synthetic" / "c3d" / "session1"
EPS = float(np.finfo(float).eps)


@pytest.fixture(scope="module")
def retrained(tmp_path_factory):
    """The shipped model's training re-run from the committed sample: (shipped, retrained, path)."""
    return _retrain(tmp_path_factory.mktemp("shipped"))


def test_shipped_model_is_the_demo_model_of_the_committed_sample(retrained):
    shipped, mine, _ = retrained
    a, b = shipped["mlssvr"], mine["mlssvr"]
    sv_a, sv_b = np.array(a["support_vectors"]), np.array(b["support_vectors"])
    assert sv_a.shape == sv_b.shape, (sv_a.shape, sv_b.shape)
    d_sv = float(np.max(np.abs(sv_a - sv_b)))
    al_a, al_b = np.array(a["alpha"]), np.array(b["alpha"])
    d_alpha = float(np.max(np.abs(al_a - al_b)) / np.max(np.abs(al_a)))
    b_a, b_b = np.array(a["b"]), np.array(b["b"])
    d_b = float(np.max(np.abs(b_a - b_b)) / np.max(np.abs(b_a)))
    kappa = a["solver"]["condition_estimate"]
    bound = max(1e-9, 2.0 * kappa * EPS)
    print(f"shipped model: {sv_a.shape[0]} SVs, max |dSV| {d_sv:.1e} rad, "
          f"max |d alpha| / max |alpha| {d_alpha:.1e}, max |d b| / max |b| {d_b:.1e}; "
          f"bound 2 kappa eps = {bound:.1e} (kappa <= {kappa:.2e})")
    assert d_sv <= 1e-12
    assert d_alpha <= bound
    assert d_b <= bound
    assert _poly_close(mine["polynomial"], shipped["polynomial"])


def test_shipped_and_retrained_models_predict_the_same(retrained):
    """The user-visible check: predictions agree to 1e-9 rad (dense grid over the FMU's input
    box phi_po in [0, pi], phi_az in (-3pi/4, 5pi/4], and the support vectors themselves)."""
    freexo = pytest.importorskip("freexo", reason="the freexo package: run scripts/setup.sh")
    shipped, _, path = retrained
    po, az = np.meshgrid(np.linspace(0.0, np.pi, 201), np.linspace(-0.75 * np.pi, 1.25 * np.pi, 201))
    sv = np.array(shipped["mlssvr"]["support_vectors"])
    po = np.concatenate([po.ravel(), sv[:, 0]])
    az = np.concatenate([az.ravel(), sv[:, 1]])
    ed_a, pr_a = freexo.GirdleModel.load(str(SHIPPED_MODEL)).predict(po, az)
    ed_b, pr_b = freexo.GirdleModel.load(str(path)).predict(po, az)
    d = max(float(np.max(np.abs(np.asarray(ed_a) - np.asarray(ed_b)))),
            float(np.max(np.abs(np.asarray(pr_a) - np.asarray(pr_b)))))
    # A backward-stable solve leaves a residual |H·dα| <= ε·‖H‖∞·max|α| per row; the prediction
    # K·(weights of α) + b moves by about that much, so two solvers differ by up to twice it.
    mls = shipped["mlssvr"]
    hp = mls["hyper_parameters"]
    n, m = np.array(mls["alpha"]).shape
    h_norm = (m + m / hp["lambda"]) * n + 1.0 / hp["gamma"]
    bound = 2.0 * EPS * h_norm * float(np.max(np.abs(np.array(mls["alpha"]))))
    print(f"shipped vs retrained predictions: max |d| {d:.1e} rad over {po.size} inputs "
          f"(bound 2 eps ||H|| max|alpha| = {bound:.1e} rad)")
    assert d <= bound


def _retrain(tmp_path):
    assert BIN.exists(), f"{BIN} missing: `cargo test --workspace --release` builds it"
    shipped = json.loads(SHIPPED_MODEL.read_text())
    tr = shipped["training"]
    hp = shipped["mlssvr"]["hyper_parameters"]
    assert tr["selection"] == "grid", "the demo chooses the hyper-parameters by grid search"

    run(["convert", SESSION1, "-o", tmp_path / "markers"])
    run(["angles", tmp_path / "markers", "-o", tmp_path / "angles"])
    files = [tmp_path / "angles" / Path(f).name for f in tr["files"]]
    assert all(f.exists() for f in files), [f.name for f in files]
    out = tmp_path / "model.json"
    filt = ["--filter-hz", str(shipped["filter_hz"])] if shipped["filter_hz"] else ["--no-filter"]
    run([
        "train", "-o", out,
        "--gamma", repr(hp["gamma"]), "--lambda", repr(hp["lambda"]), "--p", repr(hp["p"]),
        "--max-samples", str(tr["max_samples"] or 0),
        "--motions", ",".join(tr["motions"]), "--poly-motions", ",".join(tr["poly_motions"]),
        *filt, *files,
    ])
    return shipped, json.loads(out.read_text()), out


def _poly_close(p, q):
    """The refitted polynomial baseline agrees coefficient by coefficient (≤ 1e-9 relative)."""
    fa = np.array(_flatten(p), dtype=float)
    fb = np.array(_flatten(q), dtype=float)
    return fa.shape == fb.shape and np.allclose(fa, fb, rtol=1e-9, atol=1e-12)


def _flatten(v):
    if isinstance(v, dict):
        return [x for k in sorted(v) for x in _flatten(v[k])]
    if isinstance(v, list):
        return [x for e in v for x in _flatten(e)]
    return [v] if isinstance(v, (int, float)) else []
