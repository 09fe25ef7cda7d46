"""The posterior forest plot draws one interval per fitted jump."""

from __future__ import annotations

import math


def test_plot_heights_draws_intervals_and_skips_left_out_jumps():
    from bayesjump.plots.posterior import plot_heights

    rows = [
        {
            "subject": "1",
            "jump": 1,
            "height_m": 0.30,
            "height_mean_m": 0.301,
            "height_lo_m": 0.295,
            "height_hi_m": 0.307,
        },
        {
            "subject": "1",
            "jump": 2,
            "height_m": 0.25,
            "height_mean_m": math.nan,
            "height_lo_m": math.nan,
            "height_hi_m": math.nan,
        },
        {
            "subject": "2",
            "jump": 1,
            "height_m": 0.40,
            "height_mean_m": 0.398,
            "height_lo_m": 0.39,
            "height_hi_m": 0.41,
        },
    ]
    fig = plot_heights(rows, truth_m=[0.3, 0.4])
    ax = fig.axes[0]
    assert [t.get_text() for t in ax.get_yticklabels()] == ["1/1", "2/1"]
    # interval line of the second shown jump spans 39..41 cm
    xs = sorted({tuple(line.get_xdata()) for line in ax.lines if len(line.get_xdata()) == 2})
    assert (39.0, 41.0) in [tuple(round(v, 6) for v in x) for x in xs]
