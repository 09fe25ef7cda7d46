"""PSIS-LOO Pareto k through ArviZ 1.x."""

from __future__ import annotations

import warnings

import numpy as np

from bayesjump.errors import InputError


def pareto_k(log_lik, *, groups=None) -> tuple[np.ndarray, np.ndarray]:
    """Pareto k and pointwise ELPD of PSIS-LOO, per observation or per group.

    Parameters
    ----------
    log_lik
        ``(chain, draw, n)`` or ``(draw, n)`` pointwise log-likelihood. With the
        hierarchical model, ``n`` is jumps (each jump's rows summed): leaving a jump out
        is then what PSIS approximates, and k > 0.7 says that jump alone moved the
        shared parameters. An ``arviz`` DataTree with a ``log_likelihood`` group is
        accepted too (its first variable is used).
    groups
        Optional ``(n,)`` labels (e.g. the jump of each frame): the result is the
        largest k and the summed ELPD of each group, in order of first appearance.

    Returns
    -------
    k, elpd
        Arrays over observations (or groups).

    References
    ----------
    Vehtari A, Gelman A, Gabry J (2017). Practical Bayesian model evaluation using
    leave-one-out cross-validation and WAIC. Stat Comput 27:1413-1432.
    Vehtari A, Simpson D, Gelman A, Yao Y, Gabry J (2024). Pareto smoothed importance
    sampling. JMLR 25(72).
    """
    import arviz as az

    if hasattr(log_lik, "children") or hasattr(log_lik, "groups"):
        tree = log_lik
    else:
        ll = np.asarray(log_lik, float)
        if ll.ndim == 2:
            ll = ll[None]
        if ll.ndim != 3 or ll.shape[1] < 10:
            msg = f"log_lik must be (chain, draw, n) with >= 10 draws, got shape {ll.shape}"
            raise InputError(msg)
        tree = az.from_dict(
            {"posterior": {"_": np.zeros(ll.shape[:2])}, "log_likelihood": {"ll": ll}},
            dims={"ll": ["obs"]},
        )
    with warnings.catch_warnings():
        # the Pareto k warning is the result we report, not a problem of the run
        warnings.simplefilter("ignore")
        res = az.loo(tree, pointwise=True)
    k = np.asarray(res.pareto_k).ravel()
    elpd = np.asarray(res.elpd_i).ravel()
    if groups is None:
        return k, elpd
    groups = np.asarray(groups)
    labels = list(dict.fromkeys(groups.tolist()))
    kg = np.array([k[groups == g].max() for g in labels])
    eg = np.array([elpd[groups == g].sum() for g in labels])
    return kg, eg
