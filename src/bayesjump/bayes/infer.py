"""Inference runners: NUTS, SVI and MAP + Laplace, all with one shape.

``run_nuts / run_svi / run_map(model, data, *, key, config) -> FitResult``: the posterior
as an ArviZ DataTree (groups posterior, sample_stats, log_likelihood per jump,
observed_data), convergence diagnostics and a status with plain-words warnings.

Layering: numpyro, optimistix, arviz; ``bayesjump.bayes`` only.
"""

from __future__ import annotations

import contextlib
import dataclasses
import math
import threading
import time
import warnings
from dataclasses import dataclass, field

import arviz as az
import jax
import jax.numpy as jnp
import numpy as np
import numpyro
import optimistix as optx
from numpyro.distributions import constraints
from numpyro.distributions.transforms import biject_to
from numpyro.infer import MCMC, NUTS, SVI, Trace_ELBO, init_to_value
from numpyro.infer.autoguide import AutoNormal
from numpyro.infer.util import initialize_model, log_likelihood

from bayesjump._jax import usable_cores
from bayesjump.bayes.data import StudyData
from bayesjump.bayes.model import (
    SITE_DIMS,
    jump_model,
    noise_coordinates,
    octave_gain,
    shares_marker,
)
from bayesjump.bayes.spec import ModelSpec
from bayesjump.errors import FitError

__all__ = [
    "BayesModel",
    "Diagnostics",
    "FitResult",
    "InferenceConfig",
    "run_map",
    "run_nuts",
    "run_svi",
]

RHAT_MAX = 1.01
CHAIN_METHODS = ("auto", "cores", "sequential", "parallel", "vectorized")
ESS_MIN = 400.0


@dataclass(frozen=True)
class InferenceConfig:
    """Settings of the runners (defaults: 4 chains x 1000 + 1000 NUTS draws).

    ``chain_method`` "auto" is "cores" on CPU: the chains in equal groups, one group per
    core at once (``bayesjump._jax`` gives XLA one CPU device per usable core; see
    :func:`_grouped_over_devices` and ``benchmarks/bench_fit.py``), and on accelerators
    parallel when there is a device per chain, vectorised otherwise. "sequential" runs
    one chain after the other; "parallel" needs a device per chain (else vectorised).
    """

    num_warmup: int = 1000
    num_samples: int = 1000
    num_chains: int = 4
    chain_method: str = "auto"
    target_accept: float = 0.9
    max_tree_depth: int = 10
    dense_mass: bool = False
    svi_steps: int = 4000
    svi_learning_rate: float = 0.005
    map_max_steps: int = 2000
    map_rtol: float = 1e-7
    nuts_init: str = "map"
    drift_coordinates: str = "auto"
    laplace_draws: int = 1000
    progress_bar: bool = False

    def __post_init__(self) -> None:
        if self.chain_method not in CHAIN_METHODS:
            raise FitError(
                f"chain_method must be {'/'.join(CHAIN_METHODS)}, got {self.chain_method!r}"
            )
        if self.drift_coordinates not in ("auto", "centred", "noncentred"):
            raise FitError(
                f"drift_coordinates must be auto/centred/noncentred, got {self.drift_coordinates!r}"
            )
        if self.nuts_init not in ("map", "classic"):
            raise FitError(f"nuts_init must be map/classic, got {self.nuts_init!r}")
        for name in ("num_warmup", "num_samples", "num_chains", "svi_steps", "laplace_draws"):
            if int(getattr(self, name)) < 1:
                raise FitError(f"{name} must be at least 1, got {getattr(self, name)!r}")


@dataclass(frozen=True)
class BayesModel:
    """A model spec bound to the NumPyro model function.

    ``for_sampling`` picks the coordinates NUTS moves in (see
    :func:`~bayesjump.bayes.model.jump_model`); ``run_nuts`` sets it.
    """

    spec: ModelSpec
    for_sampling: bool = False

    @property
    def name(self) -> str:
        return self.spec.name

    def __call__(self, data: StudyData, *, observed: bool = True) -> None:
        jump_model(data, self.spec, observed=observed, for_sampling=self.for_sampling)

    def init_values(self, data: StudyData) -> dict[str, jax.Array]:
        """Starting point from the classic fits (constrained values of the sample sites)."""
        spec = self.spec
        C, J = data.n_trials, data.n_jumps
        jt = data.jump_trial
        log_s = np.log(data.init_scale_px_per_m)
        v: dict[str, np.ndarray] = {
            "focal_z": np.zeros(C),
            "apex_time_z": np.zeros(J),
            "apex_row_z": np.zeros(J),
        }
        if spec.pool_standing:
            # every jump's standing offset from its trial's mean classic row, in metres
            r_c = data.trial_standing_row_px
            v["standing_row_trial_z"] = np.zeros(C)
            v["standing_scatter_m"] = np.asarray(0.002)
            dev_m = (r_c[jt] - data.init_standing_row_px) / data.init_scale_px_per_m
            v["standing_z"] = np.clip(dev_m / 0.002, -3, 3)
        else:
            v["standing_row_z"] = np.zeros(J)
        if spec.pool_distance:
            ls_c = data.trial_log_scale
            if shares_marker(spec, data):
                v["marker_side_z"] = np.asarray(0.0)
            else:
                v["log_scale_mean_z"] = np.zeros(C)
            v["distance_scatter_rel"] = np.asarray(0.01)
            v["distance_z"] = np.clip((ls_c[jt] - log_s) / 0.01, -3, 3)
        else:
            v["log_scale_z"] = np.zeros(J)
        if spec.pitch:
            v["pitch_deg"] = np.zeros(C)
        if spec.drift:
            v["takeoff_offset_m"] = np.full(C, 0.04)
        if spec.drift and spec.pool_drift:
            v["drift_mean_m"] = np.zeros(data.n_subjects)
            v["drift_scatter_m"] = np.asarray(0.03)
            v["drift_rel" if self.for_sampling else "drift_z"] = np.zeros(J)
        elif spec.drift:
            v["drift_m"] = np.zeros(J)
        v["noise_px"] = np.array([np.median(data.init_noise_px[jt == c]) for c in range(C)])
        if spec.correlation == "ar1":
            v["noise_tau_s"] = np.full(C, 0.01)
        elif spec.correlation == "matern32":
            v["noise_length_s"] = np.full(C, 0.05)
            v["noise_white_px"] = 0.5 * v["noise_px"]
            if spec.octaves > 1:
                v["noise_octave_ratio"] = np.full(C, 0.5)
            # a start of the same RMS derivative as one octave of that SD and length
            r = v.get("noise_octave_ratio", 0.0)
            sigma = v.pop("noise_px") / np.asarray(octave_gain(r, spec.octaves))
            v.update(noise_coordinates(sigma, v["noise_length_s"], r, octaves=spec.octaves))
            if spec.octaves > 1:  # the length is derived from the coordinates
                del v["noise_length_s"]
        if spec.size_channel and data.has_size:
            # the marker's standing size in px, relative to the trial's mean (the model)
            v["marker_size_z"] = np.zeros(C)
            v["size_noise_px"] = np.full(C, 0.5)
        # jnp, not numpy: the values are substituted into traced code
        return {k: jnp.asarray(x, dtype=float) for k, x in v.items()}


@dataclass(frozen=True)
class Diagnostics:
    """Convergence figures of one run (NaN where a method has none)."""

    max_rhat: float = math.nan
    min_ess_bulk: float = math.nan
    min_ess_tail: float = math.nan
    n_divergent: int = 0
    n_chains: int = 0
    n_draws: int = 0
    converged: bool = True


@dataclass(frozen=True, eq=False)
class FitResult:
    """What every runner returns.

    Attributes
    ----------
    method
        "nuts", "svi" or "map".
    tree
        ArviZ DataTree: posterior (chain, draw, ...), sample_stats, log_likelihood
        (``rows``: per-jump log-likelihood), observed_data.
    diagnostics
        R-hat, ESS, divergences.
    status
        "ok" or "warning" (see ``warnings``).
    warnings
        Plain-words problems of this run.
    runtime_s
        Wall time, compilation included.
    """

    method: str
    tree: object
    diagnostics: Diagnostics
    status: str
    data: StudyData
    spec: ModelSpec
    warnings: tuple[str, ...] = ()
    runtime_s: float = math.nan
    extra: dict = field(default_factory=dict)

    def draws(self, name: str) -> np.ndarray:
        """Posterior draws of one variable, chains stacked: shape (draw, ...)."""
        arr = np.asarray(self.tree["posterior"][name].values)
        return arr.reshape((-1, *arr.shape[2:]))


# -- helpers --------------------------------------------------------------------------
def _coords(data: StudyData) -> dict[str, list]:
    return {
        "jump": [f"{j.subject}/{j.trial}/{j.jump}" for j in data.jumps],
        "trial": [f"{t.subject}/{t.trial}" for t in data.trials],
        "subject": list(data.subjects),
    }


_SKIP = {"innovation", "rows", "size"}


def _to_tree(
    samples: dict[str, np.ndarray],
    data: StudyData,
    model: BayesModel,
    *,
    sample_stats: dict | None = None,
) -> object:
    """DataTree from (chain, draw, ...) samples; adds the per-jump log-likelihood."""
    post = {k: np.asarray(v) for k, v in samples.items() if k not in _SKIP}
    ll = _jump_log_lik(model, data, {k: np.asarray(v) for k, v in samples.items()})
    dims = {k: v for k, v in SITE_DIMS.items() if k in post}
    dims["rows"] = ["jump"]
    groups = {"posterior": post, "log_likelihood": {"rows": ll}}
    if sample_stats:
        groups["sample_stats"] = sample_stats
    tree = az.from_dict(groups, dims=dims, coords=_coords(data))
    obs = {
        "rows": (("jump", "frame"), np.where(data.mask, data.y_px, np.nan)),
        "t_rel_s": (("jump", "frame"), np.where(data.mask, data.t_rel_s, np.nan)),
    }
    import xarray as xr

    tree["observed_data"] = xr.Dataset(obs, coords={"jump": _coords(data)["jump"]})
    return tree


_LOG_LIK_FUNCTIONS: dict = {}


def _jump_log_lik(model: BayesModel, data: StudyData, samples: dict) -> np.ndarray:
    """Log-likelihood of each jump's rows (summed over frames): (chain, draw, jump)."""
    chains, draws = next(iter(samples.values())).shape[:2]
    flat = {k: v.reshape((chains * draws, *v.shape[2:])) for k, v in samples.items()}
    sig = (repr(model.spec), model.for_sampling, jax.tree_util.tree_structure(data))
    fn = _LOG_LIK_FUNCTIONS.get(sig)
    if fn is None:  # one compiled function per model and study shape, reused
        fn = jax.jit(lambda s, d: log_likelihood(model, s, d, batch_ndims=1)["rows"].sum(-1))
        _LOG_LIK_FUNCTIONS.clear()
        _LOG_LIK_FUNCTIONS[sig] = fn
    out = []
    n = chains * draws
    step = 250
    for i in range(0, n, step):
        chunk = {k: v[i : i + step] for k, v in flat.items()}
        m = next(iter(chunk.values())).shape[0]
        if m < step:  # pad to one compiled shape
            chunk = {
                k: np.concatenate([v, np.repeat(v[-1:], step - m, 0)]) for k, v in chunk.items()
            }
        out.append(np.asarray(fn(chunk, data))[:m])
    return np.concatenate(out).reshape(chains, draws, -1)


def _diagnose(tree, *, n_divergent: int, n_chains: int, n_draws: int) -> tuple[Diagnostics, list]:
    var_names = [v for v in tree["posterior"].data_vars if v != "standing_row_px"]
    msgs: list[str] = []
    if n_chains > 1:
        rhat = az.rhat(tree, var_names=var_names)
        max_rhat = float(max(float(np.nanmax(rhat[v].values)) for v in rhat.data_vars))
    else:
        max_rhat = math.nan
    ess_b = az.ess(tree, var_names=var_names, method="bulk")
    ess_t = az.ess(tree, var_names=var_names, method="tail")
    min_b = float(min(float(np.nanmin(ess_b[v].values)) for v in ess_b.data_vars))
    min_t = float(min(float(np.nanmin(ess_t[v].values)) for v in ess_t.data_vars))
    if n_divergent:
        msgs.append(
            f"{n_divergent} divergent transitions: the sampler could not explore part of the "
            "posterior, so intervals may be too narrow; refit with a higher target_accept or "
            "check the flagged jumps"
        )
    if math.isfinite(max_rhat) and max_rhat > RHAT_MAX:
        msgs.append(
            f"chains disagree (largest R-hat {max_rhat:.3f} > {RHAT_MAX}): the result is not "
            "reliable; run longer (more warm-up and draws)"
        )
    if min_b < ESS_MIN or min_t < ESS_MIN:
        msgs.append(
            f"few effective draws (bulk ESS {min_b:.0f}, tail ESS {min_t:.0f}, want >= "
            f"{ESS_MIN:.0f}): interval ends are noisy; run more draws"
        )
    diag = Diagnostics(
        max_rhat=max_rhat,
        min_ess_bulk=min_b,
        min_ess_tail=min_t,
        n_divergent=int(n_divergent),
        n_chains=n_chains,
        n_draws=n_draws,
        converged=not msgs,
    )
    return diag, msgs


def _chain_method(config: InferenceConfig):
    """NumPyro's ``chain_method`` for ``config``, and its name for the run's report."""
    n, method = config.num_chains, config.chain_method
    if method == "auto":
        if n == 1:
            return "sequential", "sequential"
        if jax.default_backend() == "cpu":
            method = "cores"
        else:
            method = "parallel" if jax.local_device_count() >= n else "vectorized"
    if method == "cores":
        groups = _chain_groups(n)
        if groups == 1:
            return "sequential", "sequential"
        return _grouped_over_devices(groups), f"cores ({groups} at a time)"
    if method == "parallel" and jax.local_device_count() < n:
        return "vectorized", "vectorized"
    return method, method


def _chain_groups(num_chains: int) -> int:
    """How many groups of chains run at once on CPU: the largest divisor of the chain
    count that neither the CPU devices (``bayesjump._jax`` makes one per core) nor the
    cores the process may use exceed."""
    cap = max(1, min(usable_cores(), jax.local_device_count(), num_chains))
    return max(k for k in range(1, cap + 1) if num_chains % k == 0)


def _grouped_over_devices(groups: int):
    """A NumPyro ``chain_method``: the chains in ``groups`` equal groups, the groups at once
    on as many CPU devices (``jax.pmap``), each group's chains one after the other
    (``lax.map``). One chain's arithmetic is single-threaded on XLA:CPU (66 jumps: 100 %
    of one core), so on 2 cores two groups take about half the time of one after the
    other (66 jumps, 4 x (1000 + 1000): sampling 78 s against 155 s, the whole fit 106
    against 183 s; NumPyro's ``"parallel"``, 4 chains on 4 devices, 124 s;
    ``benchmarks/bench_fit.py --chain-method``). Each chain gets the same key and start
    as in ``"sequential"``; its draws agree with those only up to floating-point
    rounding, which the chain then amplifies (XLA compiles the loops differently)."""

    def mapper(f):
        def run(xs):
            n = jax.tree.leaves(xs)[0].shape[0]
            per = n // groups
            grouped = jax.tree.map(lambda a: a.reshape((groups, per, *a.shape[1:])), xs)
            out = jax.pmap(lambda g: jax.lax.map(f, g), devices=jax.local_devices()[:groups])(
                grouped
            )
            return jax.tree.map(lambda a: a.reshape((n, *a.shape[2:])), out)

        return run

    return mapper


def _initialize(model: BayesModel, data: StudyData, key, init: dict):
    """NumPyro's ``initialize_model`` at ``init``, with the data as a dynamic argument."""
    return initialize_model(
        key,
        model,
        model_args=(data,),
        init_strategy=init_to_value(values=init),
        dynamic_args=True,
    )


def _unconstrained_init(model: BayesModel, data: StudyData, key) -> tuple:
    """Unconstrained start, and potential / postprocess functions of ``(z, data)``.

    The data stay an argument (not a constant baked into the compiled code), so the
    persistent compile cache serves any study of the same shape.
    """
    info, pot_gen, post_gen, _ = _initialize(model, data, key, model.init_values(data))

    def potential(z, d):
        return pot_gen(d)(z)

    def postprocess(z, d):
        return post_gen(d)(z)

    return info.z, potential, postprocess


# -- runners --------------------------------------------------------------------------
def _eig_abs(H):
    """Eigen-decomposition of the symmetrised ``H`` with |eigenvalues| floored at 1e-8 of
    the largest: ``(eigenvalues, eigenvectors, clamped)``; the clamped form is a positive
    definite stand-in (Newton steps, Laplace draws) that keeps the curvature's scale."""
    ev, U = np.linalg.eigh(0.5 * (H + H.T))
    lam = np.maximum(np.abs(ev), 1e-8 * max(np.abs(ev).max(), 1.0))
    return ev, U, lam


def _gaussian_draws(x, H, key, n: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``n`` draws of N(x, |H|^-1) with :func:`_eig_abs`'s positive-definite stand-in
    for ``H``: ``(draws, eigenvalues of H, covariance factor)``."""
    evals, evecs, lam = _eig_abs(H)
    cov_half = evecs / np.sqrt(lam)[None, :]
    eps = np.asarray(jax.random.normal(key, (n, np.shape(x)[0])))
    return np.asarray(x)[None, :] + eps @ cov_half.T, evals, cov_half


def _drifts_pinned(lap: _Laplace, data: StudyData) -> bool:
    """Whether the data pin each jump's drift down more tightly than the jumps scatter
    around their subject's mean: the median SD of a jump's drift over the (finite)
    Laplace draws against the SD of the mode's drifts around their subject means.

    The scatter term itself is no guide: it is prior-dominated (~0.1 m with or without
    drift). At a centred mode that fell into the funnel's neck the drifts sit on their
    subject means, so the answer is no.
    """
    se = float(np.median(np.std(lap.samples["drift_m"][0][lap.ok], axis=0)))
    subj = np.asarray(data.trial_subject)[np.asarray(data.jump_trial)]
    spread = float(np.std(lap.at_mode["drift_m"] - lap.at_mode["drift_mean_m"][subj]))
    return se < spread


_SCATTER_SITES = ("distance_scatter_rel", "standing_scatter_m", "drift_scatter_m")
"""The hierarchy's scatter terms: the joint mode puts them at their prior scales."""


def _site_index(fns: _MapFunctions, dim: int) -> dict[str, np.ndarray]:
    """Indices of every site's coordinates in the flat unconstrained vector."""
    idx = fns.unravel(jnp.arange(dim, dtype=float))
    return {k: np.atleast_1d(np.asarray(v)).astype(int) for k, v in idx.items()}


def _conditional_mode(
    fns: _MapFunctions, x, theta, th, rest, data, *, max_iter: int = 30, max_hessians: int = 20
):
    """Mode of the other coordinates with the coordinates ``th`` held at ``theta``, by
    damped Newton steps from ``x``; returns ``(x, log Laplace marginal of theta)``:
    :math:`-U(\\hat x_\\theta) - \\tfrac12 \\log\\det H_{rr}` (``-inf`` if it failed).

    The Hessian (the expensive part: ~64 ms on 66 jumps, against ~1 ms for a gradient) is
    kept for the next steps while they converge, a full step at least quartering the
    Newton decrement (the chord method), and computed afresh otherwise and at the end, so
    the log-determinant is the one at the mode found."""
    x = np.array(x, float)
    x[th] = theta
    L = None  # Cholesky factor of the Hessian, kept while its steps converge
    fresh = False  # the factor is that of the Hessian at x
    dec_prev, n_hess = np.inf, 0
    for _ in range(max_iter):
        if L is None:
            if n_hess == max_hessians:
                break
            Hr = np.asarray(fns.hess(x, data))[np.ix_(rest, rest)]
            fresh, n_hess = True, n_hess + 1
            try:
                L = np.linalg.cholesky(0.5 * (Hr + Hr.T))
            except np.linalg.LinAlgError:
                L = None
        g = np.asarray(fns.grad(x, data))[rest]
        if L is None:  # not positive definite: a step along |H|, refreshed every time
            _, U, lam = _eig_abs(Hr)
            step = -(U @ ((U.T @ g) / lam))
        else:
            step = -np.linalg.solve(L.T, np.linalg.solve(L, g))
        dec = -float(g @ step)
        if not np.isfinite(dec):
            return x, -np.inf
        if dec < 1e-6 and L is not None:
            if fresh:
                return x, -float(fns.f(x, data)) - float(np.sum(np.log(np.diag(L))))
            L = None  # converged with an older Hessian: check with the one here
            continue
        f0, a = float(fns.f(x, data)), 1.0
        while a > 1e-4:
            xn = x.copy()
            xn[rest] += a * step
            fx = float(fns.f(xn, data))
            if np.isfinite(fx) and fx <= f0 - 1e-4 * a * dec:
                break
            a *= 0.5
        else:
            if fresh:
                return x, -np.inf
            L = None  # an older Hessian's step failed: try the one here
            continue
        if a < 1.0 or not (fresh or dec <= 0.25 * dec_prev):
            L = None
        else:
            fresh = False
        dec_prev = dec
        x = xn
    return x, -np.inf


def _scatter_marginal_mode(fns: _MapFunctions, x0, data, *, max_iter: int = 4, h: float = 0.5):
    """The joint mode moved to the mode of the scatter terms' Laplace marginal.

    At the joint mode (non-centred offsets) every scatter term sits at its prior scale
    whatever the data (the offsets absorb it); the Laplace marginal
    :math:`p(\\theta \\mid y)` of the log scatter terms :math:`\\theta` (the others at
    their conditional mode, :func:`_conditional_mode`) sees how much the jumps really
    scatter. A few Newton steps on it, by central differences of step ``h`` per axis.
    Started there, NUTS's first warm-up window no longer runs trees of 255-1023 steps
    (66 jumps: the posterior variances of the standing offsets were ~100x the joint
    Laplace's, the scatter terms 6-8 of its SDs below the joint mode).

    Returns the flat point and the variance of each scatter term's coordinate (by name)
    from the marginal's curvature.
    """
    x0 = np.asarray(x0, float)
    index = _site_index(fns, x0.size)
    names = [k for k in _SCATTER_SITES if k in index and index[k].size == 1]
    if not names:
        return x0, {}
    th = np.array([int(index[k][0]) for k in names])
    rest = np.setdiff1d(np.arange(x0.size), th)
    theta = x0[th].copy()
    x, L0 = _conditional_mode(fns, x0, theta, th, rest, data)
    if not np.isfinite(L0):
        return x0, {}
    curv = np.ones(theta.size)

    for _ in range(max_iter):
        # start every evaluation where the implicit derivative dx/dtheta points
        H = np.asarray(fns.hess(x, data))
        J = -np.linalg.lstsq(H[np.ix_(rest, rest)], H[np.ix_(rest, th)], rcond=None)[0]

        def start(d, x=x, J=J):
            xs = x.copy()
            xs[rest] += J @ d
            return xs

        grad = np.zeros(theta.size)
        for i in range(theta.size):
            e = np.zeros(theta.size)
            e[i] = h
            lp = _conditional_mode(fns, start(e), theta + e, th, rest, data)[1]
            lm = _conditional_mode(fns, start(-e), theta - e, th, rest, data)[1]
            if not (np.isfinite(lp) and np.isfinite(lm)):
                return x, {}
            grad[i] = (lp - lm) / (2 * h)
            curv[i] = -(lp + lm - 2 * L0) / h**2
        step = np.where(curv > 0.1, grad / np.maximum(curv, 0.1), 2.0 * np.sign(grad))
        step = np.clip(step, -4.0, 4.0)
        for _ in range(3):
            xn, Ln = _conditional_mode(fns, start(step), theta + step, th, rest, data)
            if Ln > L0:
                break
            step = 0.5 * step
        else:
            break
        gain, (x, L0, theta) = Ln - L0, (xn, Ln, theta + step)
        if gain < 0.1 or np.max(np.abs(step)) < 0.1:  # a start, not an estimate
            break
    var = np.clip(1.0 / np.maximum(curv, 1e-12), 0.05, 4.0)
    return x, dict(zip(names, var, strict=True))


def _nuts_start(model: BayesModel, data: StudyData, key, cfg: InferenceConfig):
    """MAP mode moved to the sampler's coordinates; Laplace draws and variances there.

    Also picks the drift coordinates (``drift_coordinates="auto"``): centred when the
    rows and sizes pin each jump's drift down more tightly than the jumps scatter
    around their subject's mean (median Laplace SD of a jump's drift below the SD of the
    drifts around their subject means, both at the start: the scatter terms at their
    marginal mode, :func:`_scatter_marginal_mode`), non-centred otherwise (e.g. a study without
    drift: scatter -> 0 and the centred posterior is a funnel; 8 simulated jumps without
    drift: 31 leapfrog steps per iteration non-centred, 127 centred; with 5 cm drift
    scatter the centred coordinates took 44). Returns ``(model, fns, starts,
    inverse_mass)``: the model in the chosen coordinates, its compiled functions
    (:func:`_map_functions`), one flat unconstrained start per chain.
    """
    k_map, k_nuts, k_draw = jax.random.split(key, 3)
    nc = dataclasses.replace(model, for_sampling=False)
    x_mode, H, converged, _, fns_nc = _find_mode(nc, data, k_map, cfg)
    H = np.asarray(H)
    if not (converged and np.all(np.isfinite(H)) and np.linalg.eigvalsh(0.5 * (H + H.T))[0] > 0):
        # e.g. a degenerate mode at extreme precision: starting every chain there would
        # trap them; the classic start is the safer one
        raise FitError("the MAP is not a clean local optimum")
    spec = model.spec
    # the scatter terms at their marginal mode instead of their prior scales
    x_start, var_scatter = _scatter_marginal_mode(fns_nc, x_mode, data)
    # the drift test at the moved start: at the joint mode the drift scatter's prior
    # scale inflates every drift's Laplace SD (8 jumps with 5 cm drift scatter judged
    # not pinned there: 74 leapfrog steps per iteration non-centred, 31 centred)
    H_start = np.asarray(fns_nc.hess(jnp.asarray(x_start), data))
    lap = _gaussian_at(fns_nc.constrain, x_start, H_start, data, k_draw, 200)
    at_start = lap.at_mode
    if spec.drift and spec.pool_drift and cfg.drift_coordinates != "noncentred":
        centred = cfg.drift_coordinates == "centred" or _drifts_pinned(lap, data)
        model = dataclasses.replace(model, for_sampling=centred)
    else:
        model = dataclasses.replace(model, for_sampling=False)
    init = {
        k: jnp.asarray(at_start[k]) if k in at_start else v
        for k, v in model.init_values(data).items()
    }
    if "drift_rel" in init:
        init["drift_rel"] = jnp.asarray(at_start["drift_m"] / at_start["distance_m"])
    if not all(bool(jnp.all(jnp.isfinite(v))) for v in init.values()):
        raise FitError("the MAP mode is not finite")
    if model.for_sampling:  # centred drifts: other coordinates, their own Hessian
        flat0, fns = _map_functions(model, data, k_nuts, cfg, init=init)
        H = np.asarray(fns.hess(flat0, data))
    else:  # the coordinates of the marginal-mode search: its start and Hessian
        flat0, fns, H = jnp.asarray(x_start), fns_nc, H_start
    if not np.all(np.isfinite(H)):
        raise FitError("the Hessian at the MAP mode is not finite")
    starts, _, cov_half = _gaussian_draws(flat0, H, k_draw, cfg.num_chains)
    cov = cov_half @ cov_half.T
    if var_scatter:  # the marginal's variances, not the conditional Hessian's
        index = _site_index(fns, flat0.size)
        for k, v in var_scatter.items():
            i = int(index[k][0])
            cov[i, :] = cov[:, i] = 0.0
            cov[i, i] = v
            starts[:, i] = np.asarray(flat0)[i] + np.sqrt(v) * np.asarray(
                jax.random.normal(jax.random.fold_in(k_draw, i), (cfg.num_chains,))
            )
    inv_mass = jnp.asarray(cov if cfg.dense_mass else np.diag(cov))
    return model, fns, starts, inv_mass


def run_nuts(model: BayesModel, data: StudyData, *, key, config: InferenceConfig | None = None):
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
    start_note = ""
    start = None
    if cfg.nuts_init == "map":
        try:
            start = _nuts_start(model, data, k_init, cfg)
        except (FitError, np.linalg.LinAlgError) as exc:
            start_note = f"MAP start not used ({exc}): the chains started at the classic fits"
    # The sampler moves one flat vector (the model's unconstrained sites, ravelled in
    # the order NumPyro itself uses): its tree-building loop then updates one array per
    # leapfrog step instead of one per site (66 jumps, 20 sites: 0.72 instead of 1.13 ms
    # per step, a gradient being 0.50 ms; benchmarks/bench_fit.py).
    if start is not None:
        model, fns, starts, inv_mass = start
    else:
        inv_mass = None
        flat0, fns = _map_functions(model, data, k_init, cfg)  # at the classic fits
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
        _flat_model(fns.f, starts.shape[1]),
        target_accept_prob=cfg.target_accept,
        max_tree_depth=cfg.max_tree_depth,
        dense_mass=cfg.dense_mass,
        inverse_mass_matrix=inv_mass,
    )
    method, method_name = _chain_method(cfg)
    t_start = time.perf_counter() - t0
    t_sample = time.perf_counter()
    # NumPyro draws no progress bar for grouped chains: say what runs, and for how long
    ticker = (
        _Ticker(f"NUTS {cfg.num_chains} x ({cfg.num_warmup} + {cfg.num_samples}), {method_name}")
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
            data,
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
    samples = _constrain_draws(fns.constrain, x, data)
    tree = _to_tree(samples, data, model, sample_stats={"diverging": div})
    diag, msgs = _diagnose(
        tree, n_divergent=int(div.sum()), n_chains=cfg.num_chains, n_draws=cfg.num_samples
    )
    return FitResult(
        method="nuts",
        tree=tree,
        diagnostics=diag,
        status="ok" if not msgs else "warning",
        data=data,
        spec=model.spec,
        warnings=tuple(msgs),
        runtime_s=time.perf_counter() - t0,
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
            "output_s": time.perf_counter() - t0 - t_start - t_sample,
        },
    )


class _Ticker:
    """A tqdm line that shows the elapsed time while a long call runs (refreshed by a
    thread: the call gives no progress of its own)."""

    def __init__(self, what: str, every_s: float = 1.0):
        self.what, self.every_s = what, every_s
        self._done = threading.Event()

    def _run(self, bar) -> None:
        while not self._done.wait(self.every_s):
            bar.refresh()

    def __enter__(self):
        from tqdm import tqdm

        self._bar = tqdm(desc=self.what, bar_format="{desc}: {elapsed}", leave=True)
        self._thread = threading.Thread(target=self._run, args=(self._bar,), daemon=True)
        self._thread.start()
        return self

    def __exit__(self, *exc) -> None:
        self._done.set()
        self._thread.join()
        self._bar.close()


def _flat_model(potential, dim: int):
    """A NumPyro model of one flat vector ``x`` whose log density is
    ``-potential(shift + scale * x, data)`` (``x`` itself without ``scale``). The data,
    shift and scale are arguments of the model, so of the compiled sampler, not
    constants in it: a new study of the same shape reuses the persistent compile cache.
    The Jacobian of the fixed affine map is a constant, left out."""

    def flat(data, shift=None, scale=None):
        x = numpyro.sample(
            "x", numpyro.distributions.ImproperUniform(constraints.real_vector, (), (dim,))
        )
        if scale is not None:
            x = shift + scale * x
        with numpyro.handlers.block():  # the inner model's sites stay inside
            energy = potential(x, data)
        numpyro.factor("log_density", -energy)

    return flat


def _constrain_draws(constrain, x: jax.Array, data, chunk: int = 1000) -> dict[str, np.ndarray]:
    """(chain, draw, dim) flat draws -> constrained sites and deterministics,
    (chain, draw, ...), ``chunk`` draws at a time (memory stays bounded; the last chunk
    is padded, so one compiled shape serves every run: NUTS's draws, the MAP's 1000 and
    the NUTS start's 200 Laplace draws)."""
    x = np.asarray(x)
    chains, draws, dim = x.shape
    n = chains * draws
    flat = x.reshape(n, dim)
    flat = np.concatenate([flat, np.repeat(flat[-1:], -n % chunk, axis=0)])
    parts = [
        {k: np.asarray(v) for k, v in constrain(jnp.asarray(flat[i : i + chunk]), data).items()}
        for i in range(0, flat.shape[0], chunk)
    ]
    return {
        k: np.concatenate([p[k] for p in parts])[:n].reshape(chains, draws, *parts[0][k].shape[1:])
        for k in parts[0]
    }


def _hessian_groups(z0: dict, data: StudyData) -> np.ndarray:
    """Group of every unconstrained coordinate: its trial, or -1 (shared by trials).

    A per-jump site belongs to the jump's trial, a per-trial site to its trial; the
    rest (subject-level and study-level terms) is shared. The model couples no two
    coordinates of different trials except through shared ones, which is what
    :func:`_structured_hessian` relies on.
    """
    labels = {}
    for name, v in z0.items():
        dims = SITE_DIMS.get(name, [])
        shape = np.shape(v)
        if dims == ["jump"] and shape == (data.n_jumps,):
            labels[name] = np.asarray(data.jump_trial, float)
        elif dims == ["trial"] and shape == (data.n_trials,):
            labels[name] = np.arange(data.n_trials, dtype=float)
        else:
            labels[name] = np.full(shape, -1.0)
    flat, _ = jax.flatten_util.ravel_pytree(labels)
    return np.asarray(flat).astype(int)


def _structured_hessian(fn, groups: np.ndarray, chunk: int = 4):
    """Hessian of ``fn(x, data)`` from a few Hessian-vector products (graph colouring).

    Coordinates of different trials never interact directly, so one product along the
    sum of one coordinate per trial gives every trial its own column; shared coordinates
    get a product each. For 66 jumps of 6 trials: 73 products instead of 392, evaluated
    ``chunk`` at a time (4: 64 ms for the 73; 32 at a time took 110 ms on 2 cores).

    Returns a function ``(x, data) -> H``.
    """
    n = groups.size
    shared = np.flatnonzero(groups < 0)
    colour = np.empty(n, int)
    n_local = 0
    for g in np.unique(groups[groups >= 0]):
        idx = np.flatnonzero(groups == g)
        colour[idx] = np.arange(idx.size)
        n_local = max(n_local, idx.size)
    colour[shared] = n_local + np.arange(shared.size)
    n_colours = n_local + shared.size
    V = np.zeros((n_colours, n))
    V[colour, np.arange(n)] = 1.0
    same = (groups[:, None] == groups[None, :]) & (groups[None, :] >= 0)
    col_shared = np.broadcast_to(groups[None, :] < 0, (n, n))
    row_shared = (groups[:, None] < 0) & (groups[None, :] >= 0)
    V, colour = jnp.asarray(V), jnp.asarray(colour)
    same, col_shared, row_shared = map(jnp.asarray, (same, col_shared, row_shared))
    grad = jax.grad(fn)

    def hess(x, d):
        def hvp(v):
            return jax.jvp(lambda y: grad(y, d), (x,), (v,))[1]

        HV = jax.lax.map(hvp, V, batch_size=chunk)  # (colour, n): sum of columns
        A = HV[colour, :].T  # A[r, i] = (H v_colour(i))[r]
        return jnp.where(same | col_shared, A, jnp.where(row_shared, A.T, 0.0))

    return hess


_MAP_FUNCTIONS: dict = {}
"""Compiled MAP functions per (model, study shape, settings): a second study of the same
shape in the same process is neither traced nor compiled again."""


@dataclass(frozen=True)
class _MapFunctions:
    unravel: object
    transforms: dict
    f: object  # (x, data) -> potential
    grad: object
    hess: object
    solve: object  # (x0, scale, data) -> optimistix solution
    constrain: object  # (draws of x, data) -> constrained sites and deterministics


def _map_functions(
    model: BayesModel, data: StudyData, key, config: InferenceConfig, *, init: dict | None = None
):
    """The unconstrained start (``init``: constrained values; default the classic fits)
    and the cached compiled functions of the MAP."""
    leaves = jax.tree_util.tree_leaves(data)
    sig = (
        repr(model.spec),
        model.for_sampling,
        jax.tree_util.tree_structure(data),
        tuple((np.shape(x), np.asarray(x).dtype.str) for x in leaves),
        config.map_max_steps,
        config.map_rtol,
    )
    fns = _MAP_FUNCTIONS.get(sig)
    init = model.init_values(data) if init is None else init
    if fns is not None:
        z0 = {k: t.inv(jnp.asarray(init[k])) for k, t in fns.transforms.items()}
        return jax.flatten_util.ravel_pytree(z0)[0], fns
    info, pot_gen, post_gen, model_trace = _initialize(model, data, key, init)
    transforms = {
        k: biject_to(site["fn"].support)
        for k, site in model_trace.items()
        if site["type"] == "sample" and not site["is_observed"]
    }
    flat0, unravel = jax.flatten_util.ravel_pytree(info.z)

    def fn(x, d):
        return pot_gen(d)(unravel(x))

    solver = optx.BFGS(rtol=config.map_rtol, atol=config.map_rtol)

    def solve(x0, scale, d):
        return optx.minimise(
            lambda y, dd: fn(x0 + scale * y, dd),
            solver,
            jnp.zeros_like(x0),
            args=d,
            max_steps=config.map_max_steps,
            throw=False,
        )

    fns = _MapFunctions(
        unravel=unravel,
        transforms=transforms,
        f=jax.jit(fn),
        grad=jax.jit(jax.grad(fn)),
        hess=jax.jit(_structured_hessian(fn, _hessian_groups(info.z, data))),
        solve=jax.jit(solve),
        constrain=jax.jit(jax.vmap(lambda x, d: post_gen(d)(unravel(x)), in_axes=(0, None))),
    )
    if len(_MAP_FUNCTIONS) >= 4:  # compiled code is large: keep the latest few
        _MAP_FUNCTIONS.pop(next(iter(_MAP_FUNCTIONS)))
    _MAP_FUNCTIONS[sig] = fns
    return flat0, fns


def _find_mode(
    model: BayesModel, data: StudyData, key, config: InferenceConfig, *, init: dict | None = None
):
    """BFGS in coordinates scaled by the Hessian's diagonal at the start, then Newton.

    The scaling makes every coordinate's curvature one at the classic start (the rows
    pin the per-jump terms down far more tightly than the noise terms): BFGS converged in
    ~1000 steps on 66 simulated jumps where it had not in 2400 unscaled. Newton steps
    with the exact (structured) Hessian then polish the mode, and that Hessian is the
    Laplace approximation's. ``init``: the start's constrained values (default: the
    classic fits). Returns ``(mode, Hessian, converged, BFGS steps, compiled functions)``.
    """
    flat0, fns = _map_functions(model, data, key, config, init=init)
    h0 = np.abs(np.diag(np.asarray(fns.hess(flat0, data))))
    scale = jnp.asarray(1.0 / np.sqrt(np.where(np.isfinite(h0) & (h0 > 1e-8), h0, 1.0)))
    sol = fns.solve(flat0, scale, data)
    x = flat0 + scale * sol.value
    x, H, newton_ok = _newton_polish(fns.f, fns.grad, fns.hess, x, data)
    converged = sol.result == optx.RESULTS.successful or newton_ok
    steps = int(sol.stats["num_steps"])
    return x, H, converged, steps, fns


def _newton_polish(f, g, hess, x, data, *, max_iter: int = 6, tol: float = 1e-6):
    """Damped Newton steps from near the mode; returns (x, Hessian at x, converged)."""
    H = np.asarray(hess(x, data))
    for _ in range(max_iter):
        gr = np.asarray(g(x, data))
        if not np.all(np.isfinite(H)):
            return x, H, False
        ev, U, lam = _eig_abs(H)
        step = -(U @ ((U.T @ gr) / lam))
        dec = -float(gr @ step)  # Newton decrement squared (positive)
        if dec < tol:
            return x, H, bool(ev.min() > 0)
        f0, a = float(f(x, data)), 1.0
        while a > 1e-3:
            fx = float(f(x + a * step, data))
            if np.isfinite(fx) and fx <= f0 - 1e-4 * a * dec:
                break
            a *= 0.5
        else:
            return x, H, False
        x = x + a * step
        H = np.asarray(hess(x, data))
    return x, H, False


def run_map(model: BayesModel, data: StudyData, *, key, config: InferenceConfig | None = None):
    """Posterior mode by BFGS (optimistix) with a Laplace approximation for intervals.

    Notes
    -----
    The mode :math:`\\hat z` of the log posterior in the unconstrained space and the
    Hessian :math:`H` of the potential there give :math:`z \\sim N(\\hat z, H^{-1})`;
    ``laplace_draws`` draws of it are mapped to the constrained space, so intervals of
    derived quantities (heights) follow the transform.
    """
    cfg = config or InferenceConfig()
    t0 = time.perf_counter()
    k_init, k_draw = jax.random.split(key)
    spec = model.spec
    # Centred drifts (the sampler's coordinates) when the data pin every drift down:
    # BFGS then needs ~40 % fewer steps (66 jumps: 808 instead of 1300). The mode of a
    # study without drift is the centred funnel's neck; "auto" sees that in the Laplace
    # draws and starts again non-centred.
    centred = spec.drift and spec.pool_drift and cfg.drift_coordinates != "noncentred"
    model = dataclasses.replace(model, for_sampling=centred)
    lap = _laplace(model, data, k_init, k_draw, cfg, cfg.laplace_draws)
    steps = lap.steps
    msgs = []
    if centred and cfg.drift_coordinates == "auto":
        clean = lap.converged and lap.evals.min() > 0 and lap.ok.mean() >= 0.9
        if not (clean and _drifts_pinned(lap, data)):
            model = dataclasses.replace(model, for_sampling=False)
            lap = _laplace(model, data, k_init, k_draw, cfg, cfg.laplace_draws)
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
    tree = _to_tree(samples, data, model)
    return FitResult(
        method="map",
        tree=tree,
        diagnostics=Diagnostics(n_chains=1, n_draws=int(ok.sum()), converged=not msgs),
        status="ok" if not msgs else "warning",
        data=data,
        spec=model.spec,
        warnings=tuple(msgs),
        runtime_s=time.perf_counter() - t0,
        extra={
            "mode_steps": steps,
            "mode": lap.at_mode,
            "drift_centred": model.for_sampling,
        },
    )


@dataclass(frozen=True)
class _Laplace:
    """The mode, the Laplace approximation there and its draws (constrained)."""

    converged: bool
    steps: int
    finite: bool  # the Hessian
    evals: np.ndarray
    samples: dict  # (1, draw, ...)
    ok: np.ndarray  # finite draws
    at_mode: dict  # the mode's constrained values


def _laplace(model: BayesModel, data: StudyData, k_init, k_draw, cfg, n_draws: int) -> _Laplace:
    """Mode by :func:`_find_mode`, ``n_draws`` draws of N(mode, |H|^-1)."""
    mode, hess, converged, steps, fns = _find_mode(model, data, k_init, cfg)
    return _gaussian_at(fns.constrain, mode, hess, data, k_draw, n_draws, converged, steps)


def _gaussian_at(constrain, x, hess, data, key, n_draws: int, converged=True, steps=0):
    """``n_draws`` draws of N(x, |H|^-1), constrained, and the constrained values at x."""
    hess = np.asarray(hess)
    finite = bool(np.all(np.isfinite(hess)))
    # the same positive-definite stand-in as the NUTS start: |eigenvalues|, floored
    z, evals, _ = _gaussian_draws(x, np.where(np.isfinite(hess), hess, 0.0), key, n_draws)
    samples = _constrain_draws(constrain, z[None], data)
    # Laplace draws far out in a flat direction (e.g. the noise correlation time) can
    # overflow; run_map drops them, and a warning says how many.
    ok = np.ones(n_draws, bool)
    for v in samples.values():
        ok &= np.all(np.isfinite(v.reshape(v.shape[1], -1)), axis=1)
    at_x = _constrain_draws(constrain, np.asarray(x)[None, None], data, chunk=1)
    at_x = {k: v[0, 0] for k, v in at_x.items()}
    return _Laplace(converged, steps, finite, evals, samples, ok, at_x)


def run_svi(model: BayesModel, data: StudyData, *, key, config: InferenceConfig | None = None):
    """Mean-field variational approximation (AutoNormal), started at the classic fits.

    The guide's means start at the classic values with a small initial scale and Adam
    runs ``svi_steps`` steps; quick, but mean-field intervals ignore posterior
    correlations and are usually too narrow: prefer NUTS for reporting.
    """
    cfg = config or InferenceConfig()
    t0 = time.perf_counter()
    k_fit, k_draw = jax.random.split(key)
    guide = AutoNormal(
        model, init_loc_fn=init_to_value(values=model.init_values(data)), init_scale=0.01
    )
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
    # deterministic sites through the model
    pred = numpyro.infer.Predictive(model, posterior_samples=post, return_sites=None)
    full = pred(k_draw, data)
    samples = {k: np.asarray(v)[None] for k, v in {**full, **post}.items() if k not in _SKIP}
    tree = _to_tree(samples, data, model)
    return FitResult(
        method="svi",
        tree=tree,
        diagnostics=Diagnostics(n_chains=1, n_draws=cfg.laplace_draws, converged=not msgs),
        status="ok" if not msgs else "warning",
        data=data,
        spec=model.spec,
        warnings=tuple(msgs),
        runtime_s=time.perf_counter() - t0,
        extra={"final_loss": float(losses[-1])},
    )
