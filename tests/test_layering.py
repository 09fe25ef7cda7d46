"""The architecture's import rules (DESIGN.md §3), checked on the source itself.

OpenCV/PyAV only under ``track/`` (and the video renderer and its scene, for test videos),
NumPyro only under ``bayes/``, matplotlib only under ``plots/``, Dask only under
``batch/``, and nothing imports ``cli``. The base layer (trajectory, gravity, errors,
jumptable, manifest, classic) imports no JAX.
Our own modules import only from layers to their left (:data:`LAYERS`, the order the
package docstring and the README state): every import in the source, lazy ones inside
functions included.
"""

import ast
from pathlib import Path

import pytest

SRC = Path(__file__).resolve().parents[1] / "src" / "bayesjump"

RULES = {
    "cv2": ("track", "simulate/render.py", "simulate/_scene.py"),
    "av": ("track", "simulate/render.py"),
    "numpyro": ("bayes",),
    "matplotlib": ("plots",),
    "dask": ("batch",),
    "distributed": ("batch",),
}
JAX_FREE = (
    "trajectory.py",
    "gravity.py",
    "body.py",
    "errors.py",
    "jumptable.py",
    "_io.py",
    "manifest.py",
    "classic",
)
JAX_ALLOWED_IN_CLASSIC = ("classic/batched.py",)


#: The layers, left to right; a module imports only from layers to its left. Each unit
#: is a top-level module or subpackage of ``bayesjump``.
LAYERS = (
    ("errors",),
    ("_io", "_jax", "gravity", "body"),
    ("trajectory", "jumptable", "manifest"),
    ("camera", "classic", "track", "checks", "agreement"),
    ("reference", "plots", "bayes"),
    ("simulate",),
    ("design",),
    ("report",),
    ("batch",),
    ("cli",),
    ("__main__", "__init__"),  # the entry points
)
RANK = {unit: i for i, layer in enumerate(LAYERS) for unit in layer}


def _unit(rel: str) -> str:
    head = rel.split("/")[0]
    return head[:-3] if head.endswith(".py") else head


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


def test_every_module_has_a_layer():
    units = {_unit(p.relative_to(SRC).as_posix()) for p in FILES}
    assert units == set(RANK), (
        f"place these in LAYERS (and the package docstring): {sorted(units ^ set(RANK))}"
    )


@pytest.mark.parametrize("path", FILES, ids=lambda p: str(p.relative_to(SRC)))
def test_layer_order(path):
    rel = path.relative_to(SRC).as_posix()
    me = _unit(rel)
    for m in sorted(_imports(path)):
        if not m.startswith("bayesjump."):
            continue
        other = m.split(".")[1]
        if other == me:
            continue
        assert RANK[other] < RANK[me], (
            f"{rel} (layer {RANK[me]}: {me}) imports {m} (layer {RANK[other]}): "
            "a layer imports only from layers to its left"
        )


def test_the_order_is_the_documented_one():
    import bayesjump

    doc = " ".join(bayesjump.__doc__.split())
    readme = " ".join((SRC.parents[1] / "README.md").read_text().split())
    for layer in LAYERS[:-1]:
        words = ", ".join(u for u in layer)
        assert words in doc, f"package docstring lacks the layer {words!r}"
        assert words in readme, f"README lacks the layer {words!r}"


def test_the_readme_points_to_files_that_say_what_they_hold():
    """Each module the README's layout names exists and opens with its docstring."""
    import re

    readme = (SRC.parents[1] / "README.md").read_text()
    layout = readme[readme.index("## Layout") :].split("```")[1]
    paths = re.findall(r"\b([a-z_]+/[a-z_]+\.py)\b", layout)
    named = {p for p in paths if (SRC / p.split("/")[0]).is_dir()}  # a subpackage's module
    assert len(named) >= 6, named
    for rel in sorted(named):
        tree = ast.parse((SRC / rel).read_text())
        assert ast.get_docstring(tree), f"src/bayesjump/{rel} does not open with a docstring"
