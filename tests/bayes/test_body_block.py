"""The model's body block (bayesjump.bayes.body): the tracked point's curvature deficit."""

from __future__ import annotations

import jax
import numpy as np
import pytest
import synth

from bayesjump.bayes.data import build_study_data
from bayesjump.bayes.infer import BayesModel, InferenceConfig, run_map
from bayesjump.bayes.spec import load_model_spec, with_body
from bayesjump.bayes.study import takeoff_heights
from bayesjump.body import load_body_prior

PRIOR = """point = "test"
[curvature]
mean = {mean}
subject_sd = {sd}
jump_sd = {sd}
[wave]
sd_m = 0.01
length_rel = 0.5
rms_m = 0.001
[takeoff]
offset_mean_m = 0.04
offset_sd_m = 0.02
"""


@pytest.fixture(scope="module")
def study():
    jumps, trials, h = synth.make_study(
        n_subjects=1, n_jumps=2, noise_px=1.0, rng=np.random.default_rng(3)
    )
    return build_study_data(jumps, trials), h


def _fit(data, body):
    spec = with_body(load_model_spec("hierarchical"), body)
    cfg = InferenceConfig(laplace_draws=4000)
    return run_map(BayesModel(spec), data, key=jax.random.key(1), config=cfg)


@pytest.mark.slow  # three fits, ~60 s: the body term is off by default
def test_a_known_deficit_scales_the_heights_and_an_unknown_one_widens_them(study, tmp_path):
    """The rows cannot tell the deficit from the scale: a point falling with g (1 - eps)
    reads heights (1 - eps) times those of a point taken to fall with g, and the
    deficit's prior SD adds to the heights' variance (independent of the rows)."""
    data, _ = study
    known = tmp_path / "known.toml"
    known.write_text(PRIOR.format(mean=0.05, sd=1e-5))
    h0 = _fit(data, "none").draws("height_m")
    h1 = _fit(data, str(known)).draws("height_m")
    np.testing.assert_allclose(h1.mean(axis=0) / h0.mean(axis=0), 0.95, rtol=3e-3)
    shipped = load_body_prior("sacrum")
    r = _fit(data, "sacrum")
    hs = r.draws("height_m")
    # the parabola's vertex: the deficit's prior widens it; the point's apex above the
    # vertex is its own prior, independent of the rows
    hv = r.draws("apex_height_m")
    want_sd = np.hypot(h0.std(axis=0), h0.mean(axis=0) * shipped.curvature_sd)
    np.testing.assert_allclose(hv.std(axis=0), want_sd, rtol=0.15)
    a = hs - hv
    np.testing.assert_allclose(a, r.draws("body_apex_m"), rtol=0, atol=1e-15)
    sd_a = np.hypot(shipped.apex_subject_sd_m, shipped.apex_jump_sd_m)
    np.testing.assert_allclose(a.mean(axis=0), shipped.apex_mean_m, atol=4 * sd_a / np.sqrt(4000))
    np.testing.assert_allclose(a.std(axis=0), sd_a, rtol=0.05)
    np.testing.assert_allclose(hs.std(axis=0), np.hypot(want_sd, sd_a), rtol=0.15)
    # the CoM's rise from take-off: the point's parabola's rise after its take-off height
    # (its prior's: nothing the rows see) over 1 - eps
    eps = r.draws("body_curvature")
    to = r.draws("body_takeoff_m")[:, 0]
    np.testing.assert_allclose(takeoff_heights(r), (hv - to[:, None]) / (1 - eps), rtol=1e-9)
    assert to.mean() == pytest.approx(shipped.takeoff_offset_mean_m, rel=0.03)
    assert to.std() == pytest.approx(shipped.takeoff_offset_sd_m, rel=0.1)
