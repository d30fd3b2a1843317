"""The import graph between svlight's packages follows the layers (docs/pipeline.md, the map): no back-arrows,
no cycles.

Every ``import svlight.X`` / ``from svlight.X... import`` in ``svlight/**/*.py`` is read with ``ast``,
the ones inside functions included (a lazy import is still a dependency), and relative imports
are resolved. A package may import only from packages in layers below its own; within a layer
only the edges listed in SAME_LAYER are allowed.
"""

from __future__ import annotations

import ast
from collections import defaultdict
from graphlib import CycleError, TopologicalSorter
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parent.parent / "svlight"

# Top to bottom. The bottom two rows were read off the code: sh imports geometry (cubemap texels);
# scenes, geometry, imaging and schemas import no other svlight package.
LAYERS: tuple[tuple[str, ...], ...] = (
    ("cli",),
    ("stages", "report", "train", "evaluate", "export"),
    ("dataset",),
    ("pipeline",),
    ("storage",),
    ("lighting",),
    ("placement",),
    ("mitsuba",),
    ("scenes", "sh"),
    ("geometry", "imaging", "schemas"),
)
# Within a layer: evaluation scores the trained model (evaluate -> train, never the other way).
SAME_LAYER = {("evaluate", "train")}
TOP_LEVEL = {"__init__", "__main__"}  # the package itself: ``python -m svlight`` enters the cli


def _layer_of() -> dict[str, int]:
    return {pkg: i for i, row in enumerate(LAYERS) for pkg in row}


def _package(path: Path) -> str:
    rel = path.relative_to(PACKAGE).with_suffix("")
    return rel.parts[0]


def _imported_modules(path: Path) -> list[tuple[str, int]]:
    """Absolute ``svlight.`` modules imported by ``path``, with the line of each import."""
    tree = ast.parse(path.read_text(), filename=str(path))
    own = ["svlight", *path.relative_to(PACKAGE).with_suffix("").parts]
    out = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            out += [(a.name, node.lineno) for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:  # from .x import y: relative to this module's package
                base = own[: len(own) - node.level] if path.name != "__init__.py" else own[: len(own) - node.level + 1]
                out.append((".".join(base + ([node.module] if node.module else [])), node.lineno))
            elif node.module:
                out.append((node.module, node.lineno))
    return [(m, line) for m, line in out if m == "svlight" or m.startswith("svlight.")]


def package_edges() -> dict[tuple[str, str], list[str]]:
    """(importer, imported) package pairs, each with the places (file:line) that make it."""
    edges: dict[tuple[str, str], list[str]] = defaultdict(list)
    for path in sorted(PACKAGE.rglob("*.py")):
        src = _package(path)
        for module, line in _imported_modules(path):
            parts = module.split(".")
            dst = parts[1] if len(parts) > 1 else "__init__"
            if dst != src:
                edges[(src, dst)].append(f"{path.relative_to(PACKAGE.parent)}:{line}")
    return edges


def test_every_package_has_a_layer() -> None:
    layer = _layer_of()
    found = {_package(p) for p in PACKAGE.rglob("*.py")} - TOP_LEVEL
    assert found - set(layer) == set(), "a new package needs a row in LAYERS (and in docs/pipeline.md)"
    assert set(layer) - found == set(), "LAYERS names a package that no longer exists"


def test_imports_point_down_the_layers() -> None:
    layer = _layer_of()
    wrong = []
    for (src, dst), where in sorted(package_edges().items()):
        if src in TOP_LEVEL:
            continue
        if dst in TOP_LEVEL:
            if dst == "__init__" and all("import __version__" in _line(w) for w in where):
                continue  # svlight.__version__ is data, not a package
            wrong.append(f"{src} -> svlight itself at {where[0]}")
            continue
        if layer[src] < layer[dst] or (src, dst) in SAME_LAYER:
            continue
        kind = "same layer" if layer[src] == layer[dst] else "back-arrow"
        wrong.append(f"{kind}: {src} -> {dst} at {', '.join(where[:3])}")
    assert wrong == []


def _line(where: str) -> str:
    path, line = where.rsplit(":", 1)
    return (PACKAGE.parent / path).read_text().splitlines()[int(line) - 1]


def test_no_cycles_between_packages() -> None:
    graph: dict[str, set[str]] = defaultdict(set)
    for src, dst in package_edges():
        if src not in TOP_LEVEL and dst not in TOP_LEVEL:
            graph[src].add(dst)
    try:
        TopologicalSorter(graph).prepare()
    except CycleError as exc:  # pragma: no cover - what the assertion reports
        pytest.fail(f"import cycle between packages: {' -> '.join(exc.args[1])}")


def test_the_checker_sees_a_back_arrow(tmp_path: Path) -> None:
    """The guard can fail: a lazy import of the engine from storage is caught, with its place."""
    src = tmp_path / "svlight" / "storage" / "x.py"
    src.parent.mkdir(parents=True)
    src.write_text("def f():\n    from svlight.pipeline.dag import StageGraph\n    return StageGraph\n")
    rel = tmp_path / "svlight" / "train" / "model.py"
    rel.parent.mkdir(parents=True)
    rel.write_text("from .checkpoint import load\nfrom ..evaluate import metrics\n")
    global PACKAGE
    saved, PACKAGE = PACKAGE, tmp_path / "svlight"
    try:
        edges = package_edges()
    finally:
        PACKAGE = saved
    assert edges[("storage", "pipeline")] == ["svlight/storage/x.py:2"]
    assert ("train", "evaluate") in edges and ("train", "checkpoint") not in edges
    layer = _layer_of()
    assert not layer["storage"] < layer["pipeline"]
    assert ("train", "evaluate") not in SAME_LAYER
