"""Study manifests now live in :mod:`bayesjump.manifest` (no JAX); this name re-exports them."""

from bayesjump.manifest import *  # noqa: F403
from bayesjump.manifest import __all__ as __all__
