"""The factors a design may vary, their valid ranges, and how each changes a study."""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

from bayesjump.body import POINTS
from bayesjump.camera import CameraSpec, focal_from_vfov
from bayesjump.errors import InputError
from bayesjump.simulate import Perturbations, PopulationConfig, Spread, StudyConfig
from bayesjump.simulate.noise import NOISE_KINDS

__all__ = ["FACTORS", "Factor", "apply_factor", "default_study", "parse_vary", "vfov_deg"]


def default_study() -> StudyConfig:
    """Paper 000's study: 6 subjects x 11 counter-movement jumps, one trial each.

    Phone 2.5 m away and 1 m high, 1080 x 1920 portrait, vertical FOV 63 deg, 240 fps;
    an ArUco marker (size channel, SD 0.3 px) tracked with 1 px fractal noise; subjects
    differ in distance (SD 0.1 m), pitch (SD 1 deg), drift habit (SD 3 cm) and noise
    (SD 0.2 px), jumps in drift (SD 2 cm): experiments/paper001/example_study.toml
    without its per-subject overrides.
    """
    return StudyConfig(
        n_subjects=6,
        n_trials=1,
        n_jumps=11,
        fps=240.0,
        camera=CameraSpec(),
        population=PopulationConfig(jump_kind="cmj"),
        perturbations=Perturbations(
            distance_m=2.5, noise="fractal", noise_px=1.0, size_noise_px=0.3
        ),
        spread=Spread(
            distance_sd_m=0.1,
            pitch_sd_deg=1.0,
            drift_subject_sd_m=0.03,
            drift_jump_sd_m=0.02,
            noise_px_sd=0.2,
        ),
    )


def vfov_deg(camera: CameraSpec) -> float:
    """Vertical field of view of a camera in degrees."""
    return math.degrees(2.0 * math.atan(camera.image_h_px / 2.0 / camera.focal_px))


def _pert(cfg: StudyConfig, **kw) -> StudyConfig:
    return dataclasses.replace(cfg, perturbations=dataclasses.replace(cfg.perturbations, **kw))


def _noise(cfg: StudyConfig, v) -> StudyConfig:
    kind = cfg.perturbations.noise
    if v > 0 and kind == "none":
        kind = "fractal"
    return _pert(cfg, noise_px=float(v), noise=kind)


def _resolution(cfg: StudyConfig, v) -> StudyConfig:
    # the long side changes, the aspect and the field of view stay
    cam = cfg.camera
    fov = vfov_deg(cam)
    long_side = max(cam.image_w_px, cam.image_h_px)
    s = float(v) / long_side
    w, h = round(cam.image_w_px * s), round(cam.image_h_px * s)
    return dataclasses.replace(
        cfg,
        camera=dataclasses.replace(
            cam, image_w_px=w, image_h_px=h, focal_px=float(focal_from_vfov(fov, h))
        ),
    )


def _fov(cfg: StudyConfig, v) -> StudyConfig:
    cam = cfg.camera
    focal = float(focal_from_vfov(float(v), cam.image_h_px))
    return dataclasses.replace(cfg, camera=dataclasses.replace(cam, focal_px=focal))


_BODY_TRACKERS = ("face", "pose")
"""The ``tracker`` values that are a body term of their own (the rest: ``marker``)."""


def _tracker(cfg: StudyConfig, v) -> StudyConfig:
    # face: the tracked point is the face (its body term: the head moves against the
    # centre of mass); pose: the pelvis of the pose tracker (the hip centre's body term
    # plus the pose model's slide); marker: the configured point (the CoM unless
    # [perturbations] body)
    if v in _BODY_TRACKERS:
        return _pert(cfg, body=str(v))
    return cfg


def _tracker_of(cfg: StudyConfig) -> str:
    body = cfg.perturbations.body
    return body if body in _BODY_TRACKERS else "marker"


@dataclass(frozen=True)
class Factor:
    """One design factor: its name, unit, valid values and how it changes a study."""

    name: str
    what: str
    apply: Callable[[StudyConfig, object], StudyConfig]
    get: Callable[[StudyConfig], object]
    low: float = -math.inf
    high: float = math.inf
    integer: bool = False
    choices: tuple[str, ...] = ()

    def describe(self) -> str:
        if self.choices:
            return f"{self.name} ({'|'.join(self.choices)})"
        return f"{self.name} ({self.low:g}..{self.high:g})"

    def parse(self, text: str) -> object:
        """One value from the command line, checked against the range."""
        text = text.strip()
        if self.choices:
            if text not in self.choices:
                raise ValueError(f"{self.name}={text} is not one of {', '.join(self.choices)}")
            return text
        try:
            v = float(text)
        except ValueError:
            raise ValueError(f"{self.name}={text} is not a number") from None
        if not (math.isfinite(v) and self.low <= v <= self.high):
            raise ValueError(f"{self.name}={text} is outside {self.low:g}..{self.high:g}")
        if self.integer:
            if v != round(v):
                raise ValueError(f"{self.name}={text} must be a whole number")
            return round(v)
        return v


FACTORS: dict[str, Factor] = {
    f.name: f
    for f in (
        Factor(
            "distance_m",
            "distance from the camera to the subject, m",
            lambda c, v: _pert(c, distance_m=float(v)),
            lambda c: c.perturbations.distance_m,
            0.5,
            10.0,
        ),
        Factor(
            "fps",
            "frame rate, frames/s",
            lambda c, v: dataclasses.replace(c, fps=float(v)),
            lambda c: c.fps,
            15.0,
            1000.0,
        ),
        Factor(
            "pitch_deg",
            "camera pitch, deg (positive = looking up)",
            lambda c, v: _pert(c, pitch_deg=float(v)),
            lambda c: c.perturbations.pitch_deg,
            -30.0,
            30.0,
        ),
        Factor(
            "noise_px",
            "tracking noise amplitude A, px (the configured kind; fractal when none)",
            _noise,
            lambda c: c.perturbations.noise_px,
            0.0,
            20.0,
        ),
        Factor(
            "resolution_px",
            "long side of the image, px (aspect and field of view kept)",
            _resolution,
            lambda c: max(c.camera.image_w_px, c.camera.image_h_px),
            320.0,
            7680.0,
            integer=True,
        ),
        Factor(
            "vfov_deg",
            "vertical field of view, deg",
            _fov,
            lambda c: vfov_deg(c.camera),
            20.0,
            120.0,
        ),
        Factor(
            "camera_height_m",
            "camera height above the floor, m",
            lambda c, v: dataclasses.replace(
                c, camera=dataclasses.replace(c.camera, camera_height_m=float(v))
            ),
            lambda c: c.camera.camera_height_m,
            0.1,
            3.0,
        ),
        Factor(
            "tracker",
            "tracked point: marker (the configured point), face or pose (their body terms)",
            _tracker,
            _tracker_of,
            choices=("marker", *_BODY_TRACKERS),
        ),
        Factor(
            "subjects",
            "subjects per study",
            lambda c, v: dataclasses.replace(c, n_subjects=int(v)),
            lambda c: c.n_subjects,
            2,
            500,
            integer=True,
        ),
        Factor(
            "jumps",
            "jumps per subject (one trial)",
            lambda c, v: dataclasses.replace(c, n_jumps=int(v)),
            lambda c: c.n_jumps,
            1,
            50,
            integer=True,
        ),
        Factor(
            "drift_m",
            "mean depth drift per jump, m (positive = away from the camera)",
            lambda c, v: _pert(c, drift_m=float(v)),
            lambda c: c.perturbations.drift_m,
            -0.5,
            0.5,
        ),
        Factor(
            "drift_sd_m",
            "between-jump SD of the drift, m",
            lambda c, v: dataclasses.replace(
                c, spread=dataclasses.replace(c.spread, drift_jump_sd_m=float(v))
            ),
            lambda c: c.spread.drift_jump_sd_m,
            0.0,
            0.5,
        ),
        Factor(
            "distortion",
            "radial distortion K1 = K2 = K3 (0.1 = 10 %)",
            lambda c, v: _pert(c, distortion=float(v)),
            lambda c: c.perturbations.distortion,
            -0.2,
            0.2,
        ),
        Factor(
            "noise",
            "tracking noise kind",
            lambda c, v: _pert(c, noise=str(v)),
            lambda c: c.perturbations.noise,
            choices=tuple(NOISE_KINDS),
        ),
        Factor(
            "body",
            "body term of the tracked point (none = the centre of mass)",
            lambda c, v: _pert(c, body=str(v)),
            lambda c: c.perturbations.body,
            choices=("none", *POINTS),
        ),
    )
}


def _valid() -> str:
    return ", ".join(f.describe() for f in FACTORS.values())


def parse_vary(items: Sequence[str]) -> list[tuple[str, list]]:
    """``["factor=v1,v2", ...]`` -> ``[(factor, [values]), ...]``, checked.

    Raises
    ------
    InputError
        An unknown factor, a value out of range, a factor given twice; the message
        lists the valid factors with their ranges.
    """
    out: list[tuple[str, list]] = []
    for item in items:
        name, sep, values = item.partition("=")
        name = name.strip()
        if not sep or not values.strip():
            raise InputError(f"--vary {item!r}: write FACTOR=V1,V2,...; valid factors: {_valid()}")
        f = FACTORS.get(name)
        if f is None:
            raise InputError(f"--vary: unknown factor {name!r}; valid factors: {_valid()}")
        if any(n == name for n, _ in out):
            raise InputError(f"--vary: {name} given twice; give all its values in one --vary")
        try:
            vals = [f.parse(v) for v in values.split(",") if v.strip()]
        except ValueError as exc:
            raise InputError(f"--vary: {exc}; valid factors: {_valid()}") from None
        if len(set(vals)) != len(vals):
            raise InputError(f"--vary: {name} lists a value twice")
        out.append((name, vals))
    return out


def apply_factor(cfg: StudyConfig, name: str, value) -> StudyConfig:
    """The study with one factor set to ``value``."""
    try:
        return FACTORS[name].apply(cfg, value)
    except ValueError as exc:  # a combination the simulator refuses
        raise InputError(f"--vary {name}={value}: {exc}") from None
