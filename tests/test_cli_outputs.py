"""Every command checks that its outputs can be written before any work starts.

The unwritable path lies under a regular file: that fails for root too (a read-only
folder does not stop root). A folder where a file is expected, and a file where a folder
is expected, fail the same way. The command's own work is replaced by a function that
fails the test, so "before any work" is checked, not assumed.
"""

from __future__ import annotations

import importlib

import pytest

from bayesjump.cli._main import main


@pytest.fixture
def blocker(tmp_path):
    f = tmp_path / "somefile"
    f.write_text("a regular file, not a folder\n")
    return f


@pytest.fixture
def no_work(monkeypatch):
    def forbidden(args):
        raise AssertionError(f"`{args.command}` started its work despite an unwritable output")

    for name in ("analyze", "track", "fit", "simulate", "agree", "demo", "report"):
        monkeypatch.setattr(importlib.import_module(f"bayesjump.cli.{name}"), "run", forbidden)


def _argv(command, tmp_path, bad):
    trial = tmp_path / "trial.csv"
    trial.write_text("t_s,x_px,y_px\n0,1,2\n0.1,1,2\n")
    video = tmp_path / "clip.mp4"
    video.write_bytes(b"\x00\x00\x00\x18ftypmp42")
    return {
        "analyze -o": ["analyze", str(trial), "-o", bad],
        "analyze --save-trajectory": ["analyze", str(video), "--save-trajectory", bad],
        "analyze --overlay": ["analyze", str(video), "--overlay", bad],
        "track -o": ["track", str(video), "-o", bad],
        "track --overlay": ["track", str(video), "-o", str(tmp_path / "t.csv"), "--overlay", bad],
        "fit -o": ["fit", str(trial), "-o", bad],
        "simulate -o": ["simulate", "-o", bad],
        "agree -o": ["agree", str(trial), "--method-a", "x_px", "--method-b", "y_px", "-o", bad],
        "agree --plot": [
            "agree",
            str(trial),
            "--method-a",
            "x_px",
            "--method-b",
            "y_px",
            "--plot",
            bad,
        ],
        "demo -o": ["demo", "-o", bad],
        "report -o": ["report", str(tmp_path), "-o", bad],
    }[command]


COMMANDS = [
    "analyze -o",
    "analyze --save-trajectory",
    "analyze --overlay",
    "track -o",
    "track --overlay",
    "fit -o",
    "simulate -o",
    "agree -o",
    "agree --plot",
    "demo -o",
    "report -o",
]


@pytest.mark.parametrize("command", COMMANDS)
def test_output_under_a_regular_file(command, tmp_path, blocker, no_work, capsys):
    bad = str(blocker / "out" / "result.csv")
    assert main(_argv(command, tmp_path, bad)) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1, err
    assert "cannot be written" in err and str(blocker) in err
    assert "Traceback" not in err


@pytest.mark.parametrize("command", ["fit -o", "simulate -o", "demo -o"])
def test_folder_output_that_is_a_file(command, tmp_path, blocker, no_work, capsys):
    assert main(_argv(command, tmp_path, str(blocker))) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "is not a folder" in err


@pytest.mark.parametrize("command", ["analyze -o", "track -o", "agree -o", "report -o"])
def test_file_output_that_is_a_folder(command, tmp_path, no_work, capsys):
    folder = tmp_path / "adir"
    folder.mkdir()
    assert main(_argv(command, tmp_path, str(folder))) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "is a folder" in err


def test_track_default_output_next_to_the_video_is_checked(tmp_path, blocker, no_work, capsys):
    # `track VIDEO` without -o writes VIDEO.csv beside it: a video inside a read-only
    # place is caught the same way (here: the default name is taken by a folder)
    video = tmp_path / "clip.mp4"
    video.write_bytes(b"\x00\x00\x00\x18ftypmp42")
    (tmp_path / "clip.csv").mkdir()
    assert main(["track", str(video)]) == 2
    assert "is a folder" in capsys.readouterr().err


def test_check_leaves_nothing_behind(tmp_path):
    from bayesjump._io import check_writable

    check_writable(tmp_path / "new" / "deeper" / "out.csv")
    check_writable(tmp_path / "newdir", folder=True)
    assert list(tmp_path.iterdir()) == []  # no folder made, no probe file left
