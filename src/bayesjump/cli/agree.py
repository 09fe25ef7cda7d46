"""``bayesjump agree``: agreement of two measurement columns (Bland–Altman, ICC)."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from bayesjump._io import atomic_write

HELP = "compare two measurement methods: bias, limits of agreement, ICC"

DESCRIPTION = """\
Compare two columns of a CSV table (for example our jump heights against motion
capture): Bland-Altman bias and 95 % limits of agreement with their confidence
intervals, proportional bias, and the intraclass correlations ICC(3,1) (consistency)
and ICC(2,1) (absolute agreement). Rows with a missing value in either column are
skipped. With --subject the repeated-measures limits (Bland & Altman 2007) are added
and the plot gives each subject its own colour and symbol. With --replicate the
Bayesian replicate-measurement model of Carstensen et al. (2008) is fitted as well.
"""

EPILOG = """\
example:
  bayesjump agree heights.csv --method-a height_m --method-b mocap_m --subject subject \\
      -o agreement.json --plot agreement.png --scale 100 --unit cm
"""


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "agree",
        help=HELP,
        description=DESCRIPTION,
        epilog=EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("table", type=Path, help="CSV table with one row per jump")
    p.add_argument("--method-a", required=True, metavar="COL", help="column of the new method")
    p.add_argument("--method-b", required=True, metavar="COL", help="column of the reference")
    p.add_argument("--subject", metavar="COL", help="column naming the subject of each row")
    p.add_argument("-o", "--output", type=Path, help="write the numbers to this JSON file")
    p.add_argument(
        "--plot",
        type=Path,
        help="Bland-Altman figure (.png/.pdf/.svg); default: next to -o with .png",
    )
    p.add_argument("--no-plot", action="store_true", help="do not draw the figure")
    p.add_argument(
        "--ci",
        choices=("exact", "approximate"),
        default="exact",
        help="confidence intervals of the limits: exact (noncentral t) or Bland & "
        "Altman 1999's approximation (default: exact)",
    )
    p.add_argument(
        "--scale",
        type=float,
        default=1.0,
        help="multiply values for the printout, the plot and the JSON's in_unit block "
        "(100: m -> cm); the JSON's other numbers stay in the table's units",
    )
    p.add_argument(
        "--unit", default="", help="unit of the scaled values, e.g. cm (recorded in the JSON)"
    )
    p.add_argument(
        "--replicate",
        action="store_true",
        help="also fit the Bayesian replicate model (needs --subject; takes ~10-30 s)",
    )
    p.add_argument("--seed", type=int, default=0, help="random seed of the replicate model")
    p.set_defaults(handler=run)


# Numbers with the table's unit (the rest, ICC, slopes and p-values, have none).
_UNIT_KEYS = (
    "bias",
    "bias_ci",
    "sd",
    "loa_low",
    "loa_low_ci",
    "loa_high",
    "loa_high_ci",
    "loa_low_repeated",
    "loa_high_repeated",
)


def _in_unit(out: dict, scale: float) -> dict:
    """The figures that carry a unit, multiplied by ``--scale`` (as printed)."""

    def sc(v):
        if isinstance(v, list | tuple):
            return [sc(x) for x in v]
        return None if v is None else float(v) * scale

    return {k: sc(out[k]) for k in _UNIT_KEYS if k in out}


def _fmt(x, scale):
    return "n/a" if x is None else f"{x * scale:+.3f}"


def run(args) -> int:
    from bayesjump.agreement import read_paired_table, summarize
    from bayesjump.errors import InputError

    a, b, subject, dropped = read_paired_table(
        args.table, args.method_a, args.method_b, args.subject
    )
    out = summarize(a, b, subject=subject, ci_method=args.ci)
    out.update(
        method_a=args.method_a, method_b=args.method_b, table=str(args.table), dropped=dropped
    )
    if args.replicate:
        if subject is None:
            msg = "--replicate needs --subject (the model has subject random effects)"
            raise InputError(msg)
        from bayesjump.bayes.replicate import fit_replicate

        rep = fit_replicate(a, b, subject, seed=args.seed)
        out["replicate"] = rep.to_dict()
        for w in rep.warnings:
            print(f"bayesjump agree: warning: replicate model: {w}", file=sys.stderr)

    s, u = args.scale, f" {args.unit}" if args.unit else ""
    out.update(scale=s, unit=args.unit or None, in_unit=_in_unit(out, s))
    print(f"{args.method_a} - {args.method_b}: n = {out['n']} pairs", end="")
    print(f" ({dropped} incomplete rows skipped)" if dropped else "")
    print(
        f"  bias      {_fmt(out['bias'], s)}{u}   95% CI {_fmt(out['bias_ci'][0], s)} .. "
        f"{_fmt(out['bias_ci'][1], s)}"
    )
    print(f"  SD        {out['sd'] * s:.3f}{u}")
    for key, name in (("loa_low", "LoA low "), ("loa_high", "LoA high")):
        ci = out[f"{key}_ci"]
        print(f"  {name}  {_fmt(out[key], s)}{u}   95% CI {_fmt(ci[0], s)} .. {_fmt(ci[1], s)}")
    print(f"  proportional bias: slope {out['prop_slope']:+.3f} (p = {out['prop_p']:.3g})")
    print(
        f"  ICC(3,1)  {out['icc3_1']:.3f}   95% CI {out['icc3_1_ci'][0]:.3f} .. "
        f"{out['icc3_1_ci'][1]:.3f}"
    )
    print(
        f"  ICC(2,1)  {out['icc2_1']:.3f}   95% CI {out['icc2_1_ci'][0]:.3f} .. "
        f"{out['icc2_1_ci'][1]:.3f}"
    )
    if subject is not None and out.get("loa_low_repeated") is not None:
        print(
            f"  repeated-measures LoA ({out['n_subjects']} subjects): "
            f"{_fmt(out['loa_low_repeated'], s)} .. {_fmt(out['loa_high_repeated'], s)}{u}"
        )
    if "replicate" in out:
        r = out["replicate"]
        print(
            f"  replicate model: bias {_fmt(r['bias'], s)} [{_fmt(r['bias_ci'][0], s)}, "
            f"{_fmt(r['bias_ci'][1], s)}], LoA {_fmt(r['loa_low'], s)} .. "
            f"{_fmt(r['loa_high'], s)}{u}, ICC {r['icc']:.3f}"
        )

    if args.output is not None:
        with atomic_write(args.output) as fh:
            json.dump(out, fh, indent=2)
            fh.write("\n")
    plot = args.plot
    if plot is None and args.output is not None:
        plot = args.output.with_suffix(".png")
    if plot is not None and not args.no_plot:
        from bayesjump.plots.agreement import bland_altman_figure, save_figure

        fig = bland_altman_figure(
            a,
            b,
            out,
            subject=subject,
            label_a=args.method_a,
            label_b=args.method_b,
            scale=s,
            unit=args.unit,
        )
        save_figure(fig, plot)
        print(f"wrote {plot}")
    if args.output is not None:
        print(f"wrote {args.output}")
    return 0
