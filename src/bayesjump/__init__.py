"""bayesjump: vertical jump height from one smartphone video, with honest uncertainty.

Layers import only to their left (see DESIGN.md §3)::

    trajectory, gravity, errors  ->  camera, simulate  ->  track (OpenCV), classic  ->
    bayes (NumPyro)  ->  checks, agreement  ->  plots, report  ->  cli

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
