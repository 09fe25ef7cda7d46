"""Real motion through a virtual phone: lab recordings -> realistic pixel trajectories.

Two kinds of real motion are read:

- **Marker motion capture** (OpenSim ``.trc``): the sacrum (mean of ``L.PSIS`` and
  ``r.PSIS``) or the hip joint centres (mean of ``L_HJC`` and ``R_HJC``), with the force
  plates' ``_grf.mot`` beside it for take-off and landing (:func:`marker_motion`).
- **Force plates only** (vertical force): the centre of mass integrated twice from the
  force (:func:`force_motion`, :func:`com_from_force`), for countermovement, squat and
  drop jumps.

:func:`project_motion` then places the motion in front of (or beside) an upright phone
camera at a chosen distance, height and pitch, resamples it to the camera's frame rate,
optionally adds forward travel during the flight (the subject lands nearer or farther
than at take-off), trims the quiet phases to what a real clip holds, projects through
:mod:`bayesjump.camera` and adds tracking noise (:mod:`bayesjump.simulate.noise`). Each
:class:`RealMotion` carries its reference heights: the point's own rise from standing to
the apex (what paper 000's method measures) and the force plate's take-off heights
(``v^2 / 2g`` and ``g T^2 / 8``: the rise after take-off).

Layering: reads the lab files through :mod:`bayesjump.reference` (its readers and
``analyze_force`` / ``body_weight``), imported inside the functions: the rest of
:mod:`bayesjump.simulate` stays free of it.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from bayesjump.camera import CameraSpec
from bayesjump.errors import InputError
from bayesjump.reference.body_prior import POINTS as MARKER_PAIRS
from bayesjump.trajectory import Trajectory

__all__ = [
    "POINTS",
    "RealJump",
    "RealMotion",
    "RealTrial",
    "com_from_force",
    "corpus_motions",
    "film_points",
    "force_motion",
    "lab_to_camera",
    "marker_motion",
    "marker_point",
    "project_motion",
    "real_data_dir",
    "rebound_references",
    "tracking_noise",
]

#: Marker pairs whose mean is the tracked point (the body prior's, by the names used here).
POINTS = {"sacrum": MARKER_PAIRS["sacrum"], "hjc": MARKER_PAIRS["hip_centre"]}

_ONSET_TOL_M = 0.01  # the point leaves standing when it is 1 cm off its starting level


@dataclass(frozen=True)
class RealJump:
    """The reference of one real jump (times in the motion's clock, heights in metres).

    Attributes
    ----------
    t_takeoff_s, t_landing_s
        Force-plate take-off and landing (force crossing its flight threshold).
    t_apex_s, apex_m
        Time and height of the point's highest sample in the flight (parabolic vertex
        of the three samples around it).
    standing_before_m, standing_after_m
        The point's standing height before the jump and after the landing (NaN where
        the motion has no standing there).
    takeoff_height_m
        Force plate: ``v^2 / 2g`` of the take-off velocity (the rise after take-off;
        NaN where the plate cannot give it).
    flight_time_height_m
        Force plate: ``g T^2 / 8``.
    """

    t_takeoff_s: float
    t_landing_s: float
    t_apex_s: float
    apex_m: float
    standing_before_m: float
    standing_after_m: float
    takeoff_height_m: float
    flight_time_height_m: float

    @property
    def rise_before_m(self) -> float:
        """Apex minus the standing height before the jump (paper 000's height)."""
        return self.apex_m - self.standing_before_m

    @property
    def rise_after_m(self) -> float:
        """Apex minus the standing height after the landing (drop and squat jumps)."""
        return self.apex_m - self.standing_after_m

    @property
    def rise_m(self) -> float:
        """The rise above the standing height before, else after, the jump."""
        return self.rise_before_m if math.isfinite(self.standing_before_m) else self.rise_after_m


@dataclass(frozen=True, eq=False)
class RealMotion:
    """A real point's 3-D motion and the reference of its jumps.

    ``pos_m`` is ``(n, 3)`` in the lab frame: forward (towards where the subject
    faces), up, lateral; force-only motions move only up. ``kind`` is ``"cmj"``,
    ``"sj"`` or ``"dj"``; ``point`` is ``"sacrum"``, ``"hjc"`` or ``"com"``.
    """

    name: str
    kind: str
    point: str
    t_s: np.ndarray
    pos_m: np.ndarray
    jumps: tuple[RealJump, ...]
    source: str = ""
    meta: dict = field(default_factory=dict)

    @property
    def height_m(self) -> np.ndarray:
        """The point's height over time."""
        return self.pos_m[:, 1]

    def onset_s(self) -> float:
        """Start of the movement before the first jump.

        The last time before the first take-off at which the point is within 1 cm of
        its height at the motion's start (for a drop jump: the step off the box).
        """
        t, y = self.t_s, self.height_m
        to = self.jumps[0].t_takeoff_s
        y0 = float(np.median(y[t <= t[0] + 0.1]))
        off = np.flatnonzero((np.abs(y - y0) > _ONSET_TOL_M) & (t < to))
        return float(t[off[0]]) if off.size else float(t[0])


@dataclass(frozen=True, eq=False)
class RealTrial:
    """A real motion seen by a virtual camera: the pixels and their truth.

    ``traj`` holds the noisy pixel trajectory (its ``extra`` the world truth
    ``X_m, Y_m, Z_m`` per frame); ``jumps`` the reference of the jumps inside the
    clip, on the clip's clock (``traj.t_s`` starts at 0).
    """

    traj: Trajectory
    motion: RealMotion
    jumps: tuple[RealJump, ...]
    camera: CameraSpec
    distance_m: float
    view: str
    travel_m: float
    t_offset_s: float  # motion time of the clip's first frame


def real_data_dir(start: str | Path | None = None) -> Path | None:
    """The real recordings folder: ``$BAYESJUMP_DATA``, else ``../shared/data`` above
    the repository (or above ``start``); None when neither exists."""
    env = os.environ.get("BAYESJUMP_DATA")
    if env:
        p = Path(env)
        return p if p.is_dir() else None
    here = Path(start) if start is not None else Path(__file__).resolve()
    for parent in (here, *here.parents):
        cand = parent / "shared" / "data"
        if cand.is_dir():
            return cand
    return None


def _apex(t: np.ndarray, y: np.ndarray, lo: int, hi: int) -> tuple[float, float]:
    """Highest sample in [lo, hi) refined by the parabola through its neighbours."""
    i = lo + int(np.argmax(y[lo:hi]))
    if 0 < i < y.size - 1:
        c = np.polyfit(t[i - 1 : i + 2] - t[i], y[i - 1 : i + 2], 2)
        if c[0] < 0:
            tv = -c[1] / (2 * c[0])
            if abs(tv) <= t[i + 1] - t[i]:
                return float(t[i] + tv), float(np.polyval(c, tv))
    return float(t[i]), float(y[i])


def _quietest_level(y: np.ndarray, lo: int, hi: int, n: int, ptp_m: float = 0.01) -> float:
    """Mean of the ``n``-sample window of smallest variance in ``y[lo:hi]``; NaN when
    there is none or its peak-to-peak exceeds ``ptp_m`` (the subject never stands still)."""
    lo, hi = max(lo, 0), min(hi, y.size)
    seg = np.asarray(y[lo:hi], float)
    if seg.size < n:
        return float("nan")
    c = np.concatenate([[0.0], np.cumsum(seg)])
    c2 = np.concatenate([[0.0], np.cumsum(seg * seg)])
    mean = (c[n:] - c[:-n]) / n
    var = (c2[n:] - c2[:-n]) / n - mean**2
    i = int(np.argmin(var))
    if np.ptp(seg[i : i + n]) > ptp_m:
        return float("nan")
    return float(mean[i])


def _settle(t_rel: np.ndarray, p0: np.ndarray, v0: np.ndarray, p1: np.ndarray, dur: float):
    """Cubic Hermite from position ``p0`` with velocity ``v0`` to rest at ``p1``."""
    u = np.clip(t_rel / dur, 0.0, 1.0)[:, None]
    h00 = 2 * u**3 - 3 * u**2 + 1
    h10 = u**3 - 2 * u**2 + u
    h01 = -2 * u**3 + 3 * u**2
    return h00 * p0 + h10 * dur * v0 + h01 * p1


def marker_motion(
    trc: str | Path,
    *,
    point: str = "sacrum",
    grf: str | Path | None = None,
    static: str | Path | None = None,
    standing_m: float | None = None,
    append_standing_s: float = 0.0,
    settle_s: float = 0.8,
    kind: str = "dj",
    g: float = 9.81,
) -> RealMotion:
    """A marker point's real motion and the reference of its jumps.

    Parameters
    ----------
    trc
        The OpenSim ``.trc`` marker file.
    point
        ``"sacrum"`` (mean of the PSIS markers) or ``"hjc"`` (mean of the hip joint
        centres).
    grf
        The force plates (default: ``<trc stem>_grf.mot`` beside it) for take-off and
        landing; their flights between two contacts are the jumps (a drop jump's fall
        from the box is not one).
    static
        A static (quiet standing) trial of the same subject: the point's median height
        there is its standing height, and its sway is what :paramref:`append_standing_s`
        appends.
    standing_m
        The standing height instead of a static trial.
    append_standing_s
        Lab drop-jump trials end at the landing. With a positive value the motion is
        extended: a smooth return from the last frame (its position and velocity) to
        rest at the standing height, ``settle_s`` long, then this many seconds of the
        static trial's real sway around the standing height (needs ``static``).
    kind
        The jump kind for the record (``"dj"``: the opencap trials are drop jumps).
    g
        Gravity for the force plate's heights.

    Raises
    ------
    InputError
        Unknown point, missing markers or force file, appending without a static trial.
    """
    from bayesjump.reference import analyze_force, read_force, read_trc

    trc = Path(trc)
    m = read_trc(trc)
    p = marker_point(m, point)
    t = np.asarray(m.t_s, float)
    ok = np.all(np.isfinite(p), axis=1)
    if not ok.all():  # short gaps: interpolate each coordinate
        p = np.stack([np.interp(t, t[ok], p[ok, k]) for k in range(3)], axis=1)
    sway = None
    if static is not None:
        st = read_trc(static)
        ps = marker_point(st, point)
        ps = ps[np.all(np.isfinite(ps), axis=1)]
        if standing_m is None:
            standing_m = float(np.median(ps[:, 1]))
        sway = ps - np.median(ps, axis=0)
    standing = float("nan") if standing_m is None else float(standing_m)
    if append_standing_s > 0:
        if sway is None or not math.isfinite(standing):
            raise InputError("appending standing needs a static trial", path=str(trc))
        dt = float(np.median(np.diff(t)))
        v_end = (p[-1] - p[-3]) / (2 * dt)
        n_settle = round(settle_s / dt)
        n_stand = min(round(append_standing_s / dt), sway.shape[0])
        rest = np.array([p[-1, 0], standing, p[-1, 2]])
        ts = np.arange(1, n_settle + 1) * dt
        seg1 = _settle(ts, p[-1], v_end, rest, settle_s)
        seg2 = rest + sway[:n_stand] - sway[0]  # continuous at the joint
        p = np.concatenate([p, seg1, seg2])
        t = t[0] + np.arange(p.shape[0]) * dt
    grf = Path(grf) if grf is not None else trc.with_name(f"{trc.stem}_grf.mot")
    fj = analyze_force(read_force(grf), g=g)
    jumps = []
    for j in fj:
        lo = int(np.searchsorted(t, j.t_takeoff_s))
        hi = int(np.searchsorted(t, j.t_landing_s))
        t_ap, apex = _apex(t, p[:, 1], lo, max(hi, lo + 1))
        after = standing if append_standing_s > 0 else float("nan")
        jumps.append(
            RealJump(
                t_takeoff_s=j.t_takeoff_s,
                t_landing_s=j.t_landing_s,
                t_apex_s=t_ap,
                apex_m=apex,
                standing_before_m=float("nan") if kind == "dj" else standing,
                standing_after_m=after if kind == "dj" else standing,
                takeoff_height_m=j.height_impulse_m,
                flight_time_height_m=j.height_flight_time_m,
            )
        )
    return RealMotion(
        name=f"{trc.parent.name}/{trc.stem}:{point}",
        kind=kind,
        point=point,
        t_s=t,
        pos_m=p,
        jumps=tuple(jumps),
        source=str(trc),
        meta={"standing_m": standing, "appended_s": float(append_standing_s)},
    )


def com_from_force(
    t_s: np.ndarray,
    fz_n: np.ndarray,
    fs_hz: float,
    flights: list[tuple[float, float]],
    *,
    kind: str,
    g: float = 9.81,
    quiet_s: float = 0.5,
) -> tuple[np.ndarray, float]:
    """The centre of mass's height (relative to standing) from vertical force.

    Parameters
    ----------
    t_s, fz_n, fs_hz
        The force record (total vertical force in N).
    flights
        ``(t_takeoff_s, t_landing_s)`` of each flight (e.g. from
        :func:`bayesjump.reference.analyze_force`).
    kind
        ``"cmj"`` / ``"sj"``: the subject stands on the plate at the start and after
        the last landing; the body weight is the mean force between the quietest
        windows before the first take-off and after the last landing (so the velocity
        is zero at both), and the height is integrated forward from the first.
        ``"dj"``: the subject starts on a box off the plate; the height is integrated
        backward from the quiet standing after the last landing down to the first
        contact, and before it the body fell freely from rest on the box.
    quiet_s
        Length of the quiet windows.

    Returns
    -------
    z_m, body_weight_n
        Height above standing at rest (0 at the quiet window the integration starts
        from), per sample; the body weight used.

    Notes
    -----
    ``a = (F - W) / m`` with ``m = W / g``, integrated with the trapezoidal rule twice.
    During flight F is zero, so the CoM falls at ``g``; any error in ``W`` bends the
    whole curve, which is why ``W`` is chosen to make the velocity vanish at both ends.
    """
    from bayesjump.reference import body_weight

    t = np.asarray(t_s, float)
    f = np.asarray(fz_n, float)
    dt = 1.0 / float(fs_hz)
    i_to = int(np.searchsorted(t, flights[0][0]))
    i_ld = int(np.searchsorted(t, flights[-1][1]))
    w = max(round(quiet_s * fs_hz), 3)
    if kind in ("cmj", "sj"):
        _, _, q0 = body_weight(f, fs_hz, window_s=quiet_s, stop=i_to)
        _, _, q1 = body_weight(f, fs_hz, window_s=quiet_s, start=i_ld)
        e = q1 + w
        bw = float(np.mean(f[q0:e]))
        acc = (f - bw) / (bw / g)
        v = np.zeros_like(f)
        v[q0 + 1 :] = np.cumsum(0.5 * (acc[q0 + 1 :] + acc[q0:-1])) * dt
        z = np.zeros_like(f)
        z[q0 + 1 :] = np.cumsum(0.5 * (v[q0 + 1 :] + v[q0:-1])) * dt
        v[e:] = 0.0  # at rest from the last quiet window on
        z[e:] = np.mean(z[q1:e])
        return z, bw
    if kind != "dj":
        raise InputError(f"kind must be cmj, sj or dj, not {kind!r}")
    bw, _, q1 = body_weight(f, fs_hz, window_s=quiet_s, start=i_ld)
    acc = (f - bw) / (bw / g)
    # first contact: the first sample the plate is loaded (above the flight threshold)
    thr = max(20.0, 0.05 * bw)
    c0 = int(np.flatnonzero(f > thr)[0])
    v = np.zeros_like(f)
    z = np.zeros_like(f)
    seg = slice(c0, q1 + 1)
    a_seg = acc[seg][::-1]
    v_rev = np.concatenate([[0.0], np.cumsum(0.5 * (a_seg[1:] + a_seg[:-1])) * dt])
    v[seg] = -v_rev[::-1]  # v(t) = -int_t^q1 a
    v_seg = v[seg][::-1]
    z_rev = np.concatenate([[0.0], np.cumsum(0.5 * (v_seg[1:] + v_seg[:-1])) * dt])
    z[seg] = -z_rev[::-1]
    z[q1:] = 0.0
    vc, zc = float(v[c0]), float(z[c0])
    t_fall = max(-vc / g, 0.0)  # fell from rest on the box
    tau = t[:c0] - t[c0]
    fall = zc + vc * tau - 0.5 * g * tau**2
    box = zc + vc**2 / (2 * g)
    z[:c0] = np.where(tau >= -t_fall, fall, box)
    return z, bw


def force_motion(
    path: str | Path,
    *,
    kind: str = "auto",
    fs_hz: float | None = None,
    point_height_m: float = 1.0,
    g: float = 9.81,
) -> RealMotion:
    """The centre of mass of a force-only trial as a motion (the point stands at
    ``point_height_m``; it moves only vertically).

    ``kind``: ``"cmj"``, ``"sj"``, ``"dj"``, or ``"auto"`` (a drop jump when the trial
    starts off the plate, else read from the file name: ``SJ`` / ``squat`` = squat jump,
    otherwise countermovement). ``fs_hz`` is needed for files without a time column
    (gidiel-fz: 1000 Hz).
    """
    from bayesjump.reference import analyze_force, read_force

    path = Path(path)
    rec = read_force(path, fs_hz=fs_hz)
    fj = analyze_force(rec, g=g)
    if kind == "auto":
        name = path.stem.lower()
        kind = (
            fj[0].kind if fj[0].kind == "dj" else "sj" if "sj" in name or "squat" in name else "cmj"
        )
    z, bw = com_from_force(
        rec.t_s,
        rec.fz_n,
        rec.fs_hz,
        [(j.t_takeoff_s, j.t_landing_s) for j in fj],
        kind="dj" if kind == "dj" else "cmj",
        g=g,
    )
    t = np.asarray(rec.t_s, float)
    y = point_height_m + z
    jumps = []
    n_q = max(round(0.3 * rec.fs_hz), 3)
    edges = [0, *[int(np.searchsorted(t, j.t_takeoff_s)) for j in fj[1:]], t.size]
    for k, j in enumerate(fj):
        lo = int(np.searchsorted(t, j.t_takeoff_s))
        hi = int(np.searchsorted(t, j.t_landing_s))
        t_ap, apex = _apex(t, y, lo, max(hi, lo + 1))
        prev_hi = 0 if k == 0 else int(np.searchsorted(t, fj[k - 1].t_landing_s))
        n_s = round(1.5 * rec.fs_hz)  # standing is looked for within 1.5 s of the jump
        before = _quietest_level(y, max(prev_hi, lo - n_s), lo, n_q)
        after = _quietest_level(y, hi, min(edges[k + 1], hi + n_s), n_q)
        if kind == "dj" and k == 0:
            before = float("nan")  # on the box: not the standing level
        if kind == "sj" and before < after - 0.05:
            before = float("nan")  # the squat hold before a squat jump is not standing
        jumps.append(
            RealJump(
                t_takeoff_s=j.t_takeoff_s,
                t_landing_s=j.t_landing_s,
                t_apex_s=t_ap,
                apex_m=apex,
                standing_before_m=before,
                standing_after_m=after,
                takeoff_height_m=j.height_impulse_m,
                flight_time_height_m=j.height_flight_time_m,
            )
        )
    pos = np.stack([np.zeros_like(y), y, np.zeros_like(y)], axis=1)
    return RealMotion(
        name=f"{path.parent.name}/{path.stem}:com",
        kind=kind,
        point="com",
        t_s=t,
        pos_m=pos,
        jumps=tuple(jumps),
        source=str(path),
        meta={"body_weight_n": bw},
    )


def corpus_motions(data_dir: str | Path | None = None) -> dict[str, RealMotion]:
    """Every real motion of ``../shared/data`` this module knows how to read.

    Keys: ``"opencap-dj/Subject4/<trial>:sacrum"`` and ``:hjc`` (drop jumps, extended
    by 0.6 s of the static trial's standing after a 0.8 s settle), and the force-only
    centres of mass ``"gidiel-fz/Single-{CMJ,SJ,DJ}-Fz:com"`` and
    ``"acl-sj-force/BFR010_squat_jump:com"``.

    Raises
    ------
    InputError
        The folder is not there.
    """
    d = Path(data_dir) if data_dir is not None else real_data_dir()
    if d is None or not d.is_dir():
        raise InputError("the real-data folder (../shared/data or $BAYESJUMP_DATA) is missing")
    out: dict[str, RealMotion] = {}
    s4 = d / "opencap-dj" / "Subject4"
    for trial in ("DJ1", "DJ2", "DJ3", "DJAsym1", "DJAsym2", "DJAsym3"):
        for point in POINTS:
            m = marker_motion(
                s4 / f"{trial}.trc", point=point, static=s4 / "static1.trc", append_standing_s=0.6
            )
            out[m.name] = m
    for kind in ("CMJ", "SJ", "DJ"):
        m = force_motion(d / "gidiel-fz" / f"Single-{kind}-Fz.txt", fs_hz=1000.0)
        out[m.name] = m
    m = force_motion(d / "acl-sj-force" / "BFR010_squat_jump.csv", kind="sj")
    out[m.name] = m
    return out


def marker_point(markers, point: str = "sacrum") -> np.ndarray:
    """The mean of a :data:`POINTS` marker pair, ``(n, 3)`` in metres (lab frame).

    ``markers`` is a :class:`bayesjump.reference.MarkerData`.
    """
    if point not in POINTS:
        raise InputError(f"point must be one of {', '.join(POINTS)}, not {point!r}")
    a, b = POINTS[point]
    return 0.5 * (markers.marker(a) + markers.marker(b))


def lab_to_camera(p: np.ndarray, ref: np.ndarray, view: str, distance_m: float):
    """Lab (forward, up, lateral) -> camera world (X lateral, Y up, Z depth).

    ``ref`` is the lab position placed at ``distance_m`` from the camera; ``view``
    ``"front"`` (the camera faces the subject: forward = closer) or ``"side"``.
    """
    fwd, up, lat = p[:, 0] - ref[0], p[:, 1], p[:, 2] - ref[2]
    if view == "front":  # camera ahead of the subject, facing back: forward = closer
        return -lat, up, distance_m - fwd
    if view == "side":
        return fwd, up, distance_m + lat
    raise InputError(f"view must be 'front' or 'side', not {view!r}")


def film_points(
    t_s: np.ndarray,
    p_lab: np.ndarray,
    ref: np.ndarray,
    t_out_s: np.ndarray,
    *,
    view: str,
    distance_m: float,
    camera: CameraSpec,
):
    """A lab point's track ``p_lab`` ``(n, 3)`` at ``t_s`` filmed at the times ``t_out_s``.

    Resampled by a cubic spline, placed by :func:`lab_to_camera` (``ref`` at
    ``distance_m``, ``view``) and projected by ``camera``; no noise. Returns the image
    column and row (px) and the depth Z (m) at ``t_out_s``.
    """
    from scipy.interpolate import CubicSpline

    p = CubicSpline(t_s, p_lab, axis=0)(t_out_s)
    X, Y, Z = lab_to_camera(p, ref, view, distance_m)
    x, y = camera.project(X, Y, Z)
    return np.asarray(x, float), np.asarray(y, float), Z


def rebound_references(
    subject_dir: str | Path, static: str, trials, *, g: float, point: str = "sacrum"
):
    """The references of drop jumps' rebounds (opencap-dj layout): per trial the tracked
    point's track and its apex-minus-standing height
    (:func:`bayesjump.reference.marker_jump_heights`, standing from the static trial) and
    the force plates' flight (:func:`bayesjump.reference.analyze_force`, the flight
    nearest the marker's apex).

    Reads ``STATIC.trc`` and, per trial, ``TRIAL.trc`` and ``TRIAL_grf.mot`` in
    ``subject_dir``. Returns ``(per trial dict, the standing position (3,), the static
    trial's times, its point track)``; a trial's dict has ``t_s``, ``p`` (the track),
    ``mocap_m``, ``t_apex_s``, ``force_flight_m``, ``flight_time_s``, ``t_takeoff_s``,
    ``t_landing_s``.
    """
    from bayesjump.reference import analyze_force, marker_jump_heights, read_force, read_trc

    d = Path(subject_dir)
    st = read_trc(d / f"{static}.trc")
    ps = marker_point(st, point)
    ref = np.nanmedian(ps, axis=0)
    out = {}
    for name in trials:
        m = read_trc(d / f"{name}.trc")
        p = marker_point(m, point)
        (mj,) = marker_jump_heights(m.t_s, p[:, 1], standing=float(ref[1]))
        fp = analyze_force(read_force(d / f"{name}_grf.mot"), g=g)
        fj = min(fp, key=lambda j: abs(0.5 * (j.t_takeoff_s + j.t_landing_s) - mj.t_apex_s))
        out[name] = {
            "t_s": m.t_s,
            "p": p,
            "mocap_m": mj.height_m,
            "t_apex_s": mj.t_apex_s,
            "force_flight_m": fj.height_flight_time_m,
            "flight_time_s": fj.flight_time_s,
            "t_takeoff_s": fj.t_takeoff_s,
            "t_landing_s": fj.t_landing_s,
        }
    return out, ref, st.t_s, ps


def _travel(t: np.ndarray, jumps, travel_m: float) -> np.ndarray:
    """Depth change ramping smoothly from each take-off to its landing."""
    out = np.zeros_like(t)
    for j in jumps:
        u = np.clip((t - j.t_takeoff_s) / (j.t_landing_s - j.t_takeoff_s), 0.0, 1.0)
        out += travel_m * u * u * (3 - 2 * u)
    return out


def tracking_noise(
    t_s: np.ndarray,
    *,
    kind: str = "fractal",
    amplitude_px: float,
    fps: float,
    rng,
    bucket: int | None = None,
) -> np.ndarray:
    """Tracking noise at times ``t_s`` (starting near 0), seeded from a NumPy ``rng``.

    :func:`bayesjump.simulate.pixel_noise` with a JAX key drawn from ``rng`` and the
    duration ``t_s[-1] + 1 / fps``. With ``bucket`` (uniform frames only) the noise is
    drawn on a grid padded to a multiple of ``bucket`` frames and cut back: clips of
    different lengths then share one compiled program (JAX compiles per shape).
    """
    import jax

    from bayesjump.simulate.noise import pixel_noise

    t = np.asarray(t_s, float)
    key = jax.random.key(int(rng.integers(0, 2**62)))
    n = t.size
    if bucket:
        n_pad = -(-n // bucket) * bucket
        t = t[0] + np.arange(n_pad) / fps
    dur = float(t[-1]) + 1.0 / fps
    out = np.asarray(pixel_noise(key, t, kind, amplitude_px, duration_s=dur, fps=fps), float)
    return out[:n]


def project_motion(
    motion: RealMotion,
    *,
    fps: float = 240.0,
    distance_m: float = 2.5,
    view: str = "front",
    camera: CameraSpec | None = None,
    travel_m: float = 0.0,
    noise: str = "fractal",
    noise_px: float = 1.0,
    quiet_before_s: float | None = None,
    after_landing_s: float | None = None,
    rng: np.random.Generator,
) -> RealTrial:
    """Film a real motion with a virtual phone: the pixel trajectory and its truth.

    Parameters
    ----------
    motion
        From :func:`marker_motion`, :func:`force_motion` or :func:`corpus_motions`.
    fps
        The camera's frame rate; the motion is resampled by a cubic spline.
    distance_m
        Horizontal distance from the camera to the point at the first take-off.
    view
        ``"front"`` (the camera faces the subject: forward motion is depth drift) or
        ``"side"`` (forward motion is lateral).
    camera
        Intrinsics, height, pitch and distortion (default: paper 001's phone, 1 m high).
    travel_m
        Extra depth change during each flight, ramping from take-off to landing
        (positive: the subject lands farther from the camera).
    noise, noise_px
        Tracking noise kind and amplitude (:func:`bayesjump.simulate.pixel_noise`), on
        both coordinates.
    quiet_before_s
        Keep this much of the motion before its movement onset
        (:meth:`RealMotion.onset_s`); 0: the clip starts as the subject starts to move.
        None keeps everything.
    after_landing_s
        End the clip this long after the last landing; None keeps everything.
    rng
        Seeds the noise.

    Returns
    -------
    RealTrial
        The clip starts at ``t_s = 0``; ``traj.extra`` holds the world truth.
    """
    cam = camera or CameraSpec()
    if not (math.isfinite(fps) and fps > 0):
        raise InputError(f"fps must be positive, got {fps!r}")
    t_m = motion.t_s
    t0, t1 = float(t_m[0]), float(t_m[-1])
    if quiet_before_s is not None:
        t0 = max(t0, motion.onset_s() - float(quiet_before_s))
    if after_landing_s is not None:
        t1 = min(t1, motion.jumps[-1].t_landing_s + float(after_landing_s))
    t = np.arange(t0, t1 + 1e-9, 1.0 / fps)
    from scipy.interpolate import CubicSpline

    p = CubicSpline(t_m, motion.pos_m, axis=0)(t)
    first = motion.jumps[0]
    ref = CubicSpline(t_m, motion.pos_m, axis=0)(first.t_takeoff_s)
    X, Y, Z = lab_to_camera(p, ref, view, distance_m)
    Z = Z + _travel(t, motion.jumps, travel_m)
    x, y = cam.project(X, Y, Z)
    x, y = np.asarray(x, float), np.asarray(y, float)
    if noise != "none" and noise_px > 0:
        kw = dict(kind=noise, amplitude_px=noise_px, fps=fps, rng=rng, bucket=2048)
        y = y + tracking_noise(t - t[0], **kw)
        x = x + tracking_noise(t - t[0], **kw)
    meta = {"fps": repr(float(fps)), "source": f"real:{motion.name}", **cam.to_meta()}
    traj = Trajectory(
        t_s=t - t0,
        x_px=x,
        y_px=y,
        meta=meta,
        extra={"X_m": X, "Y_m": Y, "Z_m": Z},
        source=f"real:{motion.name}",
    )
    inside = tuple(
        replace(
            j,
            t_takeoff_s=j.t_takeoff_s - t0,
            t_landing_s=j.t_landing_s - t0,
            t_apex_s=j.t_apex_s - t0,
        )
        for j in motion.jumps
        if t0 <= j.t_takeoff_s and j.t_landing_s <= t1
    )
    return RealTrial(
        traj=traj,
        motion=motion,
        jumps=inside,
        camera=cam,
        distance_m=float(distance_m),
        view=view,
        travel_m=float(travel_m),
        t_offset_s=t0,
    )
