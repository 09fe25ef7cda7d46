"""Does the noise model state the right height variance? A population-limit check.

The model's intervals can only be calibrated if its residual kernel, with the
hyperparameters the data lead it to, states the variance its height estimate really
has. This script answers that without sampling, for paper 001's fractal noise (A = 2 px,
d = 2.5 m, the accuracy experiment's first study, 8 jumps, the frames the model sees):

1. For each kernel family, the hyperparameters that minimise the expected restricted
   (REML) negative log-likelihood under the simulator's exact noise covariance
   ``Σ`` (experiments/accuracy/oracle.py):
   ``E[-log p] = ½ [tr(P Σ) + log det K + log det X'K⁻¹X]``, with
   ``P = K⁻¹ - K⁻¹X (X'K⁻¹X)⁻¹ X'K⁻¹``. REML, because the posterior integrates over
   the standing row and the parabola (the design ``X``; scale known) as REML does;
   this is where infinitely many such studies would put the hyperparameters.
2. With those hyperparameters, the variance of the height contrast (standing row -
   apex row) that the kernel states, ``g' (X'K⁻¹X)⁻¹ g``, against the variance that
   estimator truly has under ``Σ``, ``g' A X'K⁻¹ Σ K⁻¹X A g``. A ratio below 1: too
   narrow intervals.

    .venv/bin/python experiments/calibration/kernel_reml.py     # ~2 min; prints JSON
"""

from __future__ import annotations

import importlib.util
import json
from pathlib import Path

import numpy as np
from scipy.optimize import minimize

HERE = Path(__file__).resolve().parent


def _oracle():
    path = HERE.parent / "accuracy" / "oracle.py"
    spec = importlib.util.spec_from_file_location("oracle", path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def matern32(D, sd, length):
    a = np.sqrt(3.0) * D / length
    return sd * sd * (1.0 + a) * np.exp(-a)


def matern52(D, sd, length):
    a = np.sqrt(5.0) * D / length
    return sd * sd * (1.0 + a + a * a / 3.0) * np.exp(-a)


#: name -> (kernel(D, params), starting params)
FAMILIES = {
    "matern32 + white (the model)": (
        lambda D, p: matern32(D, p[0], p[1]) + p[2] ** 2 * (D == 0),
        [1.0, 0.08, 0.01],
    ),
    "matern52 + white": (
        lambda D, p: matern52(D, p[0], p[1]) + p[2] ** 2 * (D == 0),
        [1.0, 0.08, 0.01],
    ),
    "matern32 + matern32 + white": (
        lambda D, p: matern32(D, p[0], p[1]) + matern32(D, p[2], p[3]) + p[4] ** 2 * (D == 0),
        [0.8, 0.15, 0.4, 0.03, 0.01],
    ),
}


def main(n_jumps: int = 8) -> dict:
    oracle = _oracle()
    conf = {"noise": {"noise_px": 2.0, "size_noise_px": 0.3}}
    run = {"seed": 7, "subjects": 6, "jumps": 11}
    jumps = oracle._jumps(0, conf=conf, run=run, fps=240.0)[:n_jumps]
    prep = []
    for j in jumps:
        t, fl = j["t"], j["flight"]
        X = np.stack([np.where(fl, 0.0, 1.0), np.where(fl, 1.0, 0.0), np.where(fl, t, 0.0)], 1)
        z = j["y"] - np.where(fl, 0.5 * j["g"] * j["k"] * t * t, 0.0)
        prep.append((X, np.abs(t[:, None] - t[None, :]), np.linalg.inv(j["prec"]), z, j))

    def reml(log_p, kern):
        total = 0.0
        for X, D, Sig, _, _ in prep:
            K = kern(D, np.exp(log_p)) + 1e-8 * np.eye(len(D))
            Ki = np.linalg.inv(K)
            A = X.T @ Ki @ X
            P = Ki - Ki @ X @ np.linalg.solve(A, X.T @ Ki)
            total += 0.5 * (np.sum(P * Sig) + np.linalg.slogdet(K)[1] + np.linalg.slogdet(A)[1])
        return total

    out = {}
    for name, (kern, p0) in FAMILIES.items():
        r = minimize(
            reml,
            np.log(p0),
            args=(kern,),
            method="Nelder-Mead",
            options={"maxiter": 3000, "xatol": 1e-4, "fatol": 1e-4},
        )
        p = np.exp(r.x)
        stated = true = 0.0
        for X, D, Sig, z, j in prep:
            Ki = np.linalg.inv(kern(D, p) + 1e-8 * np.eye(len(D)))
            A = np.linalg.inv(X.T @ Ki @ X)
            beta = A @ X.T @ Ki @ z
            grad = np.array([1.0, -1.0, beta[2] / (j["g"] * j["k"])])  # d(s - apex)
            stated += grad @ A @ grad
            true += grad @ A @ X.T @ Ki @ Sig @ Ki @ X @ A @ grad
        out[name] = {
            "reml_nll": float(r.fun),
            "params": [float(x) for x in p],
            "stated_over_true_variance": float(stated / true),
        }
    print(json.dumps(out, indent=1))
    return out


if __name__ == "__main__":
    main()
