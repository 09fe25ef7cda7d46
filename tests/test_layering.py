"""The architecture's import rules (DESIGN.md §3), checked on the source itself.

OpenCV/PyAV only under ``track/`` (and the video renderer, which encodes test videos),
NumPyro only under ``bayes/``, matplotlib only under ``plots/``, and nothing imports
``cli``. The base layer (trajectory, gravity, errors, jumptable, classic) imports no JAX.
"""

import ast
from pathlib import Path

import pytest

SRC = Path(__file__).resolve().parents[1] / "src" / "bayesjump"

RULES = {
    "cv2": ("track", "simulate/render.py"),
    "av": ("track", "simulate/render.py"),
    "numpyro": ("bayes",),
    "matplotlib": ("plots",),
}
JAX_FREE = (
    "trajectory.py",
    "gravity.py",
    "body.py",
    "errors.py",
    "jumptable.py",
    "_io.py",
    "classic",
)
JAX_ALLOWED_IN_CLASSIC = ("classic/batched.py",)


def _imports(path: Path) -> set[str]:
    tree = ast.parse(path.read_text())
    names = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names |= {a.name for a in node.names}
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            names.add(node.module)
    return names


FILES = sorted(SRC.rglob("*.py"))


@pytest.mark.parametrize("path", FILES, ids=lambda p: str(p.relative_to(SRC)))
def test_import_rules(path):
    rel = path.relative_to(SRC).as_posix()
    mods = _imports(path)
    for lib, allowed in RULES.items():
        if any(m == lib or m.startswith(lib + ".") for m in mods):
            assert rel.startswith(allowed), f"{rel} imports {lib}; only {allowed} may"
    if not rel.startswith("cli/") and rel != "__main__.py":
        assert not any(m.startswith("bayesjump.cli") for m in mods), f"{rel} imports the CLI"
    if rel.startswith(JAX_FREE) and rel not in JAX_ALLOWED_IN_CLASSIC:
        assert not any(m == "jax" or m.startswith(("jax.", "bayesjump._jax")) for m in mods), (
            f"{rel} is in the NumPy-only base layer but imports JAX"
        )
