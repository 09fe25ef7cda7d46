"""Agreement between two measurement methods (NumPy/SciPy only).

Bland–Altman bias and limits of agreement with their confidence intervals, the
proportional-bias regression, and the Shrout & Fleiss intraclass correlations from the
two-way ANOVA; the rows of an agreement table (:func:`differences`, with missing pairs
left out and interval coverage) and the table in Markdown. The Bayesian
replicate-measurement model (Carstensen et al. 2008) lives in
:mod:`bayesjump.bayes.replicate` because it needs NumPyro.

May import: numpy, scipy, bayesjump.errors. Nothing here imports JAX or matplotlib.
"""

from bayesjump.agreement._bland_altman import BlandAltman as BlandAltman
from bayesjump.agreement._bland_altman import bland_altman as bland_altman
from bayesjump.agreement._icc import ICCResult as ICCResult
from bayesjump.agreement._icc import icc as icc
from bayesjump.agreement._icc import icc_two_methods as icc_two_methods
from bayesjump.agreement._rows import differences as differences
from bayesjump.agreement._rows import markdown_table as markdown_table
from bayesjump.agreement._table import read_paired_table as read_paired_table
from bayesjump.agreement._table import summarize as summarize

__all__ = [
    "BlandAltman",
    "ICCResult",
    "bland_altman",
    "differences",
    "icc",
    "icc_two_methods",
    "markdown_table",
    "read_paired_table",
    "summarize",
]
