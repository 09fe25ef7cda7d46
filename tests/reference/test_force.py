"""Force-plate readers and heights: synthetic jumps with exact answers, and real data."""

from __future__ import annotations

import numpy as np
import pytest

from bayesjump.errors import InputError, SegmentationError
from bayesjump.reference import analyze_force, body_weight, flight_threshold, read_force
from bayesjump.reference._force import ForceRecord

G = 9.81
FS = 1000.0
# gidiel-fz CMJ, SOURCE.txt (the authors' script): flight 0.511 s
CMJ_FLIGHT_S = 0.511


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
    """SOURCE.txt: at 1000 Hz, BW 663 N, h_flight = h_impulse = 0.320 m (values from the
    authors' script); flight CMJ_FLIGHT_S. Done-when: our two heights agree within 1 cm."""
    for name in ("Single-CMJ-Fz.txt", "Dual-CMJ-Fz.txt"):
        rec = read_force(shared_data / "gidiel-fz" / name, fs_hz=1000)
        (j,) = analyze_force(rec, g=G)
        assert j.body_weight_n == pytest.approx(663, abs=3)
        assert j.flight_time_s == pytest.approx(CMJ_FLIGHT_S, abs=0.003)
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


# --- failures seen on real exports (issue 23, item 14) -------------------------------


def _gidiel(shared_data, name="Single-CMJ-Fz.txt"):
    return read_force(shared_data / "gidiel-fz" / name, fs_hz=1000)


def _authors_cmj(j, tol_imp=0.01, tol_t=0.003):
    """SOURCE.txt, from the authors' script: BW 663 N, h 0.320 m; flight CMJ_FLIGHT_S."""
    assert j.flight_time_s == pytest.approx(CMJ_FLIGHT_S, abs=tol_t)
    assert j.height_flight_time_m == pytest.approx(0.320, abs=0.005)
    assert j.height_impulse_m == pytest.approx(0.320, abs=tol_imp)


def test_flight_threshold_follows_the_flight_noise(shared_data, tmp_path):
    """The real CMJ plus white noise of SD 10 N (peaks of 40 N in flight): the fixed
    20 N threshold broke the flight up; the noise-based one finds it whole."""
    rec = _gidiel(shared_data)
    rng = np.random.default_rng(23)
    noisy = rec.fz_n + rng.normal(0.0, 10.0, rec.fz_n.size)
    p = tmp_path / "noisy.txt"
    np.savetxt(p, noisy, fmt="%.3f")
    nrec = read_force(p, fs_hz=1000)
    (j,) = analyze_force(nrec)
    # the noise moves the quietest window, and with it the start of integration: the
    # impulse height moves by about 1 cm (seeds 1-5: 0.325-0.333 m)
    _authors_cmj(j, tol_imp=0.015)
    assert 40 < j.threshold_n < 70  # median ~1 N + 5 SD of 10 N
    assert j.meta["flight_noise_sd_n"] == pytest.approx(10.0, rel=0.15)
    jumps = analyze_force(nrec, threshold_n=20.0)  # the old default
    assert not any(abs(x.flight_time_s - CMJ_FLIGHT_S) < 0.01 for x in jumps)


def test_clean_flight_threshold_has_a_floor():
    f = np.concatenate([np.full(1000, 700.0), np.zeros(400), np.full(1000, 700.0)])
    thr, level, sd = flight_threshold(f, 1000.0)
    assert (thr, level, sd) == (20.0, 0.0, 0.0)


def test_tared_plate_needs_the_mass(shared_data, tmp_path):
    """The real CMJ written as a plate zeroed with the subject on it (flight reads
    -663 N): a clear error naming the tare and the mass it implies; with the mass the
    authors' results come back."""
    rec = _gidiel(shared_data)
    p = tmp_path / "tared.txt"
    np.savetxt(p, rec.fz_n - 663.0, fmt="%.3f")
    tared = read_force(p, fs_hz=1000)
    with pytest.raises(InputError, match=r"reads -66\d N .* zeroed with the subject") as e:
        analyze_force(tared)
    assert "67." in str(e.value) and "mass" in str(e.value)  # 663 N / 9.81 = 67.6 kg
    (j,) = analyze_force(tared, mass_kg=663.0 / G)
    _authors_cmj(j)
    assert j.flag == "" and "zeroed" in j.meta["notes"][0]
    (w,) = analyze_force(tared, mass_kg=80.0)
    assert "disagrees with the tare" in w.flag


def test_body_weight_refuses_a_restless_window(shared_data):
    """The standing before the real CMJ replaced by bouncing (SD 440 N): no body
    weight from it; the flight time stays, the impulse height is flagged with the SD."""
    rec = _gidiel(shared_data)
    f = rec.fz_n.copy()
    pre = slice(0, 1500)
    f[pre] = 663.0 + 440.0 * np.sign(np.sin(2 * np.pi * 2.5 * rec.t_s[pre]))  # SD 440 N
    with pytest.raises(SegmentationError, match=r"no quiet standing: .* SD of 4\d\d N"):
        body_weight(f[:1500], 1000.0)
    (j,) = analyze_force(ForceRecord(t_s=rec.t_s, fz_n=f, fs_hz=1000.0))
    assert j.flight_time_s == pytest.approx(CMJ_FLIGHT_S, abs=0.003)
    assert np.isnan(j.height_impulse_m) and "no quiet standing" in j.flag
    (ok,) = analyze_force(rec)
    assert ok.body_weight_sd_n == pytest.approx(1.7, abs=0.3)  # reported


def test_drop_from_a_box_on_the_plate(shared_data):
    """gidiel-fz DJ starts off the plate; rebuilt here as a box standing on the plate:
    1 s of its own quiet standing, a 50 ms step off (force ramps to 0), a 0.222 s fall,
    then the real contact and rebound. Auto mode must see the fall as no jump and
    integrate from rest on the box, through the fall, to take-off."""
    rec = _gidiel(shared_data, "Single-DJ-Fz.txt")
    f0 = rec.fz_n
    contact = int(np.flatnonzero(f0 > 100)[0]) - 10  # a little flight before contact
    quiet = f0[-1000:]
    bw = float(quiet.mean())
    n_ramp, n_fall = 50, 222
    ramp = bw * (1 - np.arange(1, n_ramp + 1) / n_ramp)
    f = np.concatenate([quiet, ramp, f0[contact - n_fall : contact], f0[contact:]])
    (j,) = analyze_force(ForceRecord(t_s=np.arange(f.size) / FS, fz_n=f, fs_hz=FS))
    assert j.kind == "dj" and j.impulse_method == "from_box"
    # by hand: rest -> ramp: -g * (mean of 1 - F/W) * 50 ms; the fall (force ~1.7 N) and
    # the contact by the left sum of (F - W)/m up to take-off
    m = bw / G
    takeoff = int(np.flatnonzero((np.arange(f.size) > 1400) & (f < j.threshold_n))[0])
    expected = float(np.sum((f[1000:takeoff] - bw) / m) / FS)
    assert j.v_takeoff_m_per_s == pytest.approx(expected, abs=0.02)
    assert abs(j.height_impulse_m - j.height_flight_time_m) < 0.05
    (cmj,) = analyze_force(rec, kind="cmj")[:1]  # the off-plate original still works
    assert cmj.flight_time_s > 0


def test_opencap_drop_jumps_against_the_markers(shared_data):
    """Plates and markers of the same six drop jumps (Subject4, 100 Hz): the velocity
    change over the rebound's contact by impulse-momentum (static-trial weight) against
    the pelvis markers' (mean of the four ASIS/PSIS) velocity change; with the markers'
    touchdown velocity the take-off velocity against the markers' take-off velocity;
    with the 0.31 m box height instead the flag says the fall was longer."""
    from bayesjump.reference import read_trc

    d = shared_data / "opencap-dj" / "Subject4"
    bw = float(read_force(d / "static1_grf.mot").fz_n.mean())
    for name in ("DJ1", "DJ2", "DJ3", "DJAsym1", "DJAsym2", "DJAsym3"):
        rec = read_force(d / f"{name}_grf.mot")
        m = read_trc(d / f"{name}.trc")
        y = np.mean([m.marker(k)[:, 1] for k in ("L.PSIS", "r.PSIS", "L.ASIS", "r.ASIS")], 0)
        v = np.gradient(y, m.t_s)
        (box,) = analyze_force(rec, body_weight_n=bw, drop_height_m=0.31)
        t_contact = rec.t_s[np.flatnonzero(rec.fz_n > box.threshold_n)[0]]
        v_c = float(np.interp(t_contact, m.t_s, v))
        v_to_mk = float(np.interp(box.t_takeoff_s, m.t_s, v))
        (mk,) = analyze_force(rec, body_weight_n=bw, v_touchdown_m_per_s=v_c)
        assert mk.impulse_method == "touchdown_velocity"
        dv_force = mk.v_takeoff_m_per_s - v_c
        assert dv_force == pytest.approx(v_to_mk - v_c, abs=0.3)
        assert mk.v_takeoff_m_per_s == pytest.approx(v_to_mk, abs=0.3)
        assert -3.0 < v_c < -2.6  # faster than the box's -sqrt(2 g 0.31) = -2.47 m/s
        if box.height_impulse_m - box.height_flight_time_m > 0.03:
            assert "implies a fall of" in box.flag
