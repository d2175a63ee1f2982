"""The subpackages form layers: none imports one above it, so there is no cycle between them.

Every import of a ``hapticlearn`` module, at module level or deferred inside a function, is an edge from the
importing unit (a subpackage, or ``core`` for the top-level modules) to the imported one. Top-level modules
(``_trialset``, ``sensors``, ``demo``…) are units of their own. The only cycle allowed is the container's lazy
file I/O: ``TrialSet.save`` / ``read_trialset`` (``_trialset`` defers to ``io``, and ``io`` builds containers).
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[1] / "src" / "hapticlearn"
ALLOWED_CYCLE = {("_trialset", "io"), ("io", "_trialset")}


def _unit(parts: tuple[str, ...]) -> str:
    """``("models", "torch", "_engine")`` -> ``"models"``; a top-level module is its own unit (``"_trialset"``)."""
    return parts[0] if parts and parts[0] != "__init__" else "hapticlearn"


def _edges() -> dict[str, dict[str, list[str]]]:
    """unit -> imported unit -> the files that import it (tests excluded)."""
    out: dict[str, dict[str, list[str]]] = {}
    for path in PACKAGE.rglob("*.py"):
        rel = path.relative_to(PACKAGE)
        if "tests" in rel.parts or rel.name == "__init__.py" and len(rel.parts) == 1:
            continue  # tests, and the package root that re-exports the public names
        parts = rel.with_suffix("").parts
        here = _unit(parts)
        package = parts[:-1]
        for node in ast.walk(ast.parse(path.read_text())):
            targets: list[tuple[str, ...]] = []
            if isinstance(node, ast.ImportFrom):
                if node.level:
                    base = package[: len(package) - node.level + 1]
                    mod = tuple(node.module.split(".")) if node.module else ()
                    if mod:
                        targets.append(base + mod)
                    else:
                        targets.extend(base + (a.name,) for a in node.names)
                elif node.module and node.module.split(".")[0] == "hapticlearn":
                    targets.append(tuple(node.module.split(".")[1:]))
            elif isinstance(node, ast.Import):
                targets.extend(
                    tuple(a.name.split(".")[1:]) for a in node.names if a.name.split(".")[0] == "hapticlearn"
                )
            for target in targets:
                there = _unit(target) if target else "hapticlearn"
                if there != here:
                    out.setdefault(here, {}).setdefault(there, []).append(str(rel))
    return out


def _cycles(edges: dict[str, dict[str, list[str]]]) -> list[list[str]]:
    """Every elementary cycle found by depth-first search, ignoring the allowed edge pair."""
    graph = {a: {b for b in targets if (a, b) not in ALLOWED_CYCLE} for a, targets in edges.items()}
    found: list[list[str]] = []

    def visit(node: str, path: list[str]) -> None:
        for nxt in sorted(graph.get(node, ())):
            if nxt == path[0]:
                found.append([*path, nxt])
            elif nxt not in path and nxt > path[0]:
                visit(nxt, [*path, nxt])

    for start in sorted(graph):
        visit(start, [start])
    return found


def test_there_is_no_cycle_between_subpackages():
    edges = _edges()
    cycles = _cycles(edges)
    detail = [
        " -> ".join(c) + "  (" + "; ".join(f"{a}->{b}: {edges[a][b][0]}" for a, b in zip(c, c[1:])) + ")"
        for c in cycles
    ]
    assert not cycles, "import cycles between subpackages:\n" + "\n".join(detail)


@pytest.mark.parametrize(
    ("lower", "forbidden"),
    [
        ("model_selection", {"models", "evaluation", "reproductions", "cli", "features", "fusion", "datasets", "sim"}),
        ("models", {"evaluation", "reproductions", "cli"}),
        ("features", {"models", "evaluation", "reproductions", "cli"}),
        ("preprocessing", {"features", "models", "evaluation", "reproductions", "cli"}),
        ("fusion", {"evaluation", "reproductions", "cli"}),
        ("evaluation", {"reproductions", "cli"}),
    ],
)
def test_lower_layers_never_import_upward(lower, forbidden):
    imported = set(_edges().get(lower, {}))
    assert not imported & forbidden, f"{lower} imports {sorted(imported & forbidden)}"


def test_the_walker_sees_real_edges():
    edges = _edges()
    # known edges, module-level and deferred: models use the base layer, the evaluation loads datasets lazily
    assert "model_selection" in edges["models"]
    assert "datasets" in edges["evaluation"]
    assert "io" in edges["_trialset"] and "_trialset" in edges["io"]
    assert _cycles({"a": {"b": []}, "b": {"c": []}, "c": {"a": []}}) == [["a", "b", "c", "a"]]
