"""The variational check of SVI fits (Yao et al. 2018): Pareto k of p/q.

Independent truth: for a Gaussian target the mean-field guide is exact when the
coordinates are independent (equal importance ratios up to the fit's error: k small),
and too narrow when they are strongly correlated: the posterior's conditional SD is
``sqrt(1 - rho^2)`` of its marginal SD, so q's variance is 0.1 of p's along the ridge for
rho = 0.995 and the ratios p/q are heavy-tailed (k far above 0.7).
"""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np
import numpyro
import numpyro.distributions as dist
import pytest
from numpyro.infer import SVI, Trace_ELBO
from numpyro.infer.autoguide import AutoNormal

from bayesjump.bayes.infer import SVI_PARETO_K_MAX, svi_pareto_k


def _gauss(rho):
    cov = jnp.array([[1.0, rho], [rho, 1.0]])

    def model(data):
        del data
        numpyro.sample("x", dist.MultivariateNormal(jnp.zeros(2), cov))

    return model


@pytest.mark.parametrize(("rho", "ok"), [(0.0, True), (0.995, False)])
def test_pareto_k_tells_a_good_guide_from_a_narrow_one(rho, ok):
    model = _gauss(rho)
    guide = AutoNormal(model)
    svi = SVI(model, guide, numpyro.optim.Adam(0.05), Trace_ELBO())
    res = svi.run(jax.random.key(0), 3000, None, progress_bar=False)
    draws = guide.sample_posterior(jax.random.key(1), res.params, sample_shape=(1000,))
    sd = np.asarray(draws["x"]).std(axis=0)
    # the mean-field SD is the conditional SD sqrt(1 - rho^2), not the marginal 1
    np.testing.assert_allclose(sd, np.sqrt(1 - rho**2), rtol=0.15)
    k = svi_pareto_k(model, guide, res.params, draws, None)
    assert (k <= SVI_PARETO_K_MAX) is ok, k


def test_pareto_k_compiles_once_for_fits_of_one_shape():
    """A second guide of the same model and shapes reuses the compiled log ratios
    (they took a compilation at every SVI fit)."""
    from bayesjump.bayes.infer import _log_ratios

    model = _gauss(0.0)
    ks, fns = [], []
    for seed in (0, 1):
        guide = AutoNormal(model)
        svi = SVI(model, guide, numpyro.optim.Adam(0.05), Trace_ELBO())
        res = svi.run(jax.random.key(seed), 2000, None, progress_bar=False)
        draws = guide.sample_posterior(jax.random.key(seed + 1), res.params, sample_shape=(500,))
        ks.append(svi_pareto_k(model, guide, res.params, draws, None))
        fns.append(_log_ratios(model, guide, res.params, None))
    assert all(k <= SVI_PARETO_K_MAX for k in ks), ks
    assert fns[0] is fns[1] and fns[0]._cache_size() == 1
