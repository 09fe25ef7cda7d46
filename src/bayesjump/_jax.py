"""JAX set-up shared by the JAX layers (camera, simulate, bayes).

Importing this module turns on 64-bit floats (pixel-scale data and 1e-6 m exactness
need them) and JAX's persistent compilation cache, which cuts NumPyro's per-run
recompilation from seconds to about one second (DESIGN.md §6). Set
``BAYESJUMP_JAX_CACHE=""`` to switch the cache off.
"""

from __future__ import annotations

import os
from pathlib import Path

import jax

jax.config.update("jax_enable_x64", True)

_cache = os.environ.get("BAYESJUMP_JAX_CACHE", str(Path.home() / ".cache" / "bayesjump" / "jax"))
if _cache:
    try:
        Path(_cache).mkdir(parents=True, exist_ok=True)
        jax.config.update("jax_compilation_cache_dir", _cache)
        jax.config.update("jax_persistent_cache_min_compile_time_secs", 0.5)
    except OSError:  # read-only home: run without the cache
        pass

__all__ = ["jax"]
