"""Smoke runs of experiments/pose (three trackers; the drawn motion-capture body) at a tiny
size. Slow, and they need the optional pose extra (skipped without it; CI does not
install it)."""

from __future__ import annotations

import json

import pytest

from bayesjump.track.pose import pose_available

pytestmark = [
    pytest.mark.slow,
    pytest.mark.skipif(
        not pose_available(),
        reason="the optional pose extra is not installed (./dev setup --pose); CI does "
        "not install it",
    ),
]


def test_compare_tiny(tmp_path, capsys):
    from experiments.pose import compare as mod

    assert mod.main(["--clips", "3", "--fps", "30", "--out", str(tmp_path)]) == 0
    t = json.loads((tmp_path / "compare.json").read_text())
    # the marker on a rendered clip is near exact; every tracker measured every jump
    assert abs(t["clips"]["aruco"]["bias_cm"]) < 0.5
    assert all(t["clips"][k]["jumps_measured"] == "6/6" for k in ("aruco", "face", "pose"))
    assert "| pose |" in capsys.readouterr().out


def test_mocap_one_trial(tmp_path, capsys, shared_data):
    from experiments.pose import mocap as mod

    code = mod.main(["--data", str(shared_data), "--trials", "1", "--out", str(tmp_path)])
    assert code == 0
    (row,) = json.loads((tmp_path / "mocap.json").read_text())["rows"]
    assert row["trial"] == "Subject4/DJ1" and row["tracked"] == "269/269"
    # the pelvis is near the drawn hip joint centres (within 10 cm) and follows them
    assert abs(row["pose_minus_hip_cm"]) < 10 and row["pose_minus_hip_sd_cm"] < 5
    assert 'point = "pose"' in capsys.readouterr().out
