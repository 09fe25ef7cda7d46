"""Parabola fit and height formulas against hand-worked values."""

import numpy as np
import pytest

from bayesjump.classic import fit_parabola, flight_time_height_m, jump_height_m, scale_m_per_px


def test_hand_worked_parabola():
    # y = 3 t^2 - 2 t + 5 (rows). Vertex at t = 2/(2*3) = 1/3, row 5 - 4/12 = 14/3.
    t = np.array([-1.0, 0.0, 0.5, 1.0, 2.0])
    y = 3 * t**2 - 2 * t + 5
    p = fit_parabola(t, y)
    assert p.a_px_per_s2 == pytest.approx(3.0, abs=1e-12)
    assert p.t_apex_s == pytest.approx(1 / 3, abs=1e-12)
    assert p.apex_row_px == pytest.approx(14 / 3, abs=1e-12)
    assert p.rmse_px == pytest.approx(0.0, abs=1e-12)
    np.testing.assert_allclose(p(t), y, atol=1e-12)


def test_rmse_of_known_residuals():
    # Residuals +1, -1, +1, -1 ... around an exact parabola that the +-1 pattern
    # cannot be absorbed into: alternating signs on 6 symmetric points.
    t = np.linspace(-1, 1, 6)
    base = 2 * t**2
    # Project an alternating pattern off the parabola space by hand: least squares of
    # [1,-1,1,-1,1,-1] on (t^2, t, 1) leaves a residual whose RMS we compute with lstsq
    # written out independently here.
    e = np.array([1.0, -1, 1, -1, 1, -1])
    X = np.stack([t**2, t, np.ones(6)], 1)
    r = e - X @ np.linalg.solve(X.T @ X, X.T @ e)
    p = fit_parabola(t, base + e)
    assert p.rmse_px == pytest.approx(np.sqrt(np.mean(r**2)), rel=1e-10)


def test_scale_and_height():
    # A ball dropped under g = 9.81 observed at 100 px/m moves y = 100 * 9.81/2 t^2 rows.
    a = 100 * 9.81 / 2
    k = scale_m_per_px(a, 9.81)
    assert k == pytest.approx(0.01)
    # 35 px between standing and apex at 1 cm/px: 0.35 m.
    assert jump_height_m(k, 500.0, 465.0) == pytest.approx(0.35)


def test_flight_time_height():
    # A 0.5 s flight under 9.81: H = 9.81 * 0.25 / 8 = 0.3065625 m.
    assert flight_time_height_m(0.5, 9.81) == pytest.approx(0.3065625)


def test_time_offset_does_not_hurt_conditioning():
    t = np.linspace(0, 0.4, 97) + 3600.0  # an hour into the recording
    y = 1200.0 * (t - 3600.2) ** 2 + 400.0
    p = fit_parabola(t, y)
    assert p.t_apex_s == pytest.approx(3600.2, abs=1e-9)
    assert p.apex_row_px == pytest.approx(400.0, abs=1e-6)
