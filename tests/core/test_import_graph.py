"""The import graph of the repository's Python (ftgc_codegen/, with the shipped models) has no circles, and the
toolchain imports no model (the one-way boundary: only ftgc_codegen/models/ imports ftgc_codegen.models).

Read with ast, every import counts: at module level, inside functions and under TYPE_CHECKING (a circle that
is only hidden by a late import is still a circle). A resolver of its own, independent of manifest.py's.
"""

from __future__ import annotations

import ast
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
PACKAGES = ("ftgc_codegen",)  # the shipped models live inside it (ftgc_codegen/models/)


def _module_name(path: Path) -> str:
    parts = list(path.relative_to(ROOT).with_suffix("").parts)
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def _modules() -> dict[str, Path]:
    out = {}
    for pkg in PACKAGES:
        for p in (ROOT / pkg).rglob("*.py"):
            if "__pycache__" not in p.parts:
                out[_module_name(p)] = p
    return out


def _edges(mods: dict[str, Path]) -> dict[str, set[str]]:
    graph: dict[str, set[str]] = {m: set() for m in mods}
    for name, path in mods.items():
        pkg = name if path.name == "__init__.py" else name.rpartition(".")[0]
        for node in ast.walk(ast.parse(path.read_text(), filename=str(path))):
            targets: list[str] = []
            if isinstance(node, ast.Import):
                targets = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom):
                base = node.module or ""
                if node.level:
                    up = pkg.split(".")[: len(pkg.split(".")) - node.level + 1]
                    base = ".".join(up + ([node.module] if node.module else []))
                targets = [f"{base}.{a.name}" if f"{base}.{a.name}" in mods else base for a in node.names]
            graph[name] |= {t for t in targets if t in mods and t != name}
    return graph


def _circles(graph: dict[str, set[str]]) -> list[list[str]]:
    """Strongly connected components of more than one module (Tarjan)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on: set[str] = set()
    out: list[list[str]] = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        on.add(v)
        for w in sorted(graph[v]):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                out.append(sorted(comp))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return out


def test_the_finder_finds_a_circle_hidden_in_a_function() -> None:
    g = {"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}
    assert _circles(g) == [["a", "b", "c"]]
    assert _circles({"a": {"b"}, "b": set()}) == []


def test_the_graph_sees_late_imports() -> None:
    g = _edges(_modules())
    assert "ftgc_codegen.codegen" in g["ftgc_codegen.build"]  # imported inside regenerate()
    assert "ftgc_codegen.errors" in g["ftgc_codegen.manifest"]


def test_no_import_circles() -> None:
    assert _circles(_edges(_modules())) == []


def test_the_toolchain_imports_no_model() -> None:
    """One-way boundary: outside ftgc_codegen/models/, no module imports a model (models are found by folder)."""
    g = _edges(_modules())
    shipped = "ftgc_codegen.models"
    bad = sorted((m, t) for m, ts in g.items() if not (m == shipped or m.startswith(shipped + "."))
                 for t in ts if t == shipped or t.startswith(shipped + "."))
    assert bad == []
    assert any(t.startswith("ftgc_codegen.scenarios") for t in g["ftgc_codegen.models.b747.scenarios.flights"])
