"""The Bayesian jump model (NumPyro) and its inference runners.

May import: numpy, scipy, jax, numpyro, optimistix, arviz, xarray, tqdm and the layers to its
left (the order in ``bayesjump``'s docstring: ``trajectory``, ``classic``, ``checks``, ...). This
package is the only place numpyro is imported (``bayes/replicate.py`` belongs to the
agreement layer's replicate models).

- :mod:`~bayesjump.bayes.spec`: named model specs (``models/*.toml``), validated on load.
- :mod:`~bayesjump.bayes.data`: the jumps' standing and free-fall frames as padded arrays.
- :mod:`~bayesjump.bayes.model`: the generative model (perspective camera, drift, noise)
  and :class:`BayesModel`, a spec bound to it with its start at the classic fits.
- :mod:`~bayesjump.bayes.noise`: the tracking-noise kernels (Matérn-3/2 conditionals,
  octaves) the likelihood uses.
- :mod:`~bayesjump.bayes.config`: :class:`InferenceConfig`, the runners' settings.
- :mod:`~bayesjump.bayes.infer`: ``run_nuts / run_svi / run_map`` -> :class:`FitResult`.
- :mod:`~bayesjump.bayes.result`: :class:`FitResult`, its ArviZ tree and diagnostics.
- :mod:`~bayesjump.bayes.laplace`: the MAP (BFGS + Newton) and its Laplace approximation.
- ``_potential`` (the compiled potential, its structured Hessian), ``_nuts_start`` (the
  chains' start), ``_devices`` (the chains over CPU cores): the runners' internals.
- :mod:`~bayesjump.bayes.study`: trajectories -> classic segmentation -> fit -> tables.
"""

import jax

import bayesjump._jax  # noqa: F401  (x64 and the persistent compile cache)

# NumPyro traces a model op by op before compiling it: hundreds of tiny compilations that
# cost ~10 s per process unless the persistent cache keeps them too (then ~1 s).
if jax.config.jax_compilation_cache_dir:
    jax.config.update("jax_persistent_cache_min_compile_time_secs", 0.0)

from bayesjump.bayes.config import InferenceConfig as InferenceConfig
from bayesjump.bayes.data import JumpInput as JumpInput
from bayesjump.bayes.data import StudyData as StudyData
from bayesjump.bayes.data import TrialInfo as TrialInfo
from bayesjump.bayes.data import build_study_data as build_study_data
from bayesjump.bayes.infer import run_map as run_map
from bayesjump.bayes.infer import run_nuts as run_nuts
from bayesjump.bayes.infer import run_svi as run_svi
from bayesjump.bayes.model import BayesModel as BayesModel
from bayesjump.bayes.result import Diagnostics as Diagnostics
from bayesjump.bayes.result import FitResult as FitResult
from bayesjump.bayes.spec import ModelSpec as ModelSpec
from bayesjump.bayes.spec import list_models as list_models
from bayesjump.bayes.spec import load_model_spec as load_model_spec

__all__ = [
    "BayesModel",
    "Diagnostics",
    "FitResult",
    "InferenceConfig",
    "JumpInput",
    "ModelSpec",
    "StudyData",
    "TrialInfo",
    "build_study_data",
    "list_models",
    "load_model_spec",
    "run_map",
    "run_nuts",
    "run_svi",
]
