"""The calibration studies' helpers: cells, streams, truth matching, the clustered SE."""

from __future__ import annotations

import numpy as np
import pytest

from bayesjump.errors import InputError
from bayesjump.simulate.calibration import (
    MATCH_S,
    StudyOutcome,
    cell_study,
    cell_summary,
    clustered_se,
    grid_cell,
    grid_cells,
    header_focal_error,
    study_seed,
    true_jump,
    write_rows,
)


def test_grid_cells_vary_the_last_key_fastest(tmp_path):
    assert grid_cells({"a": [1, 2], "b": ["x", "y"]}) == [
        {"a": 1, "b": "x"},
        {"a": 1, "b": "y"},
        {"a": 2, "b": "x"},
        {"a": 2, "b": "y"},
    ]
    cfg = tmp_path / "grid.toml"
    cfg.write_text('[run]\nseed = 3\n[grid]\na = [1, 2]\nb = ["x", "y"]\n')
    assert grid_cell(cfg, 3) == ({"seed": 3}, 2, {"a": 2, "b": "x"})
    with pytest.raises(InputError, match=r"grid.toml: the grid has cells 1\.\.4, not 5"):
        grid_cell(cfg, 5)


def test_study_seed_is_one_stream_per_cell_and_replicate():
    a = study_seed(7, 1, 2).random(3)
    np.testing.assert_array_equal(a, np.random.default_rng([7, 1, 2]).random(3))
    assert not np.array_equal(a, study_seed(7, 2, 1).random(3))


def test_true_jump_is_the_nearest_apex_within_the_window():
    truth = {("1", "1"): [{"t_apex_s": 2.0, "j": 1}, {"t_apex_s": 5.0, "j": 2}]}
    assert true_jump(truth, "1", "1", 4.9)["j"] == 2
    assert true_jump(truth, "1", "1", 2.0 - MATCH_S)["j"] == 1  # the window's end counts
    assert true_jump(truth, "1", "1", 3.5) is None  # 1.5 s from either: spurious
    assert true_jump(truth, "1", "1", 3.5, within_s=2.0)["j"] == 1


def test_cell_summary_by_hand():
    """Two studies of one cell, three jumps (no pitch in the rows): coverage 2/3, model
    errors +1, -1, +2 cm (RMSE sqrt(6 / 3) cm), classic errors 0, 0, +3 cm (sqrt 3 cm),
    SDs 1, 2, 3 cm (mean 2 cm); divergences 1 + 2, R-hat the larger."""

    def jump(rep, trial, inside, mean_m, classic_m, sd_m):
        return dict(replicate=rep, subject="1", trial=trial, inside=inside, true_m=0.30,
                    mean_m=mean_m, classic_m=classic_m, sd_m=sd_m)  # fmt: skip

    a = StudyOutcome([jump(0, "1", True, 0.31, 0.30, 0.01), jump(0, "1", False, 0.29, 0.30, 0.02)])
    b = StudyOutcome([jump(1, "1", True, 0.32, 0.33, 0.03)], n_divergent=2, max_rhat=1.02)
    a = StudyOutcome(a.rows, n_divergent=1, max_rhat=1.01)
    cell = {"noise_px": 1.0, "pitch_deg": 0.0}
    got = cell_summary(cell, [a, b], failed=1, focal_error=0.05, model="hierarchical")
    assert got["noise_px"] == 1.0 and got["focal_error"] == 0.05 and got["n_jumps"] == 3
    assert got["failed_studies"] == 1 and got["coverage_95"] == pytest.approx(2 / 3)
    # trials 0/1/1: 1 0 and 1/1/1: 1; cluster sums of y - p: -1/3, 1/3; sqrt(2 * 2 / 9) / 3
    assert got["coverage_se"] == pytest.approx(2 / 9)
    assert got["mean_sd_cm"] == pytest.approx(2.0)
    assert got["rmse_model_cm"] == pytest.approx(np.sqrt(2.0))
    assert got["rmse_classic_cm"] == pytest.approx(np.sqrt(3.0))
    assert got["divergences"] == 3 and got["max_rhat"] == 1.02
    assert not any(k.startswith("pitch_trials") for k in got)
    empty = cell_summary(cell, [], failed=2, focal_error=0.05, model="hierarchical")
    assert empty["n_jumps"] == 0 and np.isnan(empty["coverage_95"]) and empty["failed_studies"] == 2


def test_clustered_se_by_hand():
    # trials A: 1 1, B: 0 1, C: 1 0 0; p = 4/7; cluster sums of y - p: 6/7, -1/7, -5/7
    y = [1, 1, 0, 1, 1, 0, 0]
    c = ["A", "A", "B", "B", "C", "C", "C"]
    assert clustered_se(y, c) == pytest.approx(np.sqrt(1.5 * 62 / 49) / 7)
    # every jump its own trial: the binomial SE (with the k / (k - 1) correction)
    y = [1] * 9 + [0]
    assert clustered_se(y, list(range(10))) == pytest.approx(np.sqrt(0.9 * 0.1 / 10 * 10 / 9))
    assert np.isnan(clustered_se([1, 0], ["A", "A"]))


def test_write_rows_takes_every_column_in_order_of_first_appearance(tmp_path):
    write_rows(tmp_path / "r.csv", [{"a": 1, "b": 2}, {"c": 3, "a": 4}])
    assert (tmp_path / "r.csv").read_text().splitlines() == ["a,b,c", "1,2,", "4,,3"]


def test_cell_study_header_focal_error():
    cell = {"noise_px": 1.0, "drift_jump_sd_m": 0.05, "pitch_deg": 5.0, "distance_m": 2.0}
    kw = dict(n_subjects=2, n_jumps=1)
    exact, truth0 = cell_study(cell, rng=np.random.default_rng(7), **kw)
    off, truth1 = cell_study(cell, rng=np.random.default_rng(7), focal_error=0.03, **kw)
    # the same study; only the header's focal length differs
    strip = lambda t: {k: [{**r, "focal_header_px": 0} for r in v] for k, v in t.items()}  # noqa: E731
    assert strip(truth0) == strip(truth1)
    ratios = []
    for (_, _, a, _), (_, _, b, _) in zip(exact, off, strict=True):
        np.testing.assert_array_equal(a.y_px, b.y_px)
        ratios.append(float(b.meta["focal_px"]) / float(a.meta["focal_px"]))
        assert (
            float(a.meta["focal_px"]) == truth1[(a.meta["subject"], a.meta["trial"])][0]["focal_px"]
        )
    # one lognormal draw per trial, of SD 3 %: different per trial, within 5 SD
    assert len(set(ratios)) == 2 and all(abs(np.log(r)) < 0.15 for r in ratios)
    assert all(r != 1.0 for r in ratios)
    # "prior": the SD of the shipped model's focal_rel prior (models/hierarchical.toml)
    assert header_focal_error("prior", "hierarchical") == pytest.approx(0.03)
    assert header_focal_error("0", "hierarchical") == 0.0
    with pytest.raises(InputError, match="focal error"):
        header_focal_error("-1", "hierarchical")
