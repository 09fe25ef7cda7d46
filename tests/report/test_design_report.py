"""`bayesjump report DESIGN_DIR`: the sweep figures and tables in one offline page."""

from __future__ import annotations

import json
import re
import shutil

import pytest

from bayesjump.cli._main import main


@pytest.fixture(scope="module")
def design_dir(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("design")
    cfg = tmp / "study.toml"
    cfg.write_text(
        "[study]\nn_subjects = 2\nn_jumps = 2\n[perturbations]\nnoise = 'fractal'\nnoise_px = 1.0\n"
    )
    out = tmp / "d"
    args = ["design", str(cfg), "--vary", "fps=120,240", "--vary", "noise=gaussian,fractal"]
    args += ["--replicates", "2", "--method", "classic", "--no-progress", "-o", str(out)]
    assert main(args) == 0
    return out


def test_design_report_has_every_figure_and_table(design_dir, tmp_path, capsys):
    page = tmp_path / "r.html"
    assert main(["report", str(design_dir), "-o", str(page)]) == 0
    text = page.read_text()
    assert text.count("<svg") == 2  # one figure per varied factor
    assert 'id="fig-fps"' in text and 'id="fig-noise"' in text
    doc = json.loads((design_dir / "design.json").read_text())
    n_rows = len(doc["metrics"])
    assert n_rows == 4  # 2 x 2 points, classic only
    # every per-point row and every sample-size row is in the page
    assert text.count('<td class="text">classic</td>') == 2 * n_rows + 2  # + 2 decomposition rows
    assert "Subjects needed" in text and "dominant" in text
    assert "<script" not in text.lower()
    assert not re.search(r'(src|href)\s*=\s*"(?!#)', text)


def test_foreign_design_folder_is_one_line(tmp_path, capsys):
    d = tmp_path / "x"
    d.mkdir()
    (d / "design.json").write_text('{"kind": "something else"}')
    assert main(["report", str(d), "-o", str(tmp_path / "r.html")]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "jumps.csv missing" in err
    (d / "jumps.csv").write_text("study\n")
    assert main(["report", str(d), "-o", str(tmp_path / "r.html")]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "was not written by bayesjump design" in err


def test_design_report_in_a_real_browser(design_dir, tmp_path):
    import subprocess

    exe = shutil.which("chromium") or shutil.which("chromium-browser")
    if exe is None:
        import os

        if os.environ.get("CI"):
            pytest.fail("chromium is not installed on CI (./dev setup installs it)")
        pytest.skip("chromium not installed")
    page = tmp_path / "r.html"
    assert main(["report", str(design_dir), "-o", str(page)]) == 0
    flags = ["--headless", "--no-sandbox", "--disable-gpu", f"--user-data-dir={tmp_path / 'p'}"]
    dom = subprocess.run(
        [exe, *flags, "--dump-dom", page.as_uri()],
        capture_output=True,
        text=True,
        timeout=120,
        check=False,
    )
    assert dom.returncode == 0, dom.stderr[-2000:]
    assert not [ln for ln in dom.stderr.splitlines() if "CONSOLE" in ln or "Uncaught" in ln]
    assert dom.stdout.count("<svg") == 2
