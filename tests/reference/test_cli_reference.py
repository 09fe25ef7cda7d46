"""``bayesjump reference``: the library's force and marker readers behind a command."""

from __future__ import annotations

import csv

import numpy as np
import pytest

from bayesjump.cli._main import main


def test_tared_plate_on_the_command_line(shared_data, tmp_path, capsys):
    """The gidiel CMJ written as a tared plate: one line and exit 2 without the mass;
    with --mass-kg the authors' height (SOURCE.txt: 0.320 m) in the CSV."""
    f = np.loadtxt(shared_data / "gidiel-fz" / "Single-CMJ-Fz.txt")
    p = tmp_path / "tared.txt"
    np.savetxt(p, f - 663.0, fmt="%.3f")
    assert main(["reference", str(p), "--fs-hz", "1000"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "--mass-kg" in err and "zeroed" in err
    out = tmp_path / "force.csv"
    assert main(["reference", str(p), "--fs-hz", "1000", "--mass-kg", "67.58", "-o", str(out)]) == 0
    (row,) = list(csv.DictReader(out.read_text().splitlines()))
    assert float(row["height_flight_time_m"]) == pytest.approx(0.320, abs=0.005)
    assert float(row["height_impulse_m"]) == pytest.approx(0.320, abs=0.01)
    assert "zeroed" in capsys.readouterr().err  # the correction is said


def test_marker_file(shared_data, tmp_path):
    """opencap-dj DJ1 sacrum marker against the static trial's standing (SOURCE.txt:
    PSIS 1.011 m): the rebound rises 0.25-0.35 m above it."""
    out = tmp_path / "m.csv"
    trc = shared_data / "opencap-dj" / "Subject4" / "DJ1.trc"
    rc = main(["reference", str(trc), "--marker", "L.PSIS", "--standing", "1.011", "-o", str(out)])
    assert rc == 0
    rows = list(csv.DictReader(out.read_text().splitlines()))
    assert rows and 0.25 < max(float(r["height_m"]) for r in rows) < 0.4


def test_unreadable_file(tmp_path, capsys):
    p = tmp_path / "x.xls"
    p.write_bytes(b"\xd0\xcf\x11\xe0\xa1\xb1\x1a\xe1" + b"\0" * 64)
    assert main(["reference", str(p)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "xls" in err
