"""An agreement table's rows by hand: paired differences, coverage, Markdown."""

from __future__ import annotations

import math

import numpy as np
import pytest

from bayesjump.agreement import differences, markdown_table
from bayesjump.errors import ConfigError


def test_differences_by_hand():
    """a - b over the complete pairs: (0.01, 0.03, -0.01) m, the NaN pair left out.
    Bias 0.01 m; SD sqrt(((0)^2 + 0.02^2 + 0.02^2) / 2) = 0.02 m; limits 0.01 -+ 1.96 x
    0.02 = (-0.0292, 0.0492) m. Intervals [a - 0.02, a + 0.02] cover b where
    |a - b| <= 0.02: 2 of 3; their median width 0.04 m."""
    a = [0.31, 0.28, np.nan, 0.40]
    b = [0.30, 0.25, 0.33, 0.41]
    lo = [x - 0.02 for x in a]
    hi = [x + 0.02 for x in a]
    got = differences(a, b, lo, hi)
    assert got["n"] == 3
    assert got["bias"] == pytest.approx(0.01, abs=1e-15)
    assert got["sd"] == pytest.approx(0.02, abs=1e-15)
    assert got["loa"] == pytest.approx((-0.0292, 0.0492), abs=1e-15)
    assert (got["covered"], got["width"]) == (2, pytest.approx(0.04, abs=1e-15))
    assert got["coverage"] == pytest.approx(2 / 3)
    cm = differences(a, b, lo, hi, scale=100, unit="cm")
    assert cm["bias_cm"] == pytest.approx(1.0) and cm["sd_cm"] == pytest.approx(2.0)
    assert cm["loa_cm"] == pytest.approx((-2.92, 4.92)) and cm["width_cm"] == pytest.approx(4.0)
    assert "covered" not in differences(a, b)


def test_differences_of_one_pair_and_of_none():
    one = differences([0.3, np.nan], [0.2, 0.1])
    assert one["n"] == 1 and one["bias"] == pytest.approx(0.1) and math.isnan(one["sd"])
    assert differences([np.nan], [0.2]) == {"n": 0}


def test_markdown_table_by_hand():
    want = "| tracker | bias cm |\n|---|---|\n| marker | -0.00 |\n| pose | +1.19 |"
    rows = [["marker", "-0.00"], ["pose", f"{1.19:+.2f}"]]
    assert markdown_table(["tracker", "bias cm"], rows) == want
    assert markdown_table("tracker | bias cm", rows) == want
    assert markdown_table("| flag |", [[""]]) == "| flag |\n|---|\n|  |"
    with pytest.raises(ConfigError, match="3 cells, the header 2"):
        markdown_table("a | b", [[1, 2, 3]])
