"""Settings of the inference runners: :class:`InferenceConfig`.

No JAX here: the CLI checks a configuration before anything compiles.
"""

from __future__ import annotations

from dataclasses import dataclass

from bayesjump.errors import FitError

__all__ = ["CHAIN_METHODS", "InferenceConfig"]

CHAIN_METHODS = ("auto", "cores", "sequential", "parallel", "vectorized")


@dataclass(frozen=True)
class InferenceConfig:
    """Settings of the runners (defaults: 4 chains x 1000 + 1000 NUTS draws).

    ``chain_method`` "auto" is "cores" on CPU: the chains in equal groups, one group per
    core at once (``bayesjump._jax`` gives XLA one CPU device per usable core; see
    :func:`~bayesjump.bayes._devices.grouped_over_devices` and
    ``benchmarks/bench_fit.py``), and on accelerators parallel when there is a device
    per chain, vectorised otherwise. "sequential" runs one chain after the other;
    "parallel" needs a device per chain (else vectorised).

    ``map_solver``: "python" (default: BFGS as a loop in Python around the compiled
    potential and the Hessian by differences of its gradient, nothing more to compile:
    a fresh process's MAP 4-5x sooner) or "compiled" (BFGS as one optimistix loop and
    the exact structured Hessian, each compiled: ~1-2 min more of compiling per study
    shape, then 4-6x faster per solve and per Hessian, so NUTS's start too: for a
    process that fits many studies of one shape; ``benchmarks/bench_fit.py --bfgs``
    and ``benchmarks/bench_fit.py --start``).

    ``pad_jumps``: MAP and NUTS fit the study with its jumps and lag patterns padded to
    a few bucket sizes (:func:`~bayesjump.bayes.data.pad_study`), so that a study of a
    nearby size reuses the compiled code; the padded jumps change no result (the
    MAP's heights the same to rounding, ``tests/bayes/test_pad.py``). False: the
    study's own shape.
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
    map_solver: str = "python"
    pad_jumps: bool = True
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
        if self.map_solver not in ("python", "compiled"):
            raise FitError(f"map_solver must be python/compiled, got {self.map_solver!r}")
        if self.nuts_init not in ("map", "classic"):
            raise FitError(f"nuts_init must be map/classic, got {self.nuts_init!r}")
        for name in ("num_warmup", "num_samples", "num_chains", "svi_steps", "laplace_draws"):
            if int(getattr(self, name)) < 1:
                raise FitError(f"{name} must be at least 1, got {getattr(self, name)!r}")
