"""The jumps of a simulated study with the exact covariance of their tracking noise.

With the simulator's fractal noise known exactly (:func:`~bayesjump.simulate.noise.
fractal_covariance`), generalised least squares on the frames the model sees is the
best linear unbiased estimate: the information floor every method using the same frames
is measured against (``experiments/accuracy/oracle.py``), and the reference a noise
kernel's fit is checked with (``experiments/calibration/kernel_reml.py``).

Layering: part of ``simulate``; it lays the frames out through
:func:`bayesjump.bayes.study.prepare_study` (imported inside the function).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np

from bayesjump.simulate.noise import fractal_covariance

__all__ = ["noise_study", "oracle_jumps"]


def noise_study(
    n_subjects: int,
    n_jumps: int,
    *,
    noise_px: float,
    size_noise_px: float,
    rng: np.random.Generator,
    drift_m=None,
) -> tuple[list, dict]:
    """A study whose only perturbation is the tracking noise: fractal noise of
    ``noise_px`` (none at 0) and marker-size noise ``size_noise_px``, every subject at
    2.5 m, no pitch and no spread beyond the population's; one trial per subject.

    ``drift_m``: None (the simulator's default drift), or every jump's depth drift (m),
    ``n_subjects * n_jumps`` in subject order. Returns ``(items, truth)``: the items for
    :func:`~bayesjump.bayes.study.prepare_study` and the truth rows by
    ``(subject, trial, jump)``.
    """
    from bayesjump.simulate import Perturbations, Spread, StudyConfig, simulate_study
    from bayesjump.simulate.population import sample_jump_heights, sample_persons
    from bayesjump.simulate.study import simulate_trial

    cfg = StudyConfig(
        n_subjects=n_subjects,
        n_jumps=n_jumps,
        perturbations=Perturbations(
            noise="fractal" if noise_px > 0 else "none",
            noise_px=noise_px,
            distance_m=2.5,
            size_noise_px=size_noise_px,
        ),
        spread=Spread(),
    )
    if drift_m is None:
        sims = simulate_study(cfg, rng=rng)
        items = [(str(s.subject), str(s.trial), s.trajectory, cfg.g) for s in sims]
        truth = {(str(s.subject), str(s.trial), r["jump"]): r for s in sims for r in s.truth}
        return items, truth
    persons = sample_persons(n_subjects, rng=rng, config=cfg.population)
    items, truth = [], {}
    for i in range(n_subjects):
        h = sample_jump_heights(n_jumps, rng=rng, config=cfg.population)
        traj, rows = simulate_trial(
            h,
            standing_m=float(persons["com_height_m"][i]),
            rng=rng,
            perturbations=cfg.perturbations,
            drift_m=np.asarray(drift_m[i * n_jumps : (i + 1) * n_jumps]),
            g=cfg.g,
        )
        items.append((str(i + 1), "1", traj, cfg.g))
        truth.update({(str(i + 1), "1", r["jump"]): r for r in rows})
    return items, truth


def oracle_jumps(items: Sequence, truth: Mapping, *, amplitude_px: float, fps: float) -> list[dict]:
    """Every fittable jump of a study with fractal noise of ``amplitude_px`` at ``fps``.

    ``items`` as :func:`~bayesjump.bayes.study.prepare_study` takes them, ``truth`` the
    simulator's truth rows by ``(subject, trial, jump)``. Per jump (the frames the model
    keeps): ``key`` (subject, trial), ``t`` (s, about the classic apex), ``y`` (rows),
    ``flight`` (mask), ``segment`` (0 standing, 1 flight: not linked), ``prec`` (the
    inverse of the noise's covariance over the frames, jittered by 1e-6 px^2), ``k``
    (true px per metre), ``g``, ``true_m`` and ``classic_m``.
    """
    from bayesjump.bayes.study import prepare_study

    lags = np.arange(4 * int(fps)) / fps
    cov_lag = fractal_covariance(lags, amplitude_px=amplitude_px, fps=fps)
    data = prepare_study(items).data
    out = []
    for i, j in enumerate(data.jumps):
        t = truth[(j.subject, j.trial, j.jump)]
        m = data.mask[i]
        ts, y, fl = data.t_rel_s[i][m], data.y_px[i][m], data.flight[i][m]
        lag = np.rint(np.abs(ts[:, None] - ts[None, :]) * fps).astype(int)
        cov = np.where(lag < lags.size, cov_lag[np.minimum(lag, lags.size - 1)], 0.0)
        prec = np.linalg.inv(cov + 1e-6 * np.eye(ts.size))
        out.append(
            dict(
                key=(j.subject, j.trial),
                t=ts,
                y=y,
                flight=fl,
                segment=np.cumsum(data.dt_s[i][m] > 1e3),  # standing, flight: unlinked
                prec=prec,
                k=t["focal_px"] / t["distance_m"],
                g=t["g"],
                true_m=t["height_true_m"],
                classic_m=j.height_m,
            )
        )
    return out
