"""Heights the fit cannot vouch for are flagged with a plain reason (issue 24, item 3).

The rule is checked on hand-made posteriors (known mean and SD against a known classic
height); the regression cases of a subject landing nearer or farther than at take-off
run the real fits (tests/bayes/test_forward_travel.py).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import pytest

from bayesjump.bayes.result import Diagnostics
from bayesjump.bayes.study import AGREE_MIN_M, fit_flags


@dataclass
class _Jump:
    height_m: float


@dataclass
class _Data:
    jumps: list


@dataclass
class _Result:
    """The part of a FitResult that fit_flags reads."""

    method: str
    heights: np.ndarray  # (draw, jump)
    classic_m: list
    diagnostics: Diagnostics = field(default_factory=Diagnostics)

    @property
    def data(self):
        return _Data([_Jump(h) for h in self.classic_m])

    def draws(self, name):
        assert name == "height_m"
        return self.heights


def _normal(mean, sd, n=4000, seed=0):
    z = np.random.default_rng(seed).standard_normal(n)
    z = (z - z.mean()) / z.std(ddof=1)  # exactly the mean and SD asked for
    return mean + sd * z


def _result(means, sds, classic, method="map", **diag):
    pairs = enumerate(zip(means, sds, strict=True))
    h = np.column_stack([_normal(m, s, seed=i) for i, (m, s) in pairs])
    return _Result(method, h, list(classic), Diagnostics(**diag))


def test_disagreement_beyond_three_sd_and_two_cm_is_flagged():
    # jump 0: 1.0 cm off with SD 0.2 cm (5 SD, but under 2 cm): kept
    # jump 1: 2.5 cm off with SD 0.5 cm (5 SD and over 2 cm): flagged
    # jump 2: 5 cm off with SD 2 cm (2.5 SD): kept, the interval says how unsure it is
    # jump 3: the case, 135.8 cm [111, 167] for a 42.8 cm classic height
    res = _result([0.31, 0.425, 0.35, 1.358], [0.002, 0.005, 0.02, 0.14], [0.30, 0.40, 0.30, 0.428])
    flags = fit_flags(res)
    assert sorted(flags) == [1, 3]
    assert "model 42.5 cm and classic 40.0 cm differ by 2.5 cm" in flags[1]
    assert "classic 42.8 cm" in flags[3]


def test_two_centimetres_is_the_floor():
    just_under = AGREE_MIN_M - 0.001
    res = _result([0.30 + just_under, 0.30 + AGREE_MIN_M + 0.001], [1e-4, 1e-4], [0.30, 0.30])
    assert sorted(fit_flags(res)) == [1]


@pytest.mark.parametrize(
    ("diag", "words"),
    [
        ({"n_divergent": 65, "max_rhat": 1.005}, "65 divergent transitions"),
        ({"n_divergent": 0, "max_rhat": 1.02}, "R-hat 1.020 > 1.01"),
    ],
)
def test_every_height_of_an_unconverged_nuts_fit_is_flagged(diag, words):
    res = _result([0.30, 0.40], [0.005, 0.005], [0.30, 0.40], method="nuts", **diag)
    flags = fit_flags(res)
    assert sorted(flags) == [0, 1]
    assert all(words in f for f in flags.values())


def test_a_clean_nuts_fit_that_agrees_is_not_flagged():
    res = _result([0.30, 0.40], [0.005, 0.005], [0.301, 0.399], "nuts", max_rhat=1.004)
    assert fit_flags(res) == {}
    # R-hat exactly at the limit is still vouched for; NaN (one chain) says nothing
    res.diagnostics = Diagnostics(max_rhat=1.01)
    assert fit_flags(res) == {}
    res.diagnostics = Diagnostics(max_rhat=math.nan)
    assert fit_flags(res) == {}
