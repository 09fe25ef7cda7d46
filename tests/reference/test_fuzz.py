"""Property tests: every reader of bayesjump.reference either returns sane data or raises
InputError with one line; the analyses raise only the project's errors.

Each property runs 200 examples by default and 2000 under ``-m slow``
(``pytest -m slow tests/reference/test_fuzz.py``). Inputs: random bytes, random tables
of number-like and keyword cells in every separator the readers accept, and mutations
(byte flips, cut-offs, dropped or doubled lines) of valid files of each format.
"""

from __future__ import annotations

import contextlib
import io
import tempfile
import types
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from labfiles import write_force_c3d, write_vicon_csv

from bayesjump.errors import BayesJumpError, InputError
from bayesjump.reference import (
    analyze_force,
    marker_jump_heights,
    read_force,
    read_markers,
    read_trc,
)
from bayesjump.reference._force import ForceRecord

FAST, FULL = 200, 2000
TMP = Path(tempfile.mkdtemp(prefix="bayesjump-fuzz-"))


def both(body, *strategies):
    """The property as a default test (200 examples) and a slow one (2000)."""
    common = {
        "deadline": None,
        "suppress_health_check": [HealthCheck.too_slow, HealthCheck.data_too_large],
        "derandomize": True,
    }
    out = []
    for n in (FAST, FULL):
        fn = types.FunctionType(body.__code__, body.__globals__, body.__name__)
        out.append(settings(max_examples=n, **common)(given(*strategies)(fn)))
    return out[0], pytest.mark.slow(out[1])


def _one_line(exc: BaseException, path: Path) -> None:
    text = str(exc)
    assert "\n" not in text and text.startswith(str(path)), text


def _check_force(path: Path, **kw) -> None:
    try:
        rec = read_force(path, **kw)
    except InputError as exc:
        _one_line(exc, path)
        return
    assert rec.fz_n.ndim == 1 and rec.fz_n.size >= 10
    assert np.all(np.isfinite(rec.fz_n)) and np.all(np.diff(rec.t_s) > 0)
    assert rec.t_s.shape == rec.fz_n.shape and np.isfinite(rec.fs_hz) and rec.fs_hz > 0
    # what a reader accepts, the analysis takes or refuses in the project's words
    with contextlib.suppress(BayesJumpError):
        analyze_force(rec)


def _check_markers(path: Path, reader=read_markers) -> None:
    try:
        m = reader(path)
    except InputError as exc:
        _one_line(exc, path)
        return
    assert m.markers and np.all(np.diff(m.t_s) > 0) and m.rate_hz > 0
    for xyz in m.markers.values():
        assert xyz.shape == (m.t_s.size, 3)


# --- valid files of each format, to mutate ---------------------------------------------


def _force_samples(n=60, fs=100.0):
    t = np.arange(n) / fs
    f = np.where((t > 0.2) & (t < 0.35), 0.0, 700.0)
    return t, f


def _valid_texts() -> dict[str, bytes]:
    t, f = _force_samples()
    plain = "\n".join(f"{v:.2f}" for v in f)
    csv = "time,Fz_left,Fz_right\n" + "\n".join(
        f"{a:.3f},{b / 2:.2f},{b / 2:.2f}" for a, b in zip(t, f, strict=True)
    )
    mot = "nRows=60\nnColumns=3\nendheader\ntime\tground_force_1_vy\tground_force_2_vy\n"
    mot += "\n".join(f"{a:.3f}\t{b / 2:.2f}\t{b / 2:.2f}" for a, b in zip(t, f, strict=True))
    eu = "Zeit (s);FP1;FP2\n" + "\n".join(
        f"{a:.3f};{b / 2:.2f};{b / 2:.2f}".replace(".", ",") for a, b in zip(t, f, strict=True)
    )
    p = write_vicon_csv(
        TMP / "valid_vicon.csv",
        [f / 2, f / 2],
        1000.0,
        markers_mm={"SACR": np.column_stack([np.zeros(6), np.zeros(6), 1000 + np.arange(6)])},
    )
    trc = (
        "PathFileType\t4\t(X/Y/Z)\tm.trc\n"
        "DataRate\tCameraRate\tNumFrames\tNumMarkers\tUnits\n"
        "100\t100\t8\t2\tmm\n"
        "Frame#\tTime\tA\t\t\tB\t\t\n"
        "\t\tX1\tY1\tZ1\tX2\tY2\tZ2\n\n"
        + "\n".join(
            f"{i + 1}\t{i / 100:.2f}\t1\t{1000 + i}\t3\t4\t5\t6" if i != 3 else "4\t0.03\t1\t\t\t"
            for i in range(8)
        )
    )
    return {
        "plain.txt": plain.encode(),
        "grf.csv": csv.encode(),
        "grf.mot": mot.encode(),
        "eu.csv": eu.encode(),
        "nexus.csv": p.read_bytes(),
        "m.trc": trc.encode(),
    }


VALID = _valid_texts()


def _valid_xlsx() -> bytes:
    import openpyxl

    t, f = _force_samples(20)
    wb = openpyxl.Workbook()
    wb.active.append(["Time (s)", "Fz (N)"])
    for a, b in zip(t, f, strict=True):
        wb.active.append([float(a), float(b)])
    buf = io.BytesIO()
    wb.save(buf)
    return buf.getvalue()


def _valid_c3d() -> bytes | None:
    try:
        import ezc3d  # noqa: F401
    except ImportError:
        return None
    _, f = _force_samples(100, 1000.0)
    return write_force_c3d(TMP / "valid.c3d", 1000.0, [f]).read_bytes()


@st.composite
def mutated(draw, raw: bytes):
    """A valid file with a few byte flips, an inserted junk run, a cut, or line edits."""
    b = bytearray(raw)
    for _ in range(draw(st.integers(0, 6))):
        kind = draw(st.sampled_from(["flip", "insert", "delete", "line"]))
        if not b:
            break
        i = draw(st.integers(0, len(b) - 1))
        if kind == "flip":
            b[i] = draw(st.integers(0, 255))
        elif kind == "insert":
            b[i:i] = draw(st.sampled_from([b",", b";", b"\t", b"\n", b"nan", b"-1e400", b"x", b""]))
        elif kind == "delete":
            del b[i : i + draw(st.integers(1, 40))]
        else:
            lines = bytes(b).split(b"\n")
            k = draw(st.integers(0, len(lines) - 1))
            if draw(st.booleans()):
                del lines[k]
            else:
                lines.insert(k, lines[k])
            b = bytearray(b"\n".join(lines))
    if draw(st.booleans()):
        b = b[: draw(st.integers(0, len(b)))]
    return bytes(b)


CELL = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True, width=32).map(lambda x: f"{x:g}"),
    st.integers(-3000, 3000).map(str),
    st.sampled_from(
        [
            *("", "time", "Fz", "FP1", "Frame", "Sub Frame", "X", "Y", "Z", "N", "mm"),
            *("endheader", "Devices", "Trajectories", "1000", "100", "nan", "inf", "1,5"),
            *("abc", "#", "-"),
        ]
    ),
)


@st.composite
def tables(draw):
    rows = draw(st.lists(st.lists(CELL, min_size=0, max_size=6), min_size=0, max_size=40))
    sep = draw(st.sampled_from([",", ";", "\t", " ", "\r\n"]))
    end = "\r\n" if draw(st.booleans()) else "\n"
    return end.join(sep.join(r) if sep != "\r\n" else " ".join(r) for r in rows)


def _write(name: str, data: bytes) -> Path:
    p = TMP / name
    p.write_bytes(data)
    return p


# --- force readers ----------------------------------------------------------------------


def _bytes_any(data, suffix, fs):
    _check_force(_write(f"any{suffix}", data), fs_hz=fs)


def _tables_force(text, fs):
    _check_force(_write("table.csv", text.encode("utf-8", "surrogatepass")), fs_hz=fs)


def _mutated_force(pair):
    name, data = pair
    _check_force(_write(f"mut_{name}", data), fs_hz=100.0 if name == "plain.txt" else None)


SUFFIX = st.sampled_from([".txt", ".csv", ".mot", ".xlsx", ".trc", ".tsv", ""])
FS = st.sampled_from([None, 100.0, 1000.0, -1.0, 0.0])
FORCE_FILES = st.sampled_from(["plain.txt", "grf.csv", "grf.mot", "eu.csv", "nexus.csv"])


test_force_random_bytes, test_force_random_bytes_2000 = both(
    _bytes_any, st.binary(max_size=600), SUFFIX, FS
)
test_force_random_tables, test_force_random_tables_2000 = both(_tables_force, tables(), FS)
test_force_mutated_exports, test_force_mutated_exports_2000 = both(
    _mutated_force, FORCE_FILES.flatmap(lambda n: st.tuples(st.just(n), mutated(VALID[n])))
)


def _mutated_xlsx(data):
    _check_force(_write("mut.xlsx", data))


XLSX = _valid_xlsx()
test_force_mutated_xlsx, test_force_mutated_xlsx_2000 = both(_mutated_xlsx, mutated(XLSX))

C3D = _valid_c3d()


def _mutated_c3d(data):
    p = _write("mut.c3d", data)
    _check_force(p)
    _check_markers(p)


needs_c3d = pytest.mark.skipif(C3D is None, reason="ezc3d not installed")
_c3d_fast, _c3d_full = both(_mutated_c3d, mutated(C3D or b""))
test_c3d_mutated = needs_c3d(_c3d_fast)
test_c3d_mutated_2000 = needs_c3d(_c3d_full)


# --- marker readers ---------------------------------------------------------------------


def _mutated_markers(pair):
    name, data = pair
    _check_markers(_write(f"mut_{name}", data))


def _bytes_markers(data, suffix):
    p = _write(f"anym{suffix}", data)
    _check_markers(p)
    if suffix == ".trc":
        _check_markers(p, read_trc)


def _tables_markers(text):
    _check_markers(_write("tablem.csv", text.encode("utf-8", "surrogatepass")))


MARKER_FILES = st.sampled_from(["m.trc", "nexus.csv"])
test_markers_mutated, test_markers_mutated_2000 = both(
    _mutated_markers, MARKER_FILES.flatmap(lambda n: st.tuples(st.just(n), mutated(VALID[n])))
)
test_markers_random_bytes, test_markers_random_bytes_2000 = both(
    _bytes_markers, st.binary(max_size=600), st.sampled_from([".trc", ".csv", ".txt", ".xyz"])
)
test_markers_random_tables, test_markers_random_tables_2000 = both(_tables_markers, tables())


# --- the analyses on arbitrary numbers ---------------------------------------------------


FORCE_VALUES = st.one_of(
    st.floats(-2000, 4000, allow_nan=False, width=32),
    st.sampled_from([0.0, 700.0, -700.0, 20.0, 1e-3]),
)


def _analyze(values, fs, kw):
    f = np.asarray(values, float)
    rec = ForceRecord(t_s=np.arange(f.size) / fs, fz_n=f, fs_hz=fs)
    try:
        jumps = analyze_force(rec, **kw)
    except BayesJumpError as exc:
        assert "\n" not in str(exc)
        return
    for j in jumps:
        assert j.t_landing_s > j.t_takeoff_s and j.flight_time_s > 0
        assert np.isfinite(j.height_flight_time_m)
        assert np.isnan(j.height_impulse_m) or j.height_impulse_m >= 0


ANALYZE_KW = st.sampled_from(
    [
        {},
        {"kind": "dj"},
        {"mass_kg": 70.0},
        {"body_weight_n": "trial_mean", "integrate_from": "start"},
        {"drop_height_m": 0.3},
        {"threshold_n": 20.0},
        {"kind": "bogus"},
        {"mass_kg": -1.0},
    ]
)


@st.composite
def force_curves(draw):
    """Piecewise-constant stand/fly stretches plus noise: reaches the jump logic."""
    n_seg = draw(st.integers(1, 6))
    parts = []
    for _ in range(n_seg):
        level = draw(FORCE_VALUES)
        length = draw(st.integers(1, 80))
        parts.append(np.full(length, level))
    f = np.concatenate(parts)
    noise = draw(st.sampled_from([0.0, 1.0, 10.0, 200.0]))
    seed = draw(st.integers(0, 2**16))
    return list(f + np.random.default_rng(seed).normal(0.0, noise, f.size))


test_analyze_force_arbitrary, test_analyze_force_arbitrary_2000 = both(
    _analyze,
    st.one_of(st.lists(FORCE_VALUES, min_size=10, max_size=300), force_curves()),
    st.sampled_from([100.0, 1000.0]),
    ANALYZE_KW,
)


def _marker_heights(y, standing):
    t = np.arange(len(y)) / 100.0
    try:
        jumps = marker_jump_heights(t, np.asarray(y, float), standing=standing)
    except BayesJumpError as exc:
        assert "\n" not in str(exc)
        return
    for j in jumps:
        assert np.isnan(j.height_m) == bool(j.flag) or not isinstance(standing, str)
        if j.flag:
            assert "px" not in j.flag


test_marker_heights_arbitrary, test_marker_heights_arbitrary_2000 = both(
    _marker_heights,
    st.lists(st.one_of(st.floats(-3, 3, width=32), st.just(float("nan"))), max_size=200),
    st.sampled_from(["before", "after", 1.0, "static", float("nan")]),
)
