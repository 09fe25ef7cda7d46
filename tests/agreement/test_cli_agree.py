"""`bayesjump agree` end to end on a small table with a known answer."""

from __future__ import annotations

import json

import numpy as np
import pytest

from bayesjump.cli import main


def test_agree_cli_writes_json_and_plot(tmp_path, capsys):
    rng = np.random.default_rng(2)
    subj = np.repeat(["s1", "s2", "s3", "s4"], [5, 3, 6, 2])  # unbalanced
    truth = rng.uniform(0.25, 0.45, subj.size)
    video = truth + 0.0085 + rng.normal(0, 0.0108, subj.size)
    rows = ["subject,height_m,mocap_m"] + [
        f"{s},{v:.5f},{t:.5f}" for s, v, t in zip(subj, video, truth, strict=True)
    ]
    rows.append("s4,0.3,")  # a jump the reference missed
    table = tmp_path / "heights.csv"
    table.write_text("\n".join(rows) + "\n")
    out = tmp_path / "agree.json"
    rc = main(
        [
            "agree",
            str(table),
            "--method-a",
            "height_m",
            "--method-b",
            "mocap_m",
            "--subject",
            "subject",
            "-o",
            str(out),
            "--scale",
            "100",
            "--unit",
            "cm",
        ]
    )
    assert rc == 0
    res = json.loads(out.read_text())
    d = np.round(video, 5) - np.round(truth, 5)
    assert res["bias"] == pytest.approx(d.mean())
    assert res["loa_high"] == pytest.approx(d.mean() + 1.959964 * d.std(ddof=1), abs=1e-6)
    assert res["dropped"] == 1 and res["n"] == 16
    assert 0 < res["icc3_1"] <= 1
    assert (tmp_path / "agree.png").stat().st_size > 10_000
    assert "ICC(3,1)" in capsys.readouterr().out


def test_agree_cli_missing_column_is_one_line_error(tmp_path, capsys):
    table = tmp_path / "t.csv"
    table.write_text("a,b\n1,2\n")
    rc = main(["agree", str(table), "--method-a", "a", "--method-b", "zz"])
    assert rc == 2
    err = capsys.readouterr().err
    assert "no column 'zz'" in err and err.count("\n") == 1
