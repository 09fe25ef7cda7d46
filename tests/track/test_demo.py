"""`bayesjump demo` end to end, at a small size (the full-size run is in the report)."""

from __future__ import annotations

from bayesjump.cli import main
from bayesjump.jumptable import read_jump_table
from bayesjump.trajectory import read_trajectory


def test_demo_small(tmp_path, capsys):
    out = tmp_path / "demo"
    code = main(["demo", "-o", str(out), "--size", "540x960", "--heights", "0.3", "--no-progress"])
    assert code == 0
    text = capsys.readouterr().out
    assert str(out.resolve()) in text and "true [cm]" in text
    for name in (
        "demo.mp4",
        "demo.truth.csv",
        "trajectory.csv",
        "jumps.csv",
        "trajectory.png",
        "overlay.mp4",
    ):
        assert (out / name).stat().st_size > 0, name
    rows = read_jump_table(out / "jumps.csv")
    assert len(rows) == 1 and rows[0]["flag"] == ""
    assert abs(float(rows[0]["height_m"]) - 0.3) < 0.005
    assert float(rows[0]["height_true_m"]) == 0.3
    assert read_trajectory(out / "trajectory.csv").meta["tracker"] == "aruco"


def test_demo_bad_size_exit_2(tmp_path, capsys):
    assert main(["demo", "-o", str(tmp_path), "--size", "big"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--size" in err[0]
