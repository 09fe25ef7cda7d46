"""Runners: webering = least squares; known truth recovered; result shape and warnings."""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np
import pytest
import synth

from bayesjump.bayes import InferenceConfig, build_study_data, load_model_spec
from bayesjump.bayes.infer import run_map, run_nuts, run_svi
from bayesjump.bayes.model import BayesModel


@pytest.fixture(scope="module")
def white_study():
    rng = np.random.default_rng(11)
    jumps, trials, h = synth.make_study(n_subjects=1, n_jumps=2, noise_px=1.0, rng=rng)
    return build_study_data(jumps, trials), jumps, h


def _ls_heights(data):
    # independent least squares (numpy.polyfit + mean of the standing rows, paper 000) on
    # the frames the model sees (the standing phase is thinned to 40 frames)
    out = []
    for i in range(data.n_jumps):
        m, fl = data.mask[i], data.flight[i]
        t, y = data.t_rel_s[i], data.y_px[i]
        k = synth.ls_init(t[m & ~fl], y[m & ~fl], t[m & fl], y[m & fl])
        out.append(k["height_m"])
    return np.array(out)


def test_webering_posterior_mean_is_least_squares(white_study):
    data, _, _ = white_study
    m = BayesModel(load_model_spec("webering"))
    ls = _ls_heights(data)
    mode = run_map(m, data, key=jax.random.key(0), config=InferenceConfig(laplace_draws=400))
    nuts = run_nuts(
        m,
        data,
        key=jax.random.key(1),
        config=InferenceConfig(num_warmup=300, num_samples=400, num_chains=1),
    )
    h_map, h_nuts = mode.draws("height_m"), nuts.draws("height_m")
    sd = h_nuts.std(axis=0)
    # the vague priors move the answer by far less than its uncertainty
    assert np.all(np.abs(mode.extra["mode"]["height_m"] - ls) < 0.02 * sd)
    assert np.all(np.abs(np.median(h_map, axis=0) - ls) < 0.25 * sd)
    # Monte Carlo error of the mean with ~400 draws: ~0.05-0.1 sd
    assert np.all(np.abs(h_nuts.mean(axis=0) - ls) < 0.25 * sd)
    assert nuts.method == "nuts" and mode.method == "map"
    assert nuts.diagnostics.n_divergent == 0
    # LOO needs the per-jump log-likelihood group
    assert nuts.tree["log_likelihood"]["rows"].shape[-1] == 2


def test_hierarchical_covers_the_truth_with_correlated_noise_drift_and_pitch():
    rng = np.random.default_rng(5)
    jumps, trials, h = synth.make_study(
        n_subjects=2,
        n_jumps=2,
        noise_px=1.5,
        tau_s=0.02,
        pitch_deg=2.0,
        drift_mean_m=0.05,
        drift_sd_m=0.03,
        with_size=True,
        size_noise_px=0.3,
        rng=rng,
    )
    data = build_study_data(jumps, trials)
    res = run_nuts(
        BayesModel(load_model_spec("hierarchical")),
        data,
        key=jax.random.key(3),
        config=InferenceConfig(num_warmup=300, num_samples=300, num_chains=1),
    )
    draws = res.draws("height_m")
    lo, hi = np.quantile(draws, [0.005, 0.995], axis=0)
    assert np.all((lo < h) & (h < hi)), (lo, h, hi)
    # and the interval is informative: a few mm, not the prior
    assert np.all(hi - lo < 0.03)
    drift = res.draws("drift_m").mean(axis=0)
    true_drift = np.array([j.extra["drift_true_m"] for j in jumps])
    assert np.all(np.abs(drift - true_drift) < 0.04)


def test_svi_gives_the_same_result_type(white_study):
    data, _, _ = white_study
    res = run_svi(
        BayesModel(load_model_spec("webering")),
        data,
        key=jax.random.key(0),
        config=InferenceConfig(svi_steps=1500, laplace_draws=200),
    )
    assert res.method == "svi"
    h = res.draws("height_m")
    assert h.shape == (200, 2)
    assert np.all(np.abs(h.mean(axis=0) - _ls_heights(data)) < 0.01)


@pytest.mark.parametrize(
    ("cores", "devices", "groups"),
    [
        # chains:  1  2  3  4  6
        (2, 2, (1, 2, 1, 2, 2)),
        (2, 4, (1, 2, 1, 2, 2)),  # more devices than cores (XLA_FLAGS set by hand)
        (4, 2, (1, 2, 1, 2, 2)),  # fewer devices than cores
        (3, 3, (1, 2, 3, 2, 3)),
        (1, 4, (1, 1, 1, 1, 1)),
    ],
)
def test_auto_chain_method_on_cpu_runs_a_group_of_chains_per_core(
    monkeypatch, cores, devices, groups
):
    # one chain's arithmetic takes one core (XLA:CPU), so on CPU the chains run in equal
    # groups, as many at once as both cores and devices allow
    import jax

    from bayesjump.bayes import _devices

    assert jax.default_backend() == "cpu"
    monkeypatch.setattr(_devices, "usable_cores", lambda: cores)
    monkeypatch.setattr(_devices.jax, "local_device_count", lambda: devices)
    for chains, want in zip((1, 2, 3, 4, 6), groups, strict=True):
        assert _devices.chain_groups(chains) == want
        method, name = _devices.chain_method(InferenceConfig(num_chains=chains))
        assert name == (f"cores ({want} at a time)" if want > 1 else "sequential")
        assert callable(method) == (want > 1)
    assert _devices.chain_method(InferenceConfig(num_chains=2, chain_method="vectorized")) == (
        "vectorized",
        "vectorized",
    )


def test_chains_grouped_over_devices_keep_their_own_inputs_and_order():
    """The grouped mapper must hand chain i its own key and start and put its output back
    at i, as the sequential map does."""
    import jax

    from bayesjump.bayes._devices import grouped_over_devices

    if jax.local_device_count() < 2:
        pytest.skip("needs 2 CPU devices (bayesjump._jax makes one per core)")

    def one_chain(args):  # a stand-in for NumPyro's per-chain run
        key, start = args
        return {"x": start * 2.0 + jax.random.uniform(key)}, start.sum()

    keys = jax.random.split(jax.random.key(0), 4)
    starts = jnp.arange(12.0).reshape(4, 3)
    got = grouped_over_devices(2)(one_chain)((keys, starts))
    want = [one_chain((keys[i], starts[i])) for i in range(4)]
    np.testing.assert_allclose(got[0]["x"], np.stack([w[0]["x"] for w in want]), rtol=1e-15)
    np.testing.assert_allclose(got[1], [float(w[1]) for w in want])


@pytest.mark.parametrize(
    ("field", "value"), [("nuts_init", "prior"), ("drift_coordinates", "centered")]
)
def test_unknown_inference_options_are_fit_errors(field, value):
    from bayesjump.bayes.config import InferenceConfig
    from bayesjump.errors import FitError

    with pytest.raises(FitError, match=field):
        InferenceConfig(**{field: value})


def test_flat_sampler_moves_exactly_as_numpyro_on_the_model():
    """run_nuts samples one flat vector (``flat_model``); NUTS on the model itself
    (NumPyro ravels its sites internally) must take the very same steps from the same
    start, key and mass matrix, and give the same constrained draws."""
    from numpyro.infer import MCMC, NUTS

    from bayesjump.bayes._potential import (
        constrain_draws,
        flat_model,
        potential_functions,
        unconstrained_init,
    )

    rng = np.random.default_rng(5)
    jumps, trials, _ = synth.make_study(
        n_subjects=2, n_jumps=2, noise_px=1.5, tau_s=0.02, pitch_deg=2.0,
        drift_mean_m=0.05, drift_sd_m=0.03, with_size=True, size_noise_px=0.3, rng=rng,
    )  # fmt: skip
    data = build_study_data(jumps, trials)
    model = BayesModel(load_model_spec("hierarchical"))
    z0, _, _ = unconstrained_init(model, data, jax.random.key(0))
    flat0, fns = potential_functions(model, data, InferenceConfig())
    inv_mass = np.linspace(0.5, 2.0, flat0.size) * 1e-2
    kw = dict(
        step_size=0.05,
        adapt_step_size=False,
        adapt_mass_matrix=False,
        max_tree_depth=4,
        inverse_mass_matrix=inv_mass,
    )
    # standardised as run_nuts does: x = shift + scale * y, the mass matrix divided by
    # scale^2: the same Hamiltonian dynamics in other units
    shift = np.asarray(flat0) + 0.1
    scale = np.sqrt(inv_mass)
    runs = {}
    for name, m, init, mass, args in (
        ("model", model, z0, inv_mass, ()),
        ("flat", flat_model(fns.potential, flat0.size), {"x": flat0}, inv_mass, ()),
        (
            "standardised",
            flat_model(fns.potential, flat0.size),
            {"x": jnp.asarray((np.asarray(flat0) - shift) / scale)},
            np.ones(flat0.size),
            (jnp.asarray(shift), jnp.asarray(scale)),
        ),
    ):
        mcmc = MCMC(
            NUTS(m, **{**kw, "inverse_mass_matrix": mass}),
            num_warmup=0,
            num_samples=12,
            progress_bar=False,
        )
        mcmc.run(jax.random.key(7), data, *args, init_params=init, extra_fields=("num_steps",))
        runs[name] = mcmc
    steps = [np.asarray(r.get_extra_fields()["num_steps"]) for r in runs.values()]
    np.testing.assert_array_equal(steps[0], steps[1])
    np.testing.assert_array_equal(steps[0], steps[2])
    ref = runs["model"].get_samples(group_by_chain=True)
    y = runs["standardised"].get_samples(group_by_chain=True)["x"]
    for x in (runs["flat"].get_samples(group_by_chain=True)["x"], shift + scale * np.asarray(y)):
        got = constrain_draws(fns.constrain, jnp.asarray(x), data)
        assert set(ref) <= set(got)
        for k, v in ref.items():
            np.testing.assert_allclose(got[k], np.asarray(v), rtol=1e-6, atol=1e-9, err_msg=k)
    # the chain moved (the test is not of a stuck start)
    assert np.ptp(np.asarray(ref["apex_time_z"])[0, :, 0]) > 0


def test_scatter_marginal_mode_finds_the_exact_marginal_of_a_gaussian_hierarchy():
    """A scatter term over standard-normal offsets with Gaussian data: y_j = s z_j + e_j,
    e_j ~ N(0, 0.1^2), z_j ~ N(0, 1), s half-normal(1), sampled as log s. The offsets
    enter linearly, so the Laplace marginal of log s is exact: written out by hand,
    y_j ~ N(0, s^2 + 0.1^2). The joint mode has s at its prior scale whatever the data;
    the marginal mode is where the data put it.
    """
    import types

    from jax.flatten_util import ravel_pytree
    from scipy.optimize import minimize_scalar
    from scipy.stats import halfnorm, norm

    from bayesjump.bayes._nuts_start import conditional_mode, scatter_marginal_mode

    rng = np.random.default_rng(3)
    y = 0.03 * rng.standard_normal(12) + 0.1 * rng.standard_normal(12)  # true s = 0.03
    _, unravel = ravel_pytree({"drift_scatter_m": 0.0, "drift_z": jnp.zeros(12)})

    def f(x, d):
        p = unravel(x)
        t, z = p["drift_scatter_m"], p["drift_z"]
        s = jnp.exp(t)
        lp = -0.5 * s**2 + t - 0.5 * jnp.sum(z**2) - 0.5 * jnp.sum((d - s * z) ** 2) / 0.01
        return -lp

    fns = types.SimpleNamespace(
        f=jax.jit(f),
        grad=jax.jit(jax.grad(f)),
        hess=jax.jit(jax.hessian(f)),
        unravel=unravel,
        index={"drift_scatter_m": np.array(0), "drift_z": np.arange(1, 13)},  # ravel's order
    )

    def exact(t):  # log p(log s | y) + const
        s = np.exp(t)
        return halfnorm.logpdf(s) + t + np.sum(norm.logpdf(y, 0.0, np.hypot(s, 0.1)))

    th, rest = np.array([0]), np.arange(1, 13)
    x0 = np.zeros(13)
    got = [conditional_mode(fns, x0, np.array([t]), th, rest, y)[1] for t in (-4.0, -2.0, 0.0)]
    want = [exact(t) for t in (-4.0, -2.0, 0.0)]
    np.testing.assert_allclose(np.diff(got), np.diff(want), rtol=1e-6)

    t_star = minimize_scalar(lambda t: -exact(t), bounds=(-8, 1), method="bounded").x
    x, var = scatter_marginal_mode(fns, x0, y)  # from log s = 0 (s = 1, the prior scale)
    assert set(var) == {"drift_scatter_m"}
    # a start (it stops once a step gains < 0.1 in log density): near the marginal's
    # mode (measured: -2.90 against -2.83), far from where it began
    assert abs(x[0] - t_star) < 0.3
    assert abs(t_star) > 2.0
    # the other coordinates at their conditional mode there (exact: a linear Gaussian)
    s = np.exp(x[0])
    np.testing.assert_allclose(x[1:], s * y / (s**2 + 0.01), rtol=1e-6)
