"""The names of the registered scenarios without importing them (ftgc-gen list answers at once).

A model folder's scenarios module registers its scenarios on import (numpy, CasADi, SciPy, the aircraft). ``list``
reads the names from the source instead: every ``register(Scenario("<name>", ...))`` in the folder's
``scenarios.py`` or ``scenarios/*.py``, for every model folder known (shipped and a user's). A folder that
registers a name that is not a literal is imported (the registry then says). A test keeps this equal to the
registry, so a scenario cannot go missing from ``list``.
"""

from __future__ import annotations

import ast
from pathlib import Path


def _scenario_files(folder: Path) -> list[Path]:
    if (folder / "scenarios.py").is_file():
        return [folder / "scenarios.py"]
    if (folder / "scenarios" / "__init__.py").is_file():
        return sorted((folder / "scenarios").glob("*.py"))
    return []


def _called(node: ast.expr, name: str) -> bool:
    f = node.func if isinstance(node, ast.Call) else None
    return (isinstance(f, ast.Name) and f.id == name) or (isinstance(f, ast.Attribute) and f.attr == name)


def literal_names(path: Path) -> list[str] | None:
    """The scenario names ``path`` registers, or None if one of its registrations does not name it literally."""
    out = []
    for node in ast.walk(ast.parse(path.read_text(), filename=str(path))):
        if not _called(node, "register"):
            continue
        arg = node.args[0] if node.args else None
        if arg is None or not _called(arg, "Scenario"):
            return None
        first = arg.args[0] if arg.args else next((k.value for k in arg.keywords if k.arg == "name"), None)
        if not (isinstance(first, ast.Constant) and isinstance(first.value, str)):
            return None
        out.append(first.value)
    return out


def names() -> list[str]:
    """Every scenario the known model folders register, sorted."""
    from .registry import trees

    out: set[str] = set()
    for t in trees():
        for model in t.names():
            for f in _scenario_files(t.models / model):
                found = literal_names(f)
                if found is None:  # a computed name: ask the registry (imports the scenarios)
                    from .scenarios import scenario_names

                    return scenario_names()
                out.update(found)
    return sorted(out)
