"""Options and helpers shared by several subcommands."""

from __future__ import annotations

import argparse
import math
import sys
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path

from bayesjump._io import check_writable
from bayesjump.classic import ClassicConfig
from bayesjump.gravity import DEFAULT_ALTITUDE_M, DEFAULT_LATITUDE_DEG, trial_gravity
from bayesjump.trajectory import META_G

FOLDER_OUTPUT_COMMANDS = frozenset({"fit", "simulate", "demo", "design", "batch"})
"""Subcommands whose ``-o`` is a folder; every other ``-o`` is a file."""

FILE_OUTPUT_OPTIONS = ("save_trajectory", "overlay", "plot")
"""Further output files some subcommands write (argparse dest names)."""


def output_paths(args: argparse.Namespace) -> list[tuple[Path, bool]]:
    """Every path the command will write, with True for a folder (from its options)."""
    out: list[tuple[Path, bool]] = []
    command = getattr(args, "command", None)
    main_out = getattr(args, "output", None)
    if main_out is None and command == "track" and getattr(args, "video", None):
        v = Path(args.video)  # `track` writes next to the video by default
        main_out = v.with_suffix(".csv") if v.suffix else v.with_name(v.name + ".csv")
    if main_out is not None:
        out.append((Path(main_out), command in FOLDER_OUTPUT_COMMANDS))
    for dest in FILE_OUTPUT_OPTIONS:
        value = getattr(args, dest, None)
        if value:
            out.append((Path(value), False))
    if (
        command == "agree"
        and main_out is not None
        and getattr(args, "plot", None) is None
        and not getattr(args, "no_plot", False)
    ):
        out.append((Path(main_out).with_suffix(".png"), False))
    return out


def check_outputs(args: argparse.Namespace) -> None:
    """Raise InputError, before any work, when an output of the command cannot be written."""
    for path, folder in output_paths(args):
        check_writable(path, folder=folder)


def add_gravity_options(p: argparse.ArgumentParser) -> None:
    g = p.add_argument_group(
        "gravity",
        "local g turns pixels into metres (IGF 1980 with the free-air correction); default: "
        f"paper 000's site, {DEFAULT_LATITUDE_DEG:g}° N, {DEFAULT_ALTITUDE_M:g} m",
    )
    g.add_argument("--g", type=float, metavar="M_S2", help="gravitational acceleration in m/s²")
    g.add_argument(
        "--latitude",
        type=float,
        metavar="DEG",
        help=f"latitude of the recording site in degrees (default {DEFAULT_LATITUDE_DEG:g})",
    )
    g.add_argument(
        "--altitude",
        type=float,
        metavar="M",
        help=f"altitude above sea level in metres (default {DEFAULT_ALTITUDE_M:g})",
    )


def gravity_from_args(
    args: argparse.Namespace,
    meta: Mapping[str, str] | None = None,
    *,
    row: object | None = None,
) -> tuple[float, str]:
    """g and where it came from, by :func:`bayesjump.gravity.trial_gravity`.

    A manifest ``row`` that gives its own site (``latitude_deg``/``altitude_m``, or
    ``g``) wins over the options for that trial; then the options; then a ``# g:``
    header line (the simulator records the g it used, so a simulated file analysed
    without options is measured with the g it was made with); then the default site.
    """
    header_g = None if meta is None else meta.get(META_G)
    return trial_gravity(args.g, args.latitude, args.altitude, header_g=header_g, row=row)


def _standing(text: str) -> str | float:
    if text in ("auto", "before", "after"):
        return text
    try:
        return float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"expected 'auto', 'before', 'after' or a row in pixels, got {text!r}"
        ) from None


def add_classic_options(p: argparse.ArgumentParser) -> None:
    from bayesjump.classic import PROTOCOLS

    d = ClassicConfig()
    c = p.add_argument_group(
        "segmentation (φ = peak-to-peak range of the trajectory; options override --protocol)"
    )
    c.add_argument(
        "--protocol",
        choices=tuple(PROTOCOLS),
        default="default",
        help="default: the standing level from the longest still stretch (>= 0.3 s) before "
        "or after each jump (real protocols: drop and squat jumps stand still only after "
        "landing); paper000: paper 000's exact thresholds (a 1 s quiet window before)",
    )
    c.add_argument(
        "--standing",
        type=_standing,
        default=None,
        metavar="auto|before|after|ROW",
        help="standing level from the quiet phase before or after each jump, whichever "
        "exists (auto, the default), only before (paper 000), only after (drop jumps), or "
        "a given image row in pixels",
    )
    c.add_argument(
        "--prominence",
        type=float,
        default=None,
        metavar="FRAC",
        help=f"a jump is a peak of prominence >= FRAC·φ (default {d.prominence_frac})",
    )
    c.add_argument(
        "--quiet-window",
        type=float,
        default=None,
        metavar="S",
        help="a fixed quiet standing window of S seconds, the first next to the jump (paper "
        f"000: {d.quiet_window_s}); default: the longest still stretch of --quiet-min or more",
    )
    c.add_argument(
        "--quiet-min",
        type=float,
        default=None,
        metavar="S",
        help=f"shortest still stretch the adaptive window accepts (default {d.quiet_min_s} s)",
    )
    c.add_argument(
        "--quiet-ptp",
        type=float,
        default=None,
        metavar="FRAC",
        help=f"the window is quiet when its range is < FRAC·φ (default {d.quiet_ptp_frac})",
    )
    c.add_argument(
        "--freefall",
        type=float,
        default=None,
        metavar="FRAC",
        help="free fall = frames higher than standing + FRAC·φ "
        f"(default {d.freefall_frac}, leaves out the push-off)",
    )
    c.add_argument(
        "--min-points",
        type=int,
        default=None,
        metavar="N",
        help=f"fewest free-fall frames to fit (default {d.min_points})",
    )


_CLASSIC_FIELDS = {
    "prominence": "prominence_frac",
    "quiet_window": "quiet_window_s",
    "quiet_min": "quiet_min_s",
    "quiet_ptp": "quiet_ptp_frac",
    "freefall": "freefall_frac",
    "standing": "standing",
    "min_points": "min_points",
}


def classic_overrides_from_args(args: argparse.Namespace) -> dict[str, object]:
    """The ``ClassicConfig`` fields set on the command line (for ``--protocol``'s settings)."""
    over = {
        f: getattr(args, a)
        for a, f in _CLASSIC_FIELDS.items()
        if getattr(args, a, None) is not None
    }
    if getattr(args, "quiet_window", None) is not None:
        over["quiet"] = "fixed"  # a given window length is paper 000's fixed window
    return over


def classic_config_from_args(
    args: argparse.Namespace, *, protocol: str | None = None, extra: dict | None = None
) -> ClassicConfig:
    """The ``--protocol``'s settings with the options given on the command line.

    ``protocol`` and ``extra`` (``ClassicConfig`` fields) override both, e.g. with a
    manifest row's own settings.
    """
    over = classic_overrides_from_args(args)
    over.update(extra or {})
    name = protocol or getattr(args, "protocol", None) or "default"
    return ClassicConfig.protocol(name, **over)


def _fmt(v: object, spec: str, scale: float = 1.0) -> str:
    if isinstance(v, float):
        return "-" if not math.isfinite(v) else format(v * scale, spec)
    return str(v)


def print_table(
    rows: Sequence[Mapping[str, object]],
    columns: Iterable[tuple],
    *,
    file=None,
) -> None:
    """Print rows as an aligned text table.

    ``columns`` are ``(key, title, format spec)`` or ``(key, title, spec, scale)``;
    the scale converts units for display only (100 for metres shown in cm), so the
    rows themselves stay in the units they are written in.
    """
    file = file or sys.stdout
    cols = [(c[0], c[1], c[2], c[3] if len(c) > 3 else 1.0) for c in columns]
    cells = [[_fmt(r.get(k, ""), spec, sc) for k, _, spec, sc in cols] for r in rows]
    widths = [max([len(c[1])] + [len(row[i]) for row in cells]) for i, c in enumerate(cols)]
    print("  ".join(c[1].rjust(w) for c, w in zip(cols, widths, strict=True)), file=file)
    for row in cells:
        print("  ".join(v.rjust(w) for v, w in zip(row, widths, strict=True)), file=file)
