"""`bayesjump simulate` end to end: files that `bayesjump analyze` reads exactly."""

from __future__ import annotations

import csv

import pytest

from bayesjump.cli._main import main


def _rows(path):
    return list(csv.DictReader(path.read_text().splitlines()))


def test_simulate_then_analyze_is_exact(tmp_path, capsys):
    out = tmp_path / "sim"
    assert main(["simulate", "--n", "2", "--seed", "5", "--no-progress", "-o", str(out)]) == 0
    manifest = _rows(out / "manifest.csv")
    truth = _rows(out / "truth.csv")
    assert len(manifest) == 2 and len(truth) == 2
    for m, tr in zip(manifest, truth, strict=True):
        jt = tmp_path / f"j{m['subject']}.csv"
        assert main(["analyze", str(out / m["path"]), "-o", str(jt)]) == 0
        (row,) = _rows(jt)
        assert abs(float(row["height_m"]) - float(tr["height_true_m"])) < 1e-6
        assert abs(float(row["t_apex_s"]) - float(tr["t_apex_s"])) < 1e-6
    assert "wrote 2 trial(s)" in capsys.readouterr().out


def test_simulate_config_and_errors(tmp_path, capsys):
    cfg = tmp_path / "c.toml"
    cfg.write_text(
        '[study]\nn_subjects = 1\nn_jumps = 2\n[perturbations]\nnoise = "gaussian"\n'
        "noise_px = 1.0\n"
    )
    assert main(["simulate", str(cfg), "--quiet", "-o", str(tmp_path / "a")]) == 0
    assert len(_rows(tmp_path / "a" / "truth.csv")) == 2
    cfg.write_text("[perturbations]\npitch = 3\n")
    assert main(["simulate", str(cfg), "-o", str(tmp_path / "b")]) == 2
    err = capsys.readouterr().err
    assert "c.toml" in err and "pitch" in err and err.count("\n") == 1
    assert main(["simulate", "--n", "0", "-o", str(tmp_path / "c")]) == 2


@pytest.mark.parametrize("argv", [["simulate", "--help"]])
def test_help(argv, capsys):
    with pytest.raises(SystemExit):
        main(argv)
    assert "paper 001" in capsys.readouterr().out


@pytest.mark.parametrize(
    ("toml", "words"),
    [
        ('[perturbations]\nnoise = "gaussian"\nnoise_px = -1.0\n', "noise_px"),
        ("[perturbations]\nsize_noise_px = -0.5\n", "size_noise_px"),
        ("[perturbations]\nmarker_side_m = 0\n", "marker_side_m"),
        ("[spread]\nnoise_px_sd = -0.2\n", "noise_px_sd"),
        ("[spread]\ndistance_sd_m = -0.1\n", "distance_sd_m"),
        ('[[subjects]]\nnoise = "gaussian"\nnoise_px = -2.0\n', "noise_px"),
    ],
)
def test_negative_noise_is_rejected_like_a_bad_model_spec(tmp_path, capsys, toml, words):
    cfg = tmp_path / "c.toml"
    cfg.write_text(toml)
    assert main(["simulate", str(cfg), "--no-progress", "-o", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "c.toml" in err and words in err
    assert not (tmp_path / "o").exists()  # rejected before anything is written
