"""Study preparation: jumps that cannot support a fit are left out with their reason."""

from __future__ import annotations

import numpy as np
import pytest

from bayesjump.bayes.study import prepare_study
from bayesjump.classic import ClassicConfig
from bayesjump.errors import FitError
from bayesjump.trajectory import Trajectory


@pytest.fixture(scope="module")
def good():
    from bayesjump.simulate import Perturbations, StudyConfig, simulate_study

    cfg = StudyConfig(
        n_subjects=1, n_jumps=2, perturbations=Perturbations(noise="gaussian", noise_px=1.0)
    )
    s = simulate_study(cfg, rng=np.random.default_rng(8))[0]
    return s.trajectory, cfg.g, s.truth


def test_bad_recording_is_left_out_and_named(good):
    traj, g, _ = good
    junk = Trajectory(t_s=np.arange(20) / 240.0, x_px=np.zeros(20), y_px=np.zeros(20))
    prep = prepare_study([("A", "1", traj, g), ("B", "1", junk, g)])
    assert prep.data.n_jumps == 2
    assert [(s.subject, s.jump) for s in prep.skipped] == [("B", 0)]
    assert any("subject B, trial 1 left out" in w for w in prep.warnings)


def test_quiet_window_is_trimmed_and_stays_on_the_standing_level(good):
    traj, g, truth = good
    prep = prepare_study([("A", "1", traj, g)])
    Y = traj.extra["Y_m"]
    for j, r in zip(prep.data.jumps, truth, strict=True):
        # the frames kept as "standing" are at the true standing CoM height (the window's
        # end, where the countermovement starts, is gone)
        idx = np.searchsorted(traj.t_s, j.t_stand_s)
        assert np.max(np.abs(Y[idx] - r["standing_com_m"])) < 1e-3
        assert j.t_stand_s[-1] < r["t_takeoff_s"] - 0.25


def test_no_fittable_jump_is_a_fit_error_with_reasons(good):
    traj, g, _ = good
    # a given standing row means no quiet-standing frames: nothing to anchor the height
    with pytest.raises(FitError, match="no quiet standing phase"):
        prepare_study([("A", "1", traj, g)], classic_config=ClassicConfig(standing=900.0))


def test_pitch_is_prior_dominated_when_the_data_remove_under_half_its_variance():
    # hand-worked against a 3 deg prior: SD 2.5 keeps 69 % of the variance (prior's),
    # SD 1.5 keeps 25 % (pinned by the data); the boundary is SD 3 / sqrt(2) = 2.12
    from bayesjump.bayes.study import pitch_prior_dominated

    assert pitch_prior_dominated(2.5, 3.0)
    assert pitch_prior_dominated(2.2, 3.0)
    assert not pitch_prior_dominated(2.0, 3.0)
    assert not pitch_prior_dominated(1.5, 3.0)
