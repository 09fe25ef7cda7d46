"""Semicolon-separated files with decimal commas (European spreadsheet exports) are read.

Each reader of comment-headed CSVs (trajectory, manifest, jump table, paired table)
goes through ``bayesjump._io.parse_commented_csv``; the same numbers written the two
ways must read the same.
"""

from __future__ import annotations

import numpy as np
import pytest

from bayesjump.errors import InputError
from bayesjump.trajectory import parse_trajectory, read_trajectory

EUROPEAN = (
    "# fps: 120\n"
    "t_s;x_px;y_px;size_px;valid\n"
    "0;540,5;1210,25;84,2;1\n"
    "0,008333;541;1209,75;;0\n"
    "0,016667;541,5;1208,5;84,0;1\n"
)
ENGLISH = (
    "# fps: 120\n"
    "t_s,x_px,y_px,size_px,valid\n"
    "0,540.5,1210.25,84.2,1\n"
    "0.008333,541,1209.75,,0\n"
    "0.016667,541.5,1208.5,84.0,1\n"
)


def test_trajectory_semicolons_and_decimal_commas():
    eu, en = parse_trajectory(EUROPEAN), parse_trajectory(ENGLISH)
    np.testing.assert_array_equal(eu.t_s, [0.0, 0.008333, 0.016667])
    np.testing.assert_array_equal(eu.y_px[[0, 2]], [1210.25, 1208.5])
    np.testing.assert_array_equal(eu.valid, [True, False, True])
    for name in ("t_s", "x_px", "y_px", "size_px", "valid"):
        np.testing.assert_array_equal(getattr(eu, name), getattr(en, name))
    assert eu.meta == en.meta == {"fps": "120"}


def test_semicolon_file_with_a_bad_header_says_so():
    with pytest.raises(InputError, match="semicolon-separated"):
        parse_trajectory("t;x;y\n0;1;2\n", source="eu.csv")


def test_comma_file_read_as_semicolons_by_mistake_is_named():
    # a semicolon file whose header happens to use commas: the rows do not fit
    with pytest.raises(InputError, match="semicolon-separated"):
        parse_trajectory("t_s,x_px,y_px\n0;1;2\n0,1;1;2\n", source="mixed.csv")


def test_european_trajectory_file(tmp_path):
    p = tmp_path / "eu.csv"
    p.write_text(EUROPEAN, encoding="utf-8-sig")  # Excel writes a byte-order mark
    assert read_trajectory(p).n_valid == 2


def test_manifest_semicolons(tmp_path):
    from bayesjump.manifest import is_manifest, read_manifest

    (tmp_path / "a.csv").write_text(ENGLISH)
    m = tmp_path / "m.csv"
    m.write_text("# study\nsubject;trial;path;latitude;altitude\ns1;1;a.csv;52,5;55\n")
    assert is_manifest(m)
    (row,) = read_manifest(m)
    assert (row.subject, row.trial, row.latitude_deg, row.altitude_m) == ("s1", "1", 52.5, 55.0)
    assert row.line == 3  # the comment line is counted


def test_jump_table_and_paired_table_semicolons(tmp_path):
    from bayesjump.agreement import read_paired_table
    from bayesjump.jumptable import read_jump_table

    p = tmp_path / "heights.csv"
    p.write_text("subject;video_m;mocap_m\ns1;0,301;0,295\ns2;0,402;\ns3;0,25;0,262\n")
    rows = read_jump_table(p)
    assert rows[0] == {"subject": "s1", "video_m": "0.301", "mocap_m": "0.295"}
    a, b, subject, dropped = read_paired_table(p, "video_m", "mocap_m", "subject")
    np.testing.assert_array_equal(a, [0.301, 0.25])
    np.testing.assert_array_equal(b, [0.295, 0.262])
    assert list(subject) == ["s1", "s3"] and dropped == 1
