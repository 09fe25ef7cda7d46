"""What a batch runs: folder input by pattern, manifests with missing files, content keys."""

from __future__ import annotations

import pytest

from bayesjump.batch import BatchOptions, read_items
from bayesjump.batch.items import item_key, slug
from bayesjump.errors import InputError


def _touch(path, text="x"):
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(text)
    return path


def test_folder_pattern_gives_subject_and_trial(tmp_path):
    _touch(tmp_path / "S01_1.mp4")
    _touch(tmp_path / "S01_2.csv")
    _touch(tmp_path / "P7_10.MOV")
    _touch(tmp_path / "notes.txt")  # not a recording: not looked at
    _touch(tmp_path / "summary.csv")  # a CSV whose name does not match: left out, named
    _touch(tmp_path / "out" / "S09_1.csv")  # the batch's own output folder
    rows, unmatched = read_items(tmp_path, exclude=tmp_path / "out")
    assert [(r.subject, r.trial, r.path.name) for r in rows] == [
        ("P7", "10", "P7_10.MOV"),
        ("S01", "1", "S01_1.mp4"),
        ("S01", "2", "S01_2.csv"),
    ]
    assert [u.name for u in unmatched] == ["summary.csv"]


def test_folder_pattern_with_subfolders_and_bad_patterns(tmp_path):
    _touch(tmp_path / "subj-A" / "jump3.mp4")
    rows, _ = read_items(tmp_path, pattern="subj-{subject}/jump{trial}")
    assert [(r.subject, r.trial) for r in rows] == [("A", "3")]
    with pytest.raises(InputError, match=r"\{trial\}"):
        read_items(tmp_path, pattern="{subject}")
    with pytest.raises(InputError, match="holds no video"):
        read_items(tmp_path, pattern="x{subject}_{trial}")


def test_manifest_keeps_missing_files_as_items(tmp_path):
    _touch(tmp_path / "a.csv")
    m = _touch(tmp_path / "m.csv", "subject,trial,path\n1,1,a.csv\n1,2,gone.csv\n")
    rows, _ = read_items(m)
    assert [r.path.name for r in rows] == ["a.csv", "gone.csv"]


def test_key_follows_content_and_options_not_path(tmp_path):
    a = _touch(tmp_path / "a" / "t.csv", "t_s,x_px,y_px\n0,1,2\n")
    b = _touch(tmp_path / "b" / "t.csv", "t_s,x_px,y_px\n0,1,2\n")
    m1 = _touch(tmp_path / "m1.csv", f"subject,trial,path\n1,1,{a}\n")
    m2 = _touch(tmp_path / "m2.csv", f"subject,trial,path\n1,1,{b}\n")
    (r1,), _ = read_items(m1)
    (r2,), _ = read_items(m2)
    opts = BatchOptions()
    assert item_key(r1, opts) == item_key(r2, opts)  # same bytes elsewhere: same key
    assert item_key(r1, opts) != item_key(r1, BatchOptions(protocol="paper000"))
    b.write_text("t_s,x_px,y_px\n0,1,3\n")
    assert item_key(r1, opts) != item_key(r2, opts)


def test_slug_is_a_safe_folder_name():
    assert slug("S 1/a", "2") == "S_1_a/2"
    assert slug("..", "x") == "_/x"
