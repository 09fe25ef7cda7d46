"""Lab export formats: each read back to the same force or markers as the original file.

The originals are the real recordings in ../shared/data (gidiel-fz plates FP1/FP2 at
1000 Hz, opencap-dj markers); the exports are written as Nexus, Excel and C3D write them
(tests/reference/labfiles.py).
"""

from __future__ import annotations

import numpy as np
import pytest
from labfiles import write_force_c3d, write_force_xlsx, write_vicon_csv

from bayesjump.errors import InputError
from bayesjump.reference import analyze_force, read_force, read_markers, read_trc

FS = 1000.0


@pytest.fixture
def dual_cmj(shared_data):
    """The two plates of gidiel-fz Dual-CMJ (N) and the authors' results."""
    rec = read_force(shared_data / "gidiel-fz" / "Dual-CMJ-Fz.txt", fs_hz=FS)
    d = np.loadtxt(shared_data / "gidiel-fz" / "Dual-CMJ-Fz.txt", skiprows=1)
    assert rec.fz_n == pytest.approx(d.sum(axis=1))
    return d[:, 0], d[:, 1]


def _same_jump(rec):
    (j,) = analyze_force(rec)
    # SOURCE.txt (the authors' script): BW 663 N, flight 0.511 s, h = 0.320 m
    assert j.body_weight_n == pytest.approx(663, abs=3)
    assert j.flight_time_s == pytest.approx(0.511, abs=0.003)
    assert j.height_flight_time_m == pytest.approx(0.320, abs=0.005)
    return j


def test_xlsx_with_title_and_units(tmp_path, dual_cmj):
    p = write_force_xlsx(tmp_path / "cmj.xlsx", FS, list(dual_cmj))
    rec = read_force(p)
    assert rec.fs_hz == pytest.approx(FS)
    assert rec.columns == ("FP1 Fz (N)", "FP2 Fz (N)")
    assert rec.fz_n == pytest.approx(dual_cmj[0] + dual_cmj[1])
    _same_jump(rec)


def test_vicon_nexus_devices_block(tmp_path, dual_cmj):
    """Nexus writes Fz negative under load: the reader turns it positive and says so."""
    p = write_vicon_csv(tmp_path / "cmj.csv", list(dual_cmj), FS)
    rec = read_force(p)
    assert rec.fs_hz == FS and len(rec.columns) == 2
    assert all(c.endswith("- Force Fz") for c in rec.columns)
    assert rec.fz_n == pytest.approx(dual_cmj[0] + dual_cmj[1], abs=1e-5)
    assert any("negative" in n for n in rec.notes)
    _same_jump(rec)
    with pytest.raises(InputError, match="given but the file says 1000"):
        read_force(p, fs_hz=500)


def test_c3d_analog_force(tmp_path, dual_cmj):
    pytest.importorskip("ezc3d")
    p = write_force_c3d(tmp_path / "cmj.c3d", FS, list(dual_cmj))
    rec = read_force(p)
    assert rec.columns == ("Force.Fz1", "Force.Fz2") and rec.fs_hz == FS
    assert rec.fz_n == pytest.approx((dual_cmj[0] + dual_cmj[1])[: rec.fz_n.size], abs=1e-3)
    _same_jump(rec)


def test_european_csv(tmp_path, dual_cmj):
    a, b = dual_cmj
    lines = ["Zeit (s);FP1;FP2"] + [
        f"{i / FS:.3f};{x:.3f};{y:.3f}".replace(".", ",")
        for i, (x, y) in enumerate(zip(a, b, strict=True))
    ]
    p = tmp_path / "eu.csv"
    p.write_text("\n".join(lines), encoding="cp1252")
    rec = read_force(p, fs_hz=FS)
    assert rec.fz_n == pytest.approx(a + b, abs=1e-3)


def test_vicon_trajectories_match_the_trc(tmp_path, shared_data):
    """opencap-dj DJ1 (Y up, m) written as Nexus markers (Z up, mm, gaps empty)."""
    trc = read_trc(shared_data / "opencap-dj" / "Subject4" / "DJ1.trc")
    names = ["L.PSIS", "r.PSIS"]
    mm = {}
    for n in names:
        xyz = trc.marker(n) * 1000.0
        mm[n] = np.stack([xyz[:, 0], -xyz[:, 2], xyz[:, 1]], axis=1)  # Y up -> Z up
    mm["L.PSIS"][5:8] = np.nan  # a gap
    p = write_vicon_csv(tmp_path / "dj.csv", None, FS, markers_mm=mm, marker_rate_hz=100)
    m = read_markers(p)
    assert m.rate_hz == 100 and m.meta["up_axis"] == "Z"
    assert m.marker("r.PSIS")[:, 2] == pytest.approx(trc.marker("r.PSIS")[:, 1], abs=1e-8)
    assert m.marker("Jumper:r.PSIS") is m.marker("r.PSIS")
    assert np.isnan(m.marker("L.PSIS")[5:8]).all()
    assert m.t_s == pytest.approx(trc.t_s - trc.t_s[0], abs=1e-9)


def test_one_file_with_devices_and_trajectories(tmp_path):
    fz = np.concatenate([np.full(500, 700.0), np.zeros(400), np.full(600, 700.0)])
    xyz = np.zeros((150, 3))
    xyz[:, 2] = 1000.0
    p = write_vicon_csv(tmp_path / "both.csv", [fz], FS, markers_mm={"SACR": xyz})
    assert read_force(p).fz_n == pytest.approx(fz)
    assert read_markers(p).marker("SACR")[:, 2] == pytest.approx(1.0)


@pytest.mark.parametrize(
    ("name", "content", "match"),
    [
        ("f.txt", b"\xff\xfe\x00F\x00z\x00\n\x001\x00", "binary"),
        ("f.xls", b"\xd0\xcf\x11\xe0\xa1\xb1\x1a\xe1" + b"\0" * 100, "legacy Excel"),
        ("f.csv", b"\xd0\xcf\x11\xe0\xa1\xb1\x1a\xe1" + b"\0" * 100, "legacy Excel"),
        ("f.csv", b"PK\x03\x04" + b"\x01" * 100, "rename it to .xlsx"),
        ("f.xlsx", b"PK\x03\x04" + b"\x01" * 100, "not a readable .xlsx"),
        ("f.xlsx", b"Fz\n700\n", "not a readable .xlsx"),
        ("f.c3d", b"\x02\x10" + b"\0" * 100, "not a C3D file"),
        ("f.csv", b"Devices\n1000\n,,a\nFrame,Sub Frame,Fz\n,,N\n1,0,x\n", "non-numeric"),
        ("f.csv", "time,Fz\n" + "\n".join(f"{i / 100},{700 - i}" for i in range(5)), "5 rows"),
    ],
)
def test_unreadable_files_say_so_in_one_line(tmp_path, name, content, match):
    p = tmp_path / name
    p.write_bytes(content if isinstance(content, bytes) else content.encode())
    with pytest.raises(InputError, match=match) as e:
        read_force(p, fs_hz=FS)
    assert "\n" not in str(e.value) and str(p) in str(e.value)


def test_xlsx_no_longer_a_unicode_error(tmp_path):
    """The reported failure: an .xlsx handed to the reader gave UnicodeDecodeError."""
    openpyxl = pytest.importorskip("openpyxl")
    wb = openpyxl.Workbook()
    wb.active.append(["Fz"])
    for v in [700.0] * 20:
        wb.active.append([v])
    wb.save(tmp_path / "w.xlsx")
    rec = read_force(tmp_path / "w.xlsx", fs_hz=100)
    assert rec.fz_n.size == 20 and rec.columns == ("Fz",)
    (tmp_path / "w.xlsx").rename(tmp_path / "w.csv")  # an xlsx saved under a CSV name
    with pytest.raises(InputError, match="Excel workbook"):
        read_force(tmp_path / "w.csv", fs_hz=100)
