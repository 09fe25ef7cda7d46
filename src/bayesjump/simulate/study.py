"""Simulated studies: subjects x trials x jumps, written as bayesjump files.

A study is configured by :class:`StudyConfig` (or a TOML file with the same sections,
see :func:`load_config` and experiments/paper001/example_study.toml). Without any
setting it is paper 001's clean case: d = 2.5 m, camera 1 m high, 1080 x 1920 portrait,
vertical FOV 63 deg, 240 fps, one jump per subject, no perturbation.
"""

from __future__ import annotations

import csv
import dataclasses
import io
import math
import tomllib
from collections.abc import Callable, Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import jax
import numpy as np

import bayesjump._jax  # noqa: F401  (x64)
from bayesjump._io import atomic_write
from bayesjump.body import load_body_prior
from bayesjump.camera import CameraSpec, focal_from_vfov
from bayesjump.errors import ConfigError, InputError
from bayesjump.gravity import resolve_gravity
from bayesjump.simulate.body import draw_body, draw_takeoff
from bayesjump.simulate.motion import (
    JumpEvents,
    MotionConfig,
    com_motion,
    depth_motion,
    layout_jumps,
)
from bayesjump.simulate.population import (
    PopulationConfig,
    sample_jump_heights,
    sample_persons,
)
from bayesjump.simulate.trial import Perturbations, render_pixels
from bayesjump.trajectory import Trajectory, write_trajectory

__all__ = [
    "TRUTH_COLUMNS",
    "SimulatedTrial",
    "Spread",
    "StudyConfig",
    "iter_study",
    "load_config",
    "simulate_study",
    "simulate_trial",
    "write_study",
]

TRUTH_COLUMNS = (
    "subject",
    "trial",
    "jump",
    "height_true_m",
    "t_apex_s",
    "t_takeoff_s",
    "t_landing_s",
    "standing_com_m",
    "stature_m",
    "distance_m",
    "pitch_deg",
    "drift_m",
    "drift_flight_m",
    "drift_profile",
    "distortion",
    "noise",
    "noise_px",
    "fractal_base_hz",
    "rounding",
    "marker_side_m",
    "size_noise_px",
    "camera_height_m",
    "focal_px",
    "focal_header_px",
    "takeoff_offset_m",
    "g",
    "body",
    "body_curvature",
    "body_apex_m",
    "height_com_m",
)


_FRAME_BUCKET = 1024
#: g at paper 000's site (52 deg N, 55 m, IGF 1980): `bayesjump analyze`'s default too.
G_SITE = resolve_gravity()


def _render_flat(key, t_s, events: dict, **kw):
    return render_pixels(key, t_s, JumpEvents(**events), **kw)


_render_jit = jax.jit(
    _render_flat,
    static_argnames=(
        "g",
        "noise",
        "drift_profile",
        "rounding",
        "fractal_base_hz",
        "duration_s",
        "fps",
    ),
)


@dataclass(frozen=True)
class Spread:
    """Random variation of the perturbations between subjects and between jumps (SDs).

    Each subject's value is the study value (``Perturbations``, or the subject's own
    override) plus a normal draw with the SD below; per-jump drift adds a second draw.

    Attributes
    ----------
    distance_sd_m
        Between-subject SD of the distance d.
    pitch_sd_deg
        Between-subject SD of the camera pitch (the camera is re-aimed per subject).
    drift_subject_sd_m
        Between-subject SD of the subject's habitual drift (their mean Δd): the
        within-subject clustering that paper 000 saw.
    drift_jump_sd_m
        Within-subject, between-jump SD of Δd.
    noise_px_sd
        Between-subject SD of the noise amplitude A (truncated at 0).
    """

    distance_sd_m: float = 0.0
    pitch_sd_deg: float = 0.0
    drift_subject_sd_m: float = 0.0
    drift_jump_sd_m: float = 0.0
    noise_px_sd: float = 0.0

    def __post_init__(self) -> None:
        for f in dataclasses.fields(self):
            v = getattr(self, f.name)
            if not (math.isfinite(v) and v >= 0):
                raise ConfigError(f"{f.name} is a standard deviation and must be >= 0, got {v!r}")


@dataclass(frozen=True)
class StudyConfig:
    """Everything a simulated study needs; the defaults are paper 001's clean case.

    Attributes
    ----------
    n_subjects, n_trials, n_jumps
        Subjects; trials per subject; jumps per trial (one CSV per trial).
    fps
        Frame rate (240, paper 001).
    g
        Gravity used for the flight: paper 000's site (52 deg N, 55 m; 9.81231 m s⁻²),
        the value `bayesjump analyze` assumes by default.
    camera
        Intrinsics and camera height (pitch and distortion come from the
        perturbations).
    population, motion, perturbations, spread
        See :class:`PopulationConfig`, :class:`MotionConfig`, :class:`Perturbations`,
        :class:`Spread`.
    subjects
        Optional per-subject overrides of :class:`Perturbations` fields, one mapping per
        subject in order (subject 1 first); subjects beyond the list use the defaults.
    """

    n_subjects: int = 20
    n_trials: int = 1
    n_jumps: int = 1
    fps: float = 240.0
    g: float = G_SITE
    camera: CameraSpec = field(default_factory=CameraSpec)
    population: PopulationConfig = field(default_factory=PopulationConfig)
    motion: MotionConfig = field(default_factory=MotionConfig)
    perturbations: Perturbations = field(default_factory=Perturbations)
    spread: Spread = field(default_factory=Spread)
    subjects: tuple[Mapping[str, object], ...] = ()


@dataclass(frozen=True, eq=False)
class SimulatedTrial:
    """One simulated trial: the trajectory and one truth row per jump."""

    subject: int
    trial: int
    trajectory: Trajectory
    truth: list[dict[str, object]]


def simulate_trial(
    heights_m: Sequence[float],
    *,
    standing_m: float,
    rng: np.random.Generator,
    camera: CameraSpec | None = None,
    perturbations: Perturbations | None = None,
    drift_m: Sequence[float] | float | None = None,
    motion: MotionConfig | None = None,
    fps: float = 240.0,
    g: float = G_SITE,
    meta: Mapping[str, str] | None = None,
) -> tuple[Trajectory, list[dict[str, object]]]:
    """Simulate one trial of jumps of the given heights.

    Parameters
    ----------
    heights_m
        True jump heights of the centre of mass (apex minus standing), one per jump;
        with a body term (``perturbations.body``) the truth rows report the tracked
        point's own rise (``height_true_m``) beside the CoM's (``height_com_m``).
    standing_m
        Standing CoM height above the floor.
    camera
        Intrinsics and height; its ``pitch_deg`` and ``k1`` are *replaced* by the
        perturbations' ``pitch_deg`` and ``distortion``.
    drift_m
        Δd per jump (overrides ``perturbations.drift_m``).

    Returns
    -------
    trajectory, truth
        The trajectory (``size_px`` = marker channel; extra columns ``X_m, Y_m, Z_m``;
        camera parameters in ``meta``) and one truth dict per jump (``TRUTH_COLUMNS``
        minus subject/trial).
    """
    cam0 = camera or CameraSpec()
    p = perturbations or Perturbations()
    cam = dataclasses.replace(
        cam0, pitch_deg=p.pitch_deg, k1=p.distortion, k2=p.distortion, k3=p.distortion
    )
    h = np.asarray(heights_m, float)
    prior = load_body_prior(p.body) if p.body != "none" else None
    # a body point leaves the ground where the learned prior puts it (the sacrum 12-17 cm
    # above standing, so the free-fall window starts in contact, as on real jumps)
    off = None if prior is None else draw_takeoff(rng, prior, h)
    events, duration = layout_jumps(h, g=g, rng=rng, config=motion, takeoff_offset_m=off)
    n_frames = math.floor(duration * fps) + 1
    t = np.arange(n_frames) / fps
    # One compiled program per (frame bucket, jump count, switches): eager JAX would
    # compile every small op anew for each trial length.
    n_pad = -(-n_frames // _FRAME_BUCKET) * _FRAME_BUCKET
    drift = np.broadcast_to(
        np.asarray(p.drift_m if drift_m is None else drift_m, float), h.shape
    ).copy()
    key = jax.random.key(int(rng.integers(0, 2**62)))
    ph = events.phases(g)
    body_kw = {}
    body = None
    if p.body != "none":
        body = draw_body(
            rng,
            np.arange(n_pad) / fps,
            ph,
            h,
            g=float(g),
            prior=prior,
            person_z=p.body_person_z,
            person_seed=p.body_person_seed,
            com_m=np.asarray(
                com_motion(np.arange(n_pad) / fps, events, standing_m=0.0, g=float(g))[0]
            ),
        )
        body_kw["body_m"] = body.delta_m
    out = _render_jit(
        key,
        np.arange(n_pad) / fps,
        dict(events.__dict__),
        standing_m=standing_m,
        g=float(g),
        focal_px=cam.focal_px,
        image_w_px=cam.image_w_px,
        image_h_px=cam.image_h_px,
        camera_height_m=cam.camera_height_m,
        distance_m=p.distance_m,
        pitch_deg=p.pitch_deg,
        drift_m=drift,
        distortion=p.distortion,
        noise_px=p.noise_px,
        size_noise_px=p.size_noise_px,
        marker_side_m=p.marker_side_m,
        noise=p.noise,
        drift_profile=p.drift_profile,
        rounding=p.rounding,
        fractal_base_hz=float(p.fractal_base_hz),
        duration_s=n_pad / fps,
        fps=float(fps),
        **body_kw,
    )
    out = {k: np.asarray(v)[:n_frames] for k, v in out.items()}
    header_cam = cam
    if p.focal_header_sd_rel > 0.0:
        # its own stream (folded off the trial's key): the rest of the study is the same
        # with or without the header error
        z = float(jax.random.normal(jax.random.fold_in(key, 1)))
        header_cam = dataclasses.replace(
            cam, focal_px=cam.focal_px * math.exp(p.focal_header_sd_rel * z)
        )
    # Δd over the flight at the exact take-off and landing times (not interpolated on the
    # frames: the depth has a kink at both, and a frame's worth of it was lost)
    t_fl = np.stack([ph["t2"], ph["t3"]])
    Z_fl = np.asarray(
        depth_motion(
            t_fl.reshape(-1),
            events,
            distance_m=p.distance_m,
            drift_m=drift,
            g=float(g),
            profile=p.drift_profile,
        )
    ).reshape(t_fl.shape)
    truth = []
    for j in range(h.size):
        truth.append(
            {
                "jump": j + 1,
                # the estimand: the tracked point's rise from standing to its apex
                "height_true_m": float(h[j] if body is None else body.point_height_m[j]),
                "t_apex_s": float(ph["t_apex"][j]),
                "t_takeoff_s": float(ph["t2"][j]),
                "t_landing_s": float(ph["t3"][j]),
                "standing_com_m": float(standing_m),
                "distance_m": p.distance_m,
                "pitch_deg": p.pitch_deg,
                "drift_m": float(drift[j]),
                "drift_flight_m": float(Z_fl[1, j] - Z_fl[0, j]),
                "drift_profile": p.drift_profile,
                "distortion": p.distortion,
                "noise": p.noise,
                "noise_px": p.noise_px,
                "fractal_base_hz": p.fractal_base_hz,
                "rounding": int(p.rounding),
                "marker_side_m": p.marker_side_m,
                "size_noise_px": p.size_noise_px,
                "camera_height_m": cam.camera_height_m,
                "focal_px": cam.focal_px,
                "focal_header_px": header_cam.focal_px,
                "takeoff_offset_m": float(events.takeoff_offset_m[j]),
                "g": g,
                "body": p.body,
                "body_curvature": 0.0 if body is None else float(body.curvature[j]),
                "body_apex_m": 0.0
                if body is None or body.apex_m is None
                else float(body.apex_m[j]),
                "height_com_m": float(h[j]),
            }
        )
    header = {
        "source": "bayesjump simulate",
        "fps": repr(float(fps)),
        **header_cam.to_meta(),
        "distance_m": repr(float(p.distance_m)),
        "marker_side_m": repr(float(p.marker_side_m)),
        "g": repr(float(g)),
        **dict(meta or {}),
    }
    traj = Trajectory(
        t_s=t,
        x_px=out["x_px"],
        y_px=out["y_px"],
        size_px=out["size_px"],
        meta=header,
        extra={"X_m": out["X_m"], "Y_m": out["Y_m"], "Z_m": out["Z_m"]},
    )
    return traj, truth


def _subject_settings(cfg: StudyConfig, i: int, rng: np.random.Generator) -> Perturbations:
    base = cfg.perturbations
    if i < len(cfg.subjects):
        over = dict(cfg.subjects[i])
        unknown = set(over) - {f.name for f in dataclasses.fields(Perturbations)}
        if unknown:
            raise InputError(
                f"subject {i + 1}: unknown setting(s) {', '.join(sorted(unknown))}; "
                f"allowed: {', '.join(f.name for f in dataclasses.fields(Perturbations))}"
            )
        base = dataclasses.replace(base, **over)
    s = cfg.spread
    if base.body != "none":  # drawn only with the body term on: other studies unchanged
        base = dataclasses.replace(
            base,
            body_person_z=float(rng.standard_normal()),
            body_person_seed=int(rng.integers(0, 2**31)),
        )
    return dataclasses.replace(
        base,
        distance_m=base.distance_m + s.distance_sd_m * rng.standard_normal(),
        pitch_deg=base.pitch_deg + s.pitch_sd_deg * rng.standard_normal(),
        drift_m=base.drift_m + s.drift_subject_sd_m * rng.standard_normal(),
        noise_px=max(0.0, base.noise_px + s.noise_px_sd * rng.standard_normal()),
    )


def iter_study(
    config: StudyConfig | None = None,
    *,
    rng: np.random.Generator,
    subject_settings: Callable[[int, np.random.Generator], Perturbations] | None = None,
) -> Iterator[SimulatedTrial]:
    """Simulate a study trial by trial (lazily: large studies need not fit in memory).

    Parameters
    ----------
    subject_settings
        Optional ``f(subject_index, rng) -> Perturbations`` replacing the config's
        per-subject settings (for models that draw subject effects their own way).
    """
    cfg = config or StudyConfig()
    persons = sample_persons(cfg.n_subjects, rng=rng, config=cfg.population)
    for i in range(cfg.n_subjects):
        if subject_settings is not None:
            p = subject_settings(i, rng)
        else:
            p = _subject_settings(cfg, i, rng)
        for tr in range(cfg.n_trials):
            h = sample_jump_heights(cfg.n_jumps, rng=rng, config=cfg.population)
            drift = p.drift_m + cfg.spread.drift_jump_sd_m * rng.standard_normal(cfg.n_jumps)
            traj, truth = simulate_trial(
                h,
                standing_m=float(persons["com_height_m"][i]),
                rng=rng,
                camera=cfg.camera,
                perturbations=p,
                drift_m=drift,
                motion=cfg.motion,
                fps=cfg.fps,
                g=cfg.g,
                meta={"subject": str(i + 1), "trial": str(tr + 1)},
            )
            for row in truth:
                row.update(subject=i + 1, trial=tr + 1, stature_m=float(persons["stature_m"][i]))
            yield SimulatedTrial(i + 1, tr + 1, traj, truth)


def simulate_study(
    config: StudyConfig | None = None,
    *,
    rng: np.random.Generator,
    subject_settings: Callable[[int, np.random.Generator], Perturbations] | None = None,
) -> list[SimulatedTrial]:
    """Simulate a whole study in memory (see :func:`iter_study`)."""
    return list(iter_study(config, rng=rng, subject_settings=subject_settings))


def _csv_text(rows: Sequence[Mapping[str, object]], columns: Sequence[str]) -> str:
    out = io.StringIO()
    w = csv.writer(out, lineterminator="\n")
    w.writerow(columns)
    for r in rows:
        w.writerow([_cell(r.get(c, "")) for c in columns])
    return out.getvalue()


def _cell(v: object) -> str:
    if isinstance(v, float):
        return repr(v)
    return str(v)


def write_study(
    trials: Sequence[SimulatedTrial] | Iterator[SimulatedTrial],
    out_dir: str | Path,
    *,
    progress: Callable[[Iterator[SimulatedTrial]], Iterator[SimulatedTrial]] | None = None,
) -> Path:
    """Write ``manifest.csv``, ``truth.csv`` and one trajectory CSV per trial.

    Trial files are ``trials/sNNN_tNN.csv``; manifest paths are relative to ``out_dir``.
    Every file is written atomically; the manifest and truth last.

    Returns
    -------
    pathlib.Path
        The manifest's path.
    """
    out = Path(out_dir)
    if out.exists() and not out.is_dir():
        raise InputError("exists and is not a folder; give a folder for the output", path=out)
    manifest, truth = [], []
    it = iter(trials)
    if progress is not None:
        it = progress(it)
    for st in it:
        rel = f"trials/s{st.subject:03d}_t{st.trial:02d}.csv"
        write_trajectory(st.trajectory, out / rel)
        manifest.append({"subject": st.subject, "trial": st.trial, "path": rel})
        truth.extend(st.truth)
    with atomic_write(out / "truth.csv", "w", encoding="utf-8", newline="") as fh:
        fh.write(_csv_text(truth, TRUTH_COLUMNS))
    with atomic_write(out / "manifest.csv", "w", encoding="utf-8", newline="") as fh:
        fh.write(_csv_text(manifest, ("subject", "trial", "path")))
    return out / "manifest.csv"


# -- TOML ------------------------------------------------------------------------------
_SECTIONS = {
    "population": PopulationConfig,
    "motion": MotionConfig,
    "perturbations": Perturbations,
    "spread": Spread,
}
_STUDY_KEYS = {"n_subjects", "n_trials", "n_jumps", "fps", "g", "seed"}
_CAMERA_KEYS = {"vfov_deg", "focal_px", "image_w_px", "image_h_px", "camera_height_m"}


def _build(cls, table: Mapping[str, object], *, where: str, section: str):
    names = {f.name: f for f in dataclasses.fields(cls)}
    unknown = sorted(set(table) - set(names))
    if unknown:
        raise InputError(
            f"[{section}] has unknown key(s) {', '.join(unknown)}; allowed: {', '.join(names)}",
            path=where,
        )
    kw = {}
    for k, v in table.items():
        default = getattr(cls(), k)
        if isinstance(default, tuple):
            if not isinstance(v, list | tuple) or len(v) != len(default):
                raise InputError(
                    f"[{section}] {k} must be a list of {len(default)} numbers, got {v!r}",
                    path=where,
                )
            v = tuple(float(x) for x in v)
        elif isinstance(default, bool):
            if not isinstance(v, bool):
                raise InputError(f"[{section}] {k} must be true or false, got {v!r}", path=where)
        elif isinstance(default, float):
            if isinstance(v, bool) or not isinstance(v, int | float):
                raise InputError(f"[{section}] {k} must be a number, got {v!r}", path=where)
            v = float(v)
        kw[k] = v
    try:
        return cls(**kw)
    except ValueError as exc:
        raise InputError(f"[{section}] {exc}", path=where) from None


def load_config(path: str | Path) -> tuple[StudyConfig, int | None]:
    """Read a study configuration TOML file.

    Sections: ``[study]`` (n_subjects, n_trials, n_jumps, fps, g, seed), ``[camera]``
    (vfov_deg or focal_px, image_w_px, image_h_px, camera_height_m), ``[population]``,
    ``[motion]``, ``[perturbations]``, ``[spread]`` (fields of the classes of the same
    name) and ``[[subjects]]`` (per-subject overrides of perturbation fields).

    Returns
    -------
    config, seed
        The configuration and ``[study] seed`` (None when absent).

    Raises
    ------
    InputError
        Missing or malformed file, unknown section or key, wrong value type.
    """
    p = Path(path)
    where = str(path)
    if not p.is_file():
        raise InputError("no such config file; check the path", path=where)
    try:
        doc = tomllib.loads(p.read_text(encoding="utf-8"))
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
        raise InputError(f"is not valid TOML ({exc})", path=where) from None
    allowed = {"study", "camera", "subjects", *_SECTIONS}
    unknown = sorted(set(doc) - allowed)
    if unknown:
        raise InputError(
            f"unknown section(s) {', '.join(unknown)}; allowed: {', '.join(sorted(allowed))}",
            path=where,
        )
    study = dict(doc.get("study", {}))
    bad = sorted(set(study) - _STUDY_KEYS)
    if bad:
        raise InputError(f"[study] has unknown key(s) {', '.join(bad)}", path=where)
    cam_t = dict(doc.get("camera", {}))
    bad = sorted(set(cam_t) - _CAMERA_KEYS)
    if bad:
        raise InputError(f"[camera] has unknown key(s) {', '.join(bad)}", path=where)
    w = int(cam_t.get("image_w_px", 1080))
    h = int(cam_t.get("image_h_px", 1920))
    if "focal_px" in cam_t:
        focal = float(cam_t["focal_px"])
    else:
        focal = float(focal_from_vfov(float(cam_t.get("vfov_deg", 63.0)), h))
    camera = CameraSpec(
        focal_px=focal,
        image_w_px=w,
        image_h_px=h,
        camera_height_m=float(cam_t.get("camera_height_m", 1.0)),
    )
    parts = {
        name: _build(cls, doc.get(name, {}), where=where, section=name)
        for name, cls in _SECTIONS.items()
    }
    subjects = doc.get("subjects", [])
    if not isinstance(subjects, list):
        raise InputError("[[subjects]] must be an array of tables", path=where)
    for i, s in enumerate(subjects):
        _build(Perturbations, s, where=where, section=f"subjects #{i + 1}")
    for k in ("n_subjects", "n_trials", "n_jumps"):
        if k in study and (not isinstance(study[k], int) or study[k] < 1):
            raise InputError(f"[study] {k} must be a positive integer", path=where)
    cfg = StudyConfig(
        n_subjects=int(study.get("n_subjects", 20)),
        n_trials=int(study.get("n_trials", 1)),
        n_jumps=int(study.get("n_jumps", 1)),
        fps=float(study.get("fps", 240.0)),
        g=float(study.get("g", G_SITE)),
        camera=camera,
        subjects=tuple(dict(s) for s in subjects),
        **parts,
    )
    seed = study.get("seed")
    return cfg, None if seed is None else int(seed)
