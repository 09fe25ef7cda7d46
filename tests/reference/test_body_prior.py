"""The body prior's pooled summary and its file, by hand on made-up jumps."""

from __future__ import annotations

import numpy as np
import pytest

from bayesjump.body import load_body_prior
from bayesjump.reference.body_prior import summarize, toml_text


def _jump(subject, curvature, offset, wave_mm=0.0, apex_mm=0.0):
    # the window's deficit is the flight's plus 0.01 here, so the two can be told apart
    return {
        "subject": subject,
        "point": "sacrum",
        "curvature": curvature,
        "window_curvature": curvature + 0.01,
        "window_apex_m": apex_mm / 1000,
        "takeoff_offset_m": offset,
        "wave_rms_m": 0.002,
        "s": np.array([0.0, 0.5, 1.0]),
        "wave": np.full(3, wave_mm / 1000),
    }


# each person's two waves are flat, 1 mm and 3 mm (A) or -1 and 1 mm (B): about the
# person's mean every residual is 1 mm, and with one degree of freedom per person and
# point, the jump RMS is sqrt(2 x 1 mm^2 / 1) = sqrt(2) mm
# apexes: A -6 and -4 mm (mean -5), B +3 and +5 mm (mean +4): mean -0.5 mm, people SD
# 9 / sqrt(2) mm, jumps about their person's mean +-1 mm (2 dof): jump SD sqrt(2) mm
JUMPS = [
    _jump("A", 0.02, 0.04, 1.0, -6.0),
    _jump("A", 0.04, 0.06, 3.0, -4.0),
    _jump("B", 0.06, 0.10, -1.0, 3.0),
    _jump("B", 0.08, 0.12, 1.0, 5.0),
    _jump("A", 0.5, 0.5, 9.0) | {"point": "c7"},
]


def test_summarize_pools_subject_means_by_hand(tmp_path):
    s = summarize(JUMPS, "sacrum", subjects=["A", "B"], wave=(0.01, 0.5))
    # the window's deficits: subject means 0.04 and 0.08: mean 0.06, SD sqrt(2) * 0.02;
    # within-subject deviations +-0.01 (four of them, 2 dof): jump SD sqrt(4e-4 / 2)
    assert s["curvature_mean"] == pytest.approx(0.06)
    assert s["curvature_subject_sd"] == pytest.approx(np.sqrt(2) * 0.02)
    assert s["curvature_jump_sd"] == pytest.approx(np.sqrt(4e-4 / 2))
    assert s["flight_curvature_mean"] == pytest.approx(0.05)
    assert s["apex_mean_m"] == pytest.approx(-0.5e-3)
    assert s["apex_subject_sd_m"] == pytest.approx(9e-3 / np.sqrt(2))
    assert s["apex_jump_sd_m"] == pytest.approx(np.sqrt(2) * 1e-3)
    assert s["takeoff_offset_mean_m"] == pytest.approx(0.08)
    assert (s["wave_sd_m"], s["wave_length_rel"]) == (0.01, 0.5)
    assert s["wave_jump_rms_m"] == pytest.approx(np.sqrt(2) * 1e-3)
    path = tmp_path / "sacrum.toml"
    path.write_text(toml_text(s, "made up"))
    p = load_body_prior(path)
    assert p.point == "sacrum" and p.curvature_mean == pytest.approx(0.06, abs=1e-4)
    assert p.apex_mean_m == pytest.approx(-0.5e-3, abs=1e-4)
    assert p.apex_subject_sd_m == pytest.approx(9e-3 / np.sqrt(2), abs=1e-4)
    assert p.takeoff_offset_mean_m == pytest.approx(0.08, abs=1e-4)
    assert p.wave_jump_rms_m == pytest.approx(np.sqrt(2) * 1e-3, abs=1e-4)
