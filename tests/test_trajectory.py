"""Trajectory CSV: round trip, gaps, and one-line errors naming file and line."""

import contextlib

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from bayesjump.errors import BayesJumpError, InputError
from bayesjump.trajectory import Trajectory, parse_trajectory, read_trajectory, write_trajectory


def test_round_trip(tmp_path):
    t = np.array([0.0, 0.004, 0.0085, 0.0125])  # non-uniform on purpose
    traj = Trajectory(
        t,
        np.array([1.0, 2.0, np.nan, 4.0]),
        np.array([10.0, 11.5, np.nan, 13.25]),
        size_px=np.array([80.0, 80.5, np.nan, 81.0]),
        meta={"source": "clip.mp4", "fps": "240"},
        extra={"Y_m": np.array([1.0, 1.1, 1.2, 1.3])},
    )
    p = write_trajectory(traj, tmp_path / "a.csv")
    back = read_trajectory(p)
    np.testing.assert_array_equal(back.t_s, t)
    np.testing.assert_array_equal(back.valid, [True, True, False, True])
    np.testing.assert_array_equal(back.y_px[[0, 1, 3]], [10.0, 11.5, 13.25])
    assert np.isnan(back.y_px[2])
    assert back.meta == {"source": "clip.mp4", "fps": "240"}
    np.testing.assert_array_equal(back.extra["Y_m"], [1.0, 1.1, 1.2, 1.3])
    np.testing.assert_array_equal(back.size_px[[0, 1, 3]], [80.0, 80.5, 81.0])


def test_hand_written_file_with_gaps():
    text = "# fps: 240\nt_s,x_px,y_px,valid\n0,1,2,1\n0.1,,,0\n0.2,3,4,0\n0.3,5,6,1\n"
    traj = parse_trajectory(text, source="x.csv")
    assert traj.n_frames == 4 and traj.n_valid == 2
    assert traj.meta["fps"] == "240"
    assert traj.fps == pytest.approx(10.0)


@pytest.mark.parametrize(
    ("text", "match"),
    [
        ("t_s,x_px\n0,1\n", r"x\.csv, line 1: missing column\(s\) y_px"),
        ("t_s,x_px,y_px\n0,1,2\n0.1,a,2\n", r"x\.csv, line 3: column 'x_px' holds 'a'"),
        ("t_s,x_px,y_px\n0,1,2\n0.2,1,2\n0.1,1,2\n", r"line 4: timestamp 0\.100000 s goes back"),
        ("t_s,x_px,y_px\n0,1,2\n0,1,2\n", r"line 3: timestamp 0\.000000 s repeats"),
        ("t_s,x_px,y_px\n0,1,2\n,1,2\n", r"line 3: column 't_s' is empty"),
        ("t_s,x_px,y_px\n0,1\n", r"line 2: has 2 fields"),
        ("t_s,x_px,y_px,valid\n0,1,2,yes\n", r"line 2: column 'valid' must be 1 or 0"),
        ("t_s,x_px,y_px\n", "no frames"),
        ("# only: metadata\n", "is empty"),
    ],
)
def test_bad_input_messages(text, match):
    with pytest.raises(InputError, match=match):
        parse_trajectory(text, source="x.csv")


def test_missing_file_and_binary(tmp_path):
    with pytest.raises(InputError, match="no such file"):
        read_trajectory(tmp_path / "nope.csv")
    b = tmp_path / "video.mp4"
    b.write_bytes(b"\x00\x00\x00\x18ftypmp42\xff\xfe")
    with pytest.raises(InputError, match="not a text file"):
        read_trajectory(b)


@settings(max_examples=300, deadline=None)
@given(st.text(alphabet=st.sampled_from(list("t_sxpy,0123456789.-#:e\n nav1")), max_size=300))
def test_reader_only_raises_our_error(text):
    with contextlib.suppress(BayesJumpError):
        parse_trajectory(text)


@settings(max_examples=100, deadline=None)
@given(
    st.lists(
        st.tuples(
            st.floats(-1e6, 1e6, allow_nan=False),
            st.one_of(st.floats(allow_nan=True, allow_infinity=False), st.none()),
        ),
        min_size=1,
        max_size=30,
    )
)
def test_reader_on_structured_rows(rows):
    body = "\n".join(
        f"{t!r},{'' if y is None else repr(y)},{'' if y is None else repr(y)}" for t, y in rows
    )
    try:
        traj = parse_trajectory("t_s,x_px,y_px\n" + body + "\n")
    except BayesJumpError:
        return
    assert np.all(np.diff(traj.t_s) > 0)


def _long_text(n: int, *, bad_line: int | None = None) -> tuple[str, np.ndarray]:
    """A plain trajectory file of ``n`` frames, values known by construction."""
    t = np.arange(n) / 240.0
    y = 900.0 + (np.arange(n) % 97) * 0.25
    lines = ["# fps: 240", "# g: 9.81", "t_s,x_px,y_px,valid,camera_dy_px"]
    for i in range(n):
        cell = "abc" if i == bad_line else f"{y[i]:.2f}"
        lines.append(f"{t[i]:.6f},540.5,{cell},{i % 2},0.5")
        if i == 10:
            lines.append("# a comment line inside the data")
    return "\n".join(lines) + "\n", y


def test_long_plain_file_reads_the_written_numbers():
    # long enough for the numeric fast path; the numbers are the ones written above
    text, y = _long_text(40_000)
    tr = parse_trajectory(text, source="long.csv")
    assert tr.t_s.size == 40_000
    assert tr.meta["fps"] == "240" and tr.meta["g"] == "9.81"
    np.testing.assert_allclose(tr.y_px, np.round(y, 2))
    np.testing.assert_array_equal(tr.x_px, 540.5)
    np.testing.assert_array_equal(tr.valid, np.arange(40_000) % 2 == 1)
    np.testing.assert_array_equal(tr.extra["camera_dy_px"], 0.5)


def test_long_file_with_a_bad_cell_names_its_line():
    text, _ = _long_text(40_000, bad_line=30_000)
    # header block of 3 lines, one comment line after frame 10: frame i is on line i + 5
    with pytest.raises(InputError, match=r"long\.csv.*30005.*'abc'"):
        parse_trajectory(text, source="long.csv")
