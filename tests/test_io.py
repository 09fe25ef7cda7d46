"""Atomic writes: all or nothing, with ordinary file permissions."""

import os

import pytest

from bayesjump._io import atomic_path, atomic_write, load_script


def test_failed_write_keeps_the_old_file(tmp_path):
    p = tmp_path / "out.csv"
    p.write_text("old\n")
    with pytest.raises(RuntimeError), atomic_write(p) as fh:
        fh.write("half a ")
        raise RuntimeError("crash mid-write")
    assert p.read_text() == "old\n"
    assert [f.name for f in tmp_path.iterdir()] == ["out.csv"]  # no temp file left


def test_permissions_follow_umask(tmp_path):
    old = os.umask(0o022)
    try:
        with atomic_write(tmp_path / "a.txt") as fh:
            fh.write("x")
        with atomic_path(tmp_path / "b.bin") as tmp:
            tmp.write_bytes(b"x")
    finally:
        os.umask(old)
    assert (tmp_path / "a.txt").stat().st_mode & 0o777 == 0o644
    assert (tmp_path / "b.bin").stat().st_mode & 0o777 == 0o644


def test_load_script_runs_a_script_once_per_path(tmp_path):

    script = tmp_path / "tools" / "count.py"
    script.parent.mkdir()
    # executing the script appends to a file: the number of lines is the number of runs
    log = tmp_path / "runs.txt"
    script.write_text(f"with open({str(log)!r}, 'a') as f:\n    f.write('x\\n')\nVALUE = 41 + 1\n")
    a = load_script(script)
    b = load_script(tmp_path / "tools" / ".." / "tools" / "count.py")
    assert a is b and a.VALUE == 42 and a.__name__ == "tools_count"
    assert log.read_text() == "x\n"
    with pytest.raises(FileNotFoundError, match=r"nope\.py"):
        load_script(tmp_path / "nope.py")
