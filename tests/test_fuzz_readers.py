"""Fuzzing the trajectory and manifest readers: any input gives a result or one InputError.

Zero uncaught exceptions: every bad file raises :class:`~bayesjump.errors.InputError` with
a one-line message, and every file that is accepted satisfies the readers' promises
(strictly increasing finite timestamps; manifest rows with files that exist). The
default run draws 200 examples per test; ``-m slow`` runs 2000.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from bayesjump.errors import InputError
from bayesjump.manifest import is_manifest, read_manifest
from bayesjump.trajectory import parse_trajectory, read_trajectory

FAST, FULL = 200, 2000
SETTINGS = {"deadline": None, "suppress_health_check": [HealthCheck.too_slow]}

# -- building blocks of CSV-like text ---------------------------------------------------
CELLS = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True).map(repr),
    st.floats(-1e4, 1e4, allow_nan=False).map(lambda v: f"{v:.3f}".replace(".", ",")),
    st.integers(-5, 5).map(str),
    st.sampled_from(["", " ", "nan", "NA", "inf", "-inf", "1e309", "0x1p3", "1_0", "1,5", "--"]),
    st.sampled_from(['"', '""', '"a,b"', '"1\n2"', "#", "# x: y", "\x00", "é", "\ufeff"]),
    st.text(max_size=6),
)
COLUMNS = st.sampled_from(
    ["t_s", "x_px", "y_px", "size_px", "valid", "Y_m", "", " t_s ", "T_S", "x_px", '"y_px"']
)
META = st.sampled_from(
    [
        "# fps: 240",
        "# image_w_px: 720",
        "# frame_h_px: 1280",
        "# g: 9.81",
        "# g: nonsense",
        "#",
        "#:",
        "# :x",
        "",
        "   ",
    ]
)


@st.composite
def csv_text(draw, columns=COLUMNS, required=("t_s", "x_px", "y_px")):
    sep = draw(st.sampled_from([",", ";", "\t"]))
    header = draw(st.lists(columns, min_size=0, max_size=7))
    if draw(st.booleans()):
        header = list(required) + header
    n = draw(st.integers(0, 12))
    width = len(header)
    rows = []
    for _ in range(n):
        k = width if draw(st.integers(0, 5)) else draw(st.integers(0, width + 2))
        rows.append(sep.join(draw(st.lists(CELLS, min_size=k, max_size=k))))
    meta = draw(st.lists(META, max_size=4))
    newline = draw(st.sampled_from(["\n", "\r\n", "\r"]))
    return newline.join([*meta, sep.join(header), *rows]) + draw(st.sampled_from(["", newline]))


def _one_line(exc: InputError) -> None:
    msg = str(exc)
    assert msg and "\n" not in msg and "\r" not in msg, repr(msg)


def _trajectory_case(text: str) -> None:
    try:
        traj = parse_trajectory(text, source="fuzz.csv")
    except InputError as exc:
        _one_line(exc)
        return
    assert traj.n_frames >= 1
    assert np.all(np.isfinite(traj.t_s))
    assert np.all(np.diff(traj.t_s) > 0)
    assert not np.any(traj.valid & ~np.isfinite(traj.y_px))


@st.composite
def timed_rows(draw):
    """Files that are almost right: numeric columns, timestamps with rare faults."""
    n = draw(st.integers(1, 30))
    t = np.cumsum(draw(st.lists(st.floats(-0.01, 0.05), min_size=n, max_size=n)))
    y = draw(st.lists(st.one_of(st.none(), st.floats(-1e6, 1e6)), min_size=n, max_size=n))
    comma = draw(st.booleans())
    sep = ";" if comma else ","

    def num(v):
        s = "" if v is None else repr(float(v))
        return s.replace(".", ",") if comma else s

    lines = [sep.join(["t_s", "x_px", "y_px", "valid"])]
    for ti, yi in zip(t, y, strict=True):
        lines.append(sep.join([num(ti), num(yi), num(yi), "0" if yi is None else "1"]))
    return "\n".join(lines) + "\n"


TEXT = st.one_of(csv_text(), timed_rows(), st.text(max_size=400))


@settings(max_examples=FAST, **SETTINGS)
@given(TEXT)
def test_trajectory_reader(text):
    _trajectory_case(text)


@pytest.mark.slow
@settings(max_examples=FULL, **SETTINGS)
@given(TEXT)
def test_trajectory_reader_2000(text):
    _trajectory_case(text)


@settings(max_examples=FAST // 4, **SETTINGS)
@given(st.binary(max_size=300))
def test_trajectory_reader_on_bytes(tmp_path_factory, data):
    p = tmp_path_factory.mktemp("b") / "x.csv"
    p.write_bytes(data)
    try:
        read_trajectory(p)
    except InputError as exc:
        _one_line(exc)


# -- manifests --------------------------------------------------------------------------
MANIFEST_COLUMNS = st.sampled_from(
    ["subject", "trial", "path", "latitude", "altitude", "g", "note", "", "subject"]
)
PATH_CELLS = st.sampled_from(["a.csv", "b.csv", "missing.csv", "sub/../a.csv", "", " a.csv "])
GEO_CELLS = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True).map(repr),
    st.sampled_from(["", "52", "52,5", "-91", "1e400", "north"]),
)


@st.composite
def manifest_text(draw):
    sep = draw(st.sampled_from([",", ";"]))
    header = draw(st.lists(MANIFEST_COLUMNS, max_size=6))
    if draw(st.booleans()):
        header = ["subject", "trial", "path", *header]
    rows = []
    for _ in range(draw(st.integers(0, 6))):
        cells = []
        for h in header:
            if h == "path":
                cells.append(draw(PATH_CELLS))
            elif h in ("latitude", "altitude", "g"):
                cells.append(draw(GEO_CELLS))
            else:
                cells.append(draw(st.one_of(st.sampled_from(["1", "2", "s1", ""]), CELLS)))
        if draw(st.integers(0, 6)) == 0:
            cells = cells[: draw(st.integers(0, len(cells)))]
        rows.append(sep.join(cells))
    meta = draw(st.lists(META, max_size=2))
    return "\n".join([*meta, sep.join(header), *rows]) + "\n"


MANIFEST = st.one_of(manifest_text(), st.text(max_size=300))


def _manifest_case(folder, text: str) -> None:
    m = folder / "manifest.csv"
    m.write_text(text, encoding="utf-8", errors="surrogatepass")
    is_manifest(m)  # never raises
    try:
        rows = read_manifest(m)
    except InputError as exc:
        _one_line(exc)
        return
    assert rows
    for r in rows:
        assert r.path.is_file() and r.subject and r.trial
        for v in (r.latitude_deg, r.altitude_m):
            assert v is None or math.isfinite(v)


@pytest.fixture(scope="module")
def folder(tmp_path_factory):
    d = tmp_path_factory.mktemp("manifest")
    (d / "sub").mkdir()
    for name in ("a.csv", "b.csv"):
        (d / name).write_text("t_s,x_px,y_px\n0,1,2\n")
    return d


@settings(max_examples=FAST, **SETTINGS)
@given(MANIFEST)
def test_manifest_reader(folder, text):
    _manifest_case(folder, text)


@pytest.mark.slow
@settings(max_examples=FULL, **SETTINGS)
@given(MANIFEST)
def test_manifest_reader_2000(folder, text):
    _manifest_case(folder, text)
