"""The information floor of the noise case: generalised least squares with the truth.

How good can any height estimate from these frames be? For the noise part of
`accuracy.py` (fractal noise A = 2 px, d = 2.5 m, no pitch or drift) the rows are
linear in the unknowns once the scale is fixed: standing row ``s``, and per jump the
parabola ``c0 + c1 t + c2 t^2`` with ``c2 = g k / 2`` (``k`` px per metre). With the
noise's exact covariance, generalised least squares (GLS) is the best linear unbiased
estimate, so its limits of agreement (LOA) bound every method that uses the same frames
(the Bayesian model included, whose posterior mean is GLS-like with an estimated
covariance). Four oracles, on the frames the model sees (`prepare_study`):

- ``gls_known_scale``: true ``k`` (and so ``c2``), standing row per jump;
- ``gls_pooled_standing_known_scale``: true ``k``, one standing row per trial;
- ``gls_pooled_standing_trial_scale``: one standing row and one ``c2`` per trial;
- ``gls_pooled_standing_study_scale``: one standing row per trial, one ``c2`` for the
  study (what one marker side shared by all trials allows).

The covariance of the simulator's fractal value noise (bayesjump.simulate.noise) is
exact: octave ``o`` holds i.i.d. uniform knots on ``[-A p^o, A p^o]`` (variance
``(A p^o)^2 / 3``) every ``1 / f_o`` seconds, interpolated by the kernel
``phi(u) = 1 - fade(|u|)`` on ``|u| <= 1``, with a uniformly random phase; its
covariance at lag ``tau`` is ``(A p^o)^2 / 3 * R(tau f_o)``, ``R`` the autocorrelation
integral of ``phi``. Octaves are independent and summed.

    .venv/bin/python experiments/accuracy/oracle.py    # ~10 s; prints JSON
"""

from __future__ import annotations

import argparse
import json
import tomllib
from collections import defaultdict
from pathlib import Path

import numpy as np

from bayesjump.simulate.noise import fractal_covariance
from bayesjump.simulate.oracle import noise_study, oracle_jumps

HERE = Path(__file__).resolve().parent


def _jumps(study, *, conf, run, fps):
    """The jumps of accuracy.py's noise study ``study`` (the same seeds) with their
    exact noise precision."""
    items, truth = noise_study(
        run["subjects"],
        run["jumps"],
        noise_px=conf["noise"]["noise_px"],
        size_noise_px=conf["noise"]["size_noise_px"],
        rng=np.random.default_rng([run["seed"], 1, study]),
    )
    return oracle_jumps(items, truth, amplitude_px=conf["noise"]["noise_px"], fps=fps)


def _gls(jumps, *, standing: str, scale: str):
    """Heights from one GLS fit of ``jumps``.

    Unknowns: standing row per jump or per trial; ``c2`` known (true scale), per trial,
    or one for all; ``c0, c1`` per jump.
    """
    trials = sorted({j["key"] for j in jumps})
    tix = {k: i for i, k in enumerate(trials)}
    n_s = len(jumps) if standing == "jump" else len(trials)
    n_c2 = {"known": 0, "trial": len(trials), "study": 1}[scale]
    n = n_s + n_c2 + 2 * len(jumps)
    A, b, cols = np.zeros((n, n)), np.zeros(n), []
    for q, j in enumerate(jumps):
        t, y, fl = j["t"], j["y"], j["flight"]
        si = q if standing == "jump" else tix[j["key"]]
        idx, X = [si], [np.where(fl, 0.0, 1.0)]
        if scale == "known":
            y = y - np.where(fl, 0.5 * j["g"] * j["k"] * t * t, 0.0)
        else:
            idx.append(n_s + (tix[j["key"]] if scale == "trial" else 0))
            X.append(np.where(fl, t * t, 0.0))
        idx += [n_s + n_c2 + 2 * q, n_s + n_c2 + 2 * q + 1]
        X += [np.where(fl, 1.0, 0.0), np.where(fl, t, 0.0)]
        X = np.stack(X, axis=1)
        A[np.ix_(idx, idx)] += X.T @ j["prec"] @ X
        b[idx] += X.T @ j["prec"] @ y
        cols.append(idx)
    beta = np.linalg.solve(A, b)
    heights = []
    for j, idx in zip(jumps, cols, strict=True):
        v = beta[idx]
        s0, (c0, c1) = v[0], v[-2:]
        k = j["k"] if scale == "known" else 2.0 * v[1] / j["g"]
        apex = c0 - c1 * c1 / (2.0 * k * j["g"])
        heights.append((s0 - apex) / k)
    return np.array(heights)


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    ap.add_argument("--config", default=str(HERE / "config.toml"))
    ap.add_argument("--studies", type=int, help="override the number of noise studies")
    args = ap.parse_args(argv)
    conf = tomllib.loads(Path(args.config).read_text())
    run = conf["run"]
    fps = 240.0  # the simulator's default frame rate
    rows = defaultdict(list)
    for s in range(args.studies or run["studies"]):
        jumps = _jumps(s, conf=conf, run=run, fps=fps)
        truth = np.array([j["true_m"] for j in jumps])
        rows["classic"] += list(np.array([j["classic_m"] for j in jumps]) - truth)
        for name, standing, scale in (
            ("gls_known_scale", "jump", "known"),
            ("gls_pooled_standing_known_scale", "trial", "known"),
            ("gls_pooled_standing_trial_scale", "trial", "trial"),
            ("gls_pooled_standing_study_scale", "trial", "study"),
        ):
            rows[name] += list(_gls(jumps, standing=standing, scale=scale) - truth)
    loa = {k: 1.96 * 100 * float(np.std(v, ddof=1)) for k, v in rows.items()}
    out = {
        "jumps": len(rows["classic"]),
        "loa_cm": loa,
        "ratio_to_classic": {k: v / loa["classic"] for k, v in loa.items()},
        "noise_lag1_correlation": float(
            fractal_covariance([1 / fps], amplitude_px=1.0, fps=fps)[0]
            / fractal_covariance([0.0], amplitude_px=1.0, fps=fps)[0]
        ),
    }
    print(json.dumps(out, indent=1))
    return out


if __name__ == "__main__":
    main()
