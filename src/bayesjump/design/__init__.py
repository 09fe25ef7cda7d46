"""What a planned set-up will measure: ``bayesjump design``.

A design is a study set-up (camera, tracker, protocol: :func:`default_study` is paper
000's study) and factors swept over a full-factorial grid (:data:`FACTORS`,
:func:`parse_vary`). At every point the simulator (:mod:`bayesjump.simulate`) makes
replicate studies; each goes through paper 000's classic method and the model
(:mod:`bayesjump.bayes`, MAP by default), and :mod:`bayesjump.agreement` says how
well each agrees with the truth (:func:`point_metrics`). A variance decomposition says
which factor dominates and :func:`subjects_needed` how many subjects x jumps give a
target precision of the limits of agreement. :func:`pilot_noise` reads the tracking
noise off a real trajectory's quiet phases.

Layer: above ``simulate``, ``classic``, ``bayes`` and ``agreement``; below ``plots``,
``report`` and ``cli``. Imports no matplotlib and no NumPyro directly.
"""

from bayesjump.design._factors import FACTORS as FACTORS
from bayesjump.design._factors import Factor as Factor
from bayesjump.design._factors import apply_factor as apply_factor
from bayesjump.design._factors import default_study as default_study
from bayesjump.design._factors import parse_vary as parse_vary
from bayesjump.design._metrics import loa_ci_halfwidth as loa_ci_halfwidth
from bayesjump.design._metrics import point_metrics as point_metrics
from bayesjump.design._metrics import subjects_needed as subjects_needed
from bayesjump.design._metrics import variance_decomposition as variance_decomposition
from bayesjump.design._pilot import PilotNoise as PilotNoise
from bayesjump.design._pilot import pilot_noise as pilot_noise
from bayesjump.design._run import DesignResult as DesignResult
from bayesjump.design._run import run_design as run_design
from bayesjump.design._run import write_design as write_design

__all__ = [
    "FACTORS",
    "DesignResult",
    "Factor",
    "PilotNoise",
    "apply_factor",
    "default_study",
    "loa_ci_halfwidth",
    "parse_vary",
    "pilot_noise",
    "point_metrics",
    "run_design",
    "subjects_needed",
    "variance_decomposition",
    "write_design",
]
