"""Force-plate readers and heights: synthetic jumps with exact answers, and real data."""

from __future__ import annotations

import numpy as np
import pytest

from bayesjump.errors import InputError
from bayesjump.reference import analyze_force, body_weight, read_force
from bayesjump.reference._force import ForceRecord

G = 9.81
FS = 1000.0


def _cmj(bw=700.0, a1=-4.0, t1=0.25, a2=12.0, t2=0.3, quiet_s=1.5):
    """Quiet standing, unweighting (net accel a1 for t1), push (a2 for t2), flight,
    landing and quiet standing. Take-off velocity v = a1 t1 + a2 t2 exactly; the
    centre of mass lands at its take-off height, so T = 2 v / g."""
    m = bw / G
    v = a1 * t1 + a2 * t2
    T = 2 * v / G
    n = lambda s: round(s * FS)  # noqa: E731
    f = np.concatenate(
        [
            np.full(n(quiet_s), bw),
            np.full(n(t1), m * (G + a1)),
            np.full(n(t2), m * (G + a2)),
            np.zeros(n(T)),
            np.full(n(0.2), m * (G + v / 0.2)),  # stop the landing in 0.2 s
            np.full(n(1.5), bw),
        ]
    )
    return ForceRecord(t_s=np.arange(f.size) / FS, fz_n=f, fs_hz=FS), v, T


def test_synthetic_cmj_heights():
    rec, v, T = _cmj()
    (j,) = analyze_force(rec, g=G)
    assert j.kind == "cmj"
    assert j.body_weight_n == pytest.approx(700.0)
    assert j.flight_time_s == pytest.approx(T, abs=2e-3)
    # one 1 ms sample of T is 1.3 mm of height
    assert j.height_flight_time_m == pytest.approx(G * T**2 / 8, abs=2e-3)
    assert j.v_takeoff_m_per_s == pytest.approx(v, abs=0.01)
    assert j.height_impulse_m == pytest.approx(v**2 / (2 * G), abs=1e-3)
    # rise before take-off: v(t) piecewise linear from rest -> exact double integral
    z = -4.0 * 0.25**2 / 2 + (-4.0 * 0.25) * 0.3 + 12.0 * 0.3**2 / 2
    assert j.com_takeoff_m == pytest.approx(z, abs=2e-3)
    assert j.flag == ""


def test_synthetic_drop_jump_both_impulse_methods():
    """Off the plate (box), contact at -sqrt(2 g 0.3), push to +v, flight, landing,
    quiet standing."""
    bw, m = 650.0, 650.0 / G
    v0, v1 = -np.sqrt(2 * G * 0.3), 2.2
    tc = 0.25
    T = 2 * v1 / G
    n = lambda s: round(s * FS)  # noqa: E731
    f = np.concatenate(
        [
            np.zeros(n(0.5)),
            np.full(n(tc), m * (G + (v1 - v0) / tc)),
            np.zeros(n(T)),
            np.full(n(0.25), m * (G + v1 / 0.25)),
            np.full(n(1.5), bw),
        ]
    )
    rec = ForceRecord(t_s=np.arange(f.size) / FS, fz_n=f, fs_hz=FS)
    (j,) = analyze_force(rec, g=G)
    assert j.kind == "dj" and j.impulse_method == "landing"
    assert j.body_weight_n == pytest.approx(bw)
    assert j.flight_time_s == pytest.approx(T, abs=2e-3)
    assert j.height_impulse_m == pytest.approx(v1**2 / (2 * G), abs=2e-3)
    (j2,) = analyze_force(rec, g=G, drop_height_m=0.3)
    assert j2.impulse_method == "drop_height"
    assert j2.v_takeoff_m_per_s == pytest.approx(v1, abs=0.01)


def test_body_weight_finds_the_quiet_window():
    rng = np.random.default_rng(0)
    f = np.concatenate([rng.normal(700, 30, 500), rng.normal(712, 1.0, 600), np.zeros(300)])
    w, sd, at = body_weight(f, 1000.0, window_s=0.5)
    assert w == pytest.approx(712, abs=0.3) and sd < 1.5 and at >= 500


def test_plain_text_needs_a_rate(tmp_path):
    p = tmp_path / "fz.txt"
    p.write_text("\n".join(["700.0"] * 50))
    with pytest.raises(InputError, match="sampling rate"):
        read_force(p)
    rec = read_force(p, fs_hz=500)
    assert rec.fs_hz == 500 and rec.t_s[-1] == pytest.approx(49 / 500)


def test_csv_with_time_and_named_columns(tmp_path):
    p = tmp_path / "grf.csv"
    rows = ["time,Fz_left,Fz_right,torque_y"] + [
        f"{i / 200:.3f},{300 + i},{400.0},{9.0}" for i in range(40)
    ]
    p.write_text("\n".join(rows))
    rec = read_force(p)
    assert rec.fs_hz == pytest.approx(200)
    assert rec.columns == ("Fz_left", "Fz_right")
    assert rec.fz_n[3] == pytest.approx(703.0)
    with pytest.raises(InputError, match="time column says"):
        read_force(p, fs_hz=1000)


def test_gidiel_cmj_flight_time_and_impulse_agree(shared_data):
    """SOURCE.txt: at 1000 Hz, BW 663 N, flight 0.511 s, h_flight = h_impulse = 0.320 m
    (values from the authors' script). Done-when: our two heights agree within 1 cm."""
    for name in ("Single-CMJ-Fz.txt", "Dual-CMJ-Fz.txt"):
        rec = read_force(shared_data / "gidiel-fz" / name, fs_hz=1000)
        (j,) = analyze_force(rec, g=G)
        assert j.body_weight_n == pytest.approx(663, abs=3)
        assert j.flight_time_s == pytest.approx(0.511, abs=0.003)
        assert abs(j.height_flight_time_m - j.height_impulse_m) < 0.01
        assert j.height_flight_time_m == pytest.approx(0.320, abs=0.005)
        assert j.height_impulse_m == pytest.approx(0.320, abs=0.01)


def test_gidiel_squat_and_drop_jump(shared_data):
    sj = analyze_force(read_force(shared_data / "gidiel-fz" / "Single-SJ-Fz.txt", fs_hz=1000))
    assert len(sj) == 1
    assert abs(sj[0].height_flight_time_m - sj[0].height_impulse_m) < 0.01
    dj = analyze_force(read_force(shared_data / "gidiel-fz" / "Single-DJ-Fz.txt", fs_hz=1000))
    # the fall from the box starts off the plate: one jump, the rebound
    assert len(dj) == 1 and dj[0].kind == "dj"
    assert abs(dj[0].height_flight_time_m - dj[0].height_impulse_m) < 0.01


def test_opensim_files(shared_data):
    """acl-sj-force (CSV after endheader, 1000 Hz, three jumps; SOURCE.txt flights of
    BFR010: 0.311 / 0.317 / 0.327 s) and opencap-dj .mot (100 Hz)."""
    rec = read_force(shared_data / "acl-sj-force" / "BFR010_squat_jump.csv")
    assert rec.fs_hz == pytest.approx(1000) and rec.columns == (
        "ground_force1_vy",
        "ground_force2_vy",
    )
    jumps = analyze_force(rec, body_weight_n="trial_mean", integrate_from="start")
    assert [round(j.flight_time_s, 2) for j in jumps] == pytest.approx(
        [0.31, 0.32, 0.33], abs=0.011
    )
    mot = read_force(shared_data / "opencap-dj" / "Subject4" / "DJ1_grf.mot")
    assert mot.fs_hz == pytest.approx(100)
    # plates 1 and 2 (plate 3 is in the file, all zeros)
    assert mot.columns[:2] == ("ground_force_1_vy", "ground_force_2_vy")
    (j,) = analyze_force(mot)  # no quiet standing in the 2.7 s trial: flagged, kept
    assert 0.3 < j.flight_time_s < 0.5 and "body weight" in j.flag
