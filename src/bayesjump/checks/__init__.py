"""Which jumps to trust: posterior predictive checks, PSIS-LOO and one outlier score.

Works from generic inputs — a jump's observed rows, posterior draws of the noise-free
rows (``mu``), posterior predictive draws (``y_rep``) and a pointwise log-likelihood —
so any model can feed it: the Bayesian model of :mod:`bayesjump.bayes`, or the fast
per-jump parabola with AR(1) noise of :mod:`bayesjump.checks.parabola` (conjugate,
NumPy only), which checks the classic fits.

May import: numpy, scipy, arviz (PSIS-LOO), bayesjump.errors, bayesjump.classic,
bayesjump.trajectory. Not matplotlib (plots live in :mod:`bayesjump.plots.checks`).
"""

from bayesjump.checks._loo import pareto_k as pareto_k
from bayesjump.checks._ppc import DISCREPANCIES as DISCREPANCIES
from bayesjump.checks._ppc import discrepancies as discrepancies
from bayesjump.checks._ppc import ppc as ppc
from bayesjump.checks._score import CHECK_COLUMNS as CHECK_COLUMNS
from bayesjump.checks._score import JumpCheck as JumpCheck
from bayesjump.checks._score import check_flights as check_flights
from bayesjump.checks._score import check_jump as check_jump
from bayesjump.checks._score import check_rows as check_rows
from bayesjump.checks._score import check_session as check_session
from bayesjump.checks._score import check_trajectory_jumps as check_trajectory_jumps
from bayesjump.checks.parabola import ParabolaPosterior as ParabolaPosterior
from bayesjump.checks.parabola import fit_parabola_ar1 as fit_parabola_ar1
from bayesjump.checks.parabola import standing_noise as standing_noise

__all__ = [
    "CHECK_COLUMNS",
    "DISCREPANCIES",
    "JumpCheck",
    "ParabolaPosterior",
    "check_flights",
    "check_jump",
    "check_rows",
    "check_session",
    "check_trajectory_jumps",
    "discrepancies",
    "fit_parabola_ar1",
    "pareto_k",
    "ppc",
    "standing_noise",
]
