"""Real motion through a virtual camera (bayesjump.simulate.real).

Hand-built force records whose centre of mass is known in closed form check the
double integration; the real opencap sacrum references are checked against
:func:`bayesjump.reference.marker_jump_heights` (a separate implementation).
"""

from __future__ import annotations

import numpy as np
import pytest

from bayesjump.simulate.real import com_from_force

G = 9.81
M = 70.0
FS = 1000.0


def _cmj_force(a=6.0, tau=0.25):
    """Rest 1 s, push at +a for tau, flight, land decelerating at +a for tau, rest 1 s.

    Take-off velocity v = a tau at height a tau^2 / 2; apex above standing
    a tau^2 / 2 + v^2 / 2g; the landing mirrors the push, so the CoM ends at 0.
    """
    v = a * tau
    T = 2 * v / G
    pieces = [(1.0, M * G), (tau, M * (G + a)), (T, 0.0), (tau, M * (G + a)), (1.0, M * G)]
    f = np.concatenate([np.full(round(d * FS), val) for d, val in pieces])
    t = np.arange(f.size) / FS
    t_to = 1.0 + tau
    return t, f, (t_to, t_to + T), a * tau**2 / 2 + v**2 / (2 * G)


def test_com_from_force_countermovement_by_hand():
    t, f, flight, apex = _cmj_force()
    z, bw = com_from_force(t, f, FS, [flight], kind="cmj", g=G)
    assert bw == pytest.approx(M * G, rel=2e-3)
    assert np.max(z) == pytest.approx(apex, abs=3e-3)
    assert abs(z[-1]) < 3e-3  # back at standing


def test_com_from_force_drop_jump_by_hand():
    """Box hb above standing: fall, +a until the velocity turns to +v at z = 0 (take-off),
    flight to hb, landing at -v, +a until rest, then up |z1| at +-a2: standing at 0."""
    hb, a, a2 = 0.3, 15.0, 4.0
    v = np.sqrt(2 * G * hb)
    t1 = v / a
    z1 = v**2 / (2 * a)
    t3 = np.sqrt(z1 / a2)
    fall = np.sqrt(2 * hb / G)
    pieces = [
        (0.8 - fall, 0.0),  # on the box (off the plate)
        (fall, 0.0),
        (2 * t1, M * (G + a)),
        (2 * v / G, 0.0),
        (t1, M * (G + a)),
        (t3, M * (G + a2)),
        (t3, M * (G - a2)),
        (1.0, M * G),
    ]
    f = np.concatenate([np.full(round(d * FS), val) for d, val in pieces])
    t = np.arange(f.size) / FS
    t_to = 0.8 + 2 * t1
    z, _ = com_from_force(t, f, FS, [(t_to, t_to + 2 * v / G)], kind="dj", g=G)
    assert z[0] == pytest.approx(hb, abs=5e-3)  # the box
    i_to = round(t_to * FS)
    assert np.max(z[i_to:]) == pytest.approx(hb, abs=5e-3)  # rebound apex
    assert np.min(z[: round(0.8 * FS)]) == pytest.approx(0.0, abs=5e-3)  # contact at 0


def test_projection_is_the_camera_and_travel_ramps(shared_data):
    from bayesjump.simulate.real import marker_motion, project_motion

    s4 = shared_data / "opencap-dj" / "Subject4"
    m = marker_motion(s4 / "DJ1.trc", static=s4 / "static1.trc", append_standing_s=0.5)
    tr = project_motion(
        m, fps=120, distance_m=2.0, travel_m=0.1, noise="none", rng=np.random.default_rng(0)
    )
    Y, Z = tr.traj.extra["Y_m"], tr.traj.extra["Z_m"]
    # an upright pinhole: row = cy - f (Y - h) / Z
    cam = tr.camera
    row = cam.image_h_px / 2 - cam.focal_px * (Y - cam.camera_height_m) / Z
    np.testing.assert_allclose(tr.traj.y_px, row, atol=1e-6)
    (j,) = tr.jumps
    i_to = np.searchsorted(tr.traj.t_s, j.t_takeoff_s)
    assert Z[i_to] == pytest.approx(2.0, abs=1e-2)  # set at take-off (one frame: 1 cm)
    i_ld = np.searchsorted(tr.traj.t_s, j.t_landing_s)
    assert Z[-1] - Z[i_ld] < 0.03  # the ramp stops at the landing
    assert np.max(Y[i_to:i_ld]) == pytest.approx(j.apex_m, abs=5e-3)


def test_sacrum_reference_matches_marker_jump_heights(shared_data):
    """The rise of the motion equals paper 000's marker reference with the static
    trial's standing (bayesjump.reference, an independent implementation)."""
    from bayesjump.reference import marker_jump_heights, read_trc
    from bayesjump.simulate.real import marker_motion, marker_point

    s4 = shared_data / "opencap-dj" / "Subject4"
    for trial in ("DJ1", "DJAsym2"):
        m = marker_motion(s4 / f"{trial}.trc", static=s4 / "static1.trc")
        st = read_trc(s4 / "static1.trc")
        raw = read_trc(s4 / f"{trial}.trc")
        standing = float(np.nanmedian(marker_point(st)[:, 1]))
        (mj,) = marker_jump_heights(raw.t_s, marker_point(raw)[:, 1], standing=standing)
        (j,) = m.jumps
        assert j.standing_before_m != j.standing_before_m  # on the box: no standing before
        assert j.apex_m - standing == pytest.approx(mj.height_m, abs=1e-3)


def test_film_points_is_the_pinhole_by_hand():
    """Side view, 2.5 m, camera 1 m high and upright: a point 1.5 m up sits
    f * 0.5 / 2.5 = 313.3 px above the image centre; lateral lab motion is depth."""
    from bayesjump.camera import CameraSpec
    from bayesjump.simulate.real import film_points

    cam = CameraSpec()
    t = np.linspace(0.0, 1.0, 11)
    p = np.column_stack([np.zeros_like(t), np.full_like(t, 1.5), 0.1 * t])  # forward, up, lat
    t_out = np.array([0.0, 0.5, 1.0])
    x, y, z = film_points(t, p, np.zeros(3), t_out, view="side", distance_m=2.5, camera=cam)
    np.testing.assert_allclose(z, [2.5, 2.55, 2.6])
    np.testing.assert_allclose(y, cam.image_h_px / 2 - cam.focal_px * 0.5 / z, rtol=1e-9)
    np.testing.assert_allclose(x, cam.image_w_px / 2, atol=1e-9)


def test_rebound_references_of_a_drop_jump(shared_data):
    """Subject4's DJ1: the plates' flight-time height is g T^2 / 8 of their flight, and
    the marker's apex lies inside that flight."""
    from bayesjump.simulate.real import rebound_references

    refs, ref, st_t, st_p = rebound_references(
        shared_data / "opencap-dj" / "Subject4", "static1", ["DJ1"], g=9.81
    )
    r = refs["DJ1"]
    T = r["t_landing_s"] - r["t_takeoff_s"]
    assert r["flight_time_s"] == pytest.approx(T)
    assert r["force_flight_m"] == pytest.approx(9.81 * T * T / 8)
    assert r["t_takeoff_s"] < r["t_apex_s"] < r["t_landing_s"]
    assert 0.1 < r["mocap_m"] < 0.6 and r["p"].shape == (r["t_s"].size, 3)
    assert st_p.shape == (st_t.size, 3) and ref[1] == pytest.approx(np.nanmedian(st_p[:, 1]))
