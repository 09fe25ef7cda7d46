"""``run.json``: what a fit was given and ran with, so that a reader can reproduce it."""

from __future__ import annotations

import json
import platform
import sys
import time
from collections.abc import Iterable, Mapping
from importlib import metadata
from pathlib import Path

from bayesjump._io import atomic_path

RUN_INFO = "run.json"
_PACKAGES = (
    "bayesjump",
    "numpyro",
    "jax",
    "jaxlib",
    "arviz",
    "numpy",
    "opencv-contrib-python-headless",
)


def _versions() -> dict[str, str]:
    out = {"python": platform.python_version()}
    for name in _PACKAGES:
        try:
            out[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            continue
    return out


def run_info(
    *,
    command: str,
    inputs: Iterable[Mapping[str, object]],
    options: Mapping[str, object],
    diagnostics: Mapping[str, object] | None = None,
) -> dict:
    """The record of one run: command line, inputs, options, versions, diagnostics.

    Parameters
    ----------
    command
        The command as typed (``bayesjump fit ...``).
    inputs
        One mapping per trial: ``subject``, ``trial``, ``path`` (the trajectory or video
        the trial was read from, absolute) and ``g_m_s2``.
    options
        The run's options (model, method, draws, chains, seed, ci, ...).
    diagnostics
        Summary numbers of the fit (R-hat, ESS, divergences, seconds).
    """
    return {
        "command": command,
        "created_utc": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
        "versions": _versions(),
        "platform": f"{platform.system()} {platform.machine()}",
        "argv": list(sys.argv),
        "inputs": [dict(i) for i in inputs],
        "options": dict(options),
        "diagnostics": dict(diagnostics or {}),
    }


def write_run_info(info: Mapping[str, object], out_dir: str | Path) -> Path:
    """Write ``run.json`` into ``out_dir`` atomically; returns its path."""
    path = Path(out_dir) / RUN_INFO
    with atomic_path(path) as tmp:
        Path(tmp).write_text(json.dumps(info, indent=2, default=str) + "\n", encoding="utf-8")
    return path
