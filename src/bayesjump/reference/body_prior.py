"""The body term's priors, learned from real motion capture (opencap-dj drop jumps).

For every drop jump's rebound the force plates give the flight (take-off, landing); in
it the centre of mass follows a parabola with g. Each tracked point's height over that
flight is fitted with a parabola (:func:`bayesjump.body.fit_flight`): its apparent g
gives the curvature deficit ``eps = 1 - g_eff / g``, the rest is the wave. Tracked
points: the sacrum (mean of L.PSIS and r.PSIS), the hip-centre midpoint (mean of L_HJC
and R_HJC, what a pose model tracks) and, for comparison, C7. Also: the point's height
above standing at take-off, and who the subjects are (segment lengths, body weight).
:func:`summarize` pools a point's jumps over subjects into the numbers of a prior file
(:func:`toml_text`, read back by :func:`bayesjump.body.load_body_prior`).

Used by ``experiments/body/learn.py`` (which writes ``models/body/*.toml``) and the
held-out check ``experiments/realdata/heldout.py``. Not re-exported by
:mod:`bayesjump.reference`.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from bayesjump.body import fit_flight
from bayesjump.reference._force import analyze_force, read_force
from bayesjump.reference._mocap import read_trc

__all__ = [
    "PAPER000",
    "POINTS",
    "SEGMENTS",
    "STATIC",
    "SUBJECTS",
    "G",
    "face_from_paper",
    "learn",
    "rebound",
    "summarize",
    "toml_text",
    "wave_reml",
]

G = 9.81  # the lab's g is not given (experiments/realdata uses 9.81 too)
SUBJECTS = {
    "Subject4": ["DJ1", "DJ2", "DJ3", "DJAsym1", "DJAsym2", "DJAsym3"],
    "OpenCapUnfiltered": ["DJ1", "DJ4", "DJ5"],
}
STATIC = {"Subject4": "static1"}
POINTS = {
    "sacrum": ("L.PSIS", "r.PSIS"),
    "hip_centre": ("L_HJC", "R_HJC"),
    "c7": ("C7", "C7"),
}
SEGMENTS = {
    "thigh (L_HJC-L_knee)": ("L_HJC", "L_knee"),
    "shank (L_knee-L_ankle)": ("L_knee", "L_ankle"),
    "hip-centre width": ("L_HJC", "R_HJC"),
    "ASIS width": ("L.ASIS", "r.ASIS"),
    "trunk (C7-L.PSIS)": ("C7", "L.PSIS"),
}
# paper 000 (66 jumps, 6 subjects, vs motion capture): sacrum ArUco marker bias +0.85 cm,
# SD 1.08 cm; face tracking bias +1.52 cm, SD 2.85 cm
PAPER000 = {"marker_bias_cm": 0.85, "marker_sd_cm": 1.08, "face_bias_cm": 1.52, "face_sd_cm": 2.85}


def point_height(m, point: str) -> np.ndarray:
    a, b = POINTS[point]
    return 0.5 * (m.marker(a)[:, 1] + m.marker(b)[:, 1])


def rebound(data_dir: str | Path, subject: str, trial: str, *, g: float = G):
    """Marker data and the rebound's force-plate jump (the last flight of the trial)."""
    d = Path(data_dir) / subject
    m = read_trc(d / f"{trial}.trc")
    fr = read_force(d / f"{trial}_grf.mot")
    return m, fr, analyze_force(fr, g=g)[-1]


def body_weight_from_impulse(m, fr, fj, *, g: float = G) -> float:
    """Body weight (N) from the rebound's contact, for subjects without a static trial.

    Between the box landing (velocity ``v0``, the sacrum's at first contact) and take-off
    (``v1 = g T / 2`` from the flight time), ``J = W dt + (W / g)(v1 - v0)``.
    """
    f, t = fr.fz_n, fr.t_s
    i1 = int(np.searchsorted(t, fj.t_takeoff_s))
    i0 = int(np.flatnonzero(f[:i1] > 20.0)[0])
    dt = 1.0 / fr.fs_hz
    v = np.gradient(point_height(m, "sacrum"), m.t_s)
    v0 = float(np.interp(t[i0], m.t_s, v))
    v1 = g * fj.flight_time_s / 2
    return float(np.sum(f[i0:i1]) * dt / ((i1 - i0) * dt + (v1 - v0) / g))


def segments(m) -> dict[str, float]:
    return {
        k: float(np.nanmedian(np.linalg.norm(m.marker(a) - m.marker(b), axis=1)))
        for k, (a, b) in SEGMENTS.items()
    }


def matern32(ds, sd, length):
    c = math.sqrt(3.0) * np.abs(ds) / length
    return sd * sd * (1.0 + c) * np.exp(-c)


def wave_reml(waves, *, white_m=3e-4):
    """Matérn-3/2 amplitude and length (normalised time) of the waves, by REML.

    Each jump's wave is one draw of a Matérn-3/2 process with the parabola's own terms (a
    quadratic in ``s``) projected out, plus the motion capture's white noise
    ``white_m``. Amplitude and length trade off along a ridge (a long, large process is
    mostly a parabola), so for each length the amplitude is the one whose projected draws
    have the waves' mean square; the length is then the REML optimum on a grid. Returns
    ``(sd_m, length_rel)``.
    """
    ms = np.mean([np.mean(r * r) for _, r in waves])
    best = (-np.inf, None, None)
    for length in np.geomspace(0.03, 1.5, 36):
        # E|P f|^2 / n for unit SD, averaged over the jumps' sample times
        unit = []
        for s, _ in waves:
            X = np.stack([np.ones_like(s), s, s * s], axis=1)
            P = np.eye(s.size) - X @ np.linalg.pinv(X)
            unit.append(np.trace(P @ matern32(s[:, None] - s[None, :], 1.0, length) @ P) / s.size)
        sd = math.sqrt(max(ms - white_m**2, 1e-12) / np.mean(unit))
        ll = 0.0
        for s, r in waves:
            K = matern32(s[:, None] - s[None, :], sd, length) + white_m**2 * np.eye(s.size)
            X = np.stack([np.ones_like(s), s, s * s], axis=1)
            L = np.linalg.cholesky(K)
            Ki_X = np.linalg.solve(K, X)
            Ki_r = np.linalg.solve(K, r)
            A = X.T @ Ki_X
            q = r @ Ki_r - (X.T @ Ki_r) @ np.linalg.solve(A, X.T @ Ki_r)
            ll += -np.sum(np.log(np.diag(L))) - 0.5 * np.linalg.slogdet(A)[1] - 0.5 * q
        if ll > best[0]:
            best = (ll, sd, length)
    return float(best[1]), float(best[2])


WINDOW_FPS = 240.0
"""Frame rate (Hz) at which :func:`window_fit` resamples the 100 Hz motion capture: a
slow-motion phone's, the rate of ``experiments/realdata``."""


def window_fit(t_s, y_m, standing_m: float, *, g: float = G) -> dict[str, float]:
    """The point's height as the pipeline sees it: paper 000's free-fall window and parabola.

    The height (m, resampled to :data:`WINDOW_FPS` by a cubic spline) goes through the
    classic method (:func:`bayesjump.classic.analyze_trajectory`, paper 000's thresholds,
    standing level given) as a trajectory of 1 px per mm; its free-fall window is then
    fitted with a parabola of free curvature. The window starts and ends in contact
    (the threshold is 0.1 of the trajectory's range above standing, the point leaves the
    ground 12-17 cm up), so its apparent g differs from the flight's
    (:func:`bayesjump.body.fit_flight`): this one is what the model fits. Returns the
    window's curvature deficit ``curvature`` (``1 - g_eff / g``), ``apex_m`` (the
    point's highest position above the parabola's vertex: the point's rise is the
    vertex's plus this), the window's start and end times, and the rise.

    Raises
    ------
    FitError
        The classic method finds no measurable jump.
    """
    from scipy.interpolate import CubicSpline

    from bayesjump.classic import ClassicConfig, analyze_trajectory
    from bayesjump.errors import FitError
    from bayesjump.trajectory import Trajectory

    t = np.asarray(t_s, float)
    ok = np.isfinite(y_m)
    tt = np.arange(t[ok][0], t[ok][-1], 1.0 / WINDOW_FPS)
    yy = CubicSpline(t[ok], np.asarray(y_m, float)[ok])(tt)
    rows = -1000.0 * yy
    traj = Trajectory(t_s=tt, x_px=np.zeros_like(tt), y_px=rows)
    cfg = ClassicConfig(standing=-1000.0 * standing_m)
    jumps = [j for j in analyze_trajectory(traj, g=g, config=cfg) if j.ok]
    if not jumps:
        raise FitError("the classic method found no jump in the motion capture")
    j = max(jumps, key=lambda r: r.height_m)  # the rebound
    ff = np.asarray(j.freefall_idx)
    c = np.polyfit(tt[ff], yy[ff], 2)
    vertex = c[2] - c[1] ** 2 / (4.0 * c[0])
    top = float(np.max(yy[ff]))
    return {
        "curvature": float(1.0 + 2.0 * c[0] / g),
        "apex_m": top - float(vertex),
        "t_start_s": float(tt[ff[0]]),
        "t_end_s": float(tt[ff[-1]]),
        "rise_m": top - standing_m,
    }


def learn(data_dir: str | Path, *, g: float = G):
    """Per jump and point: curvature, wave, take-off offset; per subject: who it is.

    ``data_dir`` is the opencap-dj folder (one folder per subject of :data:`SUBJECTS`).
    Returns ``(jumps, people, box)``: one dict per (jump, point), per subject its
    segment lengths and body weights, and per point the box height (on-box minus static
    standing, from the subject with a static trial).
    """
    data = Path(data_dir)
    jumps, people = [], {}
    motions = {}  # (subject, trial): the capture and the rebound, read once
    box = {}
    for subject, trials in SUBJECTS.items():
        seg, bw = [], []
        standing = {}
        if subject in STATIC:
            st = read_trc(data / subject / f"{STATIC[subject]}.trc")
            standing = {p: float(np.nanmedian(point_height(st, p))) for p in POINTS}
            sf = read_force(data / subject / f"{STATIC[subject]}_grf.mot")
            people[subject] = {"static_weight_n": float(np.mean(sf.fz_n))}
        for trial in trials:
            m, fr, fj = rebound(data, subject, trial, g=g)
            motions[(subject, trial)] = m, fj
            seg.append(segments(m))
            bw.append(body_weight_from_impulse(m, fr, fj, g=g))
            for p in POINTS:
                y = point_height(m, p)
                ff = fit_flight(m.t_s, y, fj.t_takeoff_s, fj.t_landing_s, g=g)
                on_box = float(np.nanmedian(y[:20]))
                y_to = float(np.interp(fj.t_takeoff_s, m.t_s, y))
                apex = float(np.nanmax(y[(m.t_s >= fj.t_takeoff_s) & (m.t_s <= fj.t_landing_s)]))
                jumps.append(
                    {
                        "subject": subject,
                        "trial": trial,
                        "point": p,
                        "flight_time_s": fj.flight_time_s,
                        "force_flight_m": fj.height_flight_time_m,
                        "g_eff": ff.g_eff,
                        "curvature": ff.curvature,
                        "wave_rms_m": float(np.sqrt(np.mean(ff.wave_m**2))),
                        "rms_known_g_m": ff.rms_known_g_m,
                        "s": ff.s,
                        "wave": ff.wave_m,
                        "on_box_m": on_box,
                        "at_takeoff_m": y_to,
                        "apex_m": apex,
                        "standing_m": standing.get(p, math.nan),
                    }
                )
        people.setdefault(subject, {})
        people[subject].update(
            {
                "segments_m": {k: float(np.mean([s[k] for s in seg])) for k in SEGMENTS},
                "impulse_weight_n": float(np.mean(bw)),
                "impulse_weight_sd_n": float(np.std(bw, ddof=1)),
                "flight_time_s": float(
                    np.mean([j["flight_time_s"] for j in jumps[-3 * len(trials) :: 3]])
                ),
            }
        )
    # box height from the subject with a static trial; assumed the same box for the other
    for p in POINTS:
        sel = [j for j in jumps if j["point"] == p and np.isfinite(j["standing_m"])]
        box[p] = float(np.mean([j["on_box_m"] - j["standing_m"] for j in sel]))
    for j in jumps:
        if not np.isfinite(j["standing_m"]):
            j["standing_m"] = j["on_box_m"] - box[j["point"]]
            j["standing_from_box"] = True
        j["takeoff_offset_m"] = j["at_takeoff_m"] - j["standing_m"]
        j["rise_takeoff_apex_m"] = j["apex_m"] - j["at_takeoff_m"]
        m, fj = motions[(j["subject"], j["trial"])]
        w = window_fit(m.t_s, point_height(m, j["point"]), j["standing_m"], g=g)
        j.update(
            window_curvature=w["curvature"],
            window_apex_m=w["apex_m"],
            window_start_s=w["t_start_s"] - fj.t_takeoff_s,
            window_end_s=w["t_end_s"] - fj.t_landing_s,
        )
    return jumps, people, box


def summarize(jumps, point, subjects=None, *, wave=None):
    """Hierarchical summary of one point's curvature (and take-off offset) over subjects.

    ``wave``: None fits the wave's amplitude and length by :func:`wave_reml`; a pair
    ``(sd_m, length_rel)`` is used as it is (a fit whose model has no wave term).
    """
    subjects = subjects or list(SUBJECTS)
    sel = [j for j in jumps if j["point"] == point and j["subject"] in subjects]
    by = {s: [j for j in sel if j["subject"] == s] for s in subjects}
    curv = _levels(by, subjects, "window_curvature")
    apex = _levels(by, subjects, "window_apex_m")
    flight = _levels(by, subjects, "curvature")
    offs = np.array([np.mean([j["takeoff_offset_m"] for j in by[s]]) for s in subjects])
    off_all = np.array([j["takeoff_offset_m"] for j in sel])
    sd_w, len_w = wave if wave is not None else wave_reml([(j["s"], j["wave"]) for j in sel])
    return {
        "point": point,
        "subjects": subjects,
        "curvature_by_subject": curv["by_subject"],
        "curvature_mean": curv["mean"],
        "curvature_subject_sd": curv["subject_sd"],
        "curvature_jump_sd": curv["jump_sd"],
        "apex_by_subject_m": apex["by_subject"],
        "apex_mean_m": apex["mean"],
        "apex_subject_sd_m": apex["subject_sd"],
        "apex_jump_sd_m": apex["jump_sd"],
        "flight_curvature_by_subject": flight["by_subject"],
        "flight_curvature_mean": flight["mean"],
        "wave_sd_m": sd_w,
        "wave_length_rel": len_w,
        "wave_rms_m": float(np.sqrt(np.mean([j["wave_rms_m"] ** 2 for j in sel]))),
        "wave_jump_rms_m": wave_jump_rms(
            [[(j["s"], j["wave"]) for j in by[x] if j["wave"] is not None] for x in subjects]
        ),
        "takeoff_by_subject_m": dict(zip(subjects, map(float, offs), strict=True)),
        "takeoff_offset_mean_m": float(np.mean(offs)),
        "takeoff_offset_sd_m": float(
            np.hypot(
                np.std(offs, ddof=1) if len(offs) > 1 else 0.0,
                np.std(off_all - np.repeat(offs, [len(by[s]) for s in subjects]), ddof=1),
            )
        ),
    }


def _levels(by: dict, subjects, key: str) -> dict:
    """A per-jump quantity's person means, their mean and SD, and the jumps' SD about
    their person's mean (pooled, ``n - people`` degrees of freedom)."""
    means = np.array([np.mean([j[key] for j in by[s]]) for s in subjects])
    within = np.concatenate(
        [[j[key] for j in by[s]] - m for s, m in zip(subjects, means, strict=True)]
    )
    dof = len(within) - len(subjects)
    return {
        "by_subject": dict(zip(subjects, map(float, means), strict=True)),
        "mean": float(np.mean(means)),
        "subject_sd": float(np.std(means, ddof=1)) if len(means) > 1 else math.nan,
        "jump_sd": float(np.sqrt(np.sum(within**2) / dof)) if dof > 0 else math.nan,
    }


def wave_jump_rms(people, *, grid: int = 65) -> float:
    """RMS of each jump's wave about its person's mean wave (m).

    ``people``: per person a list of ``(s, wave_m)``, each wave on its jump's normalised
    flight time ``s`` in [0, 1]. The waves are put on one grid of ``s``; each person's
    mean is removed, and the squared residuals are scaled by ``n / (n - 1)`` (``n`` that
    person's jumps) for the mean's own error. People with one jump are left out."""
    u = np.linspace(0.0, 1.0, grid)
    ss, dof = 0.0, 0
    for jumps in people:
        if len(jumps) < 2:
            continue
        w = np.array([np.interp(u, np.asarray(s), np.asarray(x)) for s, x in jumps])
        r = w - w.mean(axis=0)
        ss += float(np.sum(r * r))
        dof += (len(jumps) - 1) * grid
    return math.sqrt(ss / dof) if dof else math.nan


def face_from_paper(sacrum: dict) -> dict:
    """The face's term, derived: no head markers in the data (C7 is the lowest neck
    vertebra). Paper 000's face errors against its sacrum marker's: mean x 1.79
    (bias 1.52 / 0.85 cm), spreads x 2.64 (SD 2.85 / 1.08 cm)."""
    mean_f = PAPER000["face_bias_cm"] / PAPER000["marker_bias_cm"]
    sd_f = PAPER000["face_sd_cm"] / PAPER000["marker_sd_cm"]
    out = dict(sacrum)
    out.update(
        point="face",
        curvature_mean=sacrum["curvature_mean"] * mean_f,
        curvature_subject_sd=sacrum["curvature_subject_sd"] * sd_f,
        curvature_jump_sd=sacrum["curvature_jump_sd"] * sd_f,
        wave_sd_m=sacrum["wave_sd_m"] * sd_f,
        wave_rms_m=sacrum["wave_rms_m"] * sd_f,
        wave_jump_rms_m=sacrum["wave_jump_rms_m"] * sd_f,
        apex_mean_m=sacrum["apex_mean_m"] * mean_f,
        apex_subject_sd_m=sacrum["apex_subject_sd_m"] * sd_f,
        apex_jump_sd_m=sacrum["apex_jump_sd_m"] * sd_f,
    )
    return out


def toml_text(s: dict, source: str) -> str:
    """The body prior file (``models/body/POINT.toml``) of a :func:`summarize` result."""
    lines = [
        f"# Body term of the {s['point']}: {source}",
        "# Regenerate: python experiments/body/learn.py --write (experiments/body/README.md)",
        f'point = "{s["point"]}"',
        f'source = "{source}"',
        "",
        "[curvature]  # eps = 1 - g_eff / g over paper 000's free-fall window (what the model",
        "# fits; it starts and ends in contact): heights read 1 / (1 - eps) high",
        f"mean = {s['curvature_mean']:.4f}",
        f"subject_sd = {s['curvature_subject_sd']:.4f}",
        f"jump_sd = {s['curvature_jump_sd']:.4f}",
        "",
        "[apex]  # the point's highest position above that window's parabola vertex (m)",
        f"mean_m = {s['apex_mean_m']:.4f}",
        f"subject_sd_m = {s['apex_subject_sd_m']:.4f}",
        f"jump_sd_m = {s['apex_jump_sd_m']:.4f}",
        "",
        "[wave]  # Matérn-3/2 in normalised flight time, after the parabola",
        f"sd_m = {s['wave_sd_m']:.4f}  # of the process before the parabola is projected out",
        f"rms_m = {s['wave_rms_m']:.4f}  # after: the waves' RMS",
        *(
            [f"jump_rms_m = {s['wave_jump_rms_m']:.4f}  # a jump's wave about its person's mean"]
            if math.isfinite(s.get("wave_jump_rms_m", math.nan))
            else []
        ),
        f"length_rel = {s['wave_length_rel']:.3f}",
        "",
        "[takeoff]  # the point's height above standing when the feet leave the ground",
        f"offset_mean_m = {s['takeoff_offset_mean_m']:.4f}",
        f"offset_sd_m = {s['takeoff_offset_sd_m']:.4f}",
        "",
    ]
    return "\n".join(lines)
