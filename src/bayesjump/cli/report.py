"""``bayesjump report``: one self-contained HTML file of a fit, to read and to send."""

from __future__ import annotations

import argparse
from pathlib import Path

HELP = "one self-contained HTML report of a fit or design folder (figures inline, offline)"

DESCRIPTION = """\
Turn the folder written by `bayesjump fit -o DIR` into one HTML file: every jump's
trajectory with the frames used, the classic parabola and the posterior interval of
the apex; a forest plot of the heights by subject; the subject terms; the sampler's
diagnostics in plain words; the flagged jumps with their reasons; and the inputs and
versions the fit ran with. With --reference, a Bland-Altman plot and the agreement
table against a reference column (force plate, motion capture, simulated truth).

For a folder written by `bayesjump design -o DIR`: the sweep figures (each metric
against each varied factor), the per-point table, which factor dominates, and the
subjects x jumps needed for the target precision of the limits of agreement.

The file has no script and no external link: it opens offline in any browser.
"""

EPILOG = """\
examples:
  bayesjump report fit/ -o fit/report.html
  bayesjump report design/ -o design/report.html
  bayesjump report fit/ --reference height_true_m --reference-table sim/truth.csv -o report.html
"""


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "report",
        help=HELP,
        description=DESCRIPTION,
        epilog=EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument(
        "fit_dir",
        type=Path,
        metavar="FIT_DIR|DESIGN_DIR",
        help="the -o folder of bayesjump fit or bayesjump design",
    )
    p.add_argument(
        "--reference",
        metavar="COLUMN",
        help="column of reference heights in metres (in jumps.csv, or in --reference-table)",
    )
    p.add_argument(
        "--reference-table",
        type=Path,
        metavar="CSV",
        help="CSV holding the --reference column, rows matched to the jumps by subject, "
        "trial and apex time t_apex_s (or jump number); e.g. the simulator's truth.csv",
    )
    p.add_argument("-o", "--output", type=Path, required=True, metavar="HTML", help="report file")
    p.set_defaults(handler=run)


def run(args) -> int:
    from bayesjump.errors import InputError
    from bayesjump.report import (
        is_design_dir,
        render_design_report,
        render_fit_report,
        write_report,
    )

    if args.reference_table is not None and not args.reference:
        raise InputError("--reference-table needs --reference COLUMN (the column to compare)")
    out = args.output
    if out.exists() and out.is_dir():
        raise InputError(
            f"{out}: is a folder; give the report's file name, e.g. {out / 'report.html'}"
        )
    if is_design_dir(args.fit_dir):
        if args.reference:
            raise InputError(f"{args.fit_dir}: is a design folder; --reference is for fit folders")
        html = render_design_report(args.fit_dir)
    else:
        html = render_fit_report(
            args.fit_dir, reference=args.reference, reference_table=args.reference_table
        )
    write_report(html, out)
    print(f"wrote {out}")
    return 0
