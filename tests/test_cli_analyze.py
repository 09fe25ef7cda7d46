"""`bayesjump analyze` end to end on a trajectory file, and its bad-input behaviour."""

import csv
import subprocess
import sys

import numpy as np
import pytest

from bayesjump.cli import main
from bayesjump.trajectory import write_trajectory

from helpers import G, as_trajectory, hand_trial


@pytest.fixture
def trial_csv(tmp_path):
    tr = hand_trial((0.3, 0.22, 0.4))
    return tr, write_trajectory(as_trajectory(tr), tmp_path / "trial.csv")


def test_analyze_writes_the_jump_table(trial_csv, tmp_path, capsys):
    tr, path = trial_csv
    out = tmp_path / "jumps.csv"
    assert main(["analyze", str(path), "--g", str(G), "-o", str(out)]) == 0
    text = capsys.readouterr().out
    assert "3 jump(s)" in text and "30.00" in text
    rows = list(csv.DictReader(out.read_text().splitlines()))
    assert list(rows[0])[:11] == [
        "jump",
        "t_takeoff_s",
        "t_apex_s",
        "t_landing_s",
        "height_m",
        "k_m_per_px",
        "rmse_px",
        "n_points",
        "flight_time_s",
        "height_flight_time_m",
        "flag",
    ]
    got = np.array([float(r["height_m"]) for r in rows])
    np.testing.assert_allclose(got, tr.heights_m, atol=1e-5)


def test_no_checks_leaves_the_check_columns_empty_and_keeps_the_heights(trial_csv, tmp_path):
    tr, path = trial_csv
    out = tmp_path / "jumps.csv"
    assert main(["analyze", str(path), "--g", str(G), "-o", str(out), "--no-checks"]) == 0
    rows = list(csv.DictReader(out.read_text().splitlines()))
    assert all(r["outlier_score"] == "" and "--no-checks" in r["outlier_flag"] for r in rows)
    got = np.array([float(r["height_m"]) for r in rows])
    np.testing.assert_allclose(got, tr.heights_m, atol=1e-5)


def test_latitude_changes_scale(trial_csv, tmp_path):
    _tr, path = trial_csv
    out = tmp_path / "j.csv"
    main(["analyze", str(path), "--latitude", "0", "--altitude", "0", "-o", str(out)])
    h = float(next(csv.DictReader(out.read_text().splitlines()))["height_m"])
    # Heights scale with g: the file was made with 9.81, read with 9.780327.
    assert h == pytest.approx(0.3 * 9.780327 / G, rel=1e-6)


@pytest.mark.parametrize(
    ("content", "needle"),
    [
        (None, "no such file"),
        ("t_s,x_px\n0,1\n", "line 1: missing column"),
        ("t_s,x_px,y_px\n0,1,2\n0.1,x,2\n", "line 3: column 'x_px'"),
        ("t_s,x_px,y_px\n0,1,2\n0,1,2\n", "line 3: timestamp"),
        ("t_s,x_px,y_px\n0,1,2\n0.1,1,2\n", "valid frames"),
        ("t_s,x_px,y_px\n" + "".join(f"{i / 240},1,900\n" for i in range(500)), "no jump found"),
    ],
)
def test_bad_input_is_one_line_exit_2(tmp_path, content, needle):
    p = tmp_path / "bad.csv"
    if content is not None:
        p.write_text(content)
    r = subprocess.run(
        [sys.executable, "-m", "bayesjump", "analyze", str(p)],
        capture_output=True,
        text=True,
        check=False,
    )
    assert r.returncode == 2
    err = r.stderr.strip().splitlines()
    assert len(err) == 1, r.stderr
    assert str(p) in err[0] and needle in err[0]
    assert "Traceback" not in r.stderr


def test_help_explains(capsys):
    with pytest.raises(SystemExit):
        main(["analyze", "--help"])
    text = capsys.readouterr().out
    assert "--standing" in text and "--latitude" in text and "free fall" in text


def test_g_from_the_header_when_no_option(tmp_path, capsys):
    # A trajectory made under g = 9.80 (recorded in its header) is measured with 9.80,
    # unless the user says otherwise.
    tr = hand_trial((0.3,), g=9.80)
    traj = as_trajectory(tr).replace(meta={"g": "9.80"})
    path = write_trajectory(traj, tmp_path / "t.csv")
    out = tmp_path / "j.csv"
    assert main(["analyze", str(path), "-o", str(out)]) == 0
    assert "from the file's header" in capsys.readouterr().out
    h = float(next(csv.DictReader(out.read_text().splitlines()))["height_m"])
    assert h == pytest.approx(0.3, abs=1e-5)
    main(["analyze", str(path), "--g", "9.90", "-o", str(out)])
    h = float(next(csv.DictReader(out.read_text().splitlines()))["height_m"])
    assert h == pytest.approx(0.3 * 9.90 / 9.80, rel=1e-6)
