"""The inference runners: NUTS, MAP + Laplace and SVI, all with one shape.

``run_nuts / run_map / run_svi(model, data, *, key, config) -> FitResult``: the posterior
as an ArviZ DataTree (groups posterior, sample_stats, log_likelihood per jump,
observed_data), convergence diagnostics and a status with plain-words warnings
(:mod:`~bayesjump.bayes.result`). Where the work happens: the MAP and its Laplace
approximation in :mod:`~bayesjump.bayes.laplace`, NUTS's start in
:mod:`~bayesjump.bayes._nuts_start`, the compiled potential in
:mod:`~bayesjump.bayes._potential`, the chains' devices in :mod:`~bayesjump.bayes._devices`.

Layering: numpyro, optimistix, arviz; ``bayesjump.bayes`` only.
"""

from __future__ import annotations

import contextlib
import dataclasses
import time
import warnings

import jax
import jax.numpy as jnp
import numpy as np
import numpyro
from numpyro.infer import MCMC, NUTS, SVI, Trace_ELBO, init_to_value
from numpyro.infer.autoguide import AutoNormal

from bayesjump.bayes._devices import Ticker, chain_method
from bayesjump.bayes._nuts_start import nuts_start
from bayesjump.bayes._potential import (
    constrain_draws,
    flat_model,
    potential_functions,
    tree_shapes,
    unpad_sites,
)
from bayesjump.bayes.config import InferenceConfig
from bayesjump.bayes.data import StudyData, pad_study
from bayesjump.bayes.laplace import drifts_pinned, find_mode, laplace
from bayesjump.bayes.model import BayesModel
from bayesjump.bayes.result import SKIP_SITES, Diagnostics, FitResult, fit_result
from bayesjump.errors import FitError

__all__ = [
    "SVI_PARETO_K_MAX",
    "BayesModel",
    "Diagnostics",
    "FitResult",
    "InferenceConfig",
    "run_map",
    "run_nuts",
    "run_svi",
    "svi_pareto_k",
]


def run_nuts(
    model: BayesModel, data: StudyData, *, key, config: InferenceConfig | None = None
) -> FitResult:
    """Sample the posterior with NUTS, every chain started from the Laplace approximation.

    ``config.nuts_init="map"`` (default): the MAP (:func:`run_map`'s optimiser) finds the
    mode, the chains start at independent draws of the Laplace approximation there (in
    the sampler's coordinates), and its variances are the first inverse mass matrix, so
    warm-up does not begin with 1023-step trajectories far from the posterior (66 jumps,
    1 chain x (200 + 200): 223 s from the classic start, ~80 s from the MAP, mostly the
    first warm-up window). ``"classic"``: the classic fits jittered by 0.05 in the
    unconstrained space. Either way the starts differ, so R-hat can see chains that did
    not mix.
    """
    cfg = config or InferenceConfig()
    t0 = time.perf_counter()
    model = dataclasses.replace(model, for_sampling=cfg.drift_coordinates != "noncentred")
    k_init, k_jit, k_run = jax.random.split(key, 3)
    fit_data = pad_study(data) if cfg.pad_jumps else data  # what the sampler sees
    start_note = ""
    start = None
    if cfg.nuts_init == "map":
        try:
            start = nuts_start(model, fit_data, cfg, key=k_init)
        except (FitError, np.linalg.LinAlgError) as exc:
            start_note = f"MAP start not used ({exc}): the chains started at the classic fits"
    # The sampler moves one flat vector (the model's unconstrained sites, ravelled in
    # the order NumPyro itself uses): its tree-building loop then updates one array per
    # leapfrog step instead of one per site (66 jumps, 20 sites: 0.72 instead of 1.13 ms
    # per step, a gradient being 0.50 ms; benchmarks/bench_fit.py).
    if start is not None:
        model, fns, starts, inv_mass = start.model, start.fns, start.starts, start.inverse_mass
    else:
        inv_mass = None
        flat0, fns = potential_functions(model, fit_data, cfg)  # at the classic fits
        eps = jax.random.normal(k_jit, (cfg.num_chains, flat0.size))
        starts = np.asarray(flat0)[None, :] + 0.05 * np.asarray(eps)
    # The sampler's coordinates are standardised by the start's SDs: NumPyro shrinks its
    # mass-matrix estimates towards 1e-3 (absolute), which swamped the variance of
    # coordinates of posterior SD ~1e-3 (a jump's drift relative to its distance, var
    # ~2e-6: adapted inverse mass 5e-5, 30x too large; 8 jumps, centred drifts).
    if inv_mass is not None and not cfg.dense_mass:
        shift = jnp.asarray(np.mean(starts, axis=0))
        scale = jnp.sqrt(inv_mass)
        starts = (np.asarray(starts) - np.asarray(shift)) / np.asarray(scale)
        inv_mass = None  # unit variances in the standardised coordinates: the default
    else:
        shift = scale = None
    flat_init = jnp.asarray(starts[0] if cfg.num_chains == 1 else starts)
    kernel = NUTS(
        flat_model(fns.potential, starts.shape[1]),
        target_accept_prob=cfg.target_accept,
        max_tree_depth=cfg.max_tree_depth,
        dense_mass=cfg.dense_mass,
        inverse_mass_matrix=inv_mass,
    )
    method, method_name = chain_method(cfg)
    t_start = time.perf_counter() - t0
    t_sample = time.perf_counter()
    # NumPyro draws no progress bar for grouped chains: say what runs, and for how long
    ticker = (
        Ticker(f"NUTS {cfg.num_chains} x ({cfg.num_warmup} + {cfg.num_samples}), {method_name}")
        if cfg.progress_bar and callable(method)
        else contextlib.nullcontext()
    )
    with warnings.catch_warnings(), ticker:
        # numpyro warns when chains outnumber devices; we chose the method on purpose
        warnings.simplefilter("ignore", UserWarning)
        mcmc = MCMC(
            kernel,
            num_warmup=cfg.num_warmup,
            num_samples=cfg.num_samples,
            num_chains=cfg.num_chains,
            chain_method=method,
            progress_bar=cfg.progress_bar,
            # the data (and the standardisation) are arguments of the compiled sampler,
            # not constants in it: a new study of the same shape reuses the compile cache
            jit_model_args=True,
        )
        mcmc.run(
            k_run,
            fit_data,
            shift,
            scale,
            init_params={"x": flat_init},
            extra_fields=("diverging", "num_steps"),
        )
        x = jax.block_until_ready(mcmc.get_samples(group_by_chain=True)["x"])
    t_sample = time.perf_counter() - t_sample
    extra = mcmc.get_extra_fields(group_by_chain=True)
    div, n_steps = np.asarray(extra["diverging"]), np.asarray(extra["num_steps"])
    if scale is not None:
        x = shift + scale * x
    samples = unpad_sites(constrain_draws(fns.constrain, x, fit_data), fit_data, axis=2)
    res = fit_result(
        "nuts",
        samples,
        data,
        model,
        t0=t0,
        n_divergent=int(div.sum()),
        sample_stats={"diverging": div},
        extra={
            "chain_method": method_name,
            "nuts_init": "map" if start is not None else "classic",
            "nuts_start_note": start_note,
            "drift_centred": model.for_sampling,
            "mean_leapfrog_steps": float(np.mean(n_steps)),
            # the start (MAP, Laplace), the sampler (compiling it included), the rest
            # (constrained draws, per-jump log-likelihood, ArviZ tree, diagnostics)
            "start_s": t_start,
            "sampling_s": t_sample,
        },
    )
    res.extra["output_s"] = res.runtime_s - t_start - t_sample
    return res


def run_map(
    model: BayesModel, data: StudyData, *, key, config: InferenceConfig | None = None
) -> FitResult:
    """Posterior mode by BFGS with a Laplace approximation for intervals.

    Notes
    -----
    The mode :math:`\\hat z` of the log posterior in the unconstrained space and the
    Hessian :math:`H` of the potential there give :math:`z \\sim N(\\hat z, H^{-1})`;
    ``laplace_draws`` draws of it are mapped to the constrained space, so intervals of
    derived quantities (heights) follow the transform.
    """
    cfg = config or InferenceConfig()
    t0 = time.perf_counter()
    k_draw = jax.random.split(key)[1]  # the second of two (a seed keeps its draws)
    spec = model.spec
    # Centred drifts (the sampler's coordinates) when the data pin every drift down:
    # BFGS then needs ~40 % fewer steps (66 jumps: 808 instead of 1300). The mode of a
    # study without drift is the centred funnel's neck; "auto" sees that in the Laplace
    # draws and starts again non-centred.
    centred = spec.drift and spec.pool_drift and cfg.drift_coordinates != "noncentred"
    model = dataclasses.replace(model, for_sampling=centred)
    fit_data = pad_study(data) if cfg.pad_jumps else data  # what the optimiser sees
    lap = laplace(model, fit_data, cfg, key=k_draw, n_draws=cfg.laplace_draws)
    steps = lap.steps
    msgs = []
    if centred and cfg.drift_coordinates == "auto":
        clean = lap.converged and lap.evals.min() > 0 and lap.ok.mean() >= 0.9
        if not (clean and drifts_pinned(lap, data)):
            model = dataclasses.replace(model, for_sampling=False)
            lap = laplace(model, fit_data, cfg, key=k_draw, n_draws=cfg.laplace_draws)
            steps += lap.steps
            # The non-centred joint mode puts the drift scatter near its prior scale, and
            # the subject means then trade off against every jump's offset: a ridge the
            # Gaussian follows linearly while drift = mean + scatter * offset is not
            # linear. 8 simulated jumps without drift (sizes tracked): height intervals
            # 3.4x as wide as NUTS's (experiments/calibration/map_vs_nuts.py).
            msgs.append(
                "the jumps' drifts do not scatter beyond their own uncertainty (e.g. no "
                "drift at all); there the MAP's Laplace intervals come out several times "
                "too wide (the drift scatter stays at its prior): use --method nuts for "
                "the intervals"
            )
    if not lap.converged:
        msgs.append(
            "the optimiser stopped before converging: the mode (and the intervals) may be off; "
            "try --method nuts"
        )
    if not lap.finite or lap.evals.min() <= 0:
        msgs.append(
            "the posterior is not locally Gaussian at the mode (Hessian not positive "
            "definite): Laplace intervals are unreliable; use --method nuts"
        )
    ok, samples = lap.ok, lap.samples
    if not ok.all():
        if ok.mean() < 0.9:
            msgs.append(
                f"{(~ok).sum()} of {ok.size} Laplace draws were not finite (a flat direction "
                "in the posterior): the intervals are rough; use --method nuts"
            )
        if not ok.any():
            raise FitError("no finite Laplace draw: the posterior is too flat; use nuts")
        samples = {k: v[:, ok] for k, v in samples.items()}
    if not all(np.all(np.isfinite(v)) for v in lap.at_mode.values()):
        raise FitError(
            "the optimiser ran off to infinity (data without any noise, or a jump the model "
            "cannot describe); use --method nuts or check the flagged jumps"
        )
    return fit_result(
        "map",
        samples,
        data,
        model,
        t0=t0,
        warnings=msgs,
        extra={
            "mode_steps": steps,
            "mode": lap.at_mode,
            "drift_centred": model.for_sampling,
        },
    )


def run_svi(
    model: BayesModel, data: StudyData, *, key, config: InferenceConfig | None = None
) -> FitResult:
    """Mean-field variational approximation (AutoNormal), started at the posterior mode.

    The guide's means start at the mode (:func:`~bayesjump.bayes.laplace.find_mode`, the
    MAP's optimiser, in the model's own coordinates; the classic fits where it does not
    converge) with a small initial scale, and Adam runs ``svi_steps`` steps; quick, but
    mean-field intervals ignore posterior correlations and are usually too narrow:
    prefer NUTS for reporting. The draws are checked (:func:`svi_pareto_k`); a fit that
    fails the check says so in its warnings, and its heights are flagged
    (:func:`bayesjump.bayes.study.fit_flags`). On the forward-travel studies below every
    SVI fit failed it (k 5-10).

    Started at the classic fits, 4000 Adam steps left heights near the classic ones:
    1-2 cm off, inside 1 cm intervals, for subjects landing 11-15 cm nearer or farther
    than at take-off (``tests/bayes/test_forward_travel.py``).
    """
    cfg = config or InferenceConfig()
    t0 = time.perf_counter()
    k_fit, k_draw = jax.random.split(key)
    init = model.init_values(data)
    mode = find_mode(model, data, cfg)
    if mode.converged and np.all(np.isfinite(np.asarray(mode.x))):
        at = constrain_draws(mode.fns.constrain, np.asarray(mode.x)[None, None], data)
        init = {k: jnp.asarray(at[k][0, 0], dtype=float) if k in at else v for k, v in init.items()}
    guide = AutoNormal(model, init_loc_fn=init_to_value(values=init), init_scale=0.01)
    svi = SVI(model, guide, numpyro.optim.Adam(cfg.svi_learning_rate), Trace_ELBO())
    res = svi.run(k_fit, cfg.svi_steps, data, progress_bar=cfg.progress_bar)
    losses = np.asarray(res.losses)
    msgs = []
    if not np.isfinite(losses[-1]):
        raise FitError("variational fit diverged (loss is not finite); use --method nuts")
    tail = losses[-max(10, len(losses) // 10) :]
    if np.std(tail) > 0.05 * max(1.0, abs(np.mean(tail))):
        msgs.append("the variational loss was still moving at the end: run more steps")
    post = guide.sample_posterior(k_draw, res.params, sample_shape=(cfg.laplace_draws,))
    k_hat = svi_pareto_k(model, guide, res.params, post, data)
    if not k_hat <= SVI_PARETO_K_MAX:
        msgs.append(
            f"the variational approximation fails its check (PSIS k {k_hat:.2f} > "
            f"{SVI_PARETO_K_MAX}): its intervals may be too narrow; use --method map or nuts"
        )
    # deterministic sites through the model
    pred = numpyro.infer.Predictive(model, posterior_samples=post, return_sites=None)
    full = pred(k_draw, data)
    samples = {k: np.asarray(v)[None] for k, v in {**full, **post}.items() if k not in SKIP_SITES}
    return fit_result(
        "svi",
        samples,
        data,
        model,
        t0=t0,
        warnings=msgs,
        extra={"final_loss": float(losses[-1]), "pareto_k": k_hat},
    )


_LOG_RATIOS: dict = {}


def _log_ratios(model, guide, params, data):
    """The compiled ``(draws, params, data) -> log p - log q`` of :func:`svi_pareto_k`,
    one per model, guide kind and shapes: the guide's parameters and the study are its
    arguments, so a second SVI fit of the same shape does not compile it again (a guide
    of the same kind on the same shapes samples the same sites)."""
    from numpyro.handlers import substitute
    from numpyro.infer.util import log_density

    key = (model, type(guide), tree_shapes(params), tree_shapes(data))
    if key not in _LOG_RATIOS:

        def log_ratio(values, p, d):
            lp, _ = log_density(model, (d,), {}, values)
            lq, _ = log_density(substitute(guide, data=p), (d,), {}, values)
            return lp - lq

        if len(_LOG_RATIOS) >= 8:
            _LOG_RATIOS.clear()
        _LOG_RATIOS[key] = jax.jit(jax.vmap(log_ratio, in_axes=(0, None, None)))
    return _LOG_RATIOS[key]


SVI_PARETO_K_MAX = 0.7
"""Largest Pareto k of the variational fit's importance ratios at which its draws are
trusted (Yao, Vehtari, Simpson and Gelman 2018; Vehtari et al. 2024: above 0.7 the
importance ratios' variance is infinite for practical purposes)."""


def svi_pareto_k(model, guide, params, draws: dict, data: StudyData) -> float:
    """Pareto k of the log importance ratios :math:`\\log p(y, \\theta) - \\log q(\\theta)`
    over the guide's draws: the check of a variational approximation of Yao et al.
    (2018), "Yes, but did it work?: evaluating variational inference" (ICML). Small k
    (<= 0.7) says the guide covers the posterior well enough for its draws (and their
    intervals) to be used; large k says it does not: a mean-field guide typically
    misses correlations between the camera terms and the heights. NaN when the ratios
    cannot be computed (e.g. infinite densities)."""
    from arviz_stats.base import array_stats

    lw = np.asarray(_log_ratios(model, guide, params, data)(draws, params, data), dtype=float)
    if lw.size < 10 or not np.all(np.isfinite(lw)):
        return float("nan")
    if np.ptp(lw) == 0.0:  # the guide is the posterior: equal weights
        return float("-inf")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        _, k = array_stats.psislw(lw - lw.max())
    return float(np.asarray(k))
