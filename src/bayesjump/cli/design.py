"""``bayesjump design``: what will a planned study measure?"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

HELP = "what a planned set-up will measure: sweep factors over simulated replicate studies"

DESCRIPTION = """\
Simulate replicate studies of a planned set-up (camera, tracker, protocol) and say what
they will measure: per design point the bias, the 95 % limits of agreement with their
confidence interval, ICC(3,1) and ICC(2,1) against the truth, and the model's interval
width and coverage, for paper 000's classic method and for the model (MAP by default);
which varied factor dominates the error; and how many subjects x jumps give a target
precision of the limits of agreement.

Without CONFIG.toml the set-up is paper 000's study (6 subjects x 11 jumps, phone
2.5 m away and 1 m high, 1080 x 1920 at 240 fps, a marker tracked with 1 px fractal
noise, subjects that differ in distance, pitch and drift). CONFIG.toml has the format
of `bayesjump simulate` (experiments/paper001/example_study.toml). Each --vary sweeps
one factor; several make a full-factorial grid. --pilot reads the tracking noise off a
real trajectory's quiet phases.

Writes DIR/design.csv (one row per point and method), DIR/sample_size.csv,
DIR/jumps.csv (every simulated jump: truth, classic, model), DIR/design.json and
DIR/fig_<factor>.png (each metric against each varied factor).
"""

EPILOG = """\
examples:
  bayesjump design --vary distance_m=1.5,2.5,3.5 --replicates 20 -o design/
  bayesjump design --vary distance_m=1.5,2.5,3.5 --workers 2 -o design/
  bayesjump design study.toml --vary fps=60,120,240 --vary noise_px=1,2 -o design/
  bayesjump design --pilot trial.csv --method classic --replicates 200 -o design/
"""


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "design",
        help=HELP,
        description=DESCRIPTION,
        epilog=EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("config", metavar="CONFIG.toml", nargs="?", help="study set-up (optional)")
    p.add_argument(
        "--vary",
        action="append",
        default=[],
        metavar="FACTOR=V1,V2,...",
        help="sweep a factor (repeatable); `--vary help` lists the factors and their ranges",
    )
    p.add_argument(
        "--pilot",
        type=Path,
        metavar="TRAJ.csv",
        help="take the tracking noise from this real trajectory's quiet phases",
    )
    p.add_argument(
        "--replicates",
        type=int,
        default=50,
        metavar="N",
        help="simulated studies per design point (default 50)",
    )
    p.add_argument(
        "--method",
        choices=("map", "nuts", "classic"),
        default="map",
        help="the model's inference beside the classic method (classic: no model)",
    )
    p.add_argument(
        "--model",
        default="hierarchical",
        metavar="NAME",
        help="model spec (models/NAME.toml; default hierarchical)",
    )
    p.add_argument(
        "--target-loa-ci",
        type=float,
        default=0.1,
        metavar="CM",
        help="target half-width of the 95 %% CI of the limits of agreement for the "
        "sample-size table (default 0.1 cm)",
    )
    p.add_argument(
        "--reference",
        choices=("com", "point"),
        default="com",
        help="the true height the methods are compared with: com (default), the centre of "
        "mass's rise from standing to apex, as a force plate gives it; point, the tracked "
        "point's own rise, as motion capture of the marker gives it (paper 000's "
        "reference). They differ only with a body term (--vary body=...)",
    )
    p.add_argument("--seed", type=int, metavar="S", help="random seed (default: config, else 0)")
    p.add_argument(
        "--workers",
        type=int,
        default=1,
        metavar="N",
        help="run the studies on a LocalCluster of N worker processes (as `bayesjump batch`; "
        "default 1: one after the other in this process); the same results",
    )
    p.add_argument(
        "--scheduler",
        metavar="ADDRESS",
        help="run the studies on the running Dask cluster of this scheduler (tcp://HOST:8786)",
    )
    p.add_argument("--no-figures", action="store_true", help="write the tables only")
    p.add_argument("--no-progress", action="store_true", help="do not show a progress bar")
    p.add_argument(
        "-o", "--output", type=Path, metavar="DIR", help="folder (required, except for --vary help)"
    )
    p.set_defaults(handler=run)


def _version(metadata, package: str) -> str:
    try:
        return metadata.version(package)
    except metadata.PackageNotFoundError:
        return ""


def run(args: argparse.Namespace) -> int:
    import dataclasses

    from tqdm import tqdm

    from bayesjump.cli._common import print_table
    from bayesjump.design import default_study, parse_vary, run_design, write_design
    from bayesjump.design._factors import FACTORS
    from bayesjump.errors import InputError

    if any(v.strip() in ("help", "list") for v in args.vary):
        for f in FACTORS.values():
            print(f"{f.describe():40s} {f.what}")
        return 0
    if args.output is None:
        raise InputError("-o/--output DIR is required: the folder the design is written to")
    vary = parse_vary(args.vary)
    seed = None
    if args.config:
        from bayesjump.simulate import load_config

        base, seed = load_config(args.config)
    else:
        base = default_study()
    if args.seed is not None:
        seed = args.seed
    from importlib import metadata

    from bayesjump import __version__

    extra = {
        "config": str(args.config) if args.config else "paper 000's study (built in)",
        "command": " ".join(["bayesjump", *sys.argv[1:]]) if sys.argv[1:2] == ["design"] else "",
        "versions": {
            "bayesjump": __version__,
            **{p: _version(metadata, p) for p in ("numpy", "jax", "numpyro")},
        },
    }
    if args.pilot is not None:
        from bayesjump.design import pilot_noise

        pilot = pilot_noise(args.pilot)
        base = dataclasses.replace(
            base,
            perturbations=dataclasses.replace(
                base.perturbations,
                noise=pilot.kind,
                noise_px=pilot.noise_px,
                fractal_base_hz=pilot.fractal_base_hz,
            ),
        )
        extra["pilot"] = pilot.to_dict()
        print(f"pilot {args.pilot}: {pilot.summary()}", file=sys.stderr)
    if args.replicates < 2:
        raise InputError(f"--replicates must be at least 2, got {args.replicates}")
    if args.workers < 1:
        raise InputError(f"--workers must be at least 1, got {args.workers}")
    map_studies = map
    if args.workers != 1 or args.scheduler:
        from functools import partial

        from bayesjump.batch import map_tasks

        map_studies = partial(map_tasks, workers=args.workers, scheduler=args.scheduler)
    n_points = 1
    for _, v in vary:
        n_points *= len(v)

    def progress(it):
        return tqdm(
            it,
            total=n_points * args.replicates,
            desc="design",
            unit="study",
            disable=args.no_progress,
            file=sys.stderr,
        )

    result = run_design(
        base,
        vary,
        replicates=args.replicates,
        method=args.method,
        seed=0 if seed is None else seed,
        model=args.model,
        target_loa_ci_cm=args.target_loa_ci,
        reference=args.reference,
        progress=progress,
        extra_settings=extra,
        map_studies=map_studies,
    )
    paths = write_design(result, args.output)
    figs = []
    if not args.no_figures:
        from bayesjump.plots.design import design_figures

        figs = design_figures(result, args.output)
    cols = [(f, f, "") for f in result.factors] + [
        ("method", "method", ""),
        ("bias_cm", "bias cm", ".2f"),
        ("loa_cm", "LoA ± cm", ".2f"),
        ("icc3_1", "ICC(3,1)", ".3f"),
        ("interval_coverage", "coverage", ".2f"),
        ("n_measured", "measured", ""),
    ]
    print_table(result.rows, cols)
    for m, d in result.decomposition.items():
        top = d["loa_cm"]["dominant"]
        if top is None:
            continue
        print(
            f"{m}: {top} dominates the LoA ({100 * d['loa_cm']['shares'][top]:.0f} % of its "
            "variance over the sweep)"
        )
    for n in result.notes:
        print(f"note: {n}", file=sys.stderr)
    print(f"wrote {', '.join(str(p) for p in [*paths.values(), *figs])}")
    print(f"report: bayesjump report {args.output} -o {args.output / 'report.html'}")
    return 0
