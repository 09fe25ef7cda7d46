"""One self-contained HTML file to read and to send: ``bayesjump report``.

A design folder (``bayesjump design -o DIR``: ``design.json``, ``jumps.csv``) becomes
its sweep figures, the per-point table, the dominant factor and the sample-size table.
A fit folder (``bayesjump fit -o DIR``: ``jumps.csv``, ``subjects.csv``,
``posterior.nc`` and ``run.json``) becomes one HTML file with every figure inlined as
SVG, no script, no external link and nothing fetched from the network, so it opens
offline in any browser. The page is rendered by Jinja2 templates (``templates/``)
with autoescaping; no HTML is assembled by string concatenation.

Layer: above ``bayes``, ``checks``, ``agreement`` and ``plots`` (it reads what they
wrote and asks ``plots`` for figures); only ``cli`` imports it. Imports jinja2,
numpy and arviz; never matplotlib directly.
"""

from bayesjump.report._designdir import DesignDir as DesignDir
from bayesjump.report._designdir import is_design_dir as is_design_dir
from bayesjump.report._designdir import read_design_dir as read_design_dir
from bayesjump.report._designdir import render_design_report as render_design_report
from bayesjump.report._fitdir import FitDir as FitDir
from bayesjump.report._fitdir import read_fit_dir as read_fit_dir
from bayesjump.report._html import render_fit_report as render_fit_report
from bayesjump.report._html import write_report as write_report
from bayesjump.report._runinfo import RUN_INFO as RUN_INFO
from bayesjump.report._runinfo import run_info as run_info
from bayesjump.report._runinfo import write_run_info as write_run_info

__all__ = [
    "RUN_INFO",
    "DesignDir",
    "FitDir",
    "is_design_dir",
    "read_design_dir",
    "read_fit_dir",
    "render_design_report",
    "render_fit_report",
    "run_info",
    "write_report",
    "write_run_info",
]
