"""Property tests: no input makes the segmenter fail with anything but our own error."""

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from bayesjump.classic import ClassicConfig, analyze_trajectory
from bayesjump.errors import BayesJumpError
from bayesjump.trajectory import Trajectory

finite = st.floats(-1e4, 1e4, allow_nan=False, allow_infinity=False)
maybe_nan = st.one_of(finite, st.just(float("nan")))


@settings(max_examples=150, deadline=None)
@given(
    y=arrays(np.float64, st.integers(1, 600), elements=maybe_nan),
    dt=st.floats(1e-4, 0.1),
    standing=st.sampled_from(["before", "after", 900.0]),
)
def test_segmenter_never_crashes(y, dt, standing):
    t = np.arange(y.size) * dt
    traj = Trajectory(t, np.zeros_like(y), y)
    try:
        res = analyze_trajectory(traj, g=9.81, config=ClassicConfig(standing=standing))
    except BayesJumpError:
        return
    for r in res:
        assert r.flag == "" or isinstance(r.flag, str)
        if r.flag == "":
            assert np.isfinite(r.height_m)


@settings(max_examples=60, deadline=None)
@given(
    n=st.integers(2, 8),
    amp=st.floats(5, 300),
    fps=st.sampled_from([60.0, 120.0, 240.0]),
    noise=st.floats(0, 2),
    seed=st.integers(0, 2**16),
)
def test_segmenter_on_jumpy_signals(n, amp, fps, noise, seed):
    rng = np.random.default_rng(seed)
    t = np.arange(int(n * 3 * fps)) / fps
    y = 900 - amp * np.clip(np.sin(2 * np.pi * t / 3), 0, None) ** 3 + rng.normal(0, noise, t.size)
    try:
        res = analyze_trajectory(Trajectory(t, np.zeros_like(t), y), g=9.81)
    except BayesJumpError:
        return
    assert all(isinstance(r.flag, str) for r in res)
