"""The calibration studies' helpers: cells, streams, truth matching, the clustered SE."""

from __future__ import annotations

import numpy as np
import pytest

from bayesjump.errors import InputError
from bayesjump.simulate.calibration import (
    MATCH_S,
    cell_study,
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
