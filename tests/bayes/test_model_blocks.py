"""The model's blocks one at a time, against hand-worked pinhole values and densities."""

from __future__ import annotations

import dataclasses
import math

import jax.numpy as jnp
import numpy as np
import synth
from numpyro.handlers import substitute, trace

from bayesjump.bayes import sites as site
from bayesjump.bayes.data import build_study_data
from bayesjump.bayes.model import Camera, scale_block, standing_block
from bayesjump.bayes.spec import Prior, load_model_spec


def _study(n_jumps=2):
    rng = np.random.default_rng(8)
    jumps, trials, _ = synth.make_study(n_subjects=1, n_jumps=n_jumps, noise_px=0.5, rng=rng)
    return build_study_data(jumps, trials)


def test_scale_block_gives_focal_length_over_distance_and_the_moved_distance_prior():
    """A 1566.6 px focal length at 2.5 m is 626.6 px per metre (k = 1.596 mm per px), and
    at the lognormal(log 2.5, 0.6) distance prior's median the log scale's density is
    the peak of N(., 0.6): -log(0.6 sqrt(2 pi)) = -0.408113 per jump."""
    data = _study()
    base = load_model_spec("hierarchical")
    priors = base.priors | {"distance_m": Prior("lognormal", math.log(2.5), 0.6)}
    spec = dataclasses.replace(base, pool_distance=False, priors=priors)
    focal = jnp.full(data.n_trials, synth.F)
    unit = np.asarray(data.se_log_scale)
    # the sampler coordinate at which every jump's scale is f / 2.5 m
    z = (math.log(synth.F / 2.5) - np.log(data.init_scale_px_per_m)) / unit
    with trace() as tr, substitute(data={site.LOG_SCALE_Z: jnp.asarray(z)}):
        scale = scale_block(data, spec, jnp.log(focal), jnp.full(data.n_jumps, synth.F))
    np.testing.assert_allclose(np.asarray(scale.distance_m), 2.5, rtol=1e-12)
    np.testing.assert_allclose(np.asarray(tr[site.K_M_PER_PX]["value"]), 2.5 / 1566.6, rtol=1e-4)
    np.testing.assert_allclose(np.exp(np.asarray(scale.log_scale)), 626.6, rtol=1e-4)
    assert scale.log_side is None
    # density of z = density of the log scale times its unit (the change of variables)
    lp_z = float(tr[site.LOG_SCALE_Z]["fn"].log_prob(jnp.asarray(z)))
    lp_log_scale = lp_z - float(np.sum(np.log(unit)))
    assert math.isclose(lp_log_scale, data.n_jumps * -0.408113, rel_tol=1e-5)


def test_standing_block_row_offset_density_and_standing_height_by_hand():
    """Unpooled standing: the row is the classic row plus an offset with prior
    N(0, 20 px). With the row 50 px above the image centre, 2.5 m away, a 1566.6 px focal
    length and the camera pitched up 3 deg, the standing point is
    2.5 tan(atan(50 / 1566.6) + 3 deg) = 0.211164 m above the camera."""
    data = _study()
    spec = dataclasses.replace(load_model_spec("hierarchical"), pool_standing=False)
    J = data.n_jumps
    row = synth.H / 2 - 50.0
    offset = row - np.asarray(data.init_standing_row_px)
    se = np.asarray(data.se_standing_row_px)
    with trace() as tr, substitute(data={site.STANDING_ROW_Z: jnp.asarray(offset / se)}):
        f, a = jnp.full(J, synth.F), jnp.full(J, 3.0)
        cam = Camera(f[:1], a[:1], f, a, jnp.deg2rad(a))
        r0, u = standing_block(data, spec, cam, jnp.full(J, 2.5))
    np.testing.assert_allclose(np.asarray(r0), row, rtol=1e-12)
    np.testing.assert_allclose(np.asarray(u), 0.211164, rtol=1e-5)
    np.testing.assert_allclose(np.asarray(tr[site.STANDING_ROW_PX]["value"]), row, rtol=1e-12)
    # N(offset; 0, 20) per jump, written out, times the unit of the sampler coordinate
    want = np.sum(-0.5 * (offset / 20.0) ** 2 - math.log(20.0 * math.sqrt(2.0 * math.pi)))
    got = float(tr[site.STANDING_ROW_Z]["fn"].log_prob(jnp.asarray(offset / se)))
    assert math.isclose(got - float(np.sum(np.log(se))), want, rel_tol=1e-9)
