"""Named model specifications (``models/*.toml``): loading and validation.

A spec says which latent effects the jump model switches on, the noise family and
every prior. It is validated when loaded: an unknown key, a missing parameter or an
impossible prior raises :class:`~bayesjump.errors.ModelSpecError` naming the file and
the key. No JAX here (stdlib only), so the CLI can check a spec before any compilation.

File layout::

    name = "hierarchical"
    description = "..."

    [effects]
    pitch = true            # camera pitch per trial (latent)
    drift = true            # depth drift per jump (latent)
    size_channel = true     # use the marker's size_px when the trajectory has it
    pool_distance = true    # the jumps of a trial share a standing spot (hierarchy)
    pool_drift = true       # subject-level mean drift (hierarchy)
    pool_standing = true    # the jumps of a trial share a standing posture (hierarchy)
    pool_marker = true      # one marker (one side length) for the whole study

    [noise]
    family = "normal"       # or "student_t" (heavy tails for tracker glitches)
    df = 4.0                # Student-t degrees of freedom
    correlation = "matern32"  # or "ar1", "white"
    octaves = 2             # matern32: components at lengths l, l/2, ... (1..4, default 1)

    [priors]
    pitch_deg = { dist = "normal", loc = 0.0, scale = 3.0 }
    ...
"""

from __future__ import annotations

import dataclasses
import math
import tomllib
from dataclasses import dataclass, field, fields
from importlib import resources
from pathlib import Path

from bayesjump.body import POINTS, body_term
from bayesjump.errors import ModelSpecError

__all__ = [
    "BODY_POINTS",
    "DEFAULT_MODEL",
    "EFFECTS",
    "PRIORS",
    "ModelSpec",
    "Prior",
    "list_models",
    "load_model_spec",
    "models_dir",
    "with_body",
]

DEFAULT_MODEL = "hierarchical"

EFFECTS = (
    "pitch",
    "drift",
    "size_channel",
    "pool_distance",
    "pool_drift",
    "pool_standing",
    "pool_marker",
)
"""Switches of ``[effects]`` (all booleans)."""

#: Prior name -> support ("real" or "positive") and what it is.
PRIORS: dict[str, tuple[str, str]] = {
    "pitch_deg": ("real", "camera pitch per trial, degrees, positive = looking up"),
    "focal_rel": ("positive", "focal length / the header's focal length (when known)"),
    "focal_per_image_h": ("positive", "focal length / image height when the header has none"),
    "distance_m": ("positive", "distance of the subject's standing spot from the camera"),
    "distance_scatter_rel": ("positive", "relative scatter of a jump's distance in a trial"),
    "apex_height_m": ("positive", "apex height above standing (the jump height)"),
    "apex_time_offset_s": ("real", "apex time minus the classic fit's apex time"),
    "standing_row_offset_px": ("real", "standing row minus the classic standing row"),
    "standing_scatter_m": ("positive", "scatter of a jump's standing CoM height in a trial"),
    "drift_m": ("real", "depth drift over one jump (away from the camera positive)"),
    "drift_mean_m": ("real", "a subject's mean depth drift per jump"),
    "takeoff_offset_m": ("positive", "CoM height above standing at take-off (drift timing)"),
    "drift_scatter_m": ("positive", "scatter of the drift of one jump around its subject mean"),
    "noise_px": ("positive", "tracking noise SD per trial (the smooth part for matern32), px"),
    "noise_tau_s": ("positive", "correlation time of the tracking noise (ar1)"),
    "noise_length_s": ("positive", "length scale of the smooth tracking noise (matern32)"),
    "noise_white_px": ("positive", "SD of the white part of the tracking noise (matern32), px"),
    "noise_octave_ratio": (
        "positive",
        "SD ratio of each matern32 octave to the one before it (length halved), octaves > 1",
    ),
    "marker_side_m": ("positive", "marker side length (size channel)"),
    "size_noise_px": ("positive", "noise SD of the size channel, pixels"),
}

_DISTS = {"normal": ("loc", "scale"), "lognormal": ("loc", "scale"), "halfnormal": ("scale",)}
# The sampler works with log focal and log(focal / distance); these priors must be
# lognormal so that reparametrisation is exact.
_LOGNORMAL_ONLY = ("focal_rel", "focal_per_image_h", "distance_m")
MAX_OCTAVES = 4
"""Most Matérn-3/2 components of the ``matern32`` noise (``[noise] octaves``)."""
_TOP = ("name", "description", "effects", "noise", "body", "priors")
BODY_POINTS = ("none", *POINTS)
"""``[body] point``: the tracked point whose body term (:mod:`bayesjump.body`) is on."""
_NOISE = {"family": ("normal", "student_t"), "correlation": ("matern32", "ar1", "white")}


@dataclass(frozen=True)
class Prior:
    """One prior: ``dist`` in normal / lognormal (log-space loc, scale) / halfnormal.

    For a positive quantity ``normal`` means a normal truncated at zero.
    """

    dist: str
    loc: float = 0.0
    scale: float = 1.0

    def describe(self) -> str:
        """Short text, e.g. ``normal(0, 3)``."""
        if self.dist == "halfnormal":
            return f"halfnormal({self.scale:g})"
        return f"{self.dist}({self.loc:g}, {self.scale:g})"


@dataclass(frozen=True)
class ModelSpec:
    """A validated model specification.

    Attributes
    ----------
    name, description
        From the file.
    pitch, drift, size_channel, pool_distance, pool_drift, pool_standing, pool_marker
        The ``[effects]`` switches (``pool_marker`` acts only with ``pool_distance``
        and the size channel).
    family, df, correlation, octaves
        The ``[noise]`` settings (``octaves``: Matérn-3/2 components at length scales
        ``l, l/2, ...``, each's SD ``noise_octave_ratio`` times the one before).
    body
        ``[body] point``: ``"none"`` (the tracked point is taken for the centre of
        mass) or the point whose learned body term is on (``models/body/POINT.toml``):
        its curvature deficit widens the heights' intervals, and its take-off offset
        is the default ``takeoff_offset_m`` prior.
    priors
        Every prior of :data:`PRIORS` (the file's, the rest from the defaults).
    source
        The file it came from.
    """

    name: str
    description: str = ""
    pitch: bool = True
    drift: bool = True
    size_channel: bool = True
    pool_distance: bool = True
    pool_drift: bool = True
    pool_standing: bool = True
    pool_marker: bool = True
    family: str = "normal"
    df: float = 4.0
    correlation: str = "matern32"
    octaves: int = 1
    body: str = "none"
    priors: dict[str, Prior] = field(default_factory=dict)
    source: str = ""

    def prior(self, name: str) -> Prior:
        """The prior called ``name`` (see :data:`PRIORS`)."""
        return self.priors[name]

    def __hash__(self) -> int:
        # what == compares, the priors (a dict) as sorted items: a spec keys the caches
        # of compiled functions (bayes/_potential.py, bayes/result.py)
        fields_ = [getattr(self, f.name) for f in fields(self) if f.name != "priors"]
        return hash((*fields_, tuple(sorted(self.priors.items()))))


def models_dir() -> Path:
    """Folder of the named specs: the repository's ``models/`` in a checkout, else the
    copy shipped in the wheel as ``bayesjump/_models``."""
    repo = Path(__file__).resolve().parents[3] / "models"
    if repo.is_dir() and (repo / f"{DEFAULT_MODEL}.toml").is_file():
        return repo
    shipped = resources.files("bayesjump") / "_models"
    return Path(str(shipped))


def list_models() -> list[str]:
    """Names of the specs in :func:`models_dir`, sorted."""
    d = models_dir()
    return sorted(p.stem for p in d.glob("*.toml")) if d.is_dir() else []


def load_model_spec(name_or_path: str | Path = DEFAULT_MODEL) -> ModelSpec:
    """Load and validate a model spec by name (``models/NAME.toml``) or by path.

    Raises
    ------
    ModelSpecError
        No such model, a TOML syntax error, an unknown key, a missing or non-numeric
        parameter, or an impossible prior (non-positive scale, a real-valued prior on a
        positive quantity...): the message names the file and the key.
    """
    text = str(name_or_path)
    p = Path(text)
    if p.suffix == ".toml" or "/" in text or p.exists():
        path = p
        if not path.is_file():
            raise ModelSpecError(f"{path}: no such model file; check the path")
    else:
        path = models_dir() / f"{text}.toml"
        if not path.is_file():
            known = ", ".join(list_models()) or "none found"
            raise ModelSpecError(
                f"unknown model {text!r} (known: {known}); give a name or the path of a .toml"
            )
    try:
        raw = tomllib.loads(path.read_text(encoding="utf-8"))
    except tomllib.TOMLDecodeError as exc:
        raise ModelSpecError(f"{path}: not valid TOML ({exc})") from None
    return parse_model_spec(raw, source=str(path))


def _fail(source: str, key: str, msg: str) -> ModelSpecError:
    return ModelSpecError(f"{source}: {key}: {msg}")


def _number(source: str, key: str, v: object) -> float:
    if isinstance(v, bool) or not isinstance(v, int | float):
        raise _fail(source, key, f"must be a number, got {v!r}")
    f = float(v)
    if not math.isfinite(f):
        raise _fail(source, key, f"must be finite, got {v!r}")
    return f


def parse_model_spec(raw: dict, *, source: str = "model spec") -> ModelSpec:
    """Validate the parsed TOML of a spec (see :func:`load_model_spec`)."""
    for k in raw:
        if k not in _TOP:
            raise _fail(source, k, f"unknown key (allowed: {', '.join(_TOP)})")
    name = raw.get("name")
    if not isinstance(name, str) or not name.strip():
        raise _fail(source, "name", 'every spec needs a non-empty name = "..."')
    kwargs: dict = {"name": name, "description": str(raw.get("description", ""))}
    effects = raw.get("effects", {})
    if not isinstance(effects, dict):
        raise _fail(source, "effects", "must be a table [effects]")
    for k, v in effects.items():
        if k not in EFFECTS:
            raise _fail(source, f"effects.{k}", f"unknown effect (allowed: {', '.join(EFFECTS)})")
        if not isinstance(v, bool):
            raise _fail(source, f"effects.{k}", f"must be true or false, got {v!r}")
        kwargs[k] = v
    noise = raw.get("noise", {})
    if not isinstance(noise, dict):
        raise _fail(source, "noise", "must be a table [noise]")
    for k, v in noise.items():
        if k in _NOISE:
            if v not in _NOISE[k]:
                raise _fail(source, f"noise.{k}", f"must be one of {', '.join(_NOISE[k])}")
            kwargs[k] = v
        elif k == "df":
            df = _number(source, "noise.df", v)
            if df <= 2.0:
                raise _fail(source, "noise.df", f"must be > 2 (finite variance), got {v!r}")
            kwargs["df"] = df
        elif k == "octaves":
            if isinstance(v, bool) or not isinstance(v, int) or not 1 <= v <= MAX_OCTAVES:
                raise _fail(
                    source, "noise.octaves", f"must be an integer 1..{MAX_OCTAVES}, got {v!r}"
                )
            kwargs["octaves"] = v
        else:
            raise _fail(
                source, f"noise.{k}", "unknown key (allowed: family, df, correlation, octaves)"
            )
    if kwargs.get("octaves", 1) > 1 and kwargs.get("correlation", "matern32") != "matern32":
        raise _fail(source, "noise.octaves", "only the matern32 correlation has octaves")
    body = raw.get("body", {})
    if not isinstance(body, dict):
        raise _fail(source, "body", 'must be a table [body] with point = "..."')
    for k, v in body.items():
        if k != "point":
            raise _fail(source, f"body.{k}", "unknown key (allowed: point)")
        if v not in BODY_POINTS:
            raise _fail(source, "body.point", f"must be one of {', '.join(BODY_POINTS)}")
        kwargs["body"] = v
    priors = dict(_DEFAULT_PRIORS)
    given = raw.get("priors", {})
    if not isinstance(given, dict):
        raise _fail(source, "priors", "must be a table [priors]")
    for k, v in given.items():
        key = f"priors.{k}"
        if k not in PRIORS:
            raise _fail(source, key, f"unknown prior (allowed: {', '.join(PRIORS)})")
        if not isinstance(v, dict):
            raise _fail(source, key, 'must be a table like { dist = "normal", loc = 0, scale = 1 }')
        dist = v.get("dist")
        if dist not in _DISTS:
            raise _fail(source, f"{key}.dist", f"must be one of {', '.join(_DISTS)}, got {dist!r}")
        params = {}
        for pk, pv in v.items():
            if pk == "dist":
                continue
            if pk not in _DISTS[dist]:
                raise _fail(source, f"{key}.{pk}", f"{dist} takes {', '.join(_DISTS[dist])} only")
            params[pk] = _number(source, f"{key}.{pk}", pv)
        for pk in _DISTS[dist]:
            if pk not in params:
                raise _fail(
                    source, f"{key}.{pk}", f"missing ({dist} needs {', '.join(_DISTS[dist])})"
                )
        if params["scale"] <= 0:
            raise _fail(source, f"{key}.scale", f"must be positive, got {params['scale']:g}")
        support = PRIORS[k][0]
        if support == "real" and dist != "normal":
            raise _fail(source, f"{key}.dist", f"{k} can be negative: use a normal prior")
        if support == "positive" and dist == "normal" and params["loc"] + 4 * params["scale"] <= 0:
            raise _fail(source, key, f"{k} is positive but this prior puts ~no mass above zero")
        if k in _LOGNORMAL_ONLY and dist != "lognormal":
            raise _fail(source, f"{key}.dist", f"{k} must have a lognormal prior")
        priors[k] = Prior(dist=dist, **params)
    kwargs["priors"] = priors
    return ModelSpec(**kwargs, source=source)


def with_body(spec: ModelSpec, point: str) -> ModelSpec:
    """The spec with the body term of ``point`` on (or off with ``"none"``). ``point``
    may also be the path of a body prior file (``models/body/*.toml``'s form).

    The take-off offset's prior stays the spec's: the model's offset is where the rows'
    free fall may begin (its bound, :func:`bayesjump.bayes.model.takeoff_window_log_density`),
    and paper 000's window starts in contact, below a body point's take-off. The point's
    own take-off height is the body prior's (:func:`bayesjump.bayes.body.body_takeoff`).
    """
    return dataclasses.replace(spec, body=body_term(point))


_DEFAULT_PRIORS: dict[str, Prior] = {
    "pitch_deg": Prior("normal", 0.0, 3.0),
    "focal_rel": Prior("lognormal", 0.0, 0.03),
    # A phone's vertical FOV of 45..80 deg: focal 0.6..1.2 image heights (63 deg: 0.82).
    "focal_per_image_h": Prior("lognormal", math.log(0.82), 0.2),
    "distance_m": Prior("lognormal", math.log(2.5), 0.6),
    "distance_scatter_rel": Prior("halfnormal", 0.0, 0.02),
    # Jump heights of people: median 30 cm, 95 % 11-80 cm (elite CMJ with arm swing ~80 cm).
    # A truncated N(0.3, 0.3) put 11 % below 10 cm, where the SBC drew "jumps" of 0-9 mm.
    "apex_height_m": Prior("lognormal", math.log(0.3), 0.5),
    "apex_time_offset_s": Prior("normal", 0.0, 0.05),
    "standing_row_offset_px": Prior("normal", 0.0, 20.0),
    # Quiet standing between jumps returns the CoM to within a few mm (same spot, same
    # posture); 95 % of the prior mass below 2 cm.
    "standing_scatter_m": Prior("halfnormal", 0.0, 0.01),
    "drift_m": Prior("normal", 0.0, 0.15),
    "drift_mean_m": Prior("normal", 0.0, 0.1),
    "drift_scatter_m": Prior("halfnormal", 0.0, 0.1),
    # Heel rise lifts the CoM 2-10 cm above standing before the feet leave the ground
    # (Linthorne 2001; our simulator's default is 2 cm): median 4 cm, 95 % 1-16 cm.
    "takeoff_offset_m": Prior("lognormal", math.log(0.04), 0.7),
    "noise_px": Prior("lognormal", math.log(2.0), 1.0),
    "noise_tau_s": Prior("lognormal", math.log(0.02), 1.5),
    # Tracker wobble is smooth over tens of milliseconds (paper 001's fractal noise: a
    # Matérn-3/2 fit to its autocorrelation gives 0.1 s); pixel rounding adds white noise
    # of SD 0.29 px, sub-pixel corner refinement less.
    "noise_length_s": Prior("lognormal", math.log(0.1), 1.0),
    "noise_white_px": Prior("lognormal", math.log(0.3), 1.5),
    # Fractal (1/f-like) wobble has every octave weaker than the one below it: paper 001
    # halves the amplitude per octave. Half-normal(1): 0 (one component) to ~2 allowed.
    "noise_octave_ratio": Prior("halfnormal", 0.0, 1.0),
    "marker_side_m": Prior("lognormal", math.log(0.1), 1.0),
    "size_noise_px": Prior("lognormal", math.log(0.5), 1.0),
}
