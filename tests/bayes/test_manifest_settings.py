"""Per-trial settings in a study manifest (issue 23 item 6): trials of different
protocols, gravity and frame sizes pool in one study."""

from __future__ import annotations

import argparse

import numpy as np
import pytest

from bayesjump.classic import ClassicConfig
from bayesjump.errors import InputError
from bayesjump.manifest import read_manifest
from bayesjump.trajectory import Trajectory, write_trajectory


def _write(tmp_path, text: str, files=("a.csv", "b.csv")):
    for f in files:
        t = np.arange(10) / 240
        write_trajectory(Trajectory(t, t, t), tmp_path / f)
    m = tmp_path / "manifest.csv"
    m.write_text(text)
    return m


def test_optional_settings_are_read_per_row(tmp_path):
    m = _write(
        tmp_path,
        "subject,trial,path,g,protocol,standing,quiet_window_s,tracker,image_w_px,image_h_px\n"
        "S1,1,a.csv,9.8123,paper000,,,,720,1280\n"
        "S1,2,b.csv,,,after,adaptive,face,,\n",
    )
    a, b = read_manifest(m)
    assert a.g == 9.8123 and a.protocol == "paper000" and a.standing is None
    assert (a.image_w_px, a.image_h_px) == (720, 1280) and a.tracker is None
    assert a.classic_overrides() == {}
    assert b.g is None and b.standing == "after" and b.tracker == "face"
    assert b.classic_overrides() == {"standing": "after", "quiet": "adaptive"}


def test_a_fixed_quiet_window_and_a_standing_row(tmp_path):
    m = _write(tmp_path, "subject,trial,path,standing,quiet_window_s\nS1,1,a.csv,912.5,0.5\n")
    (a,) = read_manifest(m)
    assert a.classic_overrides() == {"standing": 912.5, "quiet": "fixed", "quiet_window_s": 0.5}


@pytest.mark.parametrize(
    ("cols", "cells", "match"),
    [
        ("g", "98.1", "not an Earth surface gravity"),
        ("protocol", "webering", "protocol 'webering' is unknown"),
        ("standing", "middle", "standing 'middle' must be"),
        ("quiet_window_s", "-1", "must be positive"),
        ("tracker", "openpose", "tracker 'openpose' is unknown"),
        ("image_w_px,image_h_px", "720,", "give both image_w_px and image_h_px"),
        ("image_w_px,image_h_px", "720.5,1280", "whole number of pixels"),
        ("g,latitude", "9.81,52", "g or latitude/altitude, not both"),
    ],
)
def test_bad_settings_name_the_line(tmp_path, cols, cells, match):
    m = _write(tmp_path, f"subject,trial,path,{cols}\nS1,1,a.csv,{cells}\n")
    with pytest.raises(InputError, match=match) as e:
        read_manifest(m)
    assert "manifest.csv" in str(e.value) and "2" in str(e.value)


def test_rows_become_per_trial_classic_configs(tmp_path):
    """What `fit` builds from each row: the row's protocol and settings over the
    command line's."""
    from bayesjump.cli._common import add_classic_options, classic_config_from_args

    p = argparse.ArgumentParser()
    add_classic_options(p)
    args = p.parse_args(["--quiet-ptp", "0.05"])
    m = _write(
        tmp_path,
        "subject,trial,path,protocol,standing\nS1,1,a.csv,paper000,\nS1,2,b.csv,,after\n",
    )
    a, b = read_manifest(m)
    ca = classic_config_from_args(args, protocol=a.protocol, extra=a.classic_overrides())
    cb = classic_config_from_args(args, protocol=b.protocol, extra=b.classic_overrides())
    assert ca == ClassicConfig.paper000(quiet_ptp_frac=0.05)
    assert cb == ClassicConfig(standing="after", quiet_ptp_frac=0.05)


def test_prepare_study_uses_each_trials_own_config():
    """Two copies of one trial whose only quiet phase follows the landing: the default
    protocol measures it, paper 000's (a 1 s window before) cannot; pooled in one study,
    each trial keeps its own protocol."""
    from bayesjump.bayes.study import prepare_study
    from bayesjump.simulate import simulate_trial

    traj, truth = simulate_trial([0.3], standing_m=1.0, rng=np.random.default_rng(5))
    g = truth[0]["g"]
    keep = traj.t_s >= truth[0]["t_apex_s"] - 0.9  # the quiet phase before is cut off
    cut = Trajectory(
        traj.t_s[keep] - traj.t_s[keep][0],
        traj.x_px[keep],
        traj.y_px[keep],
        size_px=traj.size_px[keep],
        meta=traj.meta,
    )
    prep = prepare_study([("A", "1", cut, g, None), ("A", "2", cut, g, ClassicConfig.paper000())])
    (r1,) = prep.classic[("A", "1")]
    (r2,) = prep.classic[("A", "2")]
    assert r1.flag == "" and r1.standing_window == "after"
    assert abs(r1.height_m - 0.3) < 5e-3
    assert "quiet" in r2.flag
