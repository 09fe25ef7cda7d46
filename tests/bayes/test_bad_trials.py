"""One bad trial in a study: every unreadable trial named at once, before any work.

Default: stop with exit 2 and one line naming all of them. With --skip-bad-trials the
rest is fitted and each bad trial is a row of jumps.csv with the reason.
"""

from __future__ import annotations

import csv

import numpy as np
import pytest

from bayesjump.cli._main import main

GOOD = "t_s,x_px,y_px\n0,1,2\n0.1,1,2\n0.2,1,2\n"
BAD = {
    7: ("t_s,x_px,y_px\n0,1,2\n0.2,1,2\n0.1,1,2\n", "goes backwards"),
    18: ("t_s,x_px,y_px\n0,1,2\n0.1,one,2\n", "'one'"),
    29: ("t_s,y_px\n0,2\n", "missing column"),
}


@pytest.fixture
def thirty(tmp_path):
    lines = ["subject,trial,path"]
    for i in range(30):
        text = BAD[i][0] if i in BAD else GOOD
        (tmp_path / f"t{i}.csv").write_text(text)
        lines.append(f"s{i % 6},{i // 6},t{i}.csv")
    (tmp_path / "manifest.csv").write_text("\n".join(lines) + "\n")
    return tmp_path / "manifest.csv"


def test_every_bad_trial_is_named_before_any_work(thirty, tmp_path, monkeypatch, capsys):
    import bayesjump.cli.fit as fit_cli

    def forbidden(*a, **k):
        raise AssertionError("the fit started although trials are unreadable")

    monkeypatch.setattr(fit_cli, "fit_and_write", forbidden)
    assert main(["fit", str(thirty), "--method", "map", "-o", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1, err
    assert "3 of 30 trial(s) cannot be read" in err
    for i, (_, why) in BAD.items():
        assert f"t{i}.csv" in err and why in err
    assert "--skip-bad-trials" in err


def test_all_bad_even_with_skip_stops(tmp_path, capsys):
    (tmp_path / "a.csv").write_text(BAD[7][0])
    (tmp_path / "m.csv").write_text("subject,trial,path\n1,1,a.csv\n")
    argv = ["fit", str(tmp_path / "m.csv"), "--skip-bad-trials", "-o", str(tmp_path / "o")]
    assert main(argv) == 2
    assert "1 of 1 trial(s) cannot be read" in capsys.readouterr().err


def test_skip_bad_trials_keeps_the_bad_as_flagged_trials(thirty, tmp_path):
    from bayesjump.bayes.study import prepare_study
    from bayesjump.cli._main import build_parser
    from bayesjump.cli.fit import load_items

    good = tmp_path / "jumps.csv"
    from bayesjump.trajectory import write_trajectory

    from helpers import as_trajectory, hand_trial

    write_trajectory(as_trajectory(hand_trial((0.3,))), good)
    text = thirty.read_text().replace("t0.csv", "jumps.csv")
    thirty.write_text(text)
    args = build_parser().parse_args(
        ["fit", str(thirty), "--skip-bad-trials", "-o", str(tmp_path / "o")]
    )
    items = load_items(args)
    assert len(items) == 27 and len(args.bad_trials) == 3
    bad = [(b.subject, b.trial, b.reason) for b in args.bad_trials]
    prep = prepare_study(items[:1], unreadable=bad)
    left = {(s.subject, s.trial): s.reason for s in prep.skipped if s.jump == 0}
    assert set(left) == {(f"s{i % 6}", str(i // 6)) for i in BAD}
    for i, (_, why) in BAD.items():
        assert (
            f"t{i}.csv" in left[(f"s{i % 6}", str(i // 6))]
            and why in left[(f"s{i % 6}", str(i // 6))]
        )
        assert prep.classic[(f"s{i % 6}", str(i // 6))] == []


@pytest.mark.slow
def test_skip_bad_trials_fits_the_rest_and_flags_the_bad(tmp_path, capsys):
    from bayesjump.simulate import Perturbations, StudyConfig, simulate_study, write_study

    cfg = StudyConfig(
        n_subjects=2, n_jumps=1, perturbations=Perturbations(noise="gaussian", noise_px=1.0)
    )
    write_study(simulate_study(cfg, rng=np.random.default_rng(3)), tmp_path)
    (tmp_path / "broken.csv").write_text(BAD[7][0])
    with open(tmp_path / "manifest.csv", "a") as fh:
        fh.write("3,1,broken.csv\n")
    out = tmp_path / "fit"
    argv = ["fit", str(tmp_path / "manifest.csv"), "--method", "map", "--skip-bad-trials"]
    assert main([*argv, "-o", str(out)]) == 0
    err = capsys.readouterr().err
    assert "left out subject 3, trial 1" in err
    with open(out / "jumps.csv", newline="") as fh:
        rows = list(csv.DictReader(fh))
    fitted = [r for r in rows if r["subject"] in ("1", "2")]
    assert len(fitted) == 2 and all(r["height_mean_m"] for r in fitted)
    (bad,) = [r for r in rows if r["subject"] == "3"]
    assert bad["height_mean_m"] == "" and "trial not read" in bad["flag"]
    assert "broken.csv" in bad["flag"] and "goes backwards" in bad["flag"]
