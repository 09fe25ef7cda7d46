"""End to end on tiny designs: simulated truth in, the design's numbers out."""

from __future__ import annotations

import dataclasses
import json

import numpy as np
import pytest

from bayesjump.cli._main import main
from bayesjump.design import default_study, parse_vary, run_design, write_design
from bayesjump.design._factors import apply_factor, vfov_deg
from bayesjump.errors import InputError
from bayesjump.simulate import Perturbations, Spread


def _clean(n_subjects=2, n_jumps=2):
    base = default_study()
    return dataclasses.replace(
        base,
        n_subjects=n_subjects,
        n_jumps=n_jumps,
        perturbations=Perturbations(distance_m=2.5),  # no noise, pitch, drift
        spread=Spread(),
    )


def test_noise_free_design_has_no_bias():
    # paper 001: without any perturbation the classic method is exact
    res = run_design(_clean(), [("distance_m", [1.5, 3.0])], replicates=2, method="classic")
    for r in res.rows:
        assert r["n_measured"] == r["n_jumps"] == 8
        assert abs(r["bias_cm"]) < 1e-3
        assert r["loa_cm"] < 1e-3


def test_noise_makes_the_loa_grow_and_noise_dominates():
    base = dataclasses.replace(_clean(3, 3), perturbations=Perturbations(noise="fractal"))
    vary = parse_vary(["noise_px=0.5,4", "camera_height_m=0.9,1.1"])
    res = run_design(base, vary, replicates=3, method="classic", seed=1)
    by = {(r["noise_px"], r["camera_height_m"]): r["loa_cm"] for r in res.rows}
    assert by[(4.0, 1.0 - 0.1)] > 3 * by[(0.5, 0.9)]
    assert res.decomposition["classic"]["loa_cm"]["dominant"] == "noise_px"


def test_write_design_outputs(tmp_path):
    res = run_design(_clean(), [("fps", [120, 240])], replicates=2, method="classic")
    paths = write_design(res, tmp_path)
    doc = json.loads(paths["summary"].read_text())
    assert doc["kind"] == "bayesjump design"
    assert [p["fps"] for p in doc["points"]] == [120, 240]
    assert paths["design"].read_text().splitlines()[0].startswith("point,fps,method")
    assert "subjects_for_11_jumps" in paths["sample_size"].read_text().splitlines()[0]


def test_factor_values_change_the_study():
    base = default_study()
    hi = apply_factor(base, "resolution_px", 1280)
    assert (hi.camera.image_w_px, hi.camera.image_h_px) == (720, 1280)
    assert vfov_deg(hi.camera) == pytest.approx(vfov_deg(base.camera))
    assert vfov_deg(apply_factor(base, "vfov_deg", 50).camera) == pytest.approx(50)
    assert apply_factor(base, "tracker", "face").perturbations.body == "face"
    assert apply_factor(base, "tracker", "pose").perturbations.body == "pose"
    assert apply_factor(base, "subjects", 9).n_subjects == 9


@pytest.mark.parametrize(
    "arg, says",
    [
        ("speed=1,2", "unknown factor 'speed'"),
        ("fps=5", "fps=5 is outside 15..1000"),
        ("tracker=laser", "not one of marker, face, pose"),
        ("jumps=2.5", "whole number"),
        ("distance_m", "write FACTOR=V1,V2"),
    ],
)
def test_bad_vary_lists_the_valid_factors(arg, says):
    with pytest.raises(InputError) as e:
        parse_vary([arg])
    assert says in str(e.value)
    assert "distance_m (0.5..10)" in str(e.value) and "tracker (marker|face|pose)" in str(e.value)


def test_cli_bad_vary_is_one_line_exit_2(tmp_path, capsys):
    rc = main(["design", "--vary", "speed=1", "-o", str(tmp_path / "d")])
    err = capsys.readouterr().err
    assert rc == 2
    assert len(err.strip().splitlines()) == 1
    assert "unknown factor 'speed'" in err and "valid factors: distance_m" in err


def test_cli_writes_and_prints_the_report_command(tmp_path, capsys):
    cfg = tmp_path / "study.toml"
    cfg.write_text("[study]\nn_subjects = 2\nn_jumps = 2\n[perturbations]\ndistance_m = 2.5\n")
    out = tmp_path / "d"
    rc = main(
        [
            "design",
            str(cfg),
            "--vary",
            "pitch_deg=0,10",
            "--replicates",
            "2",
            "--method",
            "classic",
            "--no-progress",
            "-o",
            str(out),
        ]
    )
    text = capsys.readouterr().out
    assert rc == 0
    assert f"bayesjump report {out} -o {out / 'report.html'}" in text
    for name in ("design.csv", "design.json", "sample_size.csv", "jumps.csv", "fig_pitch_deg.png"):
        assert (out / name).is_file()
    rows = json.loads((out / "design.json").read_text())["metrics"]
    # paper 001: pitch only adds a bias (up-looking camera overestimates), no noise
    assert rows[1]["bias_cm"] > rows[0]["bias_cm"] + 0.05
    assert np.isfinite(rows[0]["icc3_1"])


def test_vary_help_needs_no_output_folder_and_a_design_does(capsys):
    from bayesjump.cli._main import main

    assert main(["design", "--vary", "help"]) == 0
    assert "distance_m" in capsys.readouterr().out
    assert main(["design", "--replicates", "1"]) == 2
    assert "-o/--output" in capsys.readouterr().err
    assert main(["design", "--workers", "0", "-o", "never"]) == 2
    assert "--workers must be at least 1, got 0" in capsys.readouterr().err


def test_reference_point_or_com_with_a_body_term(tmp_path):
    # a tracked point whose apparent g is exactly 0.95 g (eps 5 %, no spread, no wave):
    # noise-free, the classic method reads its rise 1 / 0.95 too high (the curvature sets
    # the scale), while the centre of mass rises eps x (flight height) more than it
    prior = (
        'point = "sacrum"\n[curvature]\nmean = 0.05\nsubject_sd = 0.0\njump_sd = 0.0\n'
        "[wave]\nsd_m = 0.0\nrms_m = 0.0\nlength_rel = 0.8\n"
        "[takeoff]\noffset_mean_m = 0.02\noffset_sd_m = 0.005\n"
    )
    path = tmp_path / "eps5.toml"
    path.write_text(prior)
    base = dataclasses.replace(_clean(2, 2), perturbations=Perturbations(body=str(path)))
    point = run_design(base, replicates=2, method="classic", reference="point")
    com = run_design(base, replicates=2, method="classic", reference="com")
    assert point.settings["reference"] == "point"
    for p, c in zip(point.jumps, com.jumps, strict=True):
        np.testing.assert_allclose(p["classic_m"], p["height_true_m"] / 0.95, rtol=2e-3)
        assert c["height_true_m"] > p["height_true_m"]
    with pytest.raises(InputError, match="reference"):
        run_design(base, replicates=2, method="classic", reference="plate")
