"""Replicate-measurement agreement model of Carstensen, Simpson & Gurrin (2008), in NumPyro.

Paper 000 compared its heights with motion capture through this model (R's MethComp).
Each jump ``r`` of subject ``i`` is measured once by each method ``m``; the jump itself
is the "replicate", and it is *linked* across methods (both methods saw the same jump).

May import: numpy, jax (via bayesjump._jax), numpyro, bayesjump.errors.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import jax.numpy as jnp
import numpy as np
import numpyro
import numpyro.distributions as dist
from jax import random
from numpyro.infer import MCMC, NUTS, init_to_median
from scipy import stats

import bayesjump._jax  # noqa: F401  (x64 + compile cache before JAX is used)
from bayesjump.errors import FitError, InputError

#: sample-site names
BIAS, MU0, SD_MU, OMEGA, TAU, SIGMA = "bias", "mu0", "sd_subject", "omega", "tau", "sigma"


def replicate_model(subj_pair, subj_single, method_single, n_subjects, y_pair=None, y_single=None):
    """Carstensen et al. (2008) model on standardised data, jump effect marginalised.

    ``y[m, i, r] = alpha[m] + mu[i] + b[i, r] + a[i, m] + e[m, i, r]`` with
    ``alpha = (bias, 0)`` (method b is the reference), ``mu ~ N(mu0, sd_subject)``,
    ``b ~ N(0, omega)`` (linked replicate: the jump's own deviation, seen by both
    methods), ``a ~ N(0, tau)`` (method-by-subject interaction: a subject-specific
    bias), ``e ~ N(0, sigma[m])``. ``b`` is integrated out: a jump measured by both
    methods is bivariate normal with covariance ``omega^2``; a jump seen by one method
    only is normal with variance ``omega^2 + sigma[m]^2``.
    """
    bias = numpyro.sample(BIAS, dist.Normal(0.0, 1.0))
    mu0 = numpyro.sample(MU0, dist.Normal(0.0, 2.0))
    sd_mu = numpyro.sample(SD_MU, dist.HalfNormal(2.0))
    omega = numpyro.sample(OMEGA, dist.HalfNormal(1.0))
    tau = numpyro.sample(TAU, dist.HalfNormal(1.0))
    sigma = numpyro.sample(SIGMA, dist.HalfNormal(1.0).expand([2]).to_event(1))
    with numpyro.plate("subjects", n_subjects):
        z_mu = numpyro.sample("z_mu", dist.Normal(0.0, 1.0))
        z_a = numpyro.sample("z_a", dist.Normal(0.0, 1.0).expand([2]).to_event(1))
    mu = mu0 + sd_mu * z_mu
    alpha = jnp.stack([bias, 0.0])
    loc = alpha[None, :] + mu[:, None] + tau * z_a  # (subject, method)
    # Cholesky factor of [[w2 + s0^2, w2], [w2, w2 + s1^2]]
    w2 = omega**2
    l00 = jnp.sqrt(w2 + sigma[0] ** 2)
    l10 = w2 / l00
    l11 = jnp.sqrt(w2 + sigma[1] ** 2 - l10**2)
    tril = jnp.array([[l00, 0.0], [l10, l11]])
    with numpyro.plate("pairs", subj_pair.shape[0]):
        numpyro.sample(
            "y_pair", dist.MultivariateNormal(loc[subj_pair], scale_tril=tril), obs=y_pair
        )
    if subj_single.shape[0]:
        with numpyro.plate("singles", subj_single.shape[0]):
            numpyro.sample(
                "y_single",
                dist.Normal(
                    loc[subj_single, method_single], jnp.sqrt(w2 + sigma[method_single] ** 2)
                ),
                obs=y_single,
            )


@dataclass(frozen=True)
class ReplicateResult:
    """Posterior summaries (means and central intervals) in the data's units.

    ``sd_diff = sqrt(2 tau^2 + sigma_a^2 + sigma_b^2)`` is the SD of the difference of
    single measurements of one jump; the limits are ``bias -+ 1.96 sd_diff``.
    ``icc`` is the correlation of single measurements of the two methods,
    ``(s_subj^2 + omega^2) / sqrt(prod_m (s_subj^2 + omega^2 + tau^2 + sigma_m^2))``,
    the model's counterpart of ICC(3,1).
    """

    n_obs: int
    n_subjects: int
    n_jumps: int
    level: float
    bias: float
    bias_ci: tuple[float, float]
    loa_low: float
    loa_low_ci: tuple[float, float]
    loa_high: float
    loa_high_ci: tuple[float, float]
    sd_diff: float
    sd_diff_ci: tuple[float, float]
    icc: float
    icc_ci: tuple[float, float]
    tau: float
    sigma_a: float
    sigma_b: float
    omega: float
    sd_subject: float
    max_rhat: float
    n_divergent: int
    #: plain-words problems of the run (non-converged chains, divergences); empty = ok
    warnings: tuple[str, ...] = ()
    draws: dict = field(repr=False, default_factory=dict)

    def to_dict(self) -> dict:
        out = {}
        for key, value in self.__dict__.items():
            if key == "draws":
                continue
            out[key] = list(value) if isinstance(value, tuple) else value
        out["status"] = "warning" if self.warnings else "ok"
        return out


def _rhat(x):
    """Split-R-hat of draws shaped (chain, draw) (Gelman et al. BDA3, eq. 11.4)."""
    n = x.shape[1]
    if n < 4:
        return float("nan")
    half = n // 2
    s = np.concatenate([x[:, :half], x[:, half : 2 * half]], axis=0)
    nn = s.shape[1]
    w = s.var(axis=1, ddof=1).mean()
    b = nn * s.mean(axis=1).var(ddof=1)
    if w == 0:
        return float("nan")
    return float(np.sqrt(((nn - 1) / nn * w + b / nn) / w))


def fit_replicate(
    a,
    b,
    subject,
    *,
    seed: int = 0,
    num_warmup: int = 500,
    num_samples: int = 1000,
    num_chains: int = 2,
    level: float = 0.95,
    max_tree_depth: int = 10,
    progress_bar: bool = False,
) -> ReplicateResult:
    """Fit the replicate model by NUTS and summarise bias, limits of agreement and ICC.

    Parameters
    ----------
    a, b
        Measurements of each jump by the new method and the reference; NaN marks a
        measurement that is missing (the jump still informs the other method's terms).
    subject
        Subject label of each jump. Subjects may have different numbers of jumps.
    seed
        Seed of the JAX random key.
    level
        Level of the central posterior intervals.
    max_tree_depth
        NUTS tree depth limit (lower = faster, cruder on hard posteriors).

    Notes
    -----
    Model (Carstensen et al. 2008, eq. 3 with linked replicates), for method m,
    subject i, jump r::

        y_mir = alpha_m + mu_i + b_ir + a_mi + e_mir,
        b_ir ~ N(0, omega^2), a_mi ~ N(0, tau^2), e_mir ~ N(0, sigma_m^2)

    With two methods the two interaction variances are not separately identifiable, so
    one ``tau`` is shared (as MethComp does). Limits of agreement for single
    measurements: ``alpha_1 - alpha_2 -+ 1.96 sqrt(2 tau^2 + sigma_1^2 + sigma_2^2)``.
    The data are centred and scaled by their pooled mean and SD before the fit, so
    the priors (half-normal(1) on every SD) are weakly informative at any unit.

    References
    ----------
    Carstensen B, Simpson J, Gurrin LC (2008). Statistical models for assessing
    agreement in method comparison studies with replicate measurements. Int J
    Biostat 4(1): Article 16.
    """
    a = np.asarray(a, dtype=float)
    b = np.asarray(b, dtype=float)
    subject = np.asarray(subject)
    if not (a.shape == b.shape == subject.shape) or a.ndim != 1:
        msg = "a, b and subject need one value per jump each"
        raise InputError(msg)
    labels, subj_idx = np.unique(subject, return_inverse=True)
    n_subjects, n_jumps = len(labels), a.size
    both = np.isfinite(a) & np.isfinite(b)
    if both.sum() < 3 or n_subjects < 2:
        msg = (
            "the replicate model needs at least 3 jumps measured by both methods "
            f"and 2 subjects (got {int(both.sum())} and {n_subjects})"
        )
        raise InputError(msg)
    fa, fb = np.isfinite(a), np.isfinite(b)
    y_all = np.concatenate([a[fa], b[fb]])
    center, scale = float(np.mean(y_all)), float(np.std(y_all))
    if not scale > 0:
        msg = "all measurements are equal; agreement is undefined"
        raise InputError(msg)
    za, zb = (a - center) / scale, (b - center) / scale
    only_a, only_b = fa & ~fb, fb & ~fa
    y_pair = np.column_stack([za[both], zb[both]])
    y_single = np.concatenate([za[only_a], zb[only_b]])
    subj_single = np.concatenate([subj_idx[only_a], subj_idx[only_b]])
    method_single = np.concatenate([np.zeros(only_a.sum(), int), np.ones(only_b.sum(), int)])

    kernel = NUTS(
        replicate_model,
        init_strategy=init_to_median,
        target_accept_prob=0.9,
        max_tree_depth=max_tree_depth,
    )
    mcmc = MCMC(
        kernel,
        num_warmup=num_warmup,
        num_samples=num_samples,
        num_chains=num_chains,
        chain_method="sequential",
        progress_bar=progress_bar,
    )
    try:
        mcmc.run(
            random.PRNGKey(seed),
            jnp.asarray(subj_idx[both]),
            jnp.asarray(subj_single),
            jnp.asarray(method_single),
            n_subjects,
            y_pair=jnp.asarray(y_pair),
            y_single=jnp.asarray(y_single),
            extra_fields=("diverging",),
        )
    except (RuntimeError, ValueError) as exc:  # pragma: no cover - numerical failure
        msg = f"the replicate model could not be sampled ({exc}); check the inputs"
        raise FitError(msg) from exc
    post = {k: np.asarray(v) for k, v in mcmc.get_samples(group_by_chain=True).items()}
    n_div = int(np.asarray(mcmc.get_extra_fields()["diverging"]).sum())

    bias = post[BIAS] * scale
    tau = post[TAU] * scale
    sig = post[SIGMA] * scale
    omega = post[OMEGA] * scale
    sd_mu = post[SD_MU] * scale
    sd_diff = np.sqrt(2 * tau**2 + sig[..., 0] ** 2 + sig[..., 1] ** 2)
    z = float(stats.norm.ppf((1 + level) / 2))
    lo, hi = bias - z * sd_diff, bias + z * sd_diff
    shared = sd_mu**2 + omega**2
    icc = shared / np.sqrt(
        (shared + tau**2 + sig[..., 0] ** 2) * (shared + tau**2 + sig[..., 1] ** 2)
    )
    q = [(1 - level) / 2 * 100, (1 + level) / 2 * 100]

    def s(x):
        return float(np.mean(x)), tuple(float(v) for v in np.percentile(x, q))

    rhats = [
        _rhat(post[k].reshape(post[k].shape[0], post[k].shape[1], -1)[..., j])
        for k in (BIAS, TAU, SIGMA, OMEGA, SD_MU)
        for j in range(int(np.prod(post[k].shape[2:])) or 1)
    ]
    max_rhat = float(np.nanmax(rhats)) if num_chains > 1 else float("nan")
    warns = []
    if np.isfinite(max_rhat) and max_rhat > 1.05:
        warns.append(
            f"the chains disagree (R-hat {max_rhat:.2f} > 1.05): these numbers are not "
            "reliable; a reference that repeats the same value for a subject's jumps, or "
            "too few subjects, leaves variance components unidentified"
        )
    if n_div > 0:
        warns.append(
            f"{n_div} divergent transitions: the posterior has regions the sampler could "
            "not explore; treat the intervals with caution"
        )
    draws = {
        "bias": bias.ravel(),
        "loa_low": lo.ravel(),
        "loa_high": hi.ravel(),
        "sd_diff": sd_diff.ravel(),
        "icc": icc.ravel(),
    }
    return ReplicateResult(
        n_obs=int(fa.sum() + fb.sum()),
        n_subjects=n_subjects,
        n_jumps=n_jumps,
        level=level,
        bias=s(bias)[0],
        bias_ci=s(bias)[1],
        loa_low=s(lo)[0],
        loa_low_ci=s(lo)[1],
        loa_high=s(hi)[0],
        loa_high_ci=s(hi)[1],
        sd_diff=s(sd_diff)[0],
        sd_diff_ci=s(sd_diff)[1],
        icc=s(icc)[0],
        icc_ci=s(icc)[1],
        tau=float(np.mean(tau)),
        sigma_a=float(np.mean(sig[..., 0])),
        sigma_b=float(np.mean(sig[..., 1])),
        omega=float(np.mean(omega)),
        sd_subject=float(np.mean(sd_mu)),
        max_rhat=max_rhat,
        n_divergent=n_div,
        warnings=tuple(warns),
        draws=draws,
    )
