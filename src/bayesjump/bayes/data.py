"""The model's data: the standing and free-fall frames of every jump, padded to arrays.

NumPy (and JAX's pytree registry), and the checks' standing-noise residuals. One
:class:`JumpInput` per jump (its frames, its trial and subject, and the classic fit that
initialises the sampler);
:func:`build_study_data` stacks them into a :class:`StudyData` of ``(jump, frame)``
arrays with a mask, the layout the NumPyro model vectorises over.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field, fields

import jax
import numpy as np

from bayesjump.checks.parabola import standing_residuals
from bayesjump.errors import FitError, InputError

__all__ = [
    "NOISE_NEIGHBOURS",
    "JumpInput",
    "StudyData",
    "TrialInfo",
    "build_study_data",
    "jump_bucket",
    "pad_study",
    "pattern_bucket",
    "thin_indices",
]

MAX_STANDING_FRAMES = 40
"""Standing frames kept per jump (evenly thinned): the standing row needs few, and the
AR(1) noise makes neighbouring frames nearly redundant anyway."""

FRAME_BUCKET = 64
"""The padded frame axis is a multiple of this."""

MAX_FLIGHT_FRAMES = 200
"""Free-fall frames kept per jump (evenly thinned above this)."""

NOISE_NEIGHBOURS = 4
"""Previous frames each residual is conditioned on (Vecchia's approximation). On 120
frames of Matérn-3/2 noise (SD 1 px, length 0.1 s) at 240 fps the log-likelihood is off
the exact Gaussian process's by 2.3 nats on average with white noise of 0.3 px and 0.45
with 0.05 px (1 neighbour: 17 and 15; 2: 5.9 and 13; 6: 2.2 and 0.04);
tests/bayes/test_noise.py."""

PATTERN_BUCKET = 16
"""The number of lag patterns is padded to a multiple of this (compile-cache reuse)."""

UNLINKED_LAG_S = 1e6
"""Lag given to a neighbour across a break (``a`` times this for the ``a``-th): far
beyond any correlation length, so the kernel between it and anything else vanishes."""


@dataclass(frozen=True)
class TrialInfo:
    """One recording (one camera set-up) of one subject.

    ``focal_px`` is NaN when the video's field of view is unknown.
    """

    subject: str
    trial: str
    g: float
    image_w_px: float
    image_h_px: float
    focal_px: float = math.nan


@dataclass(frozen=True, eq=False)
class JumpInput:
    """The frames of one jump and its classic (least-squares) starting point.

    Attributes
    ----------
    subject, trial, jump
        Identity (``jump`` is the classic jump number, 1-based, within the trial).
    t_stand_s, y_stand_px, t_flight_s, y_flight_px
        The quiet-standing frames (before the jump, or after its landing for squat and
        drop jumps) and the free-fall frames.
    size_stand_px, size_flight_px
        The marker's apparent size in the same frames (NaN where not tracked), or None.
    t_apex_s, standing_row_px, height_m, k_m_per_px, rmse_px
        The classic fit of this jump (initial values).
    """

    subject: str
    trial: str
    jump: int
    t_stand_s: np.ndarray
    y_stand_px: np.ndarray
    t_flight_s: np.ndarray
    y_flight_px: np.ndarray
    t_apex_s: float
    standing_row_px: float
    height_m: float
    k_m_per_px: float
    rmse_px: float = 1.0
    size_stand_px: np.ndarray | None = None
    size_flight_px: np.ndarray | None = None
    extra: Mapping[str, float] = field(default_factory=dict)


@dataclass(frozen=True, eq=False)
class StudyData:
    """Padded arrays over ``(jump, frame)``; frames: standing first, then free fall.

    Times are relative to each jump's classic apex time (``t_rel_s``), which keeps the
    quadratic well conditioned. ``dt_s`` is the time since the previous kept frame of the
    same jump (1e6 s for the first), for the AR(1) correlation ``exp(-dt / tau)``.

    The Matérn residual of a frame depends on the times only through the lags to its
    :data:`NOISE_NEIGHBOURS` previous frames of the same segment (``t_i - t_{i-a}``; a
    neighbour across a break gets ``a`` x :data:`UNLINKED_LAG_S`). A video's frames share
    a handful of such patterns (regular frames, the first frames of a segment, the thinned
    standing phase): ``lag_pattern_s`` holds each distinct (trial, lags) once, rounded to
    1 ns, and ``frame_pattern`` points every frame at its own, so the model computes the
    conditional weights per pattern, not per frame.
    """

    jumps: tuple[JumpInput, ...]
    trials: tuple[TrialInfo, ...]
    subjects: tuple[str, ...]
    jump_trial: np.ndarray  # (J,) int index into trials
    trial_subject: np.ndarray  # (C,) int index into subjects
    t_rel_s: np.ndarray  # (J, N)
    dt_s: np.ndarray  # (J, N)
    y_px: np.ndarray  # (J, N)
    mask: np.ndarray  # (J, N) bool
    flight: np.ndarray  # (J, N) bool
    size_px: np.ndarray  # (J, N)
    size_mask: np.ndarray  # (J, N) bool
    lag_pattern_s: np.ndarray  # (P, NOISE_NEIGHBOURS) distinct lags to the previous frames
    pattern_trial: np.ndarray  # (P,) int: the trial whose noise terms a pattern uses
    frame_pattern: np.ndarray  # (J, N) int index into the patterns
    flight_first_s: np.ndarray  # (J,) t_rel_s of the first free-fall frame
    flight_last_s: np.ndarray  # (J,) t_rel_s of the last free-fall frame
    init_standing_row_px: np.ndarray  # (J,)
    init_height_m: np.ndarray  # (J,)
    init_apex_row_px: np.ndarray  # (J,)
    init_scale_px_per_m: np.ndarray  # (J,)
    init_noise_px: np.ndarray  # (J,) the noise SD's start (:func:`_noise_start_px`)
    init_t_apex_s: np.ndarray  # (J,)  absolute
    g: np.ndarray  # (C,)
    image_w_px: np.ndarray  # (C,)
    image_h_px: np.ndarray  # (C,)
    focal_px: np.ndarray  # (C,) NaN = unknown
    se_t_apex_s: np.ndarray  # (J,) least-squares standard errors: the sampler's units
    se_apex_row_px: np.ndarray  # (J,)
    se_log_scale: np.ndarray  # (J,)
    se_standing_row_px: np.ndarray  # (J,)
    log_size_stand_px: np.ndarray | None = None  # (C,) mean log size_px standing; NaN: none
    # per trial, over its jumps (the pooled terms' centres and sampler units):
    trial_n_jumps: np.ndarray | None = None  # (C,) float
    trial_log_scale: np.ndarray | None = None  # (C,) mean log init_scale_px_per_m
    trial_se_log_scale: np.ndarray | None = None  # (C,) SE of that mean
    trial_standing_row_px: np.ndarray | None = None  # (C,) mean init_standing_row_px
    trial_se_standing_row_px: np.ndarray | None = None  # (C,) SE of that mean
    # one marker for the study: log side = log standing size - log scale, over the
    # trials with sizes, and its SE (the shared-marker term's centre and unit)
    marker_log_side: np.ndarray | None = None  # ()
    marker_se_log_side: np.ndarray | None = None  # ()
    has_size: bool = False
    # (J,) bool: the jump's standing frames come after its landing (squat and drop
    # jumps): the subject stands where they landed, at the take-off distance plus drift
    standing_after: np.ndarray | None = None
    # (C,) s: the longest quiet-standing window of the trial's jumps, the longest lag
    # over which the data show the tracking noise on its own
    trial_quiet_span_s: np.ndarray | None = None
    # (J,) bool: False for the jumps :func:`pad_study` added (they have no frames, and
    # the model gives them a standard normal of their own, coupled to nothing); None:
    # every jump is real (an unpadded study)
    jump_real: np.ndarray | None = None

    @property
    def n_jumps(self) -> int:
        return len(self.jumps)

    @property
    def n_real_jumps(self) -> int:
        """The jumps that are not padding (:func:`pad_study`)."""
        return self.n_jumps if self.jump_real is None else int(np.sum(self.jump_real))

    @property
    def n_trials(self) -> int:
        return len(self.trials)

    @property
    def n_subjects(self) -> int:
        return len(self.subjects)


def thin_indices(n: int, keep: int) -> np.ndarray:
    """``keep`` evenly spread indices of ``range(n)`` (all of them when ``n <= keep``)."""
    if n <= keep:
        return np.arange(n)
    return np.unique(np.round(np.linspace(0, n - 1, keep)).astype(int))


def _noise_start_px(j: JumpInput) -> float:
    """Where a jump starts the optimiser's noise SD: the classic flight fit's RMSE, or the
    standing rows' RMS about a straight line where that is smaller.

    A jump the parabola describes badly (near the camera with a large drift) has a flight
    RMSE of misfit, not noise: 4-11 px against 1 px of noise in a simulated study at 1 m
    with 20-33 cm drifts. Started there, the MAP went to a local optimum 140 units of log
    density below the best, whose slow noise (80 px SD, 4.6 s) absorbed a jump (6.9 cm
    for 23.4 cm). The quiet standing phase has no such misfit.
    """
    r = float(j.rmse_px)
    try:
        res = standing_residuals(j.t_stand_s, j.y_stand_px)
    except InputError:  # fewer than 5 standing frames: the RMSE alone
        return max(r, 0.05)
    return max(min(r, float(np.sqrt(np.mean(res * res)))), 0.05)


def build_study_data(
    jumps: Sequence[JumpInput],
    trials: Sequence[TrialInfo],
    *,
    max_standing_frames: int = MAX_STANDING_FRAMES,
    max_flight_frames: int = MAX_FLIGHT_FRAMES,
) -> StudyData:
    """Stack jumps into padded arrays.

    Raises
    ------
    FitError
        No jumps, or a jump whose trial is not among ``trials``.
    """
    if not jumps:
        raise FitError("no jump can be fitted: every jump was left out (see the warnings)")
    tindex = {(t.subject, t.trial): i for i, t in enumerate(trials)}
    used = sorted({tindex[(j.subject, j.trial)] for j in jumps if (j.subject, j.trial) in tindex})
    for j in jumps:
        if (j.subject, j.trial) not in tindex:
            raise FitError(f"jump {j.jump} of {j.subject}/{j.trial} has no trial information")
    # keep only the trials that have jumps, in the given order
    trials_used = tuple(trials[i] for i in used)
    tindex = {(t.subject, t.trial): i for i, t in enumerate(trials_used)}
    subjects = tuple(dict.fromkeys(t.subject for t in trials_used))
    sindex = {s: i for i, s in enumerate(subjects)}

    rows = []
    for j in jumps:
        ks = thin_indices(len(j.t_stand_s), max_standing_frames)
        kf = thin_indices(len(j.t_flight_s), max_flight_frames)
        t = np.concatenate(
            [np.asarray(j.t_stand_s, float)[ks], np.asarray(j.t_flight_s, float)[kf]]
        )
        y = np.concatenate(
            [np.asarray(j.y_stand_px, float)[ks], np.asarray(j.y_flight_px, float)[kf]]
        )
        fl = np.concatenate([np.zeros(ks.size, bool), np.ones(kf.size, bool)])
        if j.size_stand_px is not None and j.size_flight_px is not None:
            s = np.concatenate(
                [np.asarray(j.size_stand_px, float)[ks], np.asarray(j.size_flight_px, float)[kf]]
            )
        else:
            s = np.full(t.size, np.nan)
        rows.append((t, y, fl, s))
    # Pad the frame axis to a multiple of FRAME_BUCKET: studies of similar size then share
    # one compiled sampler through the persistent compile cache.
    n = max(r[0].size for r in rows)
    n = FRAME_BUCKET * math.ceil(n / FRAME_BUCKET)
    J = len(jumps)
    t_rel = np.zeros((J, n))
    dt = np.full((J, n), 1e6)
    yy = np.zeros((J, n))
    mask = np.zeros((J, n), bool)
    flight = np.zeros((J, n), bool)
    size = np.zeros((J, n))
    size_mask = np.zeros((J, n), bool)
    for i, (j, (t, y, fl, s)) in enumerate(zip(jumps, rows, strict=True)):
        m = t.size
        t_rel[i, :m] = t - j.t_apex_s
        dt[i, 1:m] = np.diff(t)
        # no AR(1) link from the standing phase to the flight: the countermovement in
        # between is not modelled, so its residuals say nothing about the flight's
        dt[i, np.flatnonzero(fl)[:1]] = 1e6
        yy[i, :m] = y
        # padding: repeat the standing row so every loc/scale stays finite
        yy[i, m:] = j.standing_row_px
        mask[i, :m] = True
        flight[i, :m] = fl
        ok = np.isfinite(s)
        size[i, :m] = np.where(ok, s, 0.0)
        size_mask[i, :m] = ok
    g_arr = np.array([t.g for t in trials_used], float)
    jt_index = np.array([tindex[(j.subject, j.trial)] for j in jumps], int)
    lag_pattern, pattern_trial, frame_pattern = _lag_patterns(
        t_rel, mask, flight, jt_index, NOISE_NEIGHBOURS
    )
    se = np.array([_least_squares_se(j) for j in jumps])
    C = len(trials_used)
    n_c = np.bincount(jt_index, minlength=C).astype(float)

    def trial_mean(x):
        return np.bincount(jt_index, weights=x, minlength=C) / n_c

    def trial_se(se_j):  # SE of the trial's mean of jumps with these SEs
        return np.sqrt(np.bincount(jt_index, weights=se_j * se_j, minlength=C)) / n_c

    r_init = np.array([j.standing_row_px for j in jumps], float)
    scale_init = np.array([1.0 / j.k_m_per_px for j in jumps], float)
    ls_c, se_ls_c = trial_mean(np.log(scale_init)), trial_se(se[:, 2])
    ls_stand = _log_size_standing(size, size_mask & ~flight, jt_index, C)
    has = np.isfinite(ls_stand)
    n_has = max(int(has.sum()), 1)
    ff_first, ff_last = _flight_edges_s(t_rel, flight)
    spans = np.array([_span_s(j.t_stand_s) for j in jumps])
    return StudyData(
        jumps=tuple(jumps),
        trials=trials_used,
        subjects=subjects,
        jump_trial=jt_index,
        trial_subject=np.array([sindex[t.subject] for t in trials_used], int),
        t_rel_s=t_rel,
        dt_s=dt,
        y_px=yy,
        mask=mask,
        flight=flight,
        size_px=size,
        size_mask=size_mask,
        lag_pattern_s=lag_pattern,
        pattern_trial=pattern_trial,
        frame_pattern=frame_pattern,
        flight_first_s=ff_first,
        flight_last_s=ff_last,
        init_standing_row_px=r_init,
        init_height_m=np.array([j.height_m for j in jumps], float),
        init_apex_row_px=np.array([j.standing_row_px - j.height_m / j.k_m_per_px for j in jumps]),
        init_scale_px_per_m=scale_init,
        init_noise_px=np.array([_noise_start_px(j) for j in jumps], float),
        init_t_apex_s=np.array([j.t_apex_s for j in jumps], float),
        g=g_arr,
        image_w_px=np.array([t.image_w_px for t in trials_used], float),
        image_h_px=np.array([t.image_h_px for t in trials_used], float),
        focal_px=np.array([t.focal_px for t in trials_used], float),
        se_t_apex_s=se[:, 0],
        se_apex_row_px=se[:, 1],
        se_log_scale=se[:, 2],
        se_standing_row_px=se[:, 3],
        log_size_stand_px=ls_stand,
        trial_n_jumps=n_c,
        trial_log_scale=ls_c,
        trial_se_log_scale=se_ls_c,
        trial_standing_row_px=trial_mean(r_init),
        trial_se_standing_row_px=trial_se(se[:, 3]),
        marker_log_side=np.asarray(np.sum((ls_stand - ls_c)[has]) / n_has),
        marker_se_log_side=np.asarray(np.sqrt(np.sum(se_ls_c[has] ** 2)) / n_has),
        has_size=bool(size_mask.any()),
        standing_after=np.array(
            [
                len(j.t_stand_s) > 0 and float(np.min(j.t_stand_s)) > float(np.max(j.t_flight_s))
                for j in jumps
            ],
            bool,
        ),
        trial_quiet_span_s=np.array([max(spans[jt_index == k]) for k in range(C)]),
    )


JUMP_FIELDS = (
    "jump_trial",
    "t_rel_s",
    "dt_s",
    "y_px",
    "mask",
    "flight",
    "size_px",
    "size_mask",
    "frame_pattern",
    "flight_first_s",
    "flight_last_s",
    "init_standing_row_px",
    "init_height_m",
    "init_apex_row_px",
    "init_scale_px_per_m",
    "init_noise_px",
    "init_t_apex_s",
    "se_t_apex_s",
    "se_apex_row_px",
    "se_log_scale",
    "se_standing_row_px",
    "standing_after",
)
"""The :class:`StudyData` arrays over jumps (first axis), the ones :func:`pad_study` pads."""


def jump_bucket(n: int) -> int:
    """The padded number of jumps of a study of ``n``: a multiple of 8, and above 128 of
    a sixteenth of the power of two above (144, 160, ..., 256, 288, ...): at most 7
    jumps more up to 64 and 1/8 more above, 16 sizes up to 128 jumps."""
    step = max(8, 2 ** ((max(n, 1) - 1).bit_length() - 4))
    return step * math.ceil(max(n, 1) / step)


def pattern_bucket(n: int) -> int:
    """The padded number of Vecchia lag patterns: the power of two at or above ``n``
    (at least 16). The count changes from study to study of one set-up (149 to above
    192 over 150 studies of paper 000's 6 x 11 jumps at 240 fps, which a bucket of 192
    split in two compiled shapes); the patterns cost little beside the frames (the
    66-jump study's gradient 0.68-0.80 ms with 192, 256, 384 or 512 of them)."""
    return max(PATTERN_BUCKET, 1 << (max(n, 1) - 1).bit_length())


def pad_study(data: StudyData) -> StudyData:
    """The study with its jumps padded to :func:`jump_bucket` and its lag patterns to
    :func:`pattern_bucket`, so that studies of nearby sizes share one compiled model.

    A padded jump is a copy of the first jump's arrays with every frame masked out
    (``jump_real`` False), in the first jump's trial. The model gives it no likelihood,
    masks it out of every term that couples jumps (the trial means, the priors of its
    per-jump terms) and gives each of its coordinates a standard normal of its own
    instead: the posterior of the real jumps' terms is unchanged, and the padded ones
    sit at 0, uncoupled, at the mode. Returns ``data`` itself when it is padded already.
    """
    if data.jump_real is not None:
        return data
    J = data.n_jumps
    Jp = jump_bucket(J)
    P = int(np.max(data.frame_pattern)) + 1 if data.frame_pattern.size else 0
    Pp = max(pattern_bucket(P), data.lag_pattern_s.shape[0])
    take = np.concatenate([np.arange(J), np.zeros(Jp - J, int)])
    kw = {}
    for name in JUMP_FIELDS:
        v = getattr(data, name)
        if v is not None:
            kw[name] = np.asarray(v)[take]
    real = np.arange(Jp) < J
    kw["mask"] = kw["mask"] & real[:, None]
    kw["size_mask"] = kw["size_mask"] & real[:, None]
    nP = data.lag_pattern_s.shape[0]
    if Pp > nP:
        unlinked = UNLINKED_LAG_S * np.arange(1, data.lag_pattern_s.shape[1] + 1, dtype=float)
        kw["lag_pattern_s"] = np.concatenate(
            [data.lag_pattern_s, np.broadcast_to(unlinked, (Pp - nP, unlinked.size))]
        )
        kw["pattern_trial"] = np.concatenate(
            [data.pattern_trial, np.zeros(Pp - nP, data.pattern_trial.dtype)]
        )
    obj = object.__new__(StudyData)
    for f in fields(StudyData):
        object.__setattr__(obj, f.name, kw.get(f.name, getattr(data, f.name)))
    object.__setattr__(obj, "jumps", tuple(data.jumps) + (None,) * (Jp - J))
    object.__setattr__(obj, "jump_real", real)
    return obj


def _span_s(t_s) -> float:
    """Time from the first to the last of some frames (0 for fewer than two)."""
    t = np.asarray(t_s, float)
    return float(t.max() - t.min()) if t.size > 1 else 0.0


def _flight_edges_s(t_rel, flight):
    """First and last free-fall time of each jump, two ``(J,)`` arrays.

    The classic segmentation gives every fitted jump free-fall frames; a jump without any
    gets 0 for both (its classic apex).
    """
    any_ = flight.any(axis=1)
    first = np.min(np.where(flight, t_rel, np.inf), axis=1)
    last = np.max(np.where(flight, t_rel, -np.inf), axis=1)
    return np.where(any_, first, 0.0), np.where(any_, last, 0.0)


def _lag_patterns(t_rel, mask, flight, jump_trial, order: int):
    """Distinct (trial, lags to the ``order`` previous frames) over the study.

    Returns ``(lags (P, order), pattern_trial (P,), frame_pattern (J, N))``, P padded to a
    multiple of :data:`PATTERN_BUCKET` with unlinked patterns. Padding frames and the first
    frames of a segment (standing, free fall) have unlinked neighbours.
    """
    J, n = t_rel.shape
    unlinked = UNLINKED_LAG_S * np.arange(1, order + 1, dtype=float)
    lags = np.broadcast_to(unlinked, (J, n, order)).copy()
    for a in range(1, order + 1):
        same = mask[:, a:] & mask[:, :-a] & (flight[:, a:] == flight[:, :-a])
        lags[:, a:, a - 1] = np.where(same, t_rel[:, a:] - t_rel[:, :-a], lags[:, a:, a - 1])
    keys = np.concatenate(
        [
            np.broadcast_to(jump_trial[:, None, None], (J, n, 1)),
            np.round(lags * 1e9).astype(np.int64),
        ],
        axis=2,
    ).reshape(J * n, order + 1)
    uniq, first, inverse = np.unique(keys, axis=0, return_index=True, return_inverse=True)
    P = uniq.shape[0]
    P_pad = PATTERN_BUCKET * math.ceil(P / PATTERN_BUCKET)
    lag_pattern = np.broadcast_to(unlinked, (P_pad, order)).copy()
    lag_pattern[:P] = lags.reshape(J * n, order)[first]
    pattern_trial = np.zeros(P_pad, int)
    pattern_trial[:P] = uniq[:, 0]
    return lag_pattern, pattern_trial, inverse.reshape(J, n).astype(int)


def _log_size_standing(size, stand, jump_trial, n_trials: int) -> np.ndarray:
    """Mean log marker size over each trial's standing frames (NaN where it has none)."""
    total = np.zeros(n_trials)
    count = np.zeros(n_trials)
    np.add.at(total, jump_trial, np.where(stand, np.log(np.where(stand, size, 1.0)), 0.0).sum(1))
    np.add.at(count, jump_trial, stand.sum(1))
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(count > 0, total / count, np.nan)


def _least_squares_se(j: JumpInput) -> tuple[float, float, float, float]:
    """Rough standard errors of apex time, apex row, log curvature and standing row.

    From the white-noise least-squares covariance ``rmse^2 (X^T X)^-1`` of the parabola in
    time centred at the apex, inflated by 3 for correlated noise. The model samples its
    per-jump terms in these units, so every direction of the posterior has a scale near
    one and NUTS needs short trajectories from the first warm-up iteration.
    """
    t = np.asarray(j.t_flight_s, float) - j.t_apex_s
    sig = max(float(j.rmse_px), 0.05) * 3.0
    X = np.stack([t * t, t, np.ones_like(t)], axis=1)
    try:
        cov = np.linalg.inv(X.T @ X) * sig**2
    except np.linalg.LinAlgError:
        cov = np.eye(3) * sig**2
    a = j.height_m / j.k_m_per_px * 4.0 / max(float(np.ptp(t)) ** 2, 1e-6)  # ~ curvature
    a = max(abs(a), 1.0)
    se_b, se_c, se_a = math.sqrt(cov[1, 1]), math.sqrt(cov[2, 2]), math.sqrt(cov[0, 0])
    n_st = max(len(j.t_stand_s), 1)
    return (
        max(se_b / (2 * a), 1e-6),
        max(se_c, 1e-3),
        max(se_a / a, 1e-6),
        max(sig / math.sqrt(min(n_st, MAX_STANDING_FRAMES)), 1e-3),
    )


def _flatten(d: StudyData):
    names = [f.name for f in fields(StudyData) if f.name not in _STATIC]
    aux = (tuple(names), (d.n_jumps, d.n_trials, d.n_subjects, d.has_size))
    return [getattr(d, n) for n in names], aux


def _unflatten(aux, children):
    names, (n_jumps, n_trials, n_subjects, has_size) = aux
    kw = dict(zip(names, children, strict=True))
    # inside a trace only the counts are needed: the jumps' identities stay outside, so
    # every study of the same shape shares one trace (and one compiled function)
    kw.update(
        jumps=(None,) * n_jumps,
        trials=(None,) * n_trials,
        subjects=("",) * n_subjects,
        has_size=has_size,
    )
    obj = object.__new__(StudyData)
    for k, v in kw.items():
        object.__setattr__(obj, k, v)
    return obj


# A pytree: the arrays are traced arguments of the compiled sampler (so the persistent
# compile cache is reused for any study of the same shape), the rest is static and only
# its size enters the tree structure.
_STATIC = ("jumps", "trials", "subjects", "has_size")
jax.tree_util.register_pytree_node(StudyData, _flatten, _unflatten)
