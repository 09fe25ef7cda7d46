"""Where NUTS's chains run: NumPyro's ``chain_method`` for a configuration.

On CPU the chains run in equal groups, one group per core at once
(:func:`grouped_over_devices`; ``bayesjump._jax`` gives XLA one CPU device per usable
core); on accelerators in parallel when there is a device per chain, vectorised
otherwise. :class:`Ticker` shows the elapsed time of grouped chains, which NumPyro
draws no progress bar for.
"""

from __future__ import annotations

import threading

import jax

from bayesjump._jax import usable_cores
from bayesjump.bayes.config import InferenceConfig

__all__ = ["Ticker", "chain_groups", "chain_method", "grouped_over_devices"]


def chain_groups(num_chains: int) -> int:
    """How many groups of chains run at once on CPU: the largest divisor of the chain
    count that neither the CPU devices (``bayesjump._jax`` makes one per core) nor the
    cores the process may use exceed."""
    cap = max(1, min(usable_cores(), jax.local_device_count(), num_chains))
    return max(k for k in range(1, cap + 1) if num_chains % k == 0)


def grouped_over_devices(groups: int):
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


def chain_method(config: InferenceConfig):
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
        groups = chain_groups(n)
        if groups == 1:
            return "sequential", "sequential"
        return grouped_over_devices(groups), f"cores ({groups} at a time)"
    if method == "parallel" and jax.local_device_count() < n:
        return "vectorized", "vectorized"
    return method, method


class Ticker:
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
