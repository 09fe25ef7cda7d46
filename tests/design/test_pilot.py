"""--pilot: the noise the simulator put in is the noise the pilot reads off."""

from __future__ import annotations

import numpy as np
import pytest

from bayesjump.design import pilot_noise
from bayesjump.errors import InputError
from bayesjump.simulate import Perturbations, simulate_trial
from bayesjump.trajectory import Trajectory, write_trajectory


def _trial(tmp_path, noise, amp, seed=0):
    traj, _ = simulate_trial(
        [0.30, 0.28, 0.33],
        standing_m=0.95,
        rng=np.random.default_rng(seed),
        perturbations=Perturbations(noise=noise, noise_px=amp),
    )
    path = tmp_path / f"{noise}.csv"
    write_trajectory(traj, path)
    return path


def test_pilot_recovers_fractal_amplitude(tmp_path):
    p = pilot_noise(_trial(tmp_path, "fractal", 2.0))
    assert p.kind == "fractal"
    assert p.noise_px == pytest.approx(2.0, rel=0.35)
    assert p.fps == pytest.approx(240.0)


def test_pilot_recovers_white_noise(tmp_path):
    p = pilot_noise(_trial(tmp_path, "gaussian", 1.5))
    assert p.kind == "gaussian"
    assert p.noise_px == pytest.approx(1.5, rel=0.15)  # SD = A / 1.96 over ~1000 frames
    assert abs(p.lag1) < 0.15


def test_pilot_without_quiet_phase_says_so(tmp_path):
    t = np.arange(600) / 240.0
    y = 900 + 200 * np.sin(2 * np.pi * 1.5 * t)  # never still
    path = tmp_path / "moving.csv"
    write_trajectory(Trajectory(t, np.zeros_like(t), y), path)
    with pytest.raises(InputError, match="no quiet phase"):
        pilot_noise(path)


def test_cli_pilot_without_quiet_phase_is_one_line_exit_2(tmp_path, capsys):
    from bayesjump.cli._main import main

    t = np.arange(600) / 240.0
    path = tmp_path / "moving.csv"
    write_trajectory(Trajectory(t, np.zeros_like(t), 900 + 200 * np.sin(9.4 * t)), path)
    rc = main(["design", "--pilot", str(path), "--method", "classic", "-o", str(tmp_path / "d")])
    err = capsys.readouterr().err.strip()
    assert rc == 2
    assert len(err.splitlines()) == 1
    assert str(path) in err and "no quiet phase" in err
    assert not (tmp_path / "d" / "design.json").exists()
