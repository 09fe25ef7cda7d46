"""Smoke runs of the calibration and accuracy experiments with a tiny budget."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from bayesjump.errors import InputError
from experiments.accuracy import accuracy, loa_ci
from experiments.calibration import calibrate, combine, diagnose, focal_scan, mode_check


def test_calibration_smoke(tmp_path):
    mod = calibrate
    cells = mod.main(
        [
            "--out",
            str(tmp_path),
            "--max-cells",
            "1",
            "--replicates",
            "1",
            "--subjects",
            "1",
            "--jumps",
            "2",
            "--method",
            "map",
        ]
    )
    assert len(cells) == 1 and cells[0]["n_jumps"] == 2
    assert 0.0 <= cells[0]["coverage_95"] <= 1.0
    assert (tmp_path / "cells.csv").is_file() and (tmp_path / "ranks.csv").is_file()


def test_diagnose_z_and_correlations_by_hand():
    from types import SimpleNamespace

    mod = diagnose
    rng = np.random.default_rng(0)
    e = rng.normal(size=4000)
    e = (e - e.mean()) / e.std()  # exactly mean 0, SD 1
    draws = {
        "height_m": np.c_[0.31 + 0.01 * e],  # truth 0.30: z = +1
        "drift_m": np.c_[0.05 - 0.004 * e],  # truth 0.06: z = -2.5, r = -1
        "distance_m": np.c_[2.0 + 0.01 * rng.normal(size=4000)],  # r ~ 0
        "pitch_deg": np.c_[5.0 + 0.5 * e],  # trial level, truth 4: z = +2, r = +1
        # relative to the detected apex (1.0 s); truth 1.02 - 1.0: z = (0.01 - 0.02) / 0.005
        "apex_time_offset_s": np.c_[0.01 + 0.005 * e],
    }
    post = {k: None for k in draws}
    jump = SimpleNamespace(subject="1", trial="1", jump=1, t_apex_s=1.0)
    res = SimpleNamespace(
        tree={"posterior": post},
        draws=lambda k: draws[k],
        data=SimpleNamespace(jumps=[jump], jump_trial=np.array([0])),
    )
    truth = {
        ("1", "1"): [
            {
                "t_apex_s": 1.02,
                "height_true_m": 0.30,
                "drift_flight_m": 0.06,
                "distance_m": 2.0,
                "pitch_deg": 4.0,
                "focal_px": 1500.0,
            }
        ]
    }
    (row,) = mod.diagnose(res, truth)
    # no standing row among the draws: no standing term
    assert "z_standing_m" not in row
    # the standing height through the pinhole, by hand: row 100 px above the centre
    # (H = 1000) at f = 1000 px, pitch 0, d = 2 m: u = 2 * 100 / 1000 = 0.2 m
    st = {"standing_row_px": np.c_[[400.0, 400.0]], "distance_m": np.c_[[2.0, 2.0]]}
    st |= {"focal_px": np.c_[[1000.0, 1000.0]], "pitch_deg": np.c_[[0.0, 0.0]]}
    assert mod._standing_height(st, 0, 0, 1000.0) == pytest.approx([0.2, 0.2])
    st["pitch_deg"] = np.c_[[45.0, 45.0]]  # tan(atan(0.1) + 45 deg) = 1.1 / 0.9
    assert mod._standing_height(st, 0, 0, 1000.0) == pytest.approx([2 * 1.1 / 0.9] * 2)
    assert row["z_height"] == pytest.approx(1.0)
    assert row["z_drift_m"] == pytest.approx(-2.5)
    assert row["z_pitch_deg"] == pytest.approx(2.0)
    assert row["z_apex_time_offset_s"] == pytest.approx(-2.0)
    assert row["r_drift_m"] == pytest.approx(-1.0)
    assert row["r_pitch_deg"] == pytest.approx(1.0)
    assert abs(row["r_distance_m"]) < 0.1
    assert "z_focal_px" not in row  # not among the posterior's terms here


@pytest.mark.slow  # ~45 s of compilation on two cores; the calibration smoke run stays
def test_accuracy_smoke(tmp_path):
    mod = accuracy
    s = mod.main(
        [
            "--out",
            str(tmp_path),
            "--studies",
            "1",
            "--subjects",
            "1",
            "--jumps",
            "3",
            "--method",
            "map",
        ]
    )
    assert s["noise_jumps"] == 3 and s["drift_jumps"] == 3
    assert json.loads((tmp_path / "summary.json").read_text())["classic_loa_cm"] > 0


def test_combine_pools_runs_by_cell_and_drops_superseded_cells(tmp_path):
    mod = combine
    head = (
        "cell,noise_px,drift_jump_sd_m,pitch_deg,distance_m,true_m,mean_m,sd_m,inside,rank,"
        "classic_m"
    )
    a, b = tmp_path / "a", tmp_path / "b"
    a.mkdir(), b.mkdir()
    # run a: cell 1 (two jumps), cell 2 (superseded); run b: one more jump of cell 1
    (a / "ranks.csv").write_text(
        f"{head}\n0,1,0.05,5,1,0.30,0.31,0.01,1,0.1,0.32\n0,1,0.05,5,1,0.30,0.27,0.01,0,0.99,0.30\n"
        "1,5,0.05,5,4,0.30,0.50,0.01,0,1.0,0.30\n"
    )
    (b / "ranks.csv").write_text(f"{head}\n0,1,0.05,5,1,0.30,0.30,0.02,1,0.5,0.33\n")
    pooled = mod.main([str(a), str(b), "--drop", f"{a}:2"])
    # by hand: z = (mean - truth) / sd = 1, -3, 0; covered 2 of 3
    assert (pooled["n"], pooled["covered"]) == (3, 2)
    assert pooled["z_mean"] == pytest.approx(-2.0 / 3.0)
    assert pooled["z_sd"] == pytest.approx(np.std([1.0, -3.0, 0.0], ddof=1))
    assert pooled["rmse_cm"] == pytest.approx(100 * np.sqrt((0.01**2 + 0.03**2) / 3))
    assert pooled["rank_histogram"] == [1, 0, 1, 0, 1]
    assert pooled["header_z_sd"] is None  # these runs have no header errors


def test_combine_header_z_is_one_per_trial_in_units_of_the_error_sd(tmp_path):
    mod = combine
    head = (
        "cell,replicate,subject,trial,noise_px,drift_jump_sd_m,pitch_deg,distance_m,true_m,"
        "mean_m,sd_m,inside,rank,classic_m,focal_error,focal_header_log_err"
    )
    # three trials (the first with two jumps), log errors 0.03, -0.06, 0.0 at SD 0.03
    (tmp_path / "ranks.csv").write_text(
        f"{head}\n0,0,1,1,1,0.05,5,1,0.3,0.3,0.01,1,0.5,0.3,0.03,0.03\n"
        "0,0,1,1,1,0.05,5,1,0.3,0.3,0.01,1,0.5,0.3,0.03,0.03\n"
        "0,0,2,1,1,0.05,5,1,0.3,0.3,0.01,1,0.5,0.3,0.03,-0.06\n"
        "0,1,1,1,1,0.05,5,1,0.3,0.3,0.01,1,0.5,0.3,0.03,0.0\n"
    )
    pooled = mod.main([str(tmp_path)])
    assert pooled["n_trials"] == 3
    assert pooled["header_z_sd"] == pytest.approx(np.std([1.0, -2.0, 0.0], ddof=1))


def test_loa_ci_reads_the_run_in_study_order(tmp_path):
    mod = loa_ci
    run = {"subjects": 1, "jumps": 2}
    (tmp_path / "summary.json").write_text(json.dumps({"run": run}))
    # study 1: classic errors +-1 cm, model +-0.5 cm; study 2: classic +-2, model +-0.5
    rows = [(0.01, 0.005), (-0.01, -0.005), (0.02, 0.005), (-0.02, -0.005)]
    text = "true_m,classic_m,model_m\n" + "".join(f"0.3,{0.3 + c},{0.3 + m}\n" for c, m in rows)
    (tmp_path / "noise.csv").write_text(text)
    res = mod.main([str(tmp_path), "--resamples", "50"])
    assert res["per_study"] == pytest.approx([0.5, 0.25])
    # all four: SD of (+-0.5) over SD of (+-1, +-2), by hand
    assert res["ratio"] == pytest.approx(np.std([0.5, -0.5, 0.5, -0.5]) / np.std([1, -1, 2, -2]))


def test_focal_scan_summary_by_hand():
    mod = focal_scan
    hz = np.array([-2.0, -1.0, 0.0, 1.0, 2.0])
    resid = np.array([0.1, -0.2, 0.0, 0.2, -0.1])  # orthogonal to 1 and hz
    z = 0.5 * hz + resid
    rows = [
        {"focal_z": a, "header_z": b, "sd_log_focal": 0.024, "prior_sd": 0.03}
        for a, b in zip(z, hz, strict=True)
    ]
    s = mod.summarise(rows)
    assert s["trials"] == 5
    assert s["slope_on_header_z"] == pytest.approx(0.5)
    assert s["residual_sd"] == pytest.approx(np.sqrt(np.mean(resid**2)))
    assert s["share_abs_z_gt_2"] == 0.0 and s["z_mean"] == pytest.approx(0.0)
    # posterior SD 0.8 of the prior's: the prior's pull 0.8, the data's own error 0.6
    assert s["slope_expected"] == pytest.approx(0.8)
    assert s["residual_sd_expected"] == pytest.approx(0.6)
    assert mod.summarise(rows[:2]) == {"trials": 2}


def test_focal_scan_smoke(tmp_path):
    mod = focal_scan
    argv = ["--cell", "1", "--studies", "1", "--subjects", "2", "--jumps", "2"]
    s = mod.main([*argv, "--out", str(tmp_path)])
    assert s["all"]["trials"] == 2 and (tmp_path / "focal_scan.csv").is_file()
    with pytest.raises(InputError, match="cell"):
        mod.main(["--cell", "99", "--out", str(tmp_path)])


def test_mode_check_smoke():
    mod = mode_check
    argv = ["--cell", "1", "--replicate", "0", "--subjects", "2", "--jumps", "2"]
    out = mod.main([*argv, "--subject", "1"])
    assert np.isfinite(out["potential_default"]) and np.isfinite(out["potential_truth_start"])
    with pytest.raises(SystemExit, match="no jumps of subject"):
        mod.main([*argv, "--subject", "9"])


def test_band_chance_and_exact_calibration_by_hand():
    mod = combine
    # 20 jumps: only k = 19 (95 %) lies in 93-97 %; P(k = 19) = 20 * 0.95**19 * 0.05
    p19 = 20 * 0.95**19 * 0.05
    assert mod.band_chance(20) == pytest.approx(1 - p19)
    # 100 jumps: k = 93..97 inside (the band's ends count as inside)
    inside = sum(math.comb(100, k) * 0.95**k * 0.05 ** (100 - k) for k in range(93, 98))
    assert mod.band_chance(100) == pytest.approx(1 - inside, rel=1e-9)
    # the band's ends count as inside, whatever the rounding of 0.93 * n
    assert [bool(mod.in_band(k, 100)) for k in (92, 93, 97, 98)] == [False, True, True, False]
    assert mod.in_band(279, 300) and mod.in_band(291, 300) and not mod.in_band(292, 300)
    ex = mod.exact_calibration([(19, 20), (20, 20)])
    assert (ex["cells"], ex["outside"]) == (2, 1)
    assert ex["expected_outside"] == pytest.approx(2 * (1 - p19))
    assert ex["all_inside_chance"] == pytest.approx(p19**2)
    # chi-square: (19 - 19)^2 / 0.95 + (20 - 19)^2 / 0.95; on 2 df the tail is exp(-x / 2)
    assert ex["chisq"] == pytest.approx(1 / 0.95)
    assert ex["chisq_p"] == pytest.approx(np.exp(-0.5 / 0.95))
