"""Padded jumps (``pad_study``): the same fit as the unpadded study, one compiled shape.

The truth here is the unpadded study itself: its MAP is what the padded study's must
give, because a padded jump is coupled to nothing in the model.
"""

from __future__ import annotations

import jax
import numpy as np
import pytest
import synth

from bayesjump.bayes.config import InferenceConfig
from bayesjump.bayes.data import build_study_data, jump_bucket, pad_study, pattern_bucket
from bayesjump.bayes.model import BayesModel
from bayesjump.bayes.spec import load_model_spec


def test_buckets_by_hand():
    # multiples of 8 up to 128 (at most 7 jumps more), then of 16 up to 256
    assert [jump_bucket(n) for n in (1, 8, 9, 18, 22, 24, 65, 66, 128, 129)] == [
        8, 8, 16, 24, 24, 24, 72, 72, 128, 144,
    ]  # fmt: skip
    # powers of two from 16
    assert [pattern_bucket(n) for n in (1, 5, 16, 17, 64, 65, 149, 192, 256, 257)] == [
        16, 16, 16, 32, 64, 128, 256, 256, 256, 512,
    ]  # fmt: skip


@pytest.fixture(scope="module")
def study():
    rng = np.random.default_rng(11)
    jumps, trials, _ = synth.make_study(
        n_subjects=2,
        n_jumps=4,
        drift_mean_m=0.05,
        drift_sd_m=0.05,
        with_size=True,
        size_noise_px=0.2,
        rng=rng,
    )
    return jumps, trials


def test_padded_arrays(study):
    jumps, trials = study
    data = build_study_data(jumps[:-1], trials)
    pad = pad_study(data)
    assert (data.n_jumps, pad.n_jumps, pad.n_real_jumps) == (7, 8, 7)
    assert pad.jump_real.tolist() == [True] * 7 + [False]
    assert not pad.mask[7].any() and not pad.size_mask[7].any()
    np.testing.assert_array_equal(pad.mask[:7], data.mask)
    assert pad.lag_pattern_s.shape[0] == pattern_bucket(int(data.frame_pattern.max()) + 1)
    assert pad_study(pad) is pad


def test_map_of_a_padded_study_is_the_unpadded_one(study):
    """Heights at the mode and the Laplace draws' means to 1e-8 m (SDs ~2 mm);
    no padded jump in the results; a study of another size in the same bucket reuses
    the compiled functions."""
    from bayesjump.bayes._potential import _compiled
    from bayesjump.bayes.infer import run_map

    jumps, trials = study
    data = build_study_data(jumps[:-1], trials)
    model = BayesModel(load_model_spec("hierarchical"))
    key = jax.random.key(0)
    plain = run_map(model, data, key=key, config=InferenceConfig(pad_jumps=False))
    padded = run_map(model, data, key=key, config=InferenceConfig())
    h0, h1 = plain.extra["mode"]["height_m"], padded.extra["mode"]["height_m"]
    assert h1.shape == (7,)
    np.testing.assert_allclose(h1, h0, rtol=0, atol=1e-8)
    d0, d1 = plain.draws("height_m"), padded.draws("height_m")
    assert d1.shape == d0.shape == (1000, 7)
    np.testing.assert_allclose(d1.mean(0), d0.mean(0), rtol=0, atol=1e-8)
    # the SDs to 5e-5 of themselves (4.5e-6 seen): the Hessian is differences of the
    # gradient, whose rounding differs between the two shapes
    np.testing.assert_allclose(d1.std(0), d0.std(0), rtol=5e-5)
    for name in ("height_m", "distance_z", "apex_row_z"):
        assert padded.tree["posterior"][name].shape == (1, 1000, 7)
    assert padded.tree["log_likelihood"]["rows"].shape == (1, 1000, 7)
    # 6 jumps: the same bucket of 8, no new compiled functions
    misses = _compiled.cache_info().misses
    other = run_map(model, build_study_data(jumps[:-2], trials), key=key)
    assert _compiled.cache_info().misses == misses
    assert other.draws("height_m").shape == (1000, 6)
