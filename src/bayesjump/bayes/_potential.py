"""The model's potential as compiled functions of one flat unconstrained vector.

:func:`potential_functions` traces a bound model once per study shape and compiles the
potential, its gradient, its Hessian (:func:`structured_hessian`, a few Hessian-vector
products), the BFGS solve of the MAP and the map back to the constrained sites;
:func:`flat_model` is the NumPyro model NUTS samples (that flat vector), and
:func:`constrain_draws` maps flat draws back in bounded chunks. The study stays an
argument of every compiled function, not a constant in it, so the persistent compile
cache serves any study of the same shape.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass, field

import jax
import jax.flatten_util
import jax.numpy as jnp
import numpy as np
import numpyro
import optimistix as optx
from numpyro.distributions import constraints
from numpyro.distributions.transforms import biject_to
from numpyro.infer import init_to_value
from numpyro.infer.util import initialize_model

from bayesjump.bayes.config import InferenceConfig
from bayesjump.bayes.data import StudyData
from bayesjump.bayes.model import SITE_DIMS, BayesModel

__all__ = [
    "PotentialFunctions",
    "constrain_draws",
    "flat_model",
    "hessian_groups",
    "potential_functions",
    "structured_hessian",
    "unconstrained_init",
]


def _initialize(model: BayesModel, data: StudyData, key, init: dict):
    """NumPyro's ``initialize_model`` at ``init``, with the data as a dynamic argument."""
    return initialize_model(
        key,
        model,
        model_args=(data,),
        init_strategy=init_to_value(values=init),
        dynamic_args=True,
    )


def unconstrained_init(model: BayesModel, data: StudyData, key) -> tuple:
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


def flat_model(potential, dim: int):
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


def constrain_draws(constrain, x: jax.Array, data, chunk: int = 1000) -> dict[str, np.ndarray]:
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


def hessian_groups(z0: dict, data: StudyData) -> np.ndarray:
    """Group of every unconstrained coordinate: its trial, or -1 (shared by trials).

    A per-jump site belongs to the jump's trial, a per-trial site to its trial; the
    rest (subject-level and study-level terms) is shared. The model couples no two
    coordinates of different trials except through shared ones, which is what
    :func:`structured_hessian` relies on.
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


def structured_hessian(fn, groups: np.ndarray, chunk: int = 4):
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


@dataclass(frozen=True)
class PotentialFunctions:
    """The compiled functions of a bound model on one study shape.

    Each takes the flat unconstrained vector ``x`` (NumPyro's order of the sites) and
    the study ``d``.
    """

    unravel: object  # x -> {site: unconstrained value}
    transforms: dict  # site -> its bijection from the unconstrained space
    f: object  # (x, d) -> potential (minus the log density)
    grad: object  # (x, d) -> its gradient
    hess: object  # (x, d) -> its Hessian (structured_hessian)
    solve: object  # (x0, scale, d) -> optimistix BFGS solution in x = x0 + scale * y
    constrain: object  # (draws of x, d) -> constrained sites and deterministics

    def flat(self, values: dict) -> jax.Array:
        """The flat unconstrained vector of constrained site ``values``."""
        z = {k: t.inv(jnp.asarray(values[k])) for k, t in self.transforms.items()}
        return jax.flatten_util.ravel_pytree(z)[0]


@dataclass(frozen=True)
class _Signature:
    """All that the compiled functions depend on: the model, the study's tree structure,
    array shapes and dtypes and its jumps' trials (:func:`hessian_groups`), and the
    optimiser's settings. ``example`` is the study traced on a miss; any study of this
    signature gives the same functions, so it takes no part in the key."""

    model: BayesModel
    structure: object
    leaves: tuple
    jump_trial: tuple
    map_max_steps: int
    map_rtol: float
    example: StudyData = field(compare=False, repr=False)


# compiled code is large: keep the latest few; a second study of the same shape in the
# same process is then neither traced nor compiled again
@functools.lru_cache(maxsize=4)
def _compiled(sig: _Signature) -> PotentialFunctions:
    model, data = sig.model, sig.example
    # every latent site has a start value, so the key draws nothing
    info, pot_gen, post_gen, model_trace = _initialize(
        model, data, jax.random.key(0), model.init_values(data)
    )
    transforms = {
        k: biject_to(site["fn"].support)
        for k, site in model_trace.items()
        if site["type"] == "sample" and not site["is_observed"]
    }
    unravel = jax.flatten_util.ravel_pytree(info.z)[1]

    def fn(x, d):
        return pot_gen(d)(unravel(x))

    solver = optx.BFGS(rtol=sig.map_rtol, atol=sig.map_rtol)

    def solve(x0, scale, d):
        return optx.minimise(
            lambda y, dd: fn(x0 + scale * y, dd),
            solver,
            jnp.zeros_like(x0),
            args=d,
            max_steps=sig.map_max_steps,
            throw=False,
        )

    return PotentialFunctions(
        unravel=unravel,
        transforms=transforms,
        f=jax.jit(fn),
        grad=jax.jit(jax.grad(fn)),
        hess=jax.jit(structured_hessian(fn, hessian_groups(info.z, data))),
        solve=jax.jit(solve),
        constrain=jax.jit(jax.vmap(lambda x, d: post_gen(d)(unravel(x)), in_axes=(0, None))),
    )


def potential_functions(
    model: BayesModel, data: StudyData, config: InferenceConfig, *, init: dict | None = None
) -> tuple[jax.Array, PotentialFunctions]:
    """The flat unconstrained start (``init``: constrained values; default the classic
    fits, :meth:`BayesModel.init_values`) and the compiled functions, cached per
    signature (model, study shape, optimiser settings)."""
    sig = _Signature(
        model=model,
        structure=jax.tree_util.tree_structure(data),
        leaves=tuple(
            (np.shape(x), np.asarray(x).dtype.str) for x in jax.tree_util.tree_leaves(data)
        ),
        jump_trial=tuple(np.asarray(data.jump_trial).tolist()),
        map_max_steps=config.map_max_steps,
        map_rtol=config.map_rtol,
        example=data,
    )
    fns = _compiled(sig)
    return fns.flat(model.init_values(data) if init is None else init), fns
