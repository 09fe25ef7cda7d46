"""Figures (matplotlib is imported only inside this package).

Every function takes data already computed by the library and returns or saves a
matplotlib Figure; none of them computes anything a user might want as a number.
"""

from bayesjump.plots.agreement import bland_altman_figure as bland_altman_figure
from bayesjump.plots.agreement import save_figure as save_figure
from bayesjump.plots.checks import jump_check_figure as jump_check_figure
from bayesjump.plots.checks import roc_figure as roc_figure
from bayesjump.plots.posterior import plot_heights as plot_heights
from bayesjump.plots.sweeps import sweep_figure as sweep_figure
from bayesjump.plots.trajectory import plot_trajectory as plot_trajectory

__all__ = [
    "bland_altman_figure",
    "jump_check_figure",
    "plot_heights",
    "plot_trajectory",
    "roc_figure",
    "save_figure",
    "sweep_figure",
]
