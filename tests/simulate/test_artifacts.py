"""Injected tracking artifacts land where they were put, at the size asked for."""

from __future__ import annotations

import numpy as np
import pytest

from bayesjump.errors import InputError
from bayesjump.simulate.artifacts import ARTIFACT_KINDS, inject_artifact

T = np.arange(0, 2, 1 / 240)


def test_head_nod_is_the_amplitude_at_its_centre_and_nothing_far_away():
    """A 2 cm head nod at 600 px/m peaks at 12 px; the flight is 0.5-1.0 s, the bump's
    SD at most 70 ms, so 0.2 s before take-off and 0.4 s after landing it is gone."""
    y = inject_artifact(
        T,
        np.zeros_like(T),
        "head_nod",
        0.02,
        (0.5, 1.0),
        px_per_m=600.0,
        rng=np.random.default_rng(1),
    )
    assert np.max(np.abs(y)) == pytest.approx(12.0, rel=0.01)
    assert np.all(y[(T < 0.2) | (T > 1.4)] == pytest.approx(0.0, abs=1e-6))


def test_glitch_moves_one_to_three_frames_by_the_amplitude():
    y0 = np.zeros_like(T)
    g = inject_artifact(
        T, y0, "glitch", 0.01, (0.5, 1.0), px_per_m=600.0, rng=np.random.default_rng(2)
    )
    assert 1 <= np.count_nonzero(g) <= 3 and np.max(np.abs(g)) == pytest.approx(6.0)
    moved = np.flatnonzero(g)
    assert np.all((T[moved] >= 0.55) & (T[moved] <= 0.95 + 3 / 240))  # the middle 80 %
    assert np.all(y0 == 0.0)  # a new array


@pytest.mark.parametrize("kind", ["slip_step", "slip_sway"])
def test_slips_stay_within_the_amplitude(kind):
    y = inject_artifact(
        T, np.zeros_like(T), kind, 0.02, (0.5, 1.0), px_per_m=600.0, rng=np.random.default_rng(3)
    )
    assert 0.0 < np.max(np.abs(y)) <= 12.0 + 1e-9
    if kind == "slip_step":  # the marker stays where it slid to
        assert abs(y[-1]) == pytest.approx(12.0)
    else:  # the sway is over once the subject lands
        assert np.all(y[T > 1.0] == 0.0)


def test_unknown_kind_is_refused():
    assert "stepping" not in ARTIFACT_KINDS
    with pytest.raises(InputError, match="artifact kind"):
        inject_artifact(
            T, T, "stepping", 0.02, (0.5, 1.0), px_per_m=600.0, rng=np.random.default_rng(0)
        )
