"""The MAP's structured Hessian against JAX's dense one, and the mode it finds."""

from __future__ import annotations

import jax
import jax.flatten_util
import numpy as np
import pytest
import synth

from bayesjump.bayes._potential import hessian_groups, structured_hessian, unconstrained_init
from bayesjump.bayes.config import InferenceConfig
from bayesjump.bayes.data import build_study_data
from bayesjump.bayes.model import BayesModel
from bayesjump.bayes.spec import load_model_spec


@pytest.mark.parametrize(
    ("name", "for_sampling"),
    [("hierarchical", False), ("hierarchical", True), ("perspective", False)],
)
def test_structured_hessian_equals_the_dense_one(name, for_sampling):
    # three subjects (trials) of unequal size, so colours mix jumps of different trials
    rng = np.random.default_rng(5)
    jumps, trials, _ = synth.make_study(n_subjects=3, n_jumps=3, rng=rng, with_size=True)
    data = build_study_data(jumps[:-1], trials)
    model = BayesModel(load_model_spec(name), for_sampling=for_sampling)
    z0, pot, _ = unconstrained_init(model, data, jax.random.key(0))
    flat, unravel = jax.flatten_util.ravel_pytree(z0)
    # away from the start, where every term is curved
    x = flat + 0.1 * jax.random.normal(jax.random.key(1), flat.shape)

    def fn(v, d):
        return pot(unravel(v), d)

    groups = hessian_groups(z0, data)
    assert (groups >= 0).any() and (name != "hierarchical" or (groups < 0).any())
    grad = jax.jit(jax.grad(fn))
    want = np.asarray(jax.hessian(fn)(x, data))
    for scale in (None, 1.0 / np.sqrt(np.abs(np.diag(want)))):
        got = structured_hessian(grad, groups)(x, data, scale)
        np.testing.assert_allclose(got, want, rtol=1e-6, atol=1e-6 * np.abs(want).max())


def _drift_study(drift_sd_m):
    """2 subjects x 4 jumps with sizes tracked; with ``drift_sd_m`` the drifts scatter by
    that much about a 5 cm mean, else there is no drift."""
    jumps, trials, h = synth.make_study(
        n_subjects=2,
        n_jumps=4,
        noise_px=1.0,
        drift_mean_m=0.05 if drift_sd_m else 0.0,
        drift_sd_m=drift_sd_m,
        with_size=True,
        size_noise_px=0.2,
        rng=np.random.default_rng(11),
    )
    return build_study_data(jumps, trials), h


@pytest.mark.parametrize(("drift_sd_m", "centred"), [(0.0, False), (0.05, True)])
def test_map_drift_coordinates_follow_the_data(drift_sd_m, centred):
    """Centred drifts when the sizes pin each drift down and the jumps scatter by more
    (5 cm around the subject mean); without drift the centred mode is the funnel's
    neck, and the MAP starts again non-centred. Either way the heights are right."""
    from bayesjump.bayes.infer import run_map

    data, h = _drift_study(drift_sd_m)
    model = BayesModel(load_model_spec("hierarchical"))
    res = run_map(model, data, key=jax.random.key(0))
    assert res.extra["drift_centred"] is centred
    # without drift scatter the Laplace intervals are too wide, and the run says so
    assert any("use --method nuts" in w for w in res.warnings) is not centred
    draws = res.draws("height_m")
    lo, hi = np.quantile(draws, [0.005, 0.995], axis=0)
    assert np.all((lo < h) & (h < hi)), (lo, h, hi)
    if centred:
        assert np.all(hi - lo < 0.03)
    else:  # the same answer as the non-centred MAP alone
        alone = run_map(
            model,
            data,
            key=jax.random.key(0),
            config=InferenceConfig(drift_coordinates="noncentred"),
        )
        np.testing.assert_allclose(alone.draws("height_m"), draws, rtol=1e-6)


@pytest.mark.parametrize(("drift_sd_m", "centred"), [(0.0, False), (0.05, True)])
def test_nuts_start_drift_coordinates_follow_the_simulated_scatter(drift_sd_m, centred):
    """NUTS moves centred drifts when the simulated jumps scatter around their subject
    mean (5 cm; sizes tracked, so each drift is pinned to ~1 mm) and non-centred ones
    without drift. The test runs at the start with the scatter terms at their marginal
    mode: at the joint mode the drift scatter's prior scale inflated every drift's SD,
    and this 5 cm study was judged not pinned (NUTS then took 74 leapfrog steps per
    iteration instead of 31)."""
    from bayesjump.bayes._nuts_start import nuts_start
    from bayesjump.bayes.study import prepare_study
    from bayesjump.simulate import Perturbations, Spread, StudyConfig, simulate_study

    cfg = StudyConfig(
        n_subjects=2,
        n_jumps=4,
        perturbations=Perturbations(noise="fractal", noise_px=2.0, size_noise_px=0.3),
        spread=Spread(
            drift_subject_sd_m=0.05 if drift_sd_m else 0.0,
            drift_jump_sd_m=drift_sd_m,
            distance_sd_m=0.2,
        ),
    )
    sims = simulate_study(cfg, rng=np.random.default_rng(0))
    prep = prepare_study([(str(s.subject), str(s.trial), s.trajectory, cfg.g) for s in sims])
    model = BayesModel(load_model_spec("hierarchical"))
    start = nuts_start(model, prep.data, InferenceConfig(num_chains=2), key=jax.random.key(0))
    starts, inv_mass = start.starts, start.inverse_mass
    assert start.model.for_sampling is centred
    assert starts.shape == (2, np.size(inv_mass)) and np.all(np.isfinite(starts))
    assert np.all(np.asarray(inv_mass) > 0)


def test_bfgs_takes_optimistix_steps():
    """The Python BFGS is optimistix's BFGS step for step: on a curved valley (the
    extended Rosenbrock function, 6-D, from (-1.2, 1, ...)) both take the same number
    of steps and stop at the same point."""
    import jax.numpy as jnp
    import optimistix as optx

    from bayesjump.bayes._potential import bfgs

    def rosen(y, _args=None):
        return jnp.sum(100.0 * (y[1:] - y[:-1] ** 2) ** 2 + (1.0 - y[:-1]) ** 2)

    y0 = jnp.array([-1.2, 1.0, -1.2, 1.0, -1.2, 1.0])
    vg = jax.jit(jax.value_and_grad(rosen))
    want = optx.minimise(rosen, optx.BFGS(rtol=1e-8, atol=1e-8), y0, max_steps=2000, throw=False)
    got = bfgs(
        lambda y: tuple(np.asarray(v) for v in vg(y)), y0, rtol=1e-8, atol=1e-8, max_steps=2000
    )
    assert want.result == optx.RESULTS.successful and got.converged
    assert got.steps == int(want.stats["num_steps"]) > 30
    np.testing.assert_allclose(got.value, np.asarray(want.value), rtol=0, atol=1e-9)
    np.testing.assert_allclose(got.value, np.ones(6), atol=1e-5)  # the minimum


@pytest.mark.slow
def test_compiled_map_solver_finds_the_same_mode():
    """``map_solver="compiled"`` (optimistix's loop, the exact Hessian) and the default
    (Python loop, differences) run the same BFGS and find the same mode on a simulated
    study (their paths part by rounding after some hundred steps, so steps are not
    compared; on a study too small to pin
    the noise, 2 x 3 jumps, they can end in different local optima, as either can
    under any change of rounding)."""
    from bayesjump.bayes.laplace import find_mode

    data, _ = _drift_study(0.05)
    model = BayesModel(load_model_spec("hierarchical"), for_sampling=True)
    a = find_mode(model, data, InferenceConfig())
    b = find_mode(model, data, InferenceConfig(map_solver="compiled"))
    assert a.converged and b.converged
    np.testing.assert_allclose(np.asarray(a.x), np.asarray(b.x), atol=1e-4)
    # the exact structured Hessian (compiled) against the differences, at one point
    want = np.asarray(b.hessian)
    got = a.fns.hess(b.x, data, 1.0 / np.sqrt(np.abs(np.diag(want))))
    np.testing.assert_allclose(got, want, rtol=1e-5, atol=1e-6 * np.abs(want).max())
