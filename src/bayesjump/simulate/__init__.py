"""Simulator: persons, jump trials, perturbations, studies (paper 001's ground truth).

``population`` draws persons and jump heights; ``motion`` turns a jump into a continuous
CoM trajectory (quiet standing, countermovement, push-off, ballistic flight, landing)
and a depth-drift profile; ``noise`` defines the tracking noise; ``trial`` projects
through :mod:`bayesjump.camera` and perturbs; ``study`` builds subjects x trials x jumps
and writes manifest.csv, truth.csv and trial CSVs; ``batch`` lays many one-jump
windows on one time grid for sweeps (paper 001); ``real`` films real lab motion
(motion-capture sacrum and hip centres, force-plate centres of mass) with a virtual
phone. (``render`` - synthetic video - belongs to the video work.) Shared by the
experiments and not re-exported here: ``artifacts`` (tracking artifacts injected into a
jump's rows), ``sweep`` (paper 001's sweep points), ``oracle`` (a noise-only study and
its jumps with the exact noise covariance) and ``calibration`` (calibration-grid
studies fitted and scored against the truth; it fits through :mod:`bayesjump.bayes`).

Layering: may import numpy, jax, bayesjump._jax, bayesjump._io, bayesjump.errors,
bayesjump.trajectory, bayesjump.gravity, bayesjump.body (the body term's learned priors)
and bayesjump.camera (DESIGN.md §3); ``real`` also reads lab files through
bayesjump.reference, imported inside its functions (and is not re-exported here), so
importing the simulator loads no reader.
"""

from bayesjump.simulate.batch import JumpWindows as JumpWindows
from bayesjump.simulate.batch import jump_windows as jump_windows
from bayesjump.simulate.batch import window_renderer as window_renderer
from bayesjump.simulate.motion import DRIFT_PROFILES as DRIFT_PROFILES
from bayesjump.simulate.motion import JumpEvents as JumpEvents
from bayesjump.simulate.motion import MotionConfig as MotionConfig
from bayesjump.simulate.motion import com_motion as com_motion
from bayesjump.simulate.motion import depth_motion as depth_motion
from bayesjump.simulate.motion import layout_jumps as layout_jumps
from bayesjump.simulate.noise import NOISE_KINDS as NOISE_KINDS
from bayesjump.simulate.noise import fractal_noise as fractal_noise
from bayesjump.simulate.noise import fractal_noise_grid as fractal_noise_grid
from bayesjump.simulate.noise import pixel_noise as pixel_noise
from bayesjump.simulate.population import PopulationConfig as PopulationConfig
from bayesjump.simulate.population import sample_jump_heights as sample_jump_heights
from bayesjump.simulate.population import sample_persons as sample_persons
from bayesjump.simulate.study import TRUTH_COLUMNS as TRUTH_COLUMNS
from bayesjump.simulate.study import SimulatedTrial as SimulatedTrial
from bayesjump.simulate.study import Spread as Spread
from bayesjump.simulate.study import StudyConfig as StudyConfig
from bayesjump.simulate.study import iter_study as iter_study
from bayesjump.simulate.study import load_config as load_config
from bayesjump.simulate.study import simulate_study as simulate_study
from bayesjump.simulate.study import simulate_trial as simulate_trial
from bayesjump.simulate.study import write_study as write_study
from bayesjump.simulate.trial import Perturbations as Perturbations
from bayesjump.simulate.trial import render_pixels as render_pixels

__all__ = [
    "DRIFT_PROFILES",
    "NOISE_KINDS",
    "TRUTH_COLUMNS",
    "JumpEvents",
    "JumpWindows",
    "MotionConfig",
    "Perturbations",
    "PopulationConfig",
    "SimulatedTrial",
    "Spread",
    "StudyConfig",
    "com_motion",
    "depth_motion",
    "fractal_noise",
    "fractal_noise_grid",
    "iter_study",
    "jump_windows",
    "layout_jumps",
    "load_config",
    "pixel_noise",
    "render_pixels",
    "sample_jump_heights",
    "sample_persons",
    "simulate_study",
    "simulate_trial",
    "window_renderer",
    "write_study",
]
