"""bayesjump: vertical jump height from one smartphone video, with honest uncertainty.

Layers import only to their left (``tests/test_layering.py`` checks every import)::

    errors  ->  _io, _jax, gravity, body  ->  trajectory, jumptable, manifest  ->
    camera, classic, track, checks, agreement  ->  reference, plots, bayes  ->
    simulate  ->  design  ->  report  ->  batch  ->  cli

``errors`` the exceptions; ``_io`` atomic writes and comment-headed CSVs; ``_jax`` the
JAX set-up; ``gravity`` local g; ``body`` the learned body-term priors; ``trajectory``
the tracked-point file; ``jumptable`` the jump-table columns; ``manifest`` the study
manifest (subject, trial, path, per-trial settings); ``camera`` the pinhole;
``classic`` paper 000's method; ``track`` video (OpenCV, PyAV); ``checks`` posterior
predictive checks of the classic fits; ``agreement`` Bland-Altman and ICC;
``reference`` force-plate and motion-capture files; ``plots`` matplotlib figures;
``bayes`` the hierarchical model (NumPyro); ``simulate`` synthetic studies and rendered
videos; ``design`` what a planned set-up will measure (simulated replicate studies);
``report`` the HTML report; ``batch`` many recordings and fits on Dask distributed;
``cli`` the commands.

This top-level module re-exports the small, stable core only; it imports neither
JAX nor OpenCV so that ``bayesjump --help`` stays fast.
"""

from bayesjump.errors import (
    BayesJumpError as BayesJumpError,
)
from bayesjump.errors import (
    InputError as InputError,
)
from bayesjump.gravity import gravity as gravity
from bayesjump.trajectory import (
    Trajectory as Trajectory,
)
from bayesjump.trajectory import (
    read_trajectory as read_trajectory,
)
from bayesjump.trajectory import (
    write_trajectory as write_trajectory,
)

__version__ = "0.1.0"
