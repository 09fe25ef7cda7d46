"""``bayesjump simulate``: write a simulated study (trajectories + ground truth)."""

from __future__ import annotations

import argparse
import dataclasses
import sys

import numpy as np

HELP = "simulate jump trials with known heights (paper 001's camera set-up)"

DESCRIPTION = """\
Simulate people jumping in front of a phone camera and write what a tracker would
have produced, together with the truth, so any method can be checked against it.

Without a config file you get paper 001's clean set-up: camera 2.5 m away and 1 m
high, 1080 x 1920 portrait, 63 deg vertical field of view, 240 fps, one jump per
person, no noise and no perturbation (the classic method is then exact). A TOML config
adds subjects x trials x jumps, noise, camera pitch, depth drift, lens distortion and
per-subject variation (see experiments/paper001/example_study.toml and docs/simulate.md).

Writes DIR/manifest.csv (subject, trial, path), DIR/truth.csv (one row per jump: true
height, apex time and every perturbation used) and DIR/trials/*.csv (trajectory CSVs
with the true position in X_m, Y_m, Z_m and the camera in the # header), ready for
`bayesjump analyze` or `bayesjump fit`.
"""


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "simulate",
        help=HELP,
        description=DESCRIPTION,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("config", metavar="CONFIG.toml", nargs="?", help="study settings (optional)")
    p.add_argument(
        "--n",
        type=int,
        metavar="N",
        help="number of subjects (default: the config's n_subjects, else 20)",
    )
    p.add_argument("--seed", type=int, metavar="S", help="random seed (default: config, else 0)")
    p.add_argument("-o", "--output", metavar="DIR", required=True, help="folder to write into")
    p.add_argument("--no-progress", action="store_true", help="do not show a progress bar")
    # the older spelling, kept working but no longer listed
    p.add_argument("--quiet", dest="no_progress", action="store_true", help=argparse.SUPPRESS)
    p.set_defaults(handler=run)


def run(args: argparse.Namespace) -> int:
    from tqdm import tqdm

    from bayesjump.errors import InputError
    from bayesjump.simulate import StudyConfig, iter_study, load_config, write_study

    if args.config:
        cfg, seed = load_config(args.config)
    else:
        cfg, seed = StudyConfig(), None
    if args.n is not None:
        if args.n < 1:
            raise InputError(f"--n must be at least 1, got {args.n}")
        cfg = dataclasses.replace(cfg, n_subjects=args.n)
    if args.seed is not None:
        seed = args.seed
    rng = np.random.default_rng(0 if seed is None else seed)
    total = cfg.n_subjects * cfg.n_trials

    def progress(it):
        return tqdm(
            it,
            total=total,
            desc="simulate",
            unit="trial",
            disable=args.no_progress,
            file=sys.stderr,
        )

    manifest = write_study(iter_study(cfg, rng=rng), args.output, progress=progress)
    n_jumps = total * cfg.n_jumps
    print(f"wrote {total} trial(s), {n_jumps} jump(s): {manifest}")
    return 0
