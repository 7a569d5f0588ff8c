"""MLS-SVR training: freexo (faer) against numpy/scipy (OpenBLAS) on the same rows, one run.

    OPENBLAS_NUM_THREADS=2 RAYON_NUM_THREADS=2 .venv/bin/python scripts/bench_training.py [--work DIR]

1. `cargo bench -p freexo-core --bench mlssvr_fit -- script DIR` writes the data (the synthetic
   girdle rhythm, n = 1000, 2000, 4000, CSV) and freexo's times (JSON): one fit (γ = 0.5,
   λ = 2⁻¹⁰, p = 0.5, the two-Cholesky route, kernel and model included), the decompositions
   alone, and the full toolbox grid (1210 points) at n = 4000 on 2 folds (train 3200 / validate
   800 and the reverse).
2. Here, on those rows: numpy's two-Cholesky fit (the same algorithm: kernel, two n×n
   `numpy.linalg.cholesky`, triangular solves through `scipy.linalg.cho_solve`), the toolbox's
   literal (2n)×(2n) `numpy.linalg.solve`, scipy's `cho_factor` and `eigh` alone, and a numpy
   eigen-structured grid (one `numpy.linalg.eigh` per (fold, p), every (γ, λ) in closed form in
   the eigenbasis) on the same folds and grid.
3. The demo's full grid at its 2000-sample cap: `freexo train` (toolbox grid, leave one trial
   out) on the angles of the committed sample (`datasets/synthetic`, converted here), wall time.

numpy's wheel bundles OpenBLAS, so the numpy columns are the OpenBLAS measurement. Prints one
table; asserts nothing (timings belong in benches, not tests). Note the load (`uptime`).
"""
from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import scipy
import scipy.linalg as sla

ROOT = Path(__file__).resolve().parents[1]
BIN = Path(os.environ.get("FREEXO_BIN", ROOT / "target" / "release" / "freexo"))
FIT = (0.5, 2.0**-10, 0.5)  # γ, λ, p: the single fit
GAMMAS = [2.0**e for e in range(-5, 16, 2)]
LAMBDAS = [2.0**e for e in range(-10, 11, 2)]
PS = [2.0**e for e in range(-15, 4, 2)]


def sh(*args, **kw):
    r = subprocess.run([str(a) for a in args], capture_output=True, text=True, **kw)
    if r.returncode != 0:
        sys.exit(f"{' '.join(map(str, args))} failed:\n{r.stderr}")
    return r


def timed(fn):
    t0 = time.perf_counter()
    v = fn()
    return time.perf_counter() - t0, v


def kernel(p, a, b):
    d2 = ((a[:, None, :] - b[None, :, :]) ** 2).sum(-1)
    return np.exp(-p * d2)


def fit_two_cholesky(x, y, gamma, lam, p):
    """The structured route: ((m+c)K + gI)·Σz = Σr, then (cK + gI)·z_t = r_t − K·Σz."""
    n, m = y.shape
    c, g = m / lam, 1.0 / gamma
    k = kernel(p, x, x)
    eye = np.eye(n)
    l1 = np.linalg.cholesky(c * k + g * eye)
    l2 = np.linalg.cholesky((m + c) * k + g * eye)

    def solve_h(r):
        sz = sla.cho_solve((l2, True), r.sum(1))
        return sla.cho_solve((l1, True), r - (k @ sz)[:, None])

    eta = [solve_h(np.eye(m)[s][None, :].repeat(n, 0)) for s in range(m)]
    nu = solve_h(y)
    s_mat = np.array([[eta[s][:, t].sum() for s in range(m)] for t in range(m)])
    b = np.linalg.solve(s_mat, np.array([(eta[s] * y).sum() for s in range(m)]))
    return nu - sum(e * b[s] for s, e in enumerate(eta)), b


def fit_literal(x, y, gamma, lam, p):
    """MLSSVRTrain as written: H ((m·n)×(m·n)), P, two dense solves."""
    n, m = y.shape
    c, g = m / lam, 1.0 / gamma
    k = kernel(p, x, x)
    h = np.kron(np.ones((m, m)), k) + np.kron(np.eye(m), c * k) + g * np.eye(m * n)
    pm = np.kron(np.eye(m), np.ones((n, 1)))
    eta = np.linalg.solve(h, pm)
    nu = np.linalg.solve(h, y.T.reshape(-1))
    s = pm.T @ eta
    b = np.linalg.solve(s, eta.T @ y.T.reshape(-1))
    return (nu - eta @ b).reshape(m, n).T, b


def grid_eigen(x, y, folds):
    """CV SSE of every (γ, λ, p) with one eigh per (fold, p) (the eigen-structured grid)."""
    m = y.shape[1]
    sse = np.zeros((len(GAMMAS), len(LAMBDAS), len(PS)))
    for pi, p in enumerate(PS):
        for train, val in folds:
            kt, kv = kernel(p, x[train], x[train]), kernel(p, x[val], x[train])
            w, q = np.linalg.eigh(kt)
            w = np.maximum(w, 0.0)
            yt, u, v = q.T @ y[train], q.sum(0), kv @ q
            for gi, gamma in enumerate(GAMMAS):
                for li, lam in enumerate(LAMBDAS):
                    c, g = m / lam, 1.0 / gamma
                    a = c * w + g
                    beta = w / (a + m * w)
                    resid = yt - (beta * yt.sum(1))[:, None]
                    d1, d2 = (u * u / a).sum(), (u * u * beta / a).sum()
                    qv = (u[:, None] * resid / a[:, None]).sum(0)
                    b = (qv + d2 / (d1 - m * d2) * qv.sum()) / d1
                    at = (resid - u[:, None] * (b[None, :] - (beta * b.sum())[:, None])) / a[:, None]
                    # the toolbox's prediction K_val·(c·α_t + Σ_s α_s) + b, α = Q·α̃
                    pred = v @ (c * at + at.sum(1, keepdims=True)) + b[None, :]
                    sse[gi, li, pi] += ((pred - y[val]) ** 2).sum()
    return sse


def demo_grid(work: Path):
    """The demo's training: session 1, the paper's motions, toolbox grid, leave one trial out."""
    angles = work / "angles"
    if not angles.is_dir():
        sh(BIN, "convert", ROOT / "datasets" / "synthetic" / "c3d", "-o", work / "markers")
        sh(BIN, "angles", work / "markers", "-o", angles)
    files = sorted(str(f) for f in angles.rglob("*.parquet") if "session1" in str(f))
    dt, r = timed(lambda: sh(BIN, "train", *files, "-o", work / "model.json",
                             "--motions", "clean_table,reach_to_mouth,arm_cycling"))
    grid_line = next((l for l in r.stdout.splitlines() if l.startswith("grid search:")), "")
    return dt, grid_line


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--work", type=Path, help="scratch folder (default: a temporary one)")
    args = ap.parse_args()
    work = args.work or Path(tempfile.mkdtemp(prefix="bench_training_"))
    work.mkdir(parents=True, exist_ok=True)
    threads = (os.environ.get("OPENBLAS_NUM_THREADS", "all"), os.environ.get("RAYON_NUM_THREADS", "all"))
    sh("cargo", "build", "--release", "--quiet", "-p", "freexo-pipeline", "--bin", "freexo", cwd=ROOT)
    sh("cargo", "bench", "--quiet", "-p", "freexo-core", "--bench", "mlssvr_fit", "--", "script", work, cwd=ROOT)
    fx = json.loads((work / "freexo.json").read_text())
    print(f"MLS-SVR training, freexo (faer) vs numpy {np.__version__} / scipy {scipy.__version__} "
          f"(OpenBLAS), same rows; threads: OpenBLAS {threads[0]}, rayon {threads[1]} "
          f"(freexo saw {fx['threads']})")
    print(f"{'what':<44} {'freexo s':>9} {'numpy s':>9} {'ratio':>7}")
    data = {}
    for n in (1000, 2000, 4000):
        raw = np.loadtxt(work / f"data_{n}.csv", delimiter=",", skiprows=1)
        data[n] = raw
        x, y = raw[:, :2].copy(), raw[:, 2:4].copy()
        t_chol, (alpha, b) = timed(lambda: fit_two_cholesky(x, y, *FIT))
        t_lit, (alpha_l, b_l) = timed(lambda: fit_literal(x, y, *FIT))
        agree = np.abs(b - b_l).max()
        t_f = fx["fit"][str(n)]
        print(f"{f'one fit n={n}: numpy 2-Cholesky':<44} {t_f:9.3f} {t_chol:9.3f} {t_f / t_chol:6.2f}x")
        print(f"{f'one fit n={n}: numpy toolbox literal':<44} {t_f:9.3f} {t_lit:9.3f} {t_f / t_lit:6.2f}x"
              f"   (|Δb| 2-Chol vs literal {agree:.1e})")
        dec = fx["decompositions"][str(n)]
        a = 2.0 / FIT[1] * kernel(FIT[2], x, x) + np.eye(n) / FIT[0]
        t_cf, _ = timed(lambda: sla.cho_factor(a, lower=True))
        t_eigh, _ = timed(lambda: sla.eigh(a))
        print(f"{f'  Cholesky alone n={n}: faer vs scipy':<44} {dec['faer_llt']:9.3f} {t_cf:9.3f} "
              f"{dec['faer_llt'] / t_cf:6.2f}x   (nalgebra {dec['nalgebra_llt']:.3f} s)")
        na_eig = dec["nalgebra_eigen"]
        print(f"{f'  eigen alone n={n}: faer vs scipy eigh':<44} {dec['faer_eigen']:9.3f} {t_eigh:9.3f} "
              f"{dec['faer_eigen'] / t_eigh:6.2f}x   (nalgebra "
              f"{'n/a' if na_eig is None else f'{na_eig:.3f} s'}; its tridiagonal "
              f"{dec['nalgebra_tridiagonal']:.3f} s)")
    raw = data[4000]
    x, y = raw[:, :2].copy(), raw[:, 2:4].copy()
    idx = np.arange(4000)
    folds = [(idx[idx < 3200], idx[idx >= 3200]), (idx[idx >= 3200], idx[idx < 3200])]
    t_grid, sse = timed(lambda: grid_eigen(x, y, folds))
    g = fx["grid_4000"]
    mse_np = sse.reshape(-1) / (4000 * 2)  # (γ, λ, p) order, as freexo's points
    best_np = mse_np.min()
    rel = np.abs(np.array(g["mse"]) - mse_np) / mse_np
    # The core tests' agreement rule: 1e-8 where ε·cond ≤ 1e-7, cond = ((m + m/λ)·n + 1/γ)·γ.
    cond = np.array([((2 + 2 / lam) * 4000 + 1 / gam) * gam
                     for gam in GAMMAS for lam in LAMBDAS for _ in PS])
    well = np.finfo(float).eps * cond <= 1e-7
    tol = np.where(well, 1e-8, 100 * np.finfo(float).eps * cond)
    print(f"{'grid n=4000, 1210 points, 2 folds: numpy eigh':<44} {g['seconds']:9.2f} {t_grid:9.2f} "
          f"{g['seconds'] / t_grid:6.2f}x   (best MSE {g['best_mse']:.4e} vs {best_np:.4e}, same point "
          f"{int(np.argmin(g['mse'])) == int(np.argmin(mse_np))}; per-point MSE vs numpy: max rel "
          f"{rel[well].max():.1e} on the {well.sum()} well-conditioned points, {rel.max():.1e} on all, "
          f"at most {(rel / tol).max():.2f} of the core tests' tolerance; "
          f"{g['low_rank']} of 20 kernels low-rank; {g['fallbacks']} Cholesky fallbacks)")
    t_demo, grid_line = demo_grid(work)
    print(f"{'demo full grid (2000-sample cap, freexo train)':<44} {t_demo:9.2f} {'':>9} {'':>7}   ({grid_line})")


if __name__ == "__main__":
    main()
