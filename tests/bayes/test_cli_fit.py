"""`bayesjump fit`: manifest handling, outputs, bad input (simulated study as truth)."""

from __future__ import annotations

import csv

import numpy as np
import pytest

from bayesjump.cli._main import main


@pytest.fixture(scope="module")
def study(tmp_path_factory):
    from bayesjump.simulate import Perturbations, StudyConfig, simulate_study, write_study

    out = tmp_path_factory.mktemp("study")
    cfg = StudyConfig(
        n_subjects=2,
        n_jumps=2,
        perturbations=Perturbations(noise="gaussian", noise_px=1.0, size_noise_px=0.3),
    )
    write_study(simulate_study(cfg, rng=np.random.default_rng(4)), out)
    return out


def _rows(path):
    with open(path, newline="") as fh:
        return list(csv.DictReader(fh))


def test_fit_manifest_writes_tables_and_posterior(study, tmp_path, capsys):
    import arviz as az

    out = tmp_path / "fit"
    rc = main(
        ["fit", str(study / "manifest.csv"), "--method", "map", "--ci", "0.9", "-o", str(out)]
    )
    assert rc == 0
    jumps = _rows(out / "jumps.csv")
    truth = {
        (r["subject"], r["jump"]): float(r["height_true_m"]) for r in _rows(study / "truth.csv")
    }
    assert len(jumps) == 4
    for r in jumps:
        lo, hi, m = float(r["height_lo_m"]), float(r["height_hi_m"]), float(r["height_mean_m"])
        assert lo < m < hi
        # 1 px white noise: the truth is within a centimetre and the interval is sane
        assert abs(m - truth[(r["subject"], r["jump"])]) < 0.01
        assert 0.0005 < hi - lo < 0.05
        # Clean simulated jumps (white noise only) carry no outlier flag.
        assert r["outlier_flag"] == "", r["outlier_flag"]
        assert float(r["outlier_score"]) < 4
    # the CoM's rise from take-off to apex (the force plates' height): the truth is the
    # simulated height less the CoM's height at take-off, inside the (prior-wide) interval
    air = {
        (r["subject"], r["jump"]): float(r["height_true_m"]) - float(r["takeoff_offset_m"])
        for r in _rows(study / "truth.csv")
    }
    for r in jumps:
        lo, hi = float(r["height_takeoff_lo_m"]), float(r["height_takeoff_hi_m"])
        assert lo <= air[(r["subject"], r["jump"])] <= hi
        assert hi < float(r["height_hi_m"])
    assert "ppc_p_rmse" in jumps[0]
    # no Pareto k column: on real jumps it reads 7-50 everywhere (docs/decisions.md)
    assert "pareto_k" not in jumps[0]
    # clean jumps, model and classic agree: no fit flag
    assert all(r["flag"] == "" for r in jumps), [r["flag"] for r in jumps]
    subjects = _rows(out / "subjects.csv")
    assert [s["subject"] for s in subjects] == ["1", "2"]
    assert {"drift_mean_m", "distance_m_mean", "pitch_deg_lo"} <= set(subjects[0])
    tree = az.from_netcdf(out / "posterior.nc")
    assert tree["posterior"]["height_m"].shape[-1] == 4
    assert "log_likelihood" in tree.groups or "/log_likelihood" in tree.groups


def test_missing_files_are_all_listed_before_any_work(tmp_path, capsys):
    m = tmp_path / "manifest.csv"
    m.write_text("subject,trial,path\n1,1,a.csv\n1,2,b.csv\n2,1,c.csv\n")
    (tmp_path / "b.csv").write_text("t_s,x_px,y_px\n0,0,0\n")
    rc = main(["fit", str(m), "-o", str(tmp_path / "o")])
    err = capsys.readouterr().err
    assert rc == 2
    assert "a.csv" in err and "c.csv" in err and "b.csv" not in err and "2 file(s)" in err
    assert not (tmp_path / "o").exists()


def test_bad_model_spec_is_one_clear_error(study, tmp_path, capsys):
    bad = tmp_path / "bad.toml"
    bad.write_text('name = "x"\n[priors]\nnoise_px = { dist = "halfnormal", scale = 0 }\n')
    rc = main(["fit", str(study / "manifest.csv"), "--model", str(bad), "-o", str(tmp_path)])
    err = capsys.readouterr().err
    assert rc == 2 and "bad.toml" in err and "priors.noise_px.scale" in err
