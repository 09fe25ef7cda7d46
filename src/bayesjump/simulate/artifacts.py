"""Tracking artifacts injected into a jump's rows: what the outlier checks must find.

Four kinds, each added to the rows of one flight (take-off to landing): a head nod (a
smooth bump: the head tilts and comes back), a marker slip that stays (a step) or
wobbles (soft tissue under the strap), and a tracker glitch (a few frames displaced).
Used by the injected-artifact study (``experiments/artifacts``: one
:func:`artifact_trial` per trial) and the real-data validation
(``experiments/realdata``). The draws take an explicit generator.
"""

from __future__ import annotations

import numpy as np

from bayesjump.errors import InputError

__all__ = ["ARTIFACT_KINDS", "STUDY_ARTIFACTS", "artifact_trial", "inject_artifact"]

ARTIFACT_KINDS = ("head_nod", "slip_step", "slip_sway", "glitch")
"""What :func:`inject_artifact` can add."""

STUDY_ARTIFACTS = (*ARTIFACT_KINDS, "stepping")
"""What the artifact study injects (stepping: a depth drift, in the simulator)."""


def _smoothstep(x):
    return 0.5 * (1.0 + np.tanh(0.5 * x))  # the logistic, without overflow


def inject_artifact(
    t_s, y_px, kind: str, amp_m: float, flight_s, *, px_per_m: float, rng: np.random.Generator
) -> np.ndarray:
    """The rows ``y_px`` with one artifact added to the flight ``flight_s = (t_takeoff,
    t_landing)``.

    Rows grow downward; an amplitude in metres at the subject becomes
    ``amp_m * px_per_m`` pixels; the sign is random. Where and how wide the artifact
    is, is drawn from ``rng``: a head nod is a Gaussian bump of SD 30-70 ms centred in
    the middle 60 % of the flight, a slip step a 5 ms logistic step there, a slip sway a
    3-6 Hz sine under a half-sine envelope over the flight, a glitch 1-3 consecutive
    frames in the middle 80 %. Returns a new array.
    """
    if kind not in ARTIFACT_KINDS:
        raise InputError(f"artifact kind must be one of {', '.join(ARTIFACT_KINDS)}, not {kind!r}")
    t = np.asarray(t_s, float)
    t0, t1 = flight_s
    T = t1 - t0
    sign = rng.choice([-1.0, 1.0])
    a = sign * amp_m * px_per_m
    y = np.array(y_px, float)
    if kind == "head_nod":
        c = rng.uniform(t0 + 0.2 * T, t1 - 0.2 * T)
        w = rng.uniform(0.03, 0.07)
        y += a * np.exp(-0.5 * ((t - c) / w) ** 2)
    elif kind == "slip_step":
        c = rng.uniform(t0 + 0.2 * T, t1 - 0.2 * T)
        y += a * _smoothstep((t - c) / 0.005)
    elif kind == "slip_sway":
        f = rng.uniform(3.0, 6.0)
        ph = rng.uniform(0, 2 * np.pi)
        win = (t >= t0) & (t <= t1)
        env = np.sin(np.pi * np.clip((t - t0) / T, 0, 1))
        y += np.where(win, a * env * np.sin(2 * np.pi * f * (t - t0) + ph), 0.0)
    else:  # glitch: tracker confusion
        n = int(rng.integers(1, 4))
        i0 = int(np.searchsorted(t, rng.uniform(t0 + 0.1 * T, t1 - 0.1 * T)))
        y[i0 : i0 + n] += a
    return y


def artifact_trial(task: tuple[dict, int]) -> tuple[list[dict], str]:
    """One trial of the artifact study: ``(rows, note)`` for ``task = (cfg, trial)``.

    Simulates one subject at one distance (``cfg`` as ``experiments/artifacts/
    config.toml``), gives each jump one artifact or none, runs the classic algorithm
    and the checks, and gives one row per detected jump matched to a simulated one.
    The trial draws from its own stream, ``default_rng([cfg["seed"], trial])``, so it
    gives the same rows wherever and in whatever order it runs. ``note`` says why a
    trial gave no rows ("" otherwise).
    """
    import dataclasses

    from bayesjump.checks import check_trajectory_jumps
    from bayesjump.classic import analyze_trajectory
    from bayesjump.simulate import Perturbations, sample_jump_heights, simulate_trial

    cfg, trial = task
    rng = np.random.default_rng([int(cfg["seed"]), trial])
    amps = [a / 100 for a in cfg["amplitudes_cm"]]
    cells = [(k, a) for k in ARTIFACT_KINDS for a in amps] + [("stepping", None)]
    n_j = int(cfg["jumps_per_trial"])
    heights = sample_jump_heights(n_j, rng=rng)
    d = float(rng.uniform(*cfg["distance_m"]))
    noise = float(rng.uniform(*cfg["noise_px"]))
    labels = [
        ("clean", 0.0) if rng.random() < cfg["clean_fraction"] else cells[rng.integers(len(cells))]
        for _ in range(n_j)
    ]
    drift = np.zeros(n_j)
    for i, (k, _) in enumerate(labels):
        if k == "stepping":
            drift[i] = rng.choice([-1, 1]) * rng.uniform(*cfg["drift_m"])
    pert = Perturbations(distance_m=d, noise="fractal", noise_px=noise)
    traj, truth = simulate_trial(
        heights, standing_m=1.0, rng=rng, perturbations=pert, drift_m=drift, fps=cfg["fps"]
    )
    y = np.asarray(traj.y_px, float)
    px_per_m = float(traj.meta["focal_px"]) / d
    for i, (k, a) in enumerate(labels):
        if k not in ("clean", "stepping"):
            tj = (truth[i]["t_takeoff_s"], truth[i]["t_landing_s"])
            y = inject_artifact(traj.t_s, y, k, a, tj, px_per_m=px_per_m, rng=rng)
    traj = dataclasses.replace(traj, y_px=y)
    try:
        jumps = analyze_trajectory(traj, g=float(traj.meta["g"]))
    except Exception as exc:  # segmentation failed for the whole trial
        return [], f"trial {trial}: classic failed ({exc})"
    try:
        checks = check_trajectory_jumps(
            traj, jumps, rng=rng, n_draws=int(cfg["n_draws"]), frame_pareto_k=True
        )
    except Exception as exc:
        return [], f"trial {trial}: checks failed ({exc})"
    rows = []
    for j, c in zip(jumps, checks, strict=True):  # detected to simulated jumps by apex time
        i = int(np.argmin([abs(tr["t_apex_s"] - j.t_apex_s) for tr in truth]))
        if abs(truth[i]["t_apex_s"] - j.t_apex_s) > 0.2:
            continue
        k, a = labels[i]
        rows.append(
            {
                "trial": trial,
                "jump": j.jump,
                "artifact": k,
                "amplitude_m": a if a is not None else abs(drift[i]),
                "distance_m": d,
                "noise_px": noise,
                "height_true_m": truth[i]["height_true_m"],
                "height_m": j.height_m,
                "classic_flag": j.flag,
                "rmse_px": j.rmse_px,
                "outlier_score": c.score,
                "outlier_score_abs": c.score_abs,
                "outlier_basis": c.basis,
                "outlier_flag": c.flag,
                "pareto_k": c.pareto_k,
            }
        )
    return rows, ""
