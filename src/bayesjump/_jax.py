"""JAX set-up shared by the JAX layers (camera, simulate, bayes).

Importing this module turns on 64-bit floats (pixel-scale data and 1e-6 m exactness
need them) and JAX's persistent compilation cache, which cuts NumPyro's per-run
recompilation from seconds to about one second (DESIGN.md §6). Set
``BAYESJUMP_JAX_CACHE=""`` to switch the cache off.

It also switches off XLA's YNNPACK fusions on CPU (jaxlib 0.12, the pinned version):
the model's gradient reduces many arrays of ~10^4 frames, where those fusions cost more
than they save (one gradient of the 66-jump study: 0.69 -> 0.44 ms,
``benchmarks/bench_fit.py``). That needs ``XLA_FLAGS`` before JAX's first computation;
a user's own ``xla_cpu_experimental_ynn_fusion_type`` setting is kept.

And it gives XLA one CPU device per core the process may use (unless ``XLA_FLAGS``
already names a device count): one NUTS chain's arithmetic runs on one core, so the
runners put groups of chains on the devices at once (``InferenceConfig.chain_method``).
Computations still go to the first device unless told otherwise.
"""

from __future__ import annotations

import os
from importlib import metadata
from pathlib import Path

_YNN_FLAG = "--xla_cpu_experimental_ynn_fusion_type="


def _xla_flags(flags: str, jaxlib_version: str) -> str:
    """``XLA_FLAGS`` with the YNNPACK fusions off, for the jaxlib versions known to have
    that flag (an unknown flag aborts XLA) and unless the user set it."""
    if not jaxlib_version.startswith("0.12.") or "ynn_fusion_type" in flags:
        return flags
    return f"{flags} {_YNN_FLAG}".strip()


def _with_cpu_devices(flags: str, cores: int) -> str:
    """``XLA_FLAGS`` with one CPU device per core, unless it sets a device count."""
    if "xla_force_host_platform_device_count" in flags:
        return flags
    return f"{flags} --xla_force_host_platform_device_count={max(1, cores)}".strip()


def usable_cores() -> int:
    """The CPU cores this process may run on (its affinity mask where the OS has one)."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not on Linux
        return os.cpu_count() or 1


#: ``XLA_FLAGS`` as the process found it, before the settings here: worker processes
#: started from this one (``bayesjump.batch``) get their own device count, not this one's.
CALLER_XLA_FLAGS = os.environ.get("XLA_FLAGS", "")

os.environ["XLA_FLAGS"] = _with_cpu_devices(
    _xla_flags(os.environ.get("XLA_FLAGS", ""), metadata.version("jaxlib")), usable_cores()
)

import jax  # noqa: E402

jax.config.update("jax_enable_x64", True)

_cache = os.environ.get("BAYESJUMP_JAX_CACHE", str(Path.home() / ".cache" / "bayesjump" / "jax"))
if _cache:
    try:
        Path(_cache).mkdir(parents=True, exist_ok=True)
        jax.config.update("jax_compilation_cache_dir", _cache)
        jax.config.update("jax_persistent_cache_min_compile_time_secs", 0.5)
    except OSError:  # read-only home: run without the cache
        pass

#: JAX's monitoring events whose durations make up a compilation: tracing to a jaxpr,
#: lowering to MLIR, and the backend's compile (or its load from the persistent cache).
COMPILE_EVENTS = (
    "/jax/core/compile/jaxpr_trace_duration",
    "/jax/core/compile/jaxpr_to_mlir_module_duration",
    "/jax/core/compile/backend_compile_duration",
)


class CompileClock:
    """Seconds JAX spends compiling while this context is open (all threads).

    ``with CompileClock() as clock: ...`` then ``clock.seconds``; ``clock.count`` is the
    number of backend compilations (a load from the persistent cache counts as one).
    Read from :mod:`jax.monitoring`'s duration events
    (:data:`COMPILE_EVENTS`), so nothing is re-run to time it.
    """

    def __init__(self) -> None:
        self.seconds = 0.0
        self.count = 0

    def _listen(self, event: str, duration: float, **_kw) -> None:
        if event in COMPILE_EVENTS:
            self.seconds += float(duration)
            self.count += event == COMPILE_EVENTS[-1]

    def __enter__(self) -> CompileClock:
        jax.monitoring.register_event_duration_secs_listener(self._listen)
        return self

    def __exit__(self, *exc) -> None:
        jax.monitoring.unregister_event_duration_listener(self._listen)


__all__ = ["COMPILE_EVENTS", "CompileClock", "jax"]
