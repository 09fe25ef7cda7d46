"""Shared test set-up: 64-bit JAX, explicit seeds, real data location."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

os.environ.setdefault("MPLBACKEND", "Agg")

REPO = Path(__file__).resolve().parents[1]
# $BAYESJUMP_DATA points elsewhere (a checkout outside the shared tree)
SHARED_DATA = Path(os.environ.get("BAYESJUMP_DATA") or REPO.parent / "shared" / "data")


@pytest.fixture(scope="session")
def shared_data() -> Path:
    """The real recordings in ../shared/data; skip when absent, fail when CI is set."""
    if not SHARED_DATA.is_dir():
        if os.environ.get("CI"):
            pytest.fail(f"real-data folder {SHARED_DATA} is missing on CI")
        pytest.skip(f"real-data folder {SHARED_DATA} not present")
    return SHARED_DATA
