"""`bayesjump report`: one self-contained HTML file of a fit, checked in a real browser.

Truth: a simulated study (known heights); the agreement figures on the page are
checked against a Bland–Altman bias computed here by hand from the written tables.
"""

from __future__ import annotations

import csv
import json
import os
import re
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

from bayesjump.cli._main import main

CHROMIUM_FLAGS = (
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--enable-logging=stderr",
    "--v=0",
)


@pytest.fixture(scope="module")
def fit_dir(tmp_path_factory):
    from bayesjump.simulate import Perturbations, StudyConfig, simulate_study, write_study

    study = tmp_path_factory.mktemp("study")
    cfg = StudyConfig(
        n_subjects=2,
        n_jumps=2,
        perturbations=Perturbations(noise="gaussian", noise_px=1.0, size_noise_px=0.3),
    )
    write_study(simulate_study(cfg, rng=np.random.default_rng(4)), study)
    out = tmp_path_factory.mktemp("fit")
    assert main(["fit", str(study / "manifest.csv"), "--method", "map", "-o", str(out)]) == 0
    return study, out


def _rows(path):
    with open(path, newline="") as fh:
        return list(csv.DictReader(line for line in fh if not line.startswith("#")))


def _report(fit_dir, tmp_path, *extra) -> str:
    _, out = fit_dir
    html = tmp_path / "report.html"
    rc = main(["report", str(out), *extra, "-o", str(html)])
    assert rc == 0
    return html.read_text(encoding="utf-8")


def test_fit_records_its_inputs_and_versions(fit_dir):
    study, out = fit_dir
    run = json.loads((out / "run.json").read_text())
    assert run["options"]["method"] == "map"
    assert {"bayesjump", "numpyro", "jax"} <= set(run["versions"])
    paths = {Path(i["path"]) for i in run["inputs"]}
    manifest = _rows(study / "manifest.csv")
    assert paths == {(study / r["path"]).resolve() for r in manifest}


def test_report_has_every_figure_and_the_agreement_against_truth(fit_dir, tmp_path):
    study, out = fit_dir
    text = _report(
        fit_dir,
        tmp_path,
        "--reference",
        "height_true_m",
        "--reference-table",
        str(study / "truth.csv"),
    )
    jumps = _rows(out / "jumps.csv")
    # one figure per jump, each with its inline SVG, plus the forest and Bland-Altman
    for r in jumps:
        fid = f'id="j-{r["subject"]}-{r["trial"]}-{r["jump"]}"'
        assert fid in text
        block = text[text.index(fid) :].split("</figure>")[0]
        assert "<svg" in block
    assert text.count("<svg") == len(jumps) + 2
    # the bias on the page is mean(model - truth), matched here by apex time by hand
    truth = _rows(study / "truth.csv")
    diffs = []
    for r in jumps:
        same = [t for t in truth if (t["subject"], t["trial"]) == (r["subject"], r["trial"])]
        best = min(same, key=lambda t: abs(float(t["t_apex_s"]) - float(r["t_apex_s"])))
        diffs.append(float(r["height_mean_m"]) - float(best["height_true_m"]))
    bias_cm = 100 * np.mean(diffs)
    m = re.search(r"bias \[cm\]</td><td>([-0-9.]+)</td>", text)
    assert m is not None
    assert float(m.group(1)) == pytest.approx(bias_cm, abs=0.006)
    # self-contained: no script, nothing fetched, every link internal
    assert "<script" not in text.lower()
    assert not re.search(r'(src|href)\s*=\s*"(?!#)', text)
    assert "MAP + Laplace" in text  # the diagnostics say what the method is, in words


def test_missing_and_foreign_fit_folders_are_one_line(tmp_path, capsys):
    empty = tmp_path / "empty"
    empty.mkdir()
    (empty / "jumps.csv").write_text("jump,height_m\n1,0.3\n")
    assert main(["report", str(empty), "-o", str(tmp_path / "r.html")]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1
    assert "subjects.csv" in err and "posterior.nc" in err
    for name in ("subjects.csv", "posterior.nc"):
        (empty / name).write_text("x\n")
    assert main(["report", str(empty), "-o", str(tmp_path / "r.html")]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "height_mean_m" in err
    assert not (tmp_path / "r.html").exists()


def _chromium() -> str:
    exe = shutil.which("chromium") or shutil.which("chromium-browser")
    if exe is None:
        if os.environ.get("CI"):
            pytest.fail("chromium is not installed on CI (./dev setup installs it)")
        pytest.skip("chromium not installed")
    return exe


def _browser(exe: str, page: Path, tmp_path: Path, *args: str) -> subprocess.CompletedProcess:
    profile = tmp_path / f"profile-{len(list(tmp_path.iterdir()))}"
    return subprocess.run(
        [exe, *CHROMIUM_FLAGS, f"--user-data-dir={profile}", *args, page.as_uri()],
        capture_output=True,
        text=True,
        timeout=120,
        check=False,
    )


def _console_errors(stderr: str) -> list[str]:
    return [ln for ln in stderr.splitlines() if "CONSOLE" in ln or "Uncaught" in ln]


def test_report_in_a_real_browser(fit_dir, tmp_path):
    import matplotlib.image as mpimg

    exe = _chromium()
    study, out = fit_dir
    _report(
        fit_dir,
        tmp_path,
        "--reference",
        "height_true_m",
        "--reference-table",
        str(study / "truth.csv"),
    )
    page = tmp_path / "report.html"
    # the console check can fail: a page that logs an error is caught
    bad = tmp_path / "bad.html"
    bad.write_text("<html><body><script>console.error('boom')</script></body></html>")
    assert _console_errors(_browser(exe, bad, tmp_path, "--dump-dom").stderr)
    dom = _browser(exe, page, tmp_path, "--dump-dom")
    assert dom.returncode == 0, dom.stderr[-2000:]
    assert not _console_errors(dom.stderr)
    n_jumps = len(_rows(out / "jumps.csv"))
    assert dom.stdout.count("<svg") == n_jumps + 2  # the browser parsed every figure
    shot = tmp_path / "shot.png"
    r = _browser(
        exe, page, tmp_path, f"--screenshot={shot}", "--window-size=1200,2400", "--hide-scrollbars"
    )
    assert shot.is_file(), r.stderr[-2000:]
    img = mpimg.imread(shot)[..., :3]
    # not blank: figures put many distinct colours and a spread of grey levels on the page
    assert img.std() > 0.05
    assert len(np.unique((img * 255).astype(np.uint8).reshape(-1, 3), axis=0)) > 50
