"""The jump table's take-off-to-apex height against force plates (experiments/realdata/
takeoff.py): real centres of mass (force integrated twice) filmed by a virtual phone.

Truth: the plates' ``v^2 / 2g`` (impulse) and ``g T^2 / 8`` (flight time), and the
integrated CoM's rise above the standing level the fit used; never the pixels'.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from experiments.realdata import takeoff

pytestmark = pytest.mark.slow  # one MAP fit of 3 clips: minutes on two busy cores


@pytest.fixture(scope="module")
def rows(shared_data):
    with pytest.MonkeyPatch.context() as mp:
        gidiel = {k: v for k, v in takeoff.MOTIONS.items() if k.startswith("gidiel")}
        mp.setattr(takeoff, "MOTIONS", gidiel)
        mp.setattr(takeoff, "DISTANCES_M", (2.5,))
        out = takeoff.measure(shared_data, "none", seed=6)
    print("\n" + takeoff.table(out))
    return out


def test_takeoff_interval_holds_the_force_plate_height(rows):
    assert len(rows) == 3  # countermovement, squat, drop jump
    for r in rows:
        assert r["flag"] == "", r["flag"]
        lo, hi = r["height_takeoff_lo_m"], r["height_takeoff_hi_m"]
        assert lo <= r["plate_impulse_m"] <= hi
        assert lo <= r["plate_flight_m"] <= hi
        # the rise from take-off is the smaller height (the CoM is 8-9 cm up at take-off)
        assert r["height_takeoff_mean_m"] < r["height_mean_m"] - 0.03
        # the default take-off offset prior (median 4 cm) leaves it high, not below
        assert -0.01 < r["height_takeoff_mean_m"] - r["plate_impulse_m"] < 0.08


def test_standing_to_apex_height_of_a_real_centre_of_mass(rows):
    """A CoM is a point in free fall: no body term needed; within 1 cm of its rise."""
    for r in rows:
        assert math.isfinite(r["rise_m"])
        assert abs(r["height_mean_m"] - r["rise_m"]) < 0.01
        assert r["height_lo_m"] - 0.005 <= r["rise_m"] <= r["height_hi_m"] + 0.005


def test_video_flight_time_height_reads_high(rows):
    """The classic flight time runs between the free-fall threshold's crossings, which
    lie below the take-off height on these jumps: the video's g T^2 / 8 exceeds the
    plates' (measured +3.1 cm, SD 1.0, on 12 jumps in experiments/realdata)."""
    d = np.array([r["height_flight_time_m"] - r["plate_flight_m"] for r in rows])
    assert np.all(d > 0) and np.all(d < 0.06)
