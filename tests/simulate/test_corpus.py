"""The real-protocol corpus (experiments/protocols): real lab motion through virtual
phones, measured with the defaults. ``pytest -s`` prints the table.

Expected values are the motion capture's own (sacrum, hips: the marker's rise above the
static trial's standing) or the force plate's (centre of mass integrated twice), never
the pixels'.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from experiments.protocols import run as protocols


@pytest.fixture(scope="module")
def corpus(shared_data):
    rows = protocols.run_corpus(shared_data)
    print("\n" + protocols.markdown(rows) + "\n" + protocols.summary(rows))
    return rows


def test_every_jump_gets_a_height_with_the_defaults(corpus):
    assert len(corpus) == 23
    missing = [(r["case"], r["flag"]) for r in corpus if not math.isfinite(r["measured_m"])]
    assert missing == []
    assert all(r["flag"] == "" for r in corpus)
    # drop and squat jumps are measured from the standing after the landing
    for r in corpus:
        if "DJ" in r["case"] or "SJ after" in r["case"]:
            assert r["window"] == "after", r["case"]


def test_sacrum_heights_against_the_motion_capture(corpus):
    """The sacrum is no point in free fall: its effective g in flight is below 9.81, so
    the g-calibrated height reads high (paper 000: +0.85 cm; experiments/realdata,
    noise-free: +1.22 cm). Within 1.5 cm in 10 of the 12 cases; none beyond 2.5 cm."""
    err = np.array([r["measured_m"] - r["expected_m"] for r in corpus if r["point"] == "sacrum"])
    assert err.size == 12
    assert np.all(err > -0.015) and np.all(err < 0.025)
    assert np.sum(np.abs(err) <= 0.015) >= 10
    assert 0.005 < np.mean(err) < 0.018


def test_hip_and_centre_of_mass_heights(corpus):
    rows = [r for r in corpus if r["point"] != "sacrum" and math.isfinite(r["expected_m"])]
    assert len(rows) == 9
    for r in rows:
        assert abs(r["measured_m"] - r["expected_m"]) < 0.015, r["case"]


def test_the_sacrum_excess_is_its_own_gravity(corpus):
    """Calibrated with the point's own apparent g in flight (from the motion capture),
    every sacrum case is within 1.5 cm: what lies beyond is the marker's departure from
    free fall, not the segmentation. The force-plate centres of mass fall at g."""
    sac = [r for r in corpus if r["point"] == "sacrum"]
    g = np.array([r["g_apparent_m_s2"] for r in sac])
    assert np.all(g < 9.81) and np.all(g > 9.0)
    own = np.array([r["measured_own_g_m"] - r["expected_m"] for r in sac])
    assert np.all(np.abs(own) <= 0.015)
    com = [r["g_apparent_m_s2"] for r in corpus if r["point"] == "com"]
    assert len(com) == 9 and np.all(np.abs(np.array(com) - 9.81) < 0.05)
