"""Per-cell coverage of one or more calibration runs taken together.

Runs that added studies to a cell (``calibrate.py --first-replicate``) or re-ran
cells with other settings (``--cells ... --quiet-ptp``) write their own ``ranks.csv``;
this pools them by grid cell. ``--drop RUN:CELL`` leaves a run's cell out (e.g. one
superseded by a re-run with another setting).

    .venv/bin/python experiments/calibration/combine.py \\
        experiments/calibration/out_quick_octaves experiments/calibration/out_quick_octaves_more

Prints a Markdown table (covered, its SE with the trials as clusters, z = (mean -
truth) / SD: mean and SD, mean posterior SD, RMSE of the model and the classic method)
and the pooled figures with the chi-square p-value of the rank histogram (5 bins).

Then what exact calibration would give with these cells' sizes
(:func:`band_chance`): the number of cells a model whose intervals cover exactly 95 %
would put outside the 93-97 % band by chance alone, the chance that it puts every cell
inside, and a chi-square test of the cells' coverages against 95 % each. All three
treat the jumps as independent (binomial); the trials' shared errors only widen the
spread, so the expected count is a lower bound and the test rejects too easily.

The jumps of a trial share its scale, focal length, pitch and noise, so their errors
are correlated and a cell's jumps are fewer independent draws than the binomial SE
assumes: the clustered SE (:func:`clustered_se`) counts a trial as the unit.
"""

from __future__ import annotations

import argparse
import csv
from collections import defaultdict
from pathlib import Path

import numpy as np
from scipy.stats import binom, chi2, chisquare

from bayesjump.simulate.calibration import clustered_se

KEYS = ("noise_px", "drift_jump_sd_m", "pitch_deg", "distance_m")
NOMINAL = 0.95
BAND = (0.93, 0.97)  # issue 5's goal for every cell


def load(runs: list[str], drop: list[str]) -> list[dict]:
    dropped = {(d.rsplit(":", 1)[0], int(d.rsplit(":", 1)[1])) for d in drop}
    rows = []
    for run in runs:
        with open(Path(run) / "ranks.csv", newline="") as f:
            for r in csv.DictReader(f):
                if (run, int(r["cell"]) + 1) in dropped:
                    continue
                r["run"] = run
                rows.append(r)
    return rows


def in_band(covered, n, band: tuple[float, float] = BAND):
    """Whether ``covered / n`` lies in ``band``, its ends included (up to rounding)."""
    return (covered >= band[0] * n - 1e-9) & (covered <= band[1] * n + 1e-9)


def band_chance(n: int, p: float = NOMINAL, band: tuple[float, float] = BAND) -> float:
    """Chance that ``k / n`` falls outside ``band`` when ``k ~ Binomial(n, p)``: how
    often a cell of ``n`` independent jumps misses the band although the intervals
    cover exactly ``p``."""
    k = np.arange(n + 1)
    return float(1.0 - binom.pmf(k[in_band(k, n, band)], n, p).sum())


def exact_calibration(cells: list[tuple[int, int]], p: float = NOMINAL) -> dict:
    """For cells given as ``(covered, n)``: the cells outside :data:`BAND`, the number
    expected outside and the chance that none is if every cell covered exactly ``p``
    (independent jumps), and the chi-square test of :math:`\\sum_c (k_c - p n_c)^2 /
    (n_c p (1 - p))` on as many degrees of freedom as cells."""
    miss = [band_chance(n, p) for _, n in cells]
    stat = sum((k - p * n) ** 2 / (n * p * (1 - p)) for k, n in cells)
    return dict(
        cells=len(cells),
        outside=sum(not in_band(k, n) for k, n in cells),
        expected_outside=float(sum(miss)),
        all_inside_chance=float(np.prod([1.0 - m for m in miss])),
        chisq=float(stat),
        chisq_p=float(chi2.sf(stat, len(cells))),
    )


def _cluster(r: dict) -> str:
    """A jump's trial: run folder, cell, study (replicate), subject and trial."""
    keys = ("run", "cell", "replicate", "subject", "trial")
    return "/".join(str(r.get(k, "")) for k in keys)


def table(rows: list[dict]) -> tuple[str, dict]:
    cells = defaultdict(list)
    for r in rows:
        # runs before --focal-error gave the header the true focal length
        key = (*(float(r[k]) for k in KEYS), float(r.get("focal_error") or 0.0))
        cells[key].append(r)
    lines = [
        "| A [px] | scatter [cm] | pitch [deg] | d [m] | focal error | covered | SE (trials) "
        "| z mean / SD | mean SD [cm] | RMSE model [cm] | RMSE classic [cm] | header z SD |",
        "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |",
    ]

    def stats(rs):
        t = np.array([float(r["true_m"]) for r in rs])
        m = np.array([float(r["mean_m"]) for r in rs])
        s = np.array([float(r["sd_m"]) for r in rs])
        c = np.array([float(r["classic_m"]) for r in rs])
        z = (m - t) / s
        inside = [int(r["inside"]) for r in rs]
        trials = [_cluster(r) for r in rs]
        # the header's focal error per trial in units of its SD (runs since 15 Dec)
        fe = {
            _cluster(r): float(r["focal_header_log_err"]) / float(r["focal_error"])
            for r in rs
            if r.get("focal_header_log_err") not in (None, "") and float(r["focal_error"]) > 0
        }
        return dict(
            header_z_sd=float(np.std(list(fe.values()), ddof=1)) if len(fe) > 1 else None,
            n=len(rs),
            covered=int(sum(inside)),
            se_trials=clustered_se(inside, trials),
            n_trials=len(set(trials)),
            z_mean=float(z.mean()),
            z_sd=float(z.std(ddof=1)) if len(rs) > 1 else float("nan"),
            sd_cm=100 * float(s.mean()),
            rmse_cm=100 * float(np.sqrt(np.mean((m - t) ** 2))),
            classic_cm=100 * float(np.sqrt(np.mean((c - t) ** 2))),
        )

    per_cell = []
    for key in sorted(cells):
        st = stats(cells[key])
        per_cell.append((st["covered"], st["n"]))
        a, sc, p, d, fe = key
        lines.append(
            f"| {a:g} | {100 * sc:g} | {p:g} | {d:g} | {100 * fe:g} % | {st['covered']}/{st['n']} "
            f"({st['covered'] / st['n']:.3f}) | {st['se_trials']:.3f} ({st['n_trials']}) "
            f"| {st['z_mean']:+.2f} / {st['z_sd']:.2f} "
            f"| {st['sd_cm']:.3f} | {st['rmse_cm']:.3f} | {st['classic_cm']:.3f} "
            f"| {'n/a' if st['header_z_sd'] is None else format(st['header_z_sd'], '.2f')} |"
        )
    pooled = stats(rows)
    hist = np.histogram([float(r["rank"]) for r in rows], bins=5, range=(0.0, 1.0))[0]
    pooled.update(rank_histogram=hist.tolist(), rank_chisq_p=float(chisquare(hist).pvalue))
    pooled["exact"] = exact_calibration(per_cell)
    return "\n".join(lines), pooled


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    ap.add_argument("runs", nargs="+", help="output folders of calibrate.py")
    ap.add_argument("--drop", nargs="*", default=[], help="RUN:CELL to leave out (1-based)")
    args = ap.parse_args(argv)
    missing = [r for r in args.runs if not (Path(r) / "ranks.csv").is_file()]
    if missing:  # all at once, before any work (a run still going has none yet)
        ap.exit(2, f"combine.py: no ranks.csv in {', '.join(missing)}\n")
    text, pooled = table(load(args.runs, args.drop))
    print(text)
    print(
        f"\npooled: {pooled['covered']}/{pooled['n']} = {pooled['covered'] / pooled['n']:.3f} "
        f"(SE {pooled['se_trials']:.3f} over {pooled['n_trials']} trials); "
        f"z mean {pooled['z_mean']:+.2f}, SD {pooled['z_sd']:.2f}; rank bins "
        f"{' '.join(map(str, pooled['rank_histogram']))} "
        f"(chi-square p {pooled['rank_chisq_p']:.2f})"
    )
    ex = pooled["exact"]
    print(
        f"cells outside {100 * BAND[0]:g}-{100 * BAND[1]:g} %: {ex['outside']} of "
        f"{ex['cells']}; intervals covering exactly {100 * NOMINAL:g} % would put "
        f"{ex['expected_outside']:.1f} outside by chance (every cell inside: "
        f"{ex['all_inside_chance']:.2f}); cells against {100 * NOMINAL:g} %: chi-square "
        f"{ex['chisq']:.1f} on {ex['cells']}, p {ex['chisq_p']:.2f} (independent jumps)"
    )
    return pooled


if __name__ == "__main__":
    main()
