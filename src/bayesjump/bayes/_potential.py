"""The model's potential as compiled functions of one flat unconstrained vector.

:func:`potential_functions` traces a bound model once per study shape and compiles the
potential with its gradient (one function: the Hessian, :func:`structured_hessian`, is
central differences of that gradient, and the MAP's BFGS, :func:`bfgs`, calls it from
Python) and the map back to the constrained sites;
:func:`flat_model` is the NumPyro model NUTS samples (that flat vector), and
:func:`constrain_draws` maps flat draws back in bounded chunks. The study stays an
argument of every compiled function, not a constant in it, so the persistent compile
cache serves any study of the same shape.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass, field

import jax
import jax.flatten_util
import jax.numpy as jnp
import numpy as np
import numpyro
import optimistix as optx
from numpyro.distributions import constraints
from numpyro.distributions.transforms import biject_to
from numpyro.handlers import seed, substitute, trace
from numpyro.infer.util import constrain_fn, potential_energy

from bayesjump.bayes.config import InferenceConfig
from bayesjump.bayes.data import StudyData
from bayesjump.bayes.model import BayesModel
from bayesjump.bayes.result import LOG_LIK_ROWS
from bayesjump.bayes.sites import ROWS, SITE_DIMS

__all__ = [
    "LOG_LIK_ROWS",
    "PotentialFunctions",
    "constrain_draws",
    "exact_structured_hessian",
    "flat_model",
    "hessian_groups",
    "potential_functions",
    "real_index",
    "structured_hessian",
    "tree_shapes",
    "unconstrained_init",
    "unpad_sites",
]


def _latent_sites(model: BayesModel, values: dict, d: StudyData) -> dict:
    """The unconstrained value of every latent site with the constrained ``values``
    substituted (traced: the sites' supports are built inside the trace)."""
    tr = trace(seed(substitute(model, data=values), 0)).get_trace(d)
    return {
        k: biject_to(s["fn"].support).inv(s["value"])
        for k, s in tr.items()
        if s["type"] == "sample" and not s["is_observed"]
    }


def _unraveler(shapes: dict):
    """``x -> {site: value}`` for the flat vector of sites of these shapes, in the order
    :func:`jax.flatten_util.ravel_pytree` (and so NumPyro) ravels them."""
    leaves, tree = jax.tree_util.tree_flatten(shapes)
    sizes = [math.prod(leaf.shape) for leaf in leaves]
    offsets = np.cumsum([0, *sizes])

    def unravel(x):
        parts = [
            jnp.reshape(x[..., a:b], (*x.shape[:-1], *leaf.shape))
            for a, b, leaf in zip(offsets[:-1], offsets[1:], leaves, strict=True)
        ]
        return jax.tree_util.tree_unflatten(tree, parts)

    return unravel, int(offsets[-1])


def unconstrained_init(model: BayesModel, data: StudyData, key=None) -> tuple:
    """Unconstrained start at the classic fits, and potential / postprocess functions of
    ``(z, data)`` (NumPyro's ``potential_energy`` and ``constrain_fn``).

    The start is computed in one compiled function (NumPyro's ``initialize_model`` runs
    the model and its gradient op by op: ~600 one-operation compilations, 20 s of a cold
    start). The data stay an argument (not a constant baked into the compiled code), so
    the persistent compile cache serves any study of the same shape. ``key`` is unused
    (every latent site has a start value).
    """
    z0 = jax.jit(functools.partial(_latent_sites, model))(model.init_values(data), data)

    def potential(z, d):
        return potential_energy(model, (d,), {}, z)

    def postprocess(z, d):
        return constrain_fn(model, (d,), {}, z, return_deterministic=True)

    return z0, potential, postprocess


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


def constrain_draws(constrain, x: jax.Array, data, chunk: int = 200) -> dict[str, np.ndarray]:
    """(chain, draw, dim) flat draws -> constrained sites and deterministics,
    (chain, draw, ...), ``chunk`` draws at a time (memory stays bounded; the last chunk
    is padded, so one compiled shape serves every run: NUTS's draws, the MAP's 1000 and
    the NUTS start's 200 Laplace draws, and the mode alone, which a chunk of 1000 made
    cost as much as the MAP's 1000 draws: 0.5 s of a warm 66-jump MAP)."""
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
    :func:`structured_hessian` relies on. A padded jump (:func:`~bayesjump.bayes.data.
    pad_study`) is coupled to nothing: it is a group of its own (numbered after the
    trials), which adds no colour. ``z0``: the sites' values or shapes.
    """
    jump_group = np.asarray(data.jump_trial, float)
    if data.jump_real is not None:
        pad = ~np.asarray(data.jump_real)
        jump_group = np.where(pad, data.n_trials + np.cumsum(pad) - 1.0, jump_group)
    labels = {}
    for name, v in z0.items():
        dims = SITE_DIMS.get(name, [])
        shape = tuple(np.shape(v) if not hasattr(v, "shape") else v.shape)
        if dims == ["jump"] and shape == (data.n_jumps,):
            labels[name] = jump_group
        elif dims == ["trial"] and shape == (data.n_trials,):
            labels[name] = np.arange(data.n_trials, dtype=float)
        else:
            labels[name] = np.full(shape, -1.0)
    leaves = jax.tree_util.tree_leaves(labels)  # ravel_pytree's order
    return np.concatenate([np.ravel(v) for v in leaves]).astype(int)


HESSIAN_STEP = 1e-4
"""Central-difference step of :func:`structured_hessian`, in units of each coordinate's
``scale`` (its Laplace SD where known)."""


def real_index(index: dict, data: StudyData) -> np.ndarray | None:
    """Indices of the real jumps' coordinates (and every other site's) in the flat
    vector of a padded study (:func:`~bayesjump.bayes.data.pad_study`), in order: the
    unpadded study's flat vector is ``x[real_index(...)]``; None for an unpadded study
    (every coordinate). ``index``: every site's indices in the flat vector
    (:attr:`PotentialFunctions.index`)."""
    if data.jump_real is None:
        return None
    keep = []
    for name, v in index.items():
        v = np.asarray(v)
        if SITE_DIMS.get(name) == ["jump"]:
            v = v[np.asarray(data.jump_real, bool)]
        keep.append(np.ravel(v))
    return np.sort(np.concatenate(keep))


def unpad_sites(values: dict, data: StudyData, axis: int = 0) -> dict:
    """The real jumps' entries of every per-jump site (and of ``LOG_LIK_ROWS``), the jump
    axis at ``axis``: a padded study's results as the unpadded study's."""
    if data.jump_real is None:
        return values
    real = np.flatnonzero(np.asarray(data.jump_real))
    out = {}
    for k, v in values.items():
        v = np.asarray(v)
        dims = SITE_DIMS.get(k, ["jump"] if k == LOG_LIK_ROWS else [])
        if dims[:1] == ["jump"] and v.ndim > axis and v.shape[axis] == data.n_jumps:
            v = np.take(v, real, axis=axis)
        out[k] = v
    return out


def _colouring(groups: np.ndarray):
    """The graph colouring of the structured Hessians: coordinates of different trials
    (``groups`` >= 0) never interact, so one colour per position within a trial, plus
    one per shared coordinate (``groups`` < 0).

    Returns ``(V, colour, same, col_shared, row_shared)``: ``V[c]`` the 0/1 direction of
    colour ``c``, each coordinate's colour, and the masks of the Hessian's entries that a
    column of its colour's product gives (same trial; a shared column; a shared row).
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
    V = np.zeros((n_local + shared.size, n))
    V[colour, np.arange(n)] = 1.0
    same = (groups[:, None] == groups[None, :]) & (groups[None, :] >= 0)
    col_shared = np.broadcast_to(groups[None, :] < 0, (n, n))
    row_shared = (groups[:, None] < 0) & (groups[None, :] >= 0)
    return V, colour, same, col_shared, row_shared


def structured_hessian(grad, groups: np.ndarray, *, step: float = HESSIAN_STEP):
    """Hessian of a potential from central differences of its gradient (graph colouring).

    Coordinates of different trials never interact directly, so one pair of gradients
    along the sum of one coordinate per trial gives every trial its own column; shared
    coordinates get a pair each. For 66 jumps of 6 trials: 73 pairs instead of 392.
    The gradient is the compiled one the optimiser uses, so nothing more is compiled:
    the exact Hessian by forward-over-reverse differentiation (``jax.jvp`` of the
    gradient, 4 colours at a time) took 49 s of XLA compilation on 22 jumps, more than
    the rest of the MAP together (docs/fit.md), for a result the same to ~1e-8.

    ``grad(x, d)``: the gradient as a NumPy array. Returns a function
    ``(x, data, scale=None) -> H``; ``scale`` (per coordinate, default 1) sets each
    coordinate's step, ``step * scale``: the truncation error is relative to the scale
    on which the curvature changes, the rounding error grows as the step shrinks.
    """
    n = groups.size
    V, colour, same, col_shared, row_shared = _colouring(groups)
    n_colours = V.shape[0]

    def hess(x, d, scale=None):
        x = np.asarray(x, float)
        h = step * (np.ones(n) if scale is None else np.asarray(scale, float))
        D = np.empty((n_colours, n))  # D[c] = H (V[c] * h), from the gradient's change
        for c in range(n_colours):
            e = V[c] * h
            D[c] = 0.5 * (np.asarray(grad(x + e, d)) - np.asarray(grad(x - e, d)))
        A = D[colour, :].T / h[None, :]  # A[r, i] = (H V[colour(i)] h)[r] / h_i
        return np.where(same | col_shared, A, np.where(row_shared, A.T, 0.0))

    return hess


COLOUR_BUCKET = 8
"""The compiled exact Hessian's number of colours is padded to a multiple of this (zero
directions), so studies whose largest trial differs share its compiled code."""


def colouring_arrays(groups: np.ndarray) -> tuple:
    """:func:`_colouring` as the arguments of :func:`exact_structured_hessian`'s function,
    the colours padded to a multiple of :data:`COLOUR_BUCKET`."""
    V, colour, same, col_shared, row_shared = _colouring(groups)
    k = COLOUR_BUCKET * math.ceil(V.shape[0] / COLOUR_BUCKET)
    V = np.concatenate([V, np.zeros((k - V.shape[0], V.shape[1]))])
    return tuple(jnp.asarray(a) for a in (V, colour, same | col_shared, row_shared))


def exact_structured_hessian(fn, groups: np.ndarray | None = None, chunk: int = 4):
    """Hessian of ``fn(x, data)`` from a few Hessian-vector products (graph colouring),
    exact (forward-over-reverse), for ``map_solver="compiled"``: 49-70 s more to compile
    than :func:`structured_hessian` on 22 jumps, then ~64 ms instead of 0.2-1 s per
    Hessian on 66 jumps.

    Coordinates of different trials never interact directly, so one product along the
    sum of one coordinate per trial gives every trial its own column; shared coordinates
    get a product each. For 66 jumps of 6 trials: 73 products instead of 392, evaluated
    ``chunk`` at a time (4: 64 ms for the 73; 32 at a time took 110 ms on 2 cores).

    Returns a function ``(x, data) -> H``; with ``groups`` None, a function ``(x, data,
    *colouring_arrays(groups)) -> H``, the colouring an argument (not a constant of the
    compiled code: one compiled function serves studies of one shape whatever their
    jumps' trials).
    """
    grad = jax.grad(fn)

    def hess_of(x, d, V, colour, local, row_shared):
        def hvp(v):
            return jax.jvp(lambda y: grad(y, d), (x,), (v,))[1]

        HV = jax.lax.map(hvp, V, batch_size=chunk)  # (colour, n): sum of columns
        A = HV[colour, :].T  # A[r, i] = (H v_colour(i))[r]
        return jnp.where(local, A, jnp.where(row_shared, A.T, 0.0))

    if groups is None:
        return hess_of
    V, colour, local, row_shared = colouring_arrays(groups)

    def hess(x, d):
        return hess_of(x, d, V, colour, local, row_shared)

    return hess


@dataclass(frozen=True)
class Solution:
    """Where :func:`bfgs` stopped."""

    value: np.ndarray  # the last accepted point
    converged: bool  # the termination test passed (not the step limit)
    steps: int  # steps taken, rejected line-search trials included


def bfgs(value_and_grad, y0, *, rtol: float, atol: float, max_steps: int) -> Solution:
    """Minimise ``value_and_grad(y) -> (f, gradient)`` by BFGS: optimistix's ``BFGS``
    (inverse-Hessian form, backtracking Armijo search, Cauchy termination in the max
    norm), step for step, driven from Python.

    The same algorithm as ``optimistix.minimise(fn, optimistix.BFGS(rtol, atol), y0)``
    (the same iterates on the Rosenbrock function, ``tests/bayes/test_map.py``; on the
    model the paths part by rounding after some hundred steps, 720 against 726 steps on
    the 66-jump bench study), but the potential is the one compiled function the
    Hessian and the Newton steps also call: compiling optimistix's loop around the
    model's gradient took 15-45 s of XLA time (22-66 jumps, loaded machine). The price
    is per step: a standalone call of the compiled gradient costs ~2 ms against ~0.8 ms
    inside a compiled loop at load 7 (66 jumps), so a solve takes 4-5x optimistix's
    compiled one (``benchmarks/bench_fit.py --bfgs``; ``InferenceConfig(map_solver=
    "compiled")`` for a process that fits many studies of one shape).
    """
    y = np.array(y0, float)
    n = y.size
    y_eval = y.copy()
    f_acc, g_acc = 0.0, np.zeros(n)
    h_inv = np.eye(n)
    newton = np.zeros(n)
    step_size, first, terminate = 1.0, True, False
    steps = 0
    eps = np.finfo(float).eps
    while steps < max_steps and not terminate:
        f_eval, g_eval = value_and_grad(y_eval)
        y_diff = y_eval - y
        predicted = float(g_acc @ y_diff)
        accept = first or (f_eval - f_acc <= 0.1 * predicted and predicted <= 0)
        step_size = 1.0 if accept else 0.5 * step_size
        if accept:
            grad_diff = g_eval - g_acc
            inner = float(grad_diff @ y_diff)
            if inner > eps:
                inv_mvp = h_inv @ grad_diff
                mvp_inner = float(grad_diff @ inv_mvp)
                term1 = (inner + mvp_inner) * np.outer(y_diff, y_diff) / inner**2
                term2 = (np.outer(inv_mvp, y_diff) + np.outer(y_diff, inv_mvp)) / inner
                h_inv = h_inv + term1 - term2
            newton = h_inv @ g_eval
            if not first:
                y_scale = atol + rtol * np.abs(y_eval)
                f_scale = atol + rtol * abs(f_eval)
                terminate = bool(
                    np.max(np.abs(y_diff) / y_scale) < 1 and abs(f_eval - f_acc) / f_scale < 1
                )
            y, f_acc, g_acc = y_eval, f_eval, g_eval
        y_eval = y - step_size * newton
        first = False
        steps += 1
    return Solution(value=y, converged=terminate, steps=steps)


@dataclass(frozen=True)
class PotentialFunctions:
    """The compiled functions of a bound model on one study shape.

    Each takes the flat unconstrained vector ``x`` (NumPyro's order of the sites) and
    the study ``d``. Only ``value_and_grad`` and ``constrain`` are compiled for a MAP:
    the value, gradient, Hessian and the BFGS solve all call ``value_and_grad``.
    """

    unravel: object  # x -> {site: unconstrained value}
    index: dict  # {site: its indices in x} (NumPy)
    flat: object  # ({site: constrained value}, d) -> x (compiled)
    potential: object  # (x, d) -> potential, traceable (NUTS's model is built on it)
    value_and_grad: object  # (x, d) -> (potential, gradient) (compiled)
    hess: object  # (x, d, scale=None) -> its Hessian (structured_hessian)
    constrain: object  # (draws of x, d) -> sites, deterministics and LOG_LIK_ROWS
    map_max_steps: int
    map_rtol: float
    compiled_solve: object = None  # map_solver="compiled": (x0, scale, d) -> optimistix's

    def f(self, x, d) -> float:
        """The potential (minus the log density) at ``x``."""
        return float(self.value_and_grad(x, d)[0])

    def grad(self, x, d) -> np.ndarray:
        """Its gradient at ``x``."""
        return np.asarray(self.value_and_grad(x, d)[1])

    def solve(self, x0, scale, d) -> Solution:
        """BFGS (:func:`bfgs`) in ``x = x0 + scale * y`` from ``y = 0`` (with
        ``map_solver="compiled"``: optimistix's, one compiled loop)."""
        x0, scale = np.asarray(x0, float), np.asarray(scale, float)
        if self.compiled_solve is not None:
            sol = self.compiled_solve(jnp.asarray(x0), jnp.asarray(scale), d)
            return Solution(
                value=np.asarray(sol.value),
                converged=bool(sol.result == optx.RESULTS.successful),
                steps=int(sol.stats["num_steps"]),
            )

        def fg(y):
            f, g = self.value_and_grad(x0 + scale * y, d)
            return float(f), scale * np.asarray(g)

        return bfgs(
            fg,
            np.zeros_like(x0),
            rtol=self.map_rtol,
            atol=self.map_rtol,
            max_steps=self.map_max_steps,
        )


@dataclass(frozen=True)
class _Signature:
    """All that the compiled functions depend on: the model, the study's tree structure,
    array shapes and dtypes, and the optimiser's settings. ``example`` is the study
    traced on a miss; any study of this signature gives the same functions, so it takes
    no part in the key (the jumps' trials, which set the Hessian's colouring, are read
    from the study at each call)."""

    model: BayesModel
    structure: object
    leaves: tuple
    map_max_steps: int
    map_rtol: float
    map_solver: str
    example: StudyData = field(compare=False, repr=False)


# a second study of the same shape in the same process is neither traced nor compiled
# again
@functools.lru_cache(maxsize=4)
def _compiled(sig: _Signature) -> PotentialFunctions:
    model, data = sig.model, sig.example
    # one trace of the start gives the sites' shapes and the compiled start
    lowered = jax.jit(functools.partial(_latent_sites, model)).lower(model.init_values(data), data)
    shapes = lowered.out_info
    sites = lowered.compile()
    unravel, _ = _unraveler(shapes)
    # NumPy, not unravel(jnp.arange(...)): each op of that would dispatch (and compile)
    leaves, tree = jax.tree_util.tree_flatten(shapes)
    sizes = np.cumsum([0, *[math.prod(leaf.shape) for leaf in leaves]])
    index = jax.tree_util.tree_unflatten(
        tree,
        [
            np.arange(a, b).reshape(leaf.shape)
            for a, b, leaf in zip(sizes[:-1], sizes[1:], leaves, strict=True)
        ],
    )

    def fn(x, d):
        return potential_energy(model, (d,), {}, unravel(x))

    def flat(values, d):
        z = sites({k: jnp.asarray(v, dtype=float) for k, v in values.items()}, d)
        return jnp.asarray(np.concatenate([np.ravel(v) for v in jax.tree_util.tree_leaves(z)]))

    vg = jax.jit(jax.value_and_grad(fn))

    def gradient(x, d):
        return np.asarray(vg(x, d)[1])

    def constrain(x, d):
        values = constrain_fn(model, (d,), {}, unravel(x), return_deterministic=True)
        # the per-jump log-likelihood of the rows in the same compiled function (ArviZ's
        # log_likelihood group): a function of its own took ~3 s more of a cold start
        rows = trace(substitute(model, data=values)).get_trace(d)[ROWS]
        values[LOG_LIK_ROWS] = jnp.sum(rows["fn"].log_prob(rows["value"]), axis=-1)
        return values

    compiled_solve = None
    if sig.map_solver == "compiled":

        def solve(x0, scale, d):
            return optx.minimise(
                lambda y, dd: fn(x0 + scale * y, dd),
                optx.BFGS(rtol=sig.map_rtol, atol=sig.map_rtol),
                jnp.zeros_like(x0),
                args=d,
                max_steps=sig.map_max_steps,
                throw=False,
            )

        compiled_solve = jax.jit(solve)

    colourings: dict = {}  # per study layout (its jumps' groups): the colouring

    def colouring(d):
        groups = hessian_groups(shapes, d)
        key = groups.tobytes()
        if key not in colourings:
            if len(colourings) > 64:
                colourings.clear()
            colourings[key] = (
                colouring_arrays(groups)
                if sig.map_solver == "compiled"
                else structured_hessian(gradient, groups)
            )
        return colourings[key]

    if sig.map_solver == "compiled":
        exact = jax.jit(exact_structured_hessian(fn))

        def hess(x, d, scale=None):
            return np.asarray(exact(jnp.asarray(x), d, *colouring(d)))

    else:

        def hess(x, d, scale=None):
            return colouring(d)(x, d, scale)

    return PotentialFunctions(
        compiled_solve=compiled_solve,
        unravel=unravel,
        index=index,
        flat=flat,
        potential=jax.jit(fn),
        value_and_grad=vg,
        hess=hess,
        constrain=jax.jit(jax.vmap(constrain, in_axes=(0, None))),
        map_max_steps=sig.map_max_steps,
        map_rtol=sig.map_rtol,
    )


def tree_shapes(tree) -> tuple:
    """``(structure, ((shape, dtype), ...))`` of a pytree: all that code compiled for it
    depends on (a key of the compiled functions' caches)."""
    leaves, structure = jax.tree_util.tree_flatten(tree)
    return structure, tuple((np.shape(x), np.asarray(x).dtype.str) for x in leaves)


def potential_functions(
    model: BayesModel, data: StudyData, config: InferenceConfig, *, init: dict | None = None
) -> tuple[jax.Array, PotentialFunctions]:
    """The flat unconstrained start (``init``: constrained values; default the classic
    fits, :meth:`BayesModel.init_values`) and the compiled functions, cached per
    signature (model, study shape, optimiser settings)."""
    structure, leaves = tree_shapes(data)
    sig = _Signature(
        model=model,
        structure=structure,
        leaves=leaves,
        map_max_steps=config.map_max_steps,
        map_rtol=config.map_rtol,
        map_solver=config.map_solver,
        example=data,
    )
    fns = _compiled(sig)
    values = model.init_values(data) if init is None else init
    return fns.flat(values, data), fns
