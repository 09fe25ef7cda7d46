"""From trajectories to a fitted study: classic segmentation, model fit, result tables.

``prepare_study`` runs paper 000's algorithm on every trajectory (the segmentation and
the starting point), leaves out the jumps that cannot support a fit (with the reason),
and stacks the rest; ``fit_study`` runs one of the runners (once more, differently, when
the first fit cannot vouch for a height); ``jump_rows`` and ``subject_rows`` turn a
:class:`~bayesjump.bayes.result.FitResult` into table rows; ``fit_flags`` says which
heights the fit cannot vouch for, and why.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import jax
import numpy as np

from bayesjump._io import atomic_path
from bayesjump.bayes import sites as site
from bayesjump.bayes.config import InferenceConfig
from bayesjump.bayes.data import JumpInput, StudyData, TrialInfo, build_study_data
from bayesjump.bayes.infer import SVI_PARETO_K_MAX, run_map, run_nuts, run_svi
from bayesjump.bayes.model import BayesModel
from bayesjump.bayes.result import FitResult
from bayesjump.bayes.spec import ModelSpec
from bayesjump.classic import ClassicConfig, JumpResult, analyze_trajectory
from bayesjump.errors import FitError, InputError, SegmentationError
from bayesjump.trajectory import (
    META_FOCAL,
    META_IMAGE_H,
    META_IMAGE_W,
    META_VFOV,
    Trajectory,
    image_size_px,
    meta_float,
)

__all__ = [
    "AGREE_MIN_M",
    "AGREE_SD",
    "MIN_FLIGHT_FRAMES",
    "MIN_STANDING_FRAMES",
    "PreparedStudy",
    "SkippedJump",
    "fit_flags",
    "fit_study",
    "fit_tables",
    "jump_rows",
    "pitch_prior_dominated",
    "prepare_study",
    "subject_rows",
    "takeoff_heights",
    "trial_info",
    "write_fit_tables",
    "write_posterior",
]

MIN_FLIGHT_FRAMES = 8
"""Fewest free-fall frames the model fits (a parabola plus noise terms)."""

MIN_STANDING_FRAMES = 5
"""Fewest quiet-standing frames (the standing row is the height's zero)."""

RUNNERS = {"nuts": run_nuts, "svi": run_svi, "map": run_map}

AGREE_SD = 3.0
"""A posterior mean height further than this many posterior SDs from the classic height
is flagged (and at least :data:`AGREE_MIN_M` away)."""

AGREE_MIN_M = 0.02
"""Smallest model-classic difference that is flagged: below it the two agree to within
what drift and pitch (which only the model corrects) move a height at 1-3 m."""

RHAT_FLAG = 1.01
"""Largest R-hat of a fit whose heights are vouched for."""

RETRY_TARGET_ACCEPT = 0.97
"""NUTS's target acceptance on the second try (smaller steps: fewer divergences)."""

DEFAULT_IMAGE = (1080.0, 1920.0)


@dataclass(frozen=True)
class SkippedJump:
    """A jump left out of the fit, with the reason."""

    subject: str
    trial: str
    jump: int
    reason: str


@dataclass(frozen=True, eq=False)
class PreparedStudy:
    """The model's data plus what the tables need: classic results and skipped jumps."""

    data: StudyData
    classic: Mapping[tuple[str, str], list[JumpResult]]
    skipped: tuple[SkippedJump, ...]
    warnings: tuple[str, ...] = ()
    trajectories: Mapping[tuple[str, str], Trajectory] = field(default_factory=dict)


def trial_info(traj: Trajectory, *, subject: str, trial: str, g: float) -> tuple[TrialInfo, list]:
    """Camera facts the model may use from a trajectory header.

    Only the image size (``# image_w_px`` / ``# image_h_px``, or the older
    ``# frame_w_px`` / ``# frame_h_px`` that ``track`` wrote) and the focal length
    (``focal_px`` or ``vfov_deg``) are read; a simulator's true pitch or distance in the
    header is ignored on purpose (a real recording does not know them).
    """
    meta = traj.meta
    notes = []
    size = image_size_px(meta)
    if size is None:
        y = traj.y_px[traj.valid]
        w, h = DEFAULT_IMAGE
        if y.size and np.nanmax(y) >= h:
            h = float(2 * math.ceil(np.nanmax(y) / 2 + 1))
        notes.append(
            f"{traj.name}: no image size in the header (# {META_IMAGE_W} / # {META_IMAGE_H}); "
            f"assuming {w:.0f} x {h:.0f} with the principal point at its centre"
        )
    else:
        w, h = size
    focal = meta_float(meta, META_FOCAL)
    vfov = meta_float(meta, META_VFOV)
    if focal is None and vfov is not None:
        focal = (h / 2.0) / math.tan(math.radians(vfov) / 2.0)
    return TrialInfo(subject, trial, g, w, h, math.nan if focal is None else focal), notes


def _jump_input(
    traj: Trajectory, r: JumpResult, *, subject: str, trial: str
) -> JumpInput | SkippedJump:
    if not r.ok:
        return SkippedJump(subject, trial, r.jump, r.flag)
    st = np.asarray(r.standing_idx, int)
    ff = np.asarray(r.freefall_idx, int)
    st = st[traj.valid[st]] if st.size else st
    ff = ff[traj.valid[ff]] if ff.size else ff
    if st.size < MIN_STANDING_FRAMES:
        return SkippedJump(
            subject,
            trial,
            r.jump,
            f"no quiet standing phase ({st.size} frames, need {MIN_STANDING_FRAMES}): the "
            "height has no zero; record a still pause before the jump",
        )
    if ff.size < MIN_FLIGHT_FRAMES:
        return SkippedJump(
            subject,
            trial,
            r.jump,
            f"too few free-fall frames for the model ({ff.size}, need {MIN_FLIGHT_FRAMES})",
        )
    if not (math.isfinite(r.height_m) and r.height_m > 0 and r.k_m_per_px > 0):
        return SkippedJump(subject, trial, r.jump, "the classic fit gave no positive height")
    st = _quiet_core(traj, st, ff)
    size = traj.size_px
    return JumpInput(
        subject=subject,
        trial=trial,
        jump=r.jump,
        t_stand_s=traj.t_s[st],
        y_stand_px=traj.y_px[st],
        t_flight_s=traj.t_s[ff],
        y_flight_px=traj.y_px[ff],
        size_stand_px=None if size is None else size[st],
        size_flight_px=None if size is None else size[ff],
        t_apex_s=r.t_apex_s,
        standing_row_px=r.standing_row_px,
        height_m=r.height_m,
        k_m_per_px=r.k_m_per_px,
        rmse_px=r.rmse_px,
    )


STANDING_TRIM_S = 0.25
"""The end of the quiet window nearest the jump that is dropped: paper 000's window test
(range below 2 % of φ) lets the first few millimetres of the countermovement in."""


def _quiet_core(traj: Trajectory, st: np.ndarray, ff: np.ndarray) -> np.ndarray:
    """The quiet-standing frames without the edge next to the jump and without outliers."""
    t = traj.t_s
    if t[st[-1]] < t[ff[0]]:  # standing before the jump: drop its last STANDING_TRIM_S
        keep = t[st] <= t[st[-1]] - STANDING_TRIM_S
    else:  # standing after (drop jumps): drop its first STANDING_TRIM_S
        keep = t[st] >= t[st[0]] + STANDING_TRIM_S
    core = st[keep] if keep.sum() >= MIN_STANDING_FRAMES else st
    y = traj.y_px[core]
    med = np.median(y)
    mad = 1.4826 * np.median(np.abs(y - med))
    ok = np.abs(y - med) <= max(4.0 * mad, 1.0)
    return core[ok] if ok.sum() >= MIN_STANDING_FRAMES else core


def prepare_study(
    items: Sequence[tuple],
    *,
    classic_config: ClassicConfig | None = None,
    unreadable: Sequence[tuple[str, str, str]] = (),
) -> PreparedStudy:
    """Segment every trajectory with the classic algorithm and stack the fittable jumps.

    Parameters
    ----------
    items
        ``(subject, trial, trajectory, g)`` per recording, optionally with a fifth
        element: that trial's own :class:`ClassicConfig` (None: ``classic_config``), so
        trials recorded under different protocols pool in one study.
    unreadable
        ``(subject, trial, reason)`` of recordings that could not be read: each is
        kept as a left-out trial (a jump-0 row in :func:`jump_rows` with the reason).

    Raises
    ------
    FitError
        No jump in any trajectory can be fitted (the reasons are in the message).
    """
    cfg = classic_config or ClassicConfig()
    jumps: list[JumpInput] = []
    trials: list[TrialInfo] = []
    skipped: list[SkippedJump] = []
    notes: list[str] = []
    classic: dict[tuple[str, str], list[JumpResult]] = {}
    trajs: dict[tuple[str, str], Trajectory] = {}
    for subject, trial, traj, g, *own in items:
        key = (str(subject), str(trial))
        trial_cfg = own[0] if own and own[0] is not None else cfg
        if key in classic:
            raise InputError(f"subject {subject}, trial {trial} appears twice")
        info, n = trial_info(traj, subject=key[0], trial=key[1], g=g)
        notes += n
        trials.append(info)
        trajs[key] = traj
        try:
            results = analyze_trajectory(traj, g=g, config=trial_cfg)
        except SegmentationError as exc:
            classic[key] = []
            skipped.append(SkippedJump(key[0], key[1], 0, str(exc)))
            continue
        classic[key] = results
        for r in results:
            out = _jump_input(traj, r, subject=key[0], trial=key[1])
            (skipped if isinstance(out, SkippedJump) else jumps).append(out)
    for subject, trial, reason in unreadable:
        key = (str(subject), str(trial))
        if key in classic:
            raise InputError(f"subject {subject}, trial {trial} appears twice")
        classic[key] = []
        skipped.append(SkippedJump(key[0], key[1], 0, f"trial not read: {reason}"))
    for s in skipped:
        where = f"subject {s.subject}, trial {s.trial}" + (f", jump {s.jump}" if s.jump else "")
        notes.append(f"{where} left out: {s.reason}")
    if not jumps:
        raise FitError(
            "no jump can be fitted: " + "; ".join(n for n in notes if "left out" in n)[:2000]
        )
    data = build_study_data(jumps, trials)
    return PreparedStudy(data, classic, tuple(skipped), tuple(notes), trajs)


def fit_study(
    prepared: PreparedStudy,
    spec: ModelSpec,
    *,
    method: str = "nuts",
    key,
    config: InferenceConfig | None = None,
    retry: bool = False,
) -> FitResult:
    """Fit the model to a prepared study with ``method`` in nuts / svi / map.

    With ``retry``, a fit that cannot vouch for some height (:func:`fit_flags`) is run
    once more, differently: NUTS from other starts (another key) at target_accept
    :data:`RETRY_TARGET_ACCEPT`; SVI with another key and twice the steps; MAP through
    the other drift coordinates (another path of the optimiser). The fit with fewer
    flagged heights is returned (the second on a tie); ``extra["retry"]`` says what was
    tried. Without it (the default: calibration and benchmarks measure one fit), the
    flags are the same, only not retried.
    """
    if method not in RUNNERS:
        raise FitError(f"unknown method {method!r}; use one of {', '.join(RUNNERS)}")
    cfg = config or InferenceConfig()
    res = RUNNERS[method](BayesModel(spec), prepared.data, key=key, config=cfg)
    if not retry:
        return res
    first = fit_flags(res)
    if not first:
        return res
    if method == "nuts":
        cfg2 = dataclasses.replace(cfg, target_accept=max(cfg.target_accept, RETRY_TARGET_ACCEPT))
        how = f"other starts, target_accept {cfg2.target_accept:g}"
    elif method == "svi":
        cfg2 = dataclasses.replace(cfg, svi_steps=2 * cfg.svi_steps)
        how = f"another key, {cfg2.svi_steps} steps"
    else:
        other = "noncentred" if cfg.drift_coordinates != "noncentred" else "auto"
        cfg2 = dataclasses.replace(cfg, drift_coordinates=other)
        how = f"drift coordinates {other}"
    key2 = jax.random.fold_in(key, 1)
    res2 = RUNNERS[method](BayesModel(spec), prepared.data, key=key2, config=cfg2)
    second = fit_flags(res2)
    keep = res2 if len(second) <= len(first) else res
    keep.extra["retry"] = (
        f"{len(first)} height(s) not vouched for; refitted ({how}): {len(second)} still not; "
        f"kept the {'second' if keep is res2 else 'first'} fit"
    )
    return keep


def fit_flags(result: FitResult) -> dict[int, str]:
    """The fitted jumps whose height the fit cannot vouch for, with plain reasons.

    Returns ``{jump index in result.data: reason}``. A height is flagged when

    - the fit is NUTS and had divergent transitions, or an R-hat above
      :data:`RHAT_FLAG` (every height of that fit: one posterior);
    - the fit is SVI and its draws fail the variational check (Pareto k of the
      importance ratios above :data:`~bayesjump.bayes.infer.SVI_PARETO_K_MAX`, or not
      computable: :func:`~bayesjump.bayes.infer.svi_pareto_k`), every height of it;
    - its posterior mean and the classic height differ by more than
      ``max(AGREE_SD * posterior SD, AGREE_MIN_M)``: either the model let a nuisance
      term (slow tracking noise, drift) absorb part of the jump, or the classic fit is
      off (it ignores drift and pitch, which the model corrects); either way the
      height needs a look.
    """
    h = result.draws(site.HEIGHT_M)
    dg = result.diagnostics
    common = []
    if result.method == "nuts":
        if dg.n_divergent:
            common.append(
                f"the sampler had {dg.n_divergent} divergent transitions: the interval may "
                "miss part of the posterior"
            )
        if math.isfinite(dg.max_rhat) and dg.max_rhat > RHAT_FLAG:
            common.append(
                f"the chains disagree (R-hat {dg.max_rhat:.3f} > {RHAT_FLAG}): the height is "
                "not reliable"
            )
    if result.method == "svi":
        k = float(result.extra.get("pareto_k", math.nan))
        if not k <= SVI_PARETO_K_MAX:
            common.append(
                "the variational approximation fails its check (Pareto k "
                f"{k:.2f} > {SVI_PARETO_K_MAX}): its interval may be too narrow; refit with "
                "--method map or nuts"
            )
    out = {}
    for i, j in enumerate(result.data.jumps):
        reasons = list(common)
        x = h[:, i]
        x = x[np.isfinite(x)]
        if x.size < 2:
            reasons.append("the fit gave no finite height draws")
        else:
            m, sd = float(np.mean(x)), float(np.std(x, ddof=1))
            diff = m - float(j.height_m)
            if abs(diff) > max(AGREE_SD * sd, AGREE_MIN_M):
                reasons.append(
                    f"model {100 * m:.1f} cm and classic {100 * j.height_m:.1f} cm differ by "
                    f"{100 * abs(diff):.1f} cm (more than {AGREE_SD:g} posterior SD and "
                    f"{100 * AGREE_MIN_M:g} cm): a noise or drift term may have absorbed part "
                    "of the jump, or the classic fit is off; check the jump"
                )
        if reasons:
            out[i] = "; ".join(reasons)
    return out


def _interval(x: np.ndarray, ci: float) -> tuple[float, float, float, float]:
    lo, hi = np.quantile(x, [(1 - ci) / 2, (1 + ci) / 2], axis=0)
    return float(np.mean(x)), float(np.std(x, ddof=1)), float(lo), float(hi)


def add_check_columns(prep: PreparedStudy, rows: list[dict], *, seed: int) -> list[dict]:
    """Add the outlier score, flag and PPC p-values (:mod:`bayesjump.checks`) to rows.

    Each trial's jumps are checked as one session against their own quiet-standing
    noise (``checks.check_rows``), on the classic fits of ``prep``; ``rows`` are
    :func:`jump_rows` and are updated in place (and returned). No jump-level PSIS-LOO
    Pareto k: each jump has its own height and apex time, so leaving it out is too far
    from the full posterior for importance sampling (k 7-50 on every real jump;
    docs/decisions.md).
    """
    from bayesjump.checks import CHECK_COLUMNS, check_rows

    extra: dict[tuple[str, str, int], dict] = {}
    for (subject, trial), results in prep.classic.items():
        traj = prep.trajectories.get((subject, trial))
        if traj is None or not results:
            continue
        for r in check_rows(traj, results, seed=seed):
            extra[(subject, trial, int(r["jump"]))] = {c: r.get(c) for c in CHECK_COLUMNS}
    for row in rows:
        key = (row.get("subject"), row.get("trial"), int(row.get("jump", 0)))
        row.update(extra.get(key, {}))
    return rows


def takeoff_heights(result: FitResult) -> np.ndarray:
    """Draws ``(draw, jump)`` of the centre of mass's rise from take-off to the apex.

    The tracked point leaves the ground ``takeoff_offset_m`` above its standing height
    and rises :math:`h - h_{to}` after take-off; with a body term (its curvature deficit
    :math:`\\varepsilon`, ``body_curvature``) the point falls with
    :math:`g (1 - \\varepsilon)` while the centre of mass, in the air over the same time,
    falls with g: its rise after take-off, :math:`g T^2 / 8` of the flight time T (what
    force plates and flight-time apps report), is :math:`(h - h_{to}) / (1 - \\varepsilon)`.
    """
    post = result.tree["posterior"]
    h = result.draws(site.APEX_HEIGHT_M)  # the parabola's: the apex term is the point's own
    # a body point's take-off height is its prior's (the window starts in contact, below it)
    to_site = site.BODY_TAKEOFF_M if site.BODY_TAKEOFF_M in post else site.TAKEOFF_OFFSET_M
    h_to = result.draws(to_site)[:, np.asarray(result.data.jump_trial)]
    eps = result.draws(site.BODY_CURVATURE) if site.BODY_CURVATURE in post else 0.0
    return (h - h_to) / (1.0 - eps)


def jump_rows(
    prepared: PreparedStudy, result: FitResult, *, ci: float = 0.95
) -> list[dict[str, object]]:
    """Jump-table rows: the classic columns of every detected jump plus the posterior.

    Added columns: ``subject, trial, height_mean_m, height_sd_m, height_lo_m,
    height_hi_m`` (central ``ci`` interval of the tracked point's rise from standing to
    apex, paper 000's height), ``height_takeoff_mean_m, height_takeoff_sd_m,
    height_takeoff_lo_m, height_takeoff_hi_m`` (the centre of mass's rise from take-off
    to apex, what force plates and flight-time apps report; models with drift),
    ``drift_mean_m``, ``distance_mean_m``, ``loglik``. Jumps left out of the fit keep
    their classic columns, empty posterior columns and the reason in ``flag``; a fitted
    height the fit cannot vouch for (:func:`fit_flags`) has the reason in ``flag`` too.
    """
    if not 0 < ci < 1:
        raise FitError(f"ci must be between 0 and 1, got {ci!r}")
    h = result.draws(site.HEIGHT_M)
    d = result.draws(site.DISTANCE_M)
    drift = result.draws(site.DRIFT_M) if site.DRIFT_M in result.tree["posterior"] else None
    post = result.tree["posterior"]
    h_to = takeoff_heights(result) if site.TAKEOFF_OFFSET_M in post else None
    index = {(j.subject, j.trial, j.jump): i for i, j in enumerate(result.data.jumps)}
    flags = fit_flags(result)
    skipped = {(s.subject, s.trial, s.jump): s.reason for s in prepared.skipped}
    rows = []
    for (subject, trial), results in prepared.classic.items():
        if not results and (subject, trial, 0) in skipped:
            rows.append(
                {
                    "subject": subject,
                    "trial": trial,
                    "jump": 0,
                    "flag": skipped[(subject, trial, 0)],
                }
            )
            continue
        for r in results:
            row: dict[str, object] = {"subject": subject, "trial": trial, **r.row()}
            i = index.get((subject, trial, r.jump))
            if i is None:
                row["flag"] = skipped.get((subject, trial, r.jump), r.flag) or "left out"
                row.update(
                    height_mean_m=math.nan,
                    height_sd_m=math.nan,
                    height_lo_m=math.nan,
                    height_hi_m=math.nan,
                )
                if h_to is not None:
                    row.update(
                        {f"height_takeoff_{k}_m": math.nan for k in ("mean", "sd", "lo", "hi")}
                    )
            else:
                m, sd, lo, hi = _interval(h[:, i], ci)
                row.update(height_mean_m=m, height_sd_m=sd, height_lo_m=lo, height_hi_m=hi)
                if h_to is not None:
                    m, sd, lo, hi = _interval(h_to[:, i], ci)
                    row.update(
                        height_takeoff_mean_m=m,
                        height_takeoff_sd_m=sd,
                        height_takeoff_lo_m=lo,
                        height_takeoff_hi_m=hi,
                    )
                row["distance_mean_m"] = float(np.mean(d[:, i]))
                if drift is not None:
                    row["drift_mean_m"] = float(np.mean(drift[:, i]))
                if i in flags:
                    row["flag"] = "; ".join(x for x in (row.get("flag") or "", flags[i]) if x)
            rows.append(row)
    return rows


PITCH_PRIOR_DOMINATED = 0.5
"""A pitch posterior is prior-dominated when the data removed less than this share of
the prior's variance: ``1 - (posterior SD / prior SD)^2 < 0.5``."""


def pitch_prior_dominated(posterior_sd_deg: float, prior_sd_deg: float) -> bool:
    """Whether the data barely pin the camera pitch: its posterior keeps more than half
    of the prior's variance (:data:`PITCH_PRIOR_DOMINATED`). Such an interval is the
    prior's, not a measurement of the pitch."""
    shrink = 1.0 - (posterior_sd_deg / prior_sd_deg) ** 2
    return bool(shrink < PITCH_PRIOR_DOMINATED)


def subject_rows(result: FitResult, *, ci: float = 0.95) -> list[dict[str, object]]:
    """One row per subject: jumps fitted, mean height, and the subject-level terms.

    Trial-level terms (distance, pitch, noise, focal length) are pooled over the
    subject's trials' draws; each term has ``_mean``, ``_lo`` and ``_hi`` columns.
    """
    data = result.data
    post = result.tree["posterior"]
    jt = data.jump_trial
    subj_of_jump = data.trial_subject[jt]
    h = result.draws(site.HEIGHT_M)
    terms_trial = [  # (column, site)
        ("distance_m", site.DISTANCE_TRIAL_M),
        ("pitch_deg", site.PITCH_DEG),
        ("noise_px", site.NOISE_PX),
        ("noise_tau_s", site.NOISE_TAU_S),
        ("noise_length_s", site.NOISE_LENGTH_S),
        ("noise_white_px", site.NOISE_WHITE_PX),
        ("noise_octave_ratio", site.NOISE_OCTAVE_RATIO),
        ("focal_px", site.FOCAL_PX),
        ("marker_side_m", site.MARKER_SIDE_M),
    ]
    rows = []
    for s, name in enumerate(data.subjects):
        row: dict[str, object] = {"subject": name}
        sel = subj_of_jump == s
        row["n_jumps"] = int(sel.sum())
        m, sd, lo, hi = _interval(h[:, sel].mean(axis=1), ci)
        row.update(height_mean_m=m, height_lo_m=lo, height_hi_m=hi)
        if site.DRIFT_MEAN_M in post:
            m, sd, lo, hi = _interval(result.draws(site.DRIFT_MEAN_M)[:, s], ci)
            row.update(drift_mean_m=m, drift_sd_m=sd, drift_lo_m=lo, drift_hi_m=hi)
        elif site.DRIFT_M in post:
            m, sd, lo, hi = _interval(result.draws(site.DRIFT_M)[:, sel].mean(axis=1), ci)
            row.update(drift_mean_m=m, drift_sd_m=sd, drift_lo_m=lo, drift_hi_m=hi)
        trials_s = np.flatnonzero(data.trial_subject == s)
        for out, site_name in terms_trial:
            if site_name not in post:
                continue
            x = result.draws(site_name)[:, trials_s].ravel()
            m, sd, lo, hi = _interval(x, ci)
            row.update({f"{out}_mean": m, f"{out}_lo": lo, f"{out}_hi": hi})
        if site.PITCH_DEG in post:
            # per trial: a pitch the data cannot pin is the prior's, and says so
            prior_sd = result.spec.prior("pitch_deg").scale
            sd_t = [float(np.std(result.draws(site.PITCH_DEG)[:, c], ddof=1)) for c in trials_s]
            row["pitch_sd_deg"] = max(sd_t) if sd_t else math.nan
            dom = [pitch_prior_dominated(x, prior_sd) for x in sd_t]
            row["pitch_note"] = (
                f"prior-dominated: the data cannot pin the camera pitch (posterior SD "
                f"{max(sd_t):.1f} deg against the prior's {prior_sd:g}); the interval is the "
                "prior's"
                if any(dom)
                else ""
            )
        rows.append(row)
    return rows


def write_posterior(result: FitResult, path: str | Path) -> Path:
    """Write the posterior DataTree as NetCDF atomically; returns the path."""
    p = Path(path)
    with atomic_path(p) as tmp:
        result.tree.to_netcdf(tmp, engine="h5netcdf")
    return p


def fit_tables(
    prepared: PreparedStudy,
    spec: ModelSpec,
    *,
    method: str,
    seed: int,
    ci: float,
    config: InferenceConfig,
) -> tuple[FitResult, list[dict], list[dict]]:
    """The fit of ``bayesjump fit`` and ``bayesjump batch``, and its two tables.

    :func:`fit_study` (with its retry) from key ``seed``, then the jump rows with the
    outlier checks (:func:`add_check_columns`) and the subject rows, at level ``ci``.
    """
    res = fit_study(
        prepared, spec, method=method, key=jax.random.key(seed), config=config, retry=True
    )
    rows = add_check_columns(prepared, jump_rows(prepared, res, ci=ci), seed=seed)
    return res, rows, subject_rows(res, ci=ci)


def write_fit_tables(
    result: FitResult, rows: list[dict], subjects: list[dict], out_dir: str | Path
) -> None:
    """Write ``jumps.csv``, ``subjects.csv`` and ``posterior.nc`` into ``out_dir``."""
    from bayesjump.jumptable import seen_columns, write_jump_table

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    write_jump_table(rows, out / "jumps.csv")
    write_jump_table(subjects, out / "subjects.csv", columns=seen_columns(subjects))
    write_posterior(result, out / "posterior.nc")
