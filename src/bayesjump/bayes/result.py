"""What every runner returns: :class:`FitResult` and its :class:`Diagnostics`.

:func:`fit_result` builds one from the runner's constrained draws: the ArviZ DataTree
(groups posterior, sample_stats, log_likelihood per jump, observed_data, :func:`to_tree`),
the diagnostics and the status with plain-words warnings (:func:`diagnose` for chains).
"""

from __future__ import annotations

import functools
import math
import time
from dataclasses import dataclass, field

import arviz as az
import jax
import numpy as np
from numpyro.infer.util import log_likelihood

from bayesjump.bayes import sites as site
from bayesjump.bayes.data import StudyData
from bayesjump.bayes.model import BayesModel
from bayesjump.bayes.sites import SITE_DIMS
from bayesjump.bayes.spec import ModelSpec

__all__ = ["ESS_MIN", "RHAT_MAX", "Diagnostics", "FitResult", "diagnose", "fit_result", "to_tree"]

RHAT_MAX = 1.01
ESS_MIN = 400.0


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


def _coords(data: StudyData) -> dict[str, list]:
    return {
        "jump": [f"{j.subject}/{j.trial}/{j.jump}" for j in data.jumps],
        "trial": [f"{t.subject}/{t.trial}" for t in data.trials],
        "subject": list(data.subjects),
    }


SKIP_SITES = frozenset({site.INNOVATION, site.ROWS, site.SIZE})
"""Observed (or simulated) sites: data, not posterior variables."""

LOG_LIK_ROWS = "log_lik_rows"
"""The per-jump log-likelihood of the rows among a runner's samples (``(chain, draw,
jump)``, :data:`bayesjump.bayes._potential.LOG_LIK_ROWS`): not a posterior variable."""


@functools.lru_cache(maxsize=1)
def _log_lik_function(model: BayesModel, study_structure) -> object:
    """The compiled per-jump log-likelihood ``(samples, data) -> (draw, jump)``: one per
    model and study structure, the latest kept (``study_structure`` is only the key)."""
    return jax.jit(lambda s, d: log_likelihood(model, s, d, batch_ndims=1)[site.ROWS].sum(-1))


def _jump_log_lik(model: BayesModel, data: StudyData, samples: dict) -> np.ndarray:
    """Log-likelihood of each jump's rows (summed over frames): (chain, draw, jump)."""
    chains, draws = next(iter(samples.values())).shape[:2]
    flat = {k: v.reshape((chains * draws, *v.shape[2:])) for k, v in samples.items()}
    fn = _log_lik_function(model, jax.tree_util.tree_structure(data))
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


def to_tree(
    samples: dict[str, np.ndarray],
    data: StudyData,
    model: BayesModel,
    *,
    sample_stats: dict | None = None,
) -> object:
    """DataTree from (chain, draw, ...) samples; adds the per-jump log-likelihood (the
    samples' ``log_lik_rows`` where the runner computed it with them, else computed
    here)."""
    ll = samples.get(LOG_LIK_ROWS)
    samples = {k: np.asarray(v) for k, v in samples.items() if k != LOG_LIK_ROWS}
    post = {k: v for k, v in samples.items() if k not in SKIP_SITES}
    if ll is None:
        ll = _jump_log_lik(model, data, samples)
    dims = {k: v for k, v in SITE_DIMS.items() if k in post}
    dims[site.ROWS] = ["jump"]
    groups = {"posterior": post, "log_likelihood": {site.ROWS: ll}}
    if sample_stats:
        groups["sample_stats"] = sample_stats
    tree = az.from_dict(groups, dims=dims, coords=_coords(data))
    obs = {
        site.ROWS: (("jump", "frame"), np.where(data.mask, data.y_px, np.nan)),
        "t_rel_s": (("jump", "frame"), np.where(data.mask, data.t_rel_s, np.nan)),
    }
    import xarray as xr

    tree["observed_data"] = xr.Dataset(obs, coords={"jump": _coords(data)["jump"]})
    return tree


def diagnose(tree, *, n_divergent: int, n_chains: int, n_draws: int) -> tuple[Diagnostics, list]:
    var_names = [v for v in tree["posterior"].data_vars if v != site.STANDING_ROW_PX]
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


def fit_result(
    method: str,
    samples: dict[str, np.ndarray],
    data: StudyData,
    model: BayesModel,
    *,
    t0: float,
    warnings: list[str] | tuple[str, ...] = (),
    n_divergent: int | None = None,
    sample_stats: dict | None = None,
    extra: dict | None = None,
) -> FitResult:
    """The :class:`FitResult` of a run from its (chain, draw, ...) constrained ``samples``.

    With ``n_divergent`` (a sampler's run) the chains are diagnosed (:func:`diagnose`)
    and its warnings follow ``warnings``; otherwise the diagnostics say one chain of as
    many draws as ``samples`` has. The status is "ok" without warnings, else "warning".
    ``t0``: the run's start (``time.perf_counter()``), for ``runtime_s``.
    """
    tree = to_tree(samples, data, model, sample_stats=sample_stats)
    chains, draws = next(iter(samples.values())).shape[:2]
    msgs = list(warnings)
    if n_divergent is None:
        diag = Diagnostics(n_chains=1, n_draws=int(draws), converged=not msgs)
    else:
        diag, more = diagnose(tree, n_divergent=n_divergent, n_chains=chains, n_draws=draws)
        msgs += more
    return FitResult(
        method=method,
        tree=tree,
        diagnostics=diag,
        status="ok" if not msgs else "warning",
        data=data,
        spec=model.spec,
        warnings=tuple(msgs),
        runtime_s=time.perf_counter() - t0,
        extra=extra or {},
    )
