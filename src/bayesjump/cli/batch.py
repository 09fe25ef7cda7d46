"""``bayesjump batch``: every recording of a study tracked, analysed and fitted, on Dask."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from bayesjump.body import POINTS
from bayesjump.cli._common import (
    add_classic_options,
    add_gravity_options,
    classic_overrides_from_args,
    gravity_from_args,
)

HELP = "track, analyse and fit many recordings at once (Dask: this machine or a cluster)"

DESCRIPTION = """\
Run a whole study: track every video (or read every trajectory CSV), measure every
jump by paper 000's method with the outlier checks, then fit the model to the study
(or to each subject). The input is a manifest CSV (subject, trial, path, and the
per-trial columns `bayesjump fit` reads) or a folder whose file names give subject and
trial (--pattern).

The work runs on Dask distributed: by default a local cluster of one worker process
per core; --scheduler uses a running cluster (see the README: `dask scheduler`,
`dask worker`). One failed recording never stops the rest.

Writes into DIR: jumps.csv and subjects.csv (merged), recordings/SUBJECT/TRIAL/
(trajectory.csv, jumps.csv, overlay.mp4, item.json), fits/NAME/ (the fit's tables and
posterior.nc), failures.csv (each failed recording or fit with its reason) and
batch.json (versions, options, time per task). A rerun skips the recordings and fits
whose input files and options did not change. Exit 1 when anything failed.
"""

EPILOG = """\
examples:
  bayesjump batch study/manifest.csv -o results/
  bayesjump batch videos/ --pattern "{subject}_{trial}" -o results/ --fit map
  bayesjump batch study/manifest.csv -o results/ --scheduler tcp://10.0.0.5:8786
  bayesjump batch study/manifest.csv -o results/ --fit none --workers 2
"""


def register(sub: argparse._SubParsersAction) -> None:
    from bayesjump.cli.fit import _ci, _target_accept
    from bayesjump.cli.track import add_track_options

    p = sub.add_parser(
        "batch",
        help=HELP,
        description=DESCRIPTION,
        epilog=EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument(
        "input", metavar="MANIFEST.csv|FOLDER", help="a manifest CSV, or a folder of recordings"
    )
    p.add_argument("-o", "--output", required=True, metavar="DIR", help="the output folder")
    p.add_argument(
        "--pattern",
        default="{subject}_{trial}",
        metavar="PATTERN",
        help="folder input: file names (without suffix, relative to the folder) look like "
        "this; {subject} and {trial} mark the parts (default '{subject}_{trial}')",
    )
    e = p.add_argument_group("engine (Dask distributed)")
    e.add_argument(
        "--workers",
        type=int,
        metavar="N",
        help="worker processes of the local cluster (default: one per core)",
    )
    e.add_argument(
        "--scheduler",
        metavar="ADDRESS",
        help="use the running cluster of this scheduler (tcp://HOST:8786) instead of a "
        "local one; its workers must run this bayesjump version and see the input files "
        "at the same paths, and the output folder too",
    )
    f = p.add_argument_group("model fit")
    f.add_argument(
        "--fit",
        choices=("nuts", "map", "none"),
        default="nuts",
        help="nuts: full posterior (default); map: mode + Laplace (quick, approximate); "
        "none: the classic measurements only",
    )
    f.add_argument(
        "--fit-by",
        choices=("study", "subject"),
        default="study",
        help="one fit of the whole study (default, subjects pooled), or one per subject",
    )
    f.add_argument(
        "--model",
        default="hierarchical",
        metavar="NAME|PATH",
        help="model spec (default hierarchical; see `bayesjump fit --help`)",
    )
    f.add_argument(
        "--body",
        choices=("none", *POINTS),
        default=None,
        help="the tracked point's body term, as `bayesjump fit --body` (default: the spec's)",
    )
    f.add_argument("--ci", type=_ci, default=0.95, metavar="P", help="credible level (0.95)")
    f.add_argument("--seed", type=int, default=0, help="random seed of the fits (default 0)")
    f.add_argument("--chains", type=int, default=4, help="NUTS chains per fit (default 4)")
    f.add_argument(
        "--draws", type=int, default=1000, help="NUTS warm-up and kept draws (default 1000)"
    )
    f.add_argument(
        "--target-accept", type=_target_accept, metavar="P", help="NUTS target acceptance"
    )
    add_gravity_options(p)
    add_classic_options(p)
    add_track_options(p, overlay=False)
    p.add_argument(
        "--no-overlay", action="store_true", help="do not write the annotated video copies"
    )
    p.set_defaults(handler=run)


def options_from_args(args: argparse.Namespace):
    """The :class:`~bayesjump.batch.BatchOptions` of the command line."""
    from bayesjump.batch import BatchOptions, FitOptions
    from bayesjump.bayes.spec import load_model_spec
    from bayesjump.classic import ClassicConfig

    over = classic_overrides_from_args(args)
    ClassicConfig.protocol(args.protocol, **over)  # bad settings fail before any work
    if args.fit != "none":
        load_model_spec(args.model)
    return BatchOptions(
        tracker=args.tracker,
        dictionary=args.dictionary,
        marker_id=args.marker_id,
        face_model=args.face_model,
        stabilise=args.stabilise,
        protocol=args.protocol,
        classic=tuple(sorted(over.items())),
        g=args.g,
        latitude_deg=args.latitude,
        altitude_m=args.altitude,
        overlay=not args.no_overlay,
        fit=FitOptions(
            method=args.fit,
            by=args.fit_by,
            model=args.model,
            ci=args.ci,
            seed=args.seed,
            chains=args.chains,
            draws=args.draws,
            target_accept=args.target_accept,
            body=args.body,
        ),
    )


def run(args: argparse.Namespace) -> int:
    from bayesjump.batch import connect, read_items, run_batch, write_outputs
    from bayesjump.errors import InputError

    gravity_from_args(args)  # contradictory gravity options fail now
    if args.workers is not None and args.workers < 1:
        raise InputError(f"--workers must be at least 1, got {args.workers}")
    options = options_from_args(args)
    out = Path(args.output)
    rows, unmatched = read_items(args.input, pattern=args.pattern, exclude=out)
    notes = []
    if unmatched:
        shown = ", ".join(str(u) for u in unmatched[:3]) + (", ..." if len(unmatched) > 3 else "")
        notes.append(
            f"{len(unmatched)} file(s) in {args.input} do not match --pattern "
            f"{args.pattern!r} and were left out: {shown}"
        )
        print(f"note: {notes[-1]}", file=sys.stderr)
    quiet = args.no_progress

    def say(line: str) -> None:
        if not quiet:
            print(line, file=sys.stderr, flush=True)

    with connect(args.scheduler, workers=args.workers) as engine:
        n_fits = "no fit" if args.fit == "none" else f"fit by {args.fit_by} ({args.fit})"
        say(f"batch: {len(rows)} recording(s), {n_fits}, on a {engine.description}")
        summary = run_batch(rows, options, out, engine, say=say)
    command = "bayesjump " + " ".join(sys.argv[1:]) if sys.argv[1:] else "bayesjump batch"
    paths = write_outputs(
        rows, summary, options, out, command=command, engine=engine.description, notes=notes
    )
    n_skip = sum(bool(r.get("skipped")) for r in [*summary.items, *summary.fits])
    print(
        f"batch: {len(summary.items)} recording(s), {len(summary.fits)} fit(s) in "
        f"{summary.wall_s:.1f} s ({n_skip} unchanged, skipped); wrote {paths['jumps']}, "
        f"{paths['subjects']}, {paths['failures']}, {paths['batch']}"
    )
    failed = summary.failures
    if failed:
        print(
            f"bayesjump batch: {len(failed)} of {len(summary.items) + len(summary.fits)} "
            f"task(s) failed; the reasons are in {paths['failures']}",
            file=sys.stderr,
        )
        return 1
    return 0
