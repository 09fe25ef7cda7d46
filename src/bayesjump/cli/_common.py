"""Options and helpers shared by several subcommands."""

from __future__ import annotations

import argparse
import math
import sys
from collections.abc import Iterable, Mapping, Sequence

from bayesjump.classic import ClassicConfig
from bayesjump.gravity import resolve_gravity

VIDEO_SUFFIXES = frozenset({".mp4", ".mov", ".m4v", ".avi", ".mkv", ".webm", ".3gp", ".mts"})


def add_gravity_options(p: argparse.ArgumentParser) -> None:
    g = p.add_argument_group(
        "gravity", "local g turns pixels into metres; default: paper 000's site, 52° N, 55 m"
    )
    g.add_argument("--g", type=float, metavar="M_S2", help="gravitational acceleration in m/s²")
    g.add_argument(
        "--latitude", type=float, metavar="DEG", help="latitude of the recording site in degrees"
    )
    g.add_argument(
        "--altitude", type=float, metavar="M", help="altitude above sea level in metres (default 0)"
    )


def gravity_from_args(
    args: argparse.Namespace, meta: Mapping[str, str] | None = None
) -> tuple[float, str]:
    """g and where it came from: the options, else a ``# g:`` header line, else the default.

    The simulator records the g it used in its trajectories' headers, so a simulated
    file analysed without options is measured with the g it was made with.
    """
    if args.g is None and args.latitude is None and args.altitude is None and meta:
        text = meta.get("g")
        if text is not None:
            try:
                return resolve_gravity(float(text)), "from the file's header"
            except ValueError:
                pass
    if args.g is not None:
        return resolve_gravity(args.g, args.latitude, args.altitude), "given"
    if args.latitude is None:
        return resolve_gravity(None, None, args.altitude), "default site, 52° N"
    return resolve_gravity(None, args.latitude, args.altitude), (
        f"{args.latitude:g}° latitude, {args.altitude or 0:g} m"
    )


def _standing(text: str) -> str | float:
    if text in ("before", "after"):
        return text
    try:
        return float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"expected 'before', 'after' or a row in pixels, got {text!r}"
        ) from None


def add_classic_options(p: argparse.ArgumentParser) -> None:
    d = ClassicConfig()
    c = p.add_argument_group(
        "segmentation (paper 000's thresholds; φ = peak-to-peak range of the trajectory)"
    )
    c.add_argument(
        "--standing",
        type=_standing,
        default=d.standing,
        metavar="before|after|ROW",
        help="standing level from the quiet phase before each jump (default), after it "
        "(drop jumps), or a given image row in pixels",
    )
    c.add_argument(
        "--prominence",
        type=float,
        default=d.prominence_frac,
        metavar="FRAC",
        help=f"a jump is a peak of prominence >= FRAC·φ (default {d.prominence_frac})",
    )
    c.add_argument(
        "--quiet-window",
        type=float,
        default=d.quiet_window_s,
        metavar="S",
        help=f"length of the quiet standing window in seconds (default {d.quiet_window_s})",
    )
    c.add_argument(
        "--quiet-ptp",
        type=float,
        default=d.quiet_ptp_frac,
        metavar="FRAC",
        help=f"the window is quiet when its range is < FRAC·φ (default {d.quiet_ptp_frac})",
    )
    c.add_argument(
        "--freefall",
        type=float,
        default=d.freefall_frac,
        metavar="FRAC",
        help="free fall = frames higher than standing + FRAC·φ "
        f"(default {d.freefall_frac}, leaves out the push-off)",
    )
    c.add_argument(
        "--min-points",
        type=int,
        default=d.min_points,
        metavar="N",
        help=f"fewest free-fall frames to fit (default {d.min_points})",
    )


def classic_config_from_args(args: argparse.Namespace) -> ClassicConfig:
    return ClassicConfig(
        prominence_frac=args.prominence,
        quiet_window_s=args.quiet_window,
        quiet_ptp_frac=args.quiet_ptp,
        freefall_frac=args.freefall,
        standing=args.standing,
        min_points=args.min_points,
    )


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
