"""Marker files and apex-minus-standing heights."""

from __future__ import annotations

import numpy as np
import pytest

from bayesjump.errors import InputError
from bayesjump.reference import analyze_force, marker_jump_heights, read_force, read_trc

G = 9.81


def _trajectory(stand_before, apex, stand_after, fs=100.0, dip=0.08):
    """Quiet, a dip, a ballistic flight (apex given exactly), a landing dip, quiet."""
    t_up = np.sqrt(2 * 0.12 / G)  # flight from 0.12 m below apex to apex
    parts = [np.full(int(1.5 * fs), stand_before)]
    bottom = min(stand_before, stand_after) - dip
    parts.append(stand_before + (bottom - stand_before) * np.sin(np.linspace(0, np.pi / 2, 40)))
    tt = np.arange(-t_up, t_up, 1 / fs)
    parts.append(np.linspace(bottom, apex - 0.12, int(0.3 * fs)))
    parts.append(apex - G / 2 * tt**2)
    parts.append(np.linspace(apex - 0.12, stand_after - 0.1, int(0.15 * fs)))
    parts.append(np.linspace(stand_after - 0.1, stand_after, int(0.3 * fs)))
    parts.append(np.full(int(1.5 * fs), stand_after))
    y = np.concatenate(parts)
    return np.arange(y.size) / fs, y


def test_cmj_marker_height():
    t, y = _trajectory(1.0, 1.3, 1.0)
    (j,) = marker_jump_heights(t, y)
    assert j.height_m == pytest.approx(0.3, abs=2e-3)
    assert j.standing_m == pytest.approx(1.0, abs=1e-9)


def test_drop_jump_needs_after_or_given_standing():
    t, y = _trajectory(1.3, 1.28, 1.0, dip=0.1)  # on a box before, floor after
    (after,) = marker_jump_heights(t, y, standing="after")
    assert after.height_m == pytest.approx(0.28, abs=2e-3)
    (given,) = marker_jump_heights(t, y, standing=1.0)
    assert given.height_m == pytest.approx(0.28, abs=2e-3) and given.standing_source == "given"
    (before,) = marker_jump_heights(t, y, standing="before")
    assert before.height_m == pytest.approx(-0.02, abs=2e-3)  # the box: wrong on purpose
    with pytest.raises(InputError):
        marker_jump_heights(t, y, standing="static")


def test_trc_units_and_missing_values(tmp_path):
    p = tmp_path / "m.trc"
    p.write_text(
        "PathFileType\t4\t(X/Y/Z)\tm.trc\n"
        "DataRate\tCameraRate\tNumFrames\tNumMarkers\tUnits\n"
        "200\t200\t3\t2\tmm\n"
        "Frame#\tTime\tA\t\t\tB\t\t\n"
        "\t\tX1\tY1\tZ1\tX2\tY2\tZ2\n"
        "\n"
        "1\t0.000\t1\t1000\t3\t4\t5\t6\n"
        "2\t0.005\t1\t1010\t3\t\t\t\n"
        "3\t0.010\t1\t1020\t3\t4\t5\t6\n"
    )
    m = read_trc(p)
    assert m.rate_hz == 200 and list(m.markers) == ["A", "B"]
    assert m.marker("A")[:, 1] == pytest.approx([1.0, 1.01, 1.02])
    assert np.isnan(m.marker("B")[1]).all()
    with pytest.raises(InputError, match="no marker 'C'"):
        m.marker("C")


def test_opencap_psis_apex_inside_force_plate_flight(shared_data):
    """Two instruments: the PSIS apex of the rebound (mocap) must fall inside the
    flight the force plates measured, near its middle."""
    d = shared_data / "opencap-dj" / "Subject4"
    static = read_trc(d / "static1.trc")
    h0 = float(np.median((static.marker("L.PSIS")[:, 1] + static.marker("r.PSIS")[:, 1]) / 2))
    assert h0 == pytest.approx(1.011, abs=0.002)  # SOURCE.txt
    m = read_trc(d / "DJ1.trc")
    assert m.rate_hz == 100
    y = (m.marker("L.PSIS")[:, 1] + m.marker("r.PSIS")[:, 1]) / 2
    (j,) = marker_jump_heights(m.t_s, y, standing=h0)
    (fj,) = analyze_force(read_force(d / "DJ1_grf.mot"))
    assert fj.t_takeoff_s < j.t_apex_s < fj.t_landing_s
    assert j.t_apex_s == pytest.approx((fj.t_takeoff_s + fj.t_landing_s) / 2, abs=0.04)
    # apex above standing exceeds the flight-time height: the CoM rises before take-off
    assert j.height_m > fj.height_flight_time_m


def test_c3d_through_ezc3d(tmp_path):
    ezc3d = pytest.importorskip("ezc3d")
    from bayesjump.reference import read_c3d

    c = ezc3d.c3d()
    c["parameters"]["POINT"]["RATE"]["value"] = [200]
    c["parameters"]["POINT"]["LABELS"]["value"] = ("sacrum", "head")
    pts = np.ones((4, 2, 5))
    pts[1, 0, :] = 1000.0 + 10.0 * np.arange(5)  # mm, C3D's default unit
    c["data"]["points"] = pts
    c.write(str(tmp_path / "t.c3d"))
    m = read_c3d(tmp_path / "t.c3d")
    assert m.rate_hz == 200 and set(m.markers) == {"sacrum", "head"}
    assert m.marker("sacrum")[:, 1] == pytest.approx([1.0, 1.01, 1.02, 1.03, 1.04])
    assert m.t_s == pytest.approx(np.arange(5) / 200)


def test_messages_in_the_data_units(shared_data):
    """The opencap DJ1 pelvis height (metres) with paper 000's 1 s window before the
    jump: the trial has none, and the reason says metres and the function's own
    setting, not pixels or a CLI flag."""
    m = read_trc(shared_data / "opencap-dj" / "Subject4" / "DJ1.trc")
    y = (m.marker("L.PSIS")[:, 1] + m.marker("r.PSIS")[:, 1]) / 2
    jumps = marker_jump_heights(m.t_s, y, standing="before")
    flagged = [j for j in jumps if j.flag]
    assert flagged
    for j in flagged:
        assert np.isnan(j.height_m)
        assert " m " in j.flag and "quiet_ptp_frac" in j.flag
        assert "px" not in j.flag and "--quiet-ptp" not in j.flag
    with pytest.raises(InputError, match="increasing"):
        marker_jump_heights(m.t_s[::-1], y)
