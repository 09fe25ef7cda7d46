"""Smoke run of experiments/realdata on a tiny budget (the full run is in its README)."""

from __future__ import annotations

import json

from experiments.realdata import run as realdata


def test_realdata_smoke(shared_data, tmp_path):
    rc = realdata.main(
        [
            "--repeats",
            "1",
            "--distances",
            "2.5",
            "--views",
            "side",
            "--trials",
            "DJ1",
            "DJ2",
            "DJ3",
            "--no-model",
            "--out",
            str(tmp_path),
        ]
    )
    assert rc == 0
    s = json.loads((tmp_path / "summary.json").read_text())
    refs = {r["trial"]: r for r in s["references"]}
    # the sacrum rises 0.28-0.32 m above static standing; the force plates see 0.17-0.19 m
    assert 0.25 < refs["DJ1"]["mocap_m"] < 0.35
    assert refs["DJ1"]["force_flight_m"] < refs["DJ1"]["mocap_m"]
    rows = [t for t in s["agreement"] if t["reference"] == "mocap_m" and t["view"] == "all"]
    assert rows and abs(rows[0]["bias"]) < 0.03  # within 3 cm of the marker's own height
