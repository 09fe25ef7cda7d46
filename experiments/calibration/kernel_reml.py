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

Each family is evaluated as the model evaluates it (each residual conditioned on the
``NOISE_NEIGHBOURS`` frames before it within its segment, standing and flight
unlinked), whose implied precision is ``(I - W)' D^-1 (I - W)``; ``--exact`` adds the
exact Gaussian process over all of a jump's frames.

    .venv/bin/python experiments/calibration/kernel_reml.py     # ~45 s; prints JSON
"""

from __future__ import annotations

import itertools
import json
from pathlib import Path

import numpy as np
from scipy.optimize import minimize

from bayesjump.simulate.oracle import noise_study, oracle_jumps

HERE = Path(__file__).resolve().parent


def matern32(D, sd, length):
    a = np.sqrt(3.0) * D / length
    return sd * sd * (1.0 + a) * np.exp(-a)


def matern52(D, sd, length):
    a = np.sqrt(5.0) * D / length
    return sd * sd * (1.0 + a + a * a / 3.0) * np.exp(-a)


def octaves(n):
    """``[noise] octaves = n``: Matérn-3/2 at lengths l / 2^o, SDs sd r^o; plus white."""

    def kern(D, p):  # p = sd, length, ratio, white
        out = p[3] ** 2 * (D == 0)
        for o in range(n):
            out = out + matern32(D, p[0] * p[2] ** o, p[1] / 2**o)
        return out

    return kern


#: name -> (kernel(D, params), starting params)
FAMILIES = {
    "matern32 + white (octaves = 1)": (
        lambda D, p: matern32(D, p[0], p[1]) + p[2] ** 2 * (D == 0),
        [1.0, 0.08, 0.01],
    ),
    "matern32 octaves = 2 + white (the default model)": (octaves(2), [1.0, 0.15, 0.5, 0.01]),
    "matern52 + white": (
        lambda D, p: matern52(D, p[0], p[1]) + p[2] ** 2 * (D == 0),
        [1.0, 0.08, 0.01],
    ),
    "matern32 + matern32 + white": (
        lambda D, p: matern32(D, p[0], p[1]) + matern32(D, p[2], p[3]) + p[4] ** 2 * (D == 0),
        [0.8, 0.15, 0.4, 0.03, 0.01],
    ),
}


def vecchia_precision(K, segment, m):
    """Precision implied by conditioning each frame on the ``m`` before it in its segment.

    ``K``: the kernel's covariance of the frames (time order); ``segment``: an id per
    frame (no conditioning across segments). ``(I - W)' D^-1 (I - W)``, row *i* of ``W``
    the Gaussian-conditional weights, ``D`` the conditional variances.
    """
    n = K.shape[0]
    B, d_inv = np.eye(n), np.zeros(n)
    for i in range(n):
        nb = [i - a for a in range(1, m + 1) if i - a >= 0 and segment[i - a] == segment[i]]
        v = K[i, i]
        if nb:
            w = np.linalg.solve(K[np.ix_(nb, nb)], K[nb, i])
            v = K[i, i] - K[nb, i] @ w
            B[i, nb] = -w
        d_inv[i] = 1.0 / v
    return B.T @ (d_inv[:, None] * B)


def main(argv=None) -> dict:
    import argparse

    from bayesjump.bayes.data import NOISE_NEIGHBOURS

    ap = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    ap.add_argument("--jumps", type=int, default=8, help="jumps of the first study used")
    ap.add_argument("--exact", action="store_true", help="also the exact Gaussian process")
    args = ap.parse_args(argv)
    # the first noise study of experiments/accuracy (its seeds: [7, 1, study])
    items, truth = noise_study(
        6, 11, noise_px=2.0, size_noise_px=0.3, rng=np.random.default_rng([7, 1, 0])
    )
    jumps = oracle_jumps(items, truth, amplitude_px=2.0, fps=240.0)[: args.jumps]
    prep = []
    for j in jumps:
        t, fl = j["t"], j["flight"]
        X = np.stack([np.where(fl, 0.0, 1.0), np.where(fl, 1.0, 0.0), np.where(fl, t, 0.0)], 1)
        z = j["y"] - np.where(fl, 0.5 * j["g"] * j["k"] * t * t, 0.0)
        prep.append((X, np.abs(t[:, None] - t[None, :]), np.linalg.inv(j["prec"]), z, j))

    def precision(kern, p, D, j, vecchia):
        K = kern(D, p) + 1e-8 * np.eye(len(D))
        if vecchia:
            return vecchia_precision(K, j["segment"], NOISE_NEIGHBOURS)
        return np.linalg.inv(K)

    def reml(log_p, kern, vecchia):
        total = 0.0
        for X, D, Sig, _, j in prep:
            Ki = precision(kern, np.exp(log_p), D, j, vecchia)
            A = X.T @ Ki @ X
            P = Ki - Ki @ X @ np.linalg.solve(A, X.T @ Ki)
            total += 0.5 * (np.sum(P * Sig) - np.linalg.slogdet(Ki)[1] + np.linalg.slogdet(A)[1])
        return total

    out = {}
    modes = [("the model's Vecchia", True)] + ([("exact GP", False)] if args.exact else [])
    for (name, (kern, p0)), (mode, vecchia) in itertools.product(FAMILIES.items(), modes):
        r = minimize(
            reml,
            np.log(p0),
            args=(kern, vecchia),
            method="Nelder-Mead",
            options={"maxiter": 4000, "xatol": 1e-4, "fatol": 1e-4},
        )
        p = np.exp(r.x)
        stated = true = 0.0
        for X, D, Sig, z, j in prep:
            Ki = precision(kern, p, D, j, vecchia)
            A = np.linalg.inv(X.T @ Ki @ X)
            beta = A @ X.T @ Ki @ z
            grad = np.array([1.0, -1.0, beta[2] / (j["g"] * j["k"])])  # d(s - apex)
            stated += grad @ A @ grad
            true += grad @ A @ X.T @ Ki @ Sig @ Ki @ X @ A @ grad
        out[f"{name}, {mode}"] = {
            "reml_nll": float(r.fun),
            "params": [float(x) for x in p],
            "stated_over_true_variance": float(stated / true),
        }
    print(json.dumps(out, indent=1))
    return out


if __name__ == "__main__":
    main()
