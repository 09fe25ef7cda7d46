"""``bayesjump fit``: posterior jump heights with credible intervals (the Bayesian model)."""

from __future__ import annotations

import argparse
import dataclasses
import sys
from pathlib import Path

from bayesjump.body import POINTS
from bayesjump.cli._common import (
    add_classic_options,
    add_gravity_options,
    classic_config_from_args,
    gravity_from_args,
    print_table,
)
from bayesjump.trajectory import META_SUBJECT, META_TRIAL

HELP = "fit the Bayesian jump model: heights with credible intervals (trajectory, video, study)"

DESCRIPTION = """\
Fit the Bayesian jump model to one trajectory CSV, one video, or a whole study (a
manifest CSV with columns subject, trial, path and optionally, per trial, latitude,
altitude or g, protocol, standing, quiet_window_s, tracker, image_w_px, image_h_px; paths
are relative to the manifest). Each jump is first found and measured by paper 000's
method; the model then explains the standing and free-fall rows with a perspective
camera (pitch), depth drift, the marker's apparent size and time-correlated tracking
noise, pooled per subject, and reports each height with a credible interval.

Writes into DIR: jumps.csv (the jump table plus subject, trial, height_mean_m,
height_sd_m, height_lo_m, height_hi_m), subjects.csv (per-subject terms with intervals)
and posterior.nc (the full posterior, NetCDF, open it with arviz.from_netcdf).
"""

EPILOG = """\
examples:
  bayesjump fit trial.csv -o fit/
  bayesjump fit study/manifest.csv --model perspective --ci 0.9 -o fit/
  bayesjump fit study/manifest.csv --method map -o quick/      (tens of seconds, approximate)
  bayesjump fit trial.csv --model my_priors.toml -o fit/       (a copy of models/*.toml)
"""

TABLE = (
    ("subject", "subject", ""),
    ("trial", "trial", ""),
    ("jump", "jump", "d"),
    ("height_m", "classic [cm]", ".2f", 100.0),
    ("height_mean_m", "model [cm]", ".2f", 100.0),
    ("height_lo_m", "lo [cm]", ".2f", 100.0),
    ("height_hi_m", "hi [cm]", ".2f", 100.0),
    # the rise from take-off to apex: what force plates and flight-time apps report
    ("height_takeoff_mean_m", "take-off to apex [cm]", ".2f", 100.0),
    ("height_takeoff_lo_m", "lo [cm]", ".2f", 100.0),
    ("height_takeoff_hi_m", "hi [cm]", ".2f", 100.0),
    ("flag", "flag", ""),
)


def _ci(text: str) -> float:
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number like 0.95, got {text!r}") from None
    if not 0.0 < v < 1.0:
        raise argparse.ArgumentTypeError(f"the credible level must be between 0 and 1, got {v}")
    return v


def _target_accept(text: str) -> float:
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number like 0.95, got {text!r}") from None
    if not 0.5 <= v < 1.0:
        raise argparse.ArgumentTypeError(f"the target acceptance must be in [0.5, 1), got {v}")
    return v


# The library's warnings name config fields; the CLI user sets them through options.
_OPTION_OF_FIELD = {"target_accept": "--target-accept"}


def cli_words(message: str) -> str:
    """A library warning with its config-field names replaced by the CLI's options."""
    import re

    for field, option in _OPTION_OF_FIELD.items():
        message = re.sub(rf"(?<![\w-]){field}(?!\w)", option, message)
    return message


def add_fit_options(p: argparse.ArgumentParser) -> None:
    """Model and inference options (shared with ``analyze --method bayes``)."""
    m = p.add_argument_group("model and inference")
    m.add_argument(
        "--model",
        default="hierarchical",
        metavar="NAME|PATH",
        help="model spec: webering (paper 000's assumptions), perspective, hierarchical "
        "(default), or the path of your own .toml",
    )
    m.add_argument(
        "--method",
        choices=("nuts", "svi", "map"),
        default="nuts",
        help="nuts: full posterior (default; 4 chains x (1000 + 1000) draws on a 66-jump "
        "study take about 105-180 s on 2 cores); map: mode + Laplace (22 jumps on 2 "
        "cores: 11-28 s the first time, 6-13 s once the compile cache holds a study of "
        "that padded size); svi: variational (fast, "
        "intervals often too narrow: heights are flagged when its draws fail the "
        "variational check, Pareto k > 0.7)",
    )
    m.add_argument(
        "--ci",
        type=_ci,
        default=0.95,
        metavar="P",
        help="credible level of the height intervals (default 0.95)",
    )
    m.add_argument(
        "--body",
        choices=("none", *POINTS),
        default=None,
        help="the tracked point's body term (models/body): sacrum (a marker on the "
        "sacrum), hip_centre (the hips' joint centres), face, pose (the pelvis of "
        "--tracker pose: the hip centre plus the pose model's own slide); none: the point "
        "is taken for the centre of mass (default: the spec's [body], else none)",
    )
    m.add_argument("--seed", type=int, default=0, help="random seed (default 0)")
    m.add_argument(
        "--chains",
        type=int,
        default=4,
        help="NUTS chains (default 4); on CPU up to one per core run at once",
    )
    m.add_argument(
        "--draws",
        type=int,
        default=1000,
        help="NUTS warm-up and kept draws per chain (default 1000 each)",
    )
    m.add_argument(
        "--target-accept",
        type=_target_accept,
        metavar="P",
        help="NUTS target acceptance probability (default: the runner's, 0.9); raise it "
        "(0.95, 0.99) when the fit reports divergent transitions: smaller steps, slower",
    )


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "fit",
        help=HELP,
        description=DESCRIPTION,
        epilog=EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument(
        "input",
        metavar="INPUT",
        help="trajectory CSV, video, or manifest CSV (subject, trial, path)",
    )
    p.add_argument(
        "-o",
        "--output",
        required=True,
        metavar="DIR",
        help="folder for jumps.csv, subjects.csv and posterior.nc",
    )
    p.add_argument(
        "--skip-bad-trials",
        action="store_true",
        help="fit the readable trials of a manifest and list the unreadable ones in "
        "jumps.csv with the reason (default: stop, naming every unreadable trial)",
    )
    add_fit_options(p)
    add_gravity_options(p)
    add_classic_options(p)
    from bayesjump.cli.track import add_track_options  # video input: track, then fit

    add_track_options(p, overlay=False)
    p.set_defaults(handler=run)


def load_items(args) -> list[tuple]:
    """(subject, trial, trajectory, g, classic config or None) for every readable recording.

    Every recording of a manifest is read before any work; the unreadable ones are
    listed all at once (exit 2), or, with ``--skip-bad-trials``, kept aside in
    ``args.bad_trials`` to be flagged in the output. A manifest's optional per-trial
    columns (g, protocol, standing, quiet_window_s, tracker, image size) override the
    command line for that trial.
    """
    from bayesjump.manifest import bad_trials_error, is_manifest, read_manifest, read_trials
    from bayesjump.trajectory import read_trajectory

    path = args.input
    args.bad_trials = []
    if is_manifest(path):
        rows = read_manifest(path)  # every missing file is reported before any work
        trackers = {r.path: r.tracker for r in rows}
        good, bad = read_trials(
            rows, lambda p: _read_one(str(p), args, read_trajectory, tracker=trackers.get(p))
        )
        if bad and (not getattr(args, "skip_bad_trials", False) or not good):
            raise bad_trials_error(path, bad, len(rows))
        for b in bad:
            print(f"warning: left out {b.describe()}", file=sys.stderr)
        args.bad_trials = bad
        items = []
        for r, traj in good:
            if r.image_w_px is not None:
                meta = {
                    **traj.meta,
                    "image_w_px": str(r.image_w_px),
                    "image_h_px": str(r.image_h_px),
                }
                traj = dataclasses.replace(traj, meta=meta)
            over = r.classic_overrides()
            cfg = None
            if over or r.protocol is not None:
                cfg = classic_config_from_args(args, protocol=r.protocol, extra=over)
            items.append(
                (r.subject, r.trial, traj, gravity_from_args(args, traj.meta, row=r)[0], cfg)
            )
        return items
    traj = _read_one(path, args, read_trajectory)
    subject = traj.meta.get(META_SUBJECT, Path(path).stem)
    trial = traj.meta.get(META_TRIAL, "1")
    return [(subject, trial, traj, gravity_from_args(args, traj.meta)[0], None)]


def _read_one(path: str, args, read_trajectory, *, tracker: str | None = None):
    from bayesjump._io import looks_like_video

    if looks_like_video(path):
        from bayesjump.cli.track import track_from_args

        if tracker is not None:  # the manifest row's own tracker
            args = argparse.Namespace(**{**vars(args), "tracker": tracker})
        return track_from_args(path, args)
    traj = read_trajectory(path)
    if getattr(args, "stabilise", False):  # a tracked CSV carries the camera's motion
        from bayesjump.track.camera import stabilise

        traj = stabilise(traj)
    return traj


def fit_and_write(items, args, out_dir: Path) -> int:
    """Prepare, fit, write the three outputs; print the table and plain-words warnings."""
    from bayesjump._jax import CompileClock
    from bayesjump.bayes import InferenceConfig, load_model_spec
    from bayesjump.bayes.study import fit_tables, prepare_study, write_fit_tables

    spec = load_model_spec(args.model)  # a bad spec fails before any compilation
    if args.body is not None:
        from bayesjump.bayes.spec import with_body

        spec = with_body(spec, args.body)
    prep = prepare_study(
        items,
        classic_config=classic_config_from_args(args),
        unreadable=[(b.subject, b.trial, b.reason) for b in getattr(args, "bad_trials", [])],
    )
    for w in prep.warnings:
        print(f"warning: {w}", file=sys.stderr)
    extra = {} if args.target_accept is None else {"target_accept": args.target_accept}
    cfg = InferenceConfig(
        num_warmup=args.draws,
        num_samples=args.draws,
        num_chains=args.chains,
        progress_bar=not args.no_progress and sys.stderr.isatty(),
        **extra,
    )
    n = prep.data.n_jumps
    print(
        f"fitting {n} jump(s) of {prep.data.n_subjects} subject(s) with model "
        f"{spec.name!r} by {args.method} ...",
        file=sys.stderr,
    )
    with CompileClock() as clock:
        res, rows, rows_s = fit_tables(
            prep, spec, method=args.method, seed=args.seed, ci=args.ci, config=cfg
        )
    write_fit_tables(res, rows, rows_s, out_dir)
    write_fit_run_info(items, args, res, out_dir, compile_s=clock.seconds)
    print_table(rows, TABLE)
    dg = res.diagnostics
    took = f"{res.runtime_s:.1f} s (compiling {clock.seconds:.1f} s of it)"
    if res.method == "nuts":
        print(
            f"{res.method}: {dg.n_chains} chains x {dg.n_draws} draws, R-hat max "
            f"{dg.max_rhat:.3f}, ESS min {dg.min_ess_bulk:.0f}, {dg.n_divergent} divergent, "
            + took,
            file=sys.stderr,
        )
    else:
        print(f"{res.method}: {took}", file=sys.stderr)
    for w in res.warnings:
        print(f"warning: {cli_words(w)}", file=sys.stderr)
    if "retry" in res.extra:
        print(f"note: {cli_words(res.extra['retry'])}", file=sys.stderr)
    print(f"wrote {out_dir / 'jumps.csv'}, {out_dir / 'subjects.csv'}, {out_dir / 'posterior.nc'}")
    print(f"report: bayesjump report {out_dir} -o {out_dir / 'report.html'}")
    return 0


def write_fit_run_info(items, args, res, out_dir: Path, *, compile_s: float | None = None) -> Path:
    """``run.json``: the command, inputs, options, versions and diagnostics of this fit."""
    import math

    from bayesjump.report import run_info, write_run_info

    dg = res.diagnostics
    inputs = [
        {
            "subject": subject,
            "trial": trial,
            "path": str(Path(traj.source).resolve()) if traj.source else "",
            "g_m_s2": g,
        }
        for subject, trial, traj, g, *_ in items
    ]
    opts = {k: v for k, v in vars(args).items() if k != "handler" and not callable(v)}
    diag = {
        "method": res.method,
        "runtime_s": res.runtime_s,
        "compile_s": compile_s,
        "n_chains": dg.n_chains,
        "n_draws": dg.n_draws,
        "n_divergent": dg.n_divergent,
        "max_rhat": dg.max_rhat if math.isfinite(dg.max_rhat) else None,
        "min_ess_bulk": dg.min_ess_bulk if math.isfinite(dg.min_ess_bulk) else None,
    }
    command = "bayesjump " + " ".join(sys.argv[1:]) if sys.argv[1:] else "bayesjump fit"
    info = run_info(command=command, inputs=inputs, options=opts, diagnostics=diag)
    return write_run_info(info, out_dir)


def run(args: argparse.Namespace) -> int:
    from bayesjump.bayes.spec import load_model_spec

    load_model_spec(args.model)  # fail fast on a bad spec
    gravity_from_args(args)  # and on contradictory gravity options
    out = Path(args.output)
    items = load_items(args)
    return fit_and_write(items, args, out)


# -- `bayesjump analyze --method bayes` ------------------------------------------------
def add_bayes_analyze_options(p: argparse.ArgumentParser) -> None:
    """The options `analyze` gets for ``--method bayes``."""
    b = p.add_argument_group("Bayesian fit (--method bayes)")
    b.add_argument(
        "--method",
        choices=("classic", "bayes"),
        default="classic",
        help="classic: paper 000's least squares (default); bayes: the Bayesian model (NUTS), "
        "adds height_mean_m, height_sd_m, height_lo_m, height_hi_m to the table",
    )
    b.add_argument(
        "--model",
        default="hierarchical",
        metavar="NAME|PATH",
        help="model spec for --method bayes (default hierarchical)",
    )
    b.add_argument(
        "--ci",
        type=_ci,
        default=0.95,
        metavar="P",
        help="credible level for --method bayes (default 0.95)",
    )
    b.add_argument("--seed", type=int, default=0, help="random seed for --method bayes")
    b.add_argument(
        "--target-accept",
        type=_target_accept,
        metavar="P",
        help="NUTS target acceptance for --method bayes (default 0.9); raise it on divergences",
    )


def analyze_bayes(args: argparse.Namespace, traj, g: float) -> int:
    """`analyze INPUT --method bayes`: the classic table plus posterior heights."""
    from bayesjump.bayes import InferenceConfig, load_model_spec
    from bayesjump.bayes.study import fit_tables, prepare_study
    from bayesjump.jumptable import write_jump_table

    spec = load_model_spec(args.model)
    subject = traj.meta.get("subject", Path(args.input).stem)
    prep = prepare_study(
        [(subject, traj.meta.get("trial", "1"), traj, g)],
        classic_config=classic_config_from_args(args),
    )
    for w in prep.warnings:
        print(f"warning: {w}", file=sys.stderr)
    extra = {} if args.target_accept is None else {"target_accept": args.target_accept}
    cfg = InferenceConfig(progress_bar=sys.stderr.isatty(), **extra)
    res, rows, _ = fit_tables(prep, spec, method="nuts", seed=args.seed, ci=args.ci, config=cfg)
    print(f"{traj.name}: {len(rows)} jump(s), g = {g:.5f} m/s², model {spec.name!r}")
    print_table(rows, TABLE[2:])
    for w in res.warnings:
        print(f"warning: {cli_words(w)}", file=sys.stderr)
    if args.output:
        write_jump_table(rows, args.output)
        print(f"wrote {args.output}")
    return 0
