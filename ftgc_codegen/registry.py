"""Find the models: the shipped ones (ftgc_codegen/models/) and a user's own folder of models (``--models DIR``,
a project file ``ftgc.toml``, or :func:`use_models`). Each folder is a :class:`ModelTree`: ``<models>/<name>/model.py``
defining ``define() -> Model`` (an aircraft in ``<name>/aircraft.py`` with ``make_aircraft()``, scenarios in
``<name>/scenarios.py``), generated code in ``generated/<name>/`` beside the models folder, libraries in ``build/``.

The toolchain imports no model by name: models are loaded from these folders, and a model's scenarios register
themselves when its ``scenarios`` module is imported (ftgc_codegen/scenarios/base.py)."""

from __future__ import annotations

import importlib
import re
import sys
import types
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

from . import paths
from .errors import FtgcError, ModelDefinitionError

if TYPE_CHECKING:  # CasADi comes with these: finding folders (list, build's staleness check) needs none
    from .aircraft.base import Aircraft
    from .model import Model

USER_PACKAGE = "ftgc_user_models"  # the import name a user's models folder gets (its folder name may be anything)
PROJECT_FILE = "ftgc.toml"


@dataclass(frozen=True)
class ModelTree:
    """A folder of model folders and where their generated code, libraries and interface pages go."""

    models: Path
    generated: Path
    build: Path
    interface_docs: Path | None
    package: str  # import name of the models folder
    root: Path  # what the manifest's file keys of this tree's models are relative to
    shipped: bool = False

    def names(self) -> list[str]:
        return sorted(p.parent.name for p in self.models.glob("*/model.py"))


SHIPPED = ModelTree(paths.SHIPPED_MODELS, paths.SHIPPED_GENERATED, paths.BUILD, paths.INTERFACE_DOCS,
                    "ftgc_codegen.models", paths.ROOT, shipped=True)
_trees: list[ModelTree] = [SHIPPED]
_cache: dict[str, Model] = {}


def user_tree(models: str | Path) -> ModelTree:
    """A user's models folder: generated/ and build/ beside it (in the project folder that holds it)."""
    d = Path(models).expanduser().resolve()
    if not d.is_dir():
        raise FtgcError(f"models folder {models} does not exist (give a folder holding <name>/model.py)")
    if d == paths.SHIPPED_MODELS.resolve():
        return SHIPPED
    project = d.parent
    return ModelTree(d, project / "generated", project / "build", project / "docs" / "interfaces", USER_PACKAGE,
                     project)


def use_models(models: str | Path | None) -> ModelTree | None:
    """Make a user's models folder known beside the shipped ones (one at a time; None: shipped models only)."""
    global _trees
    _cache.clear()
    for k in [k for k in sys.modules if k == USER_PACKAGE or k.startswith(USER_PACKAGE + ".")]:
        del sys.modules[k]
    if models is None:
        _trees = [SHIPPED]
        return None
    t = user_tree(models)
    if t.shipped:
        _trees = [SHIPPED]
        return t
    clash = sorted(set(t.names()) & set(SHIPPED.names()))
    if clash:
        raise FtgcError(f"{t.models}: model(s) {', '.join(clash)} are also shipped with ftgc; rename the folder(s)")
    pkg = types.ModuleType(USER_PACKAGE)  # a package whose path is the folder: `from .loops import ...` works inside
    pkg.__path__ = [str(t.models)]
    sys.modules[USER_PACKAGE] = pkg
    _trees = [SHIPPED, t]
    return t


def project_models(start: Path | None = None) -> Path | None:
    """The models folder a project file names: ``ftgc.toml`` in ``start`` (default: the current folder) or a folder
    above it, ``models = "DIR"`` relative to the file (default ``models``)."""
    d = (start or Path.cwd()).resolve()
    for folder in (d, *d.parents):
        f = folder / PROJECT_FILE
        if f.is_file():
            try:
                import tomllib
            except ModuleNotFoundError:  # Python 3.10
                import tomli as tomllib
            try:
                doc = tomllib.loads(f.read_text())
            except (OSError, ValueError) as exc:
                raise FtgcError(f"{f}: not a valid TOML file ({exc})") from None
            rel = doc.get("models", "models")
            if not isinstance(rel, str):
                raise FtgcError(f"{f}: models must be a folder name, got {rel!r}")
            return folder / rel
    return None


def trees() -> list[ModelTree]:
    return list(_trees)


def tree_of(name: str) -> ModelTree:
    """The folder that holds model ``name``; a one-line error naming the known models otherwise."""
    for t in _trees:
        if re.fullmatch(r"[A-Za-z_][A-Za-z0-9_]*", name or "") and (t.models / name / "model.py").is_file():
            return t
    raise FtgcError(f"unknown model '{name}'; known models: {', '.join(model_names()) or '(none)'}")


def model_names() -> list[str]:
    return sorted(n for t in _trees for n in t.names())


def model_module(name: str, module: str = "model") -> types.ModuleType:
    """A module of a model's folder (``model``, ``aircraft``, ``scenarios``, ...), imported from its tree."""
    t = tree_of(name)
    return importlib.import_module(f"{t.package}.{name}.{module}")


def load_model(name: str) -> Model:
    if name in _cache:
        return _cache[name]
    from .model import Model

    t = tree_of(name)
    mod = model_module(name)
    where = f"{t.models / name / 'model.py'}" if not t.shipped else f"models/{name}/model.py"
    if not hasattr(mod, "define"):
        raise ModelDefinitionError(f"{where} must define define() -> Model")
    model = mod.define()
    if not isinstance(model, Model) or model.name != name:
        raise ModelDefinitionError(f"{where}: define() must return Model(name='{name}', ...)")
    _cache[name] = model
    return model


def aircraft_names() -> list[str]:
    """Model folders that hold an aircraft.py."""
    return sorted(n for t in _trees for n in t.names() if (t.models / n / "aircraft.py").is_file())


def load_aircraft(name: str, *args: object, **kwargs: object) -> Aircraft:
    """The aircraft of <models>/<name>/aircraft.py (its make_aircraft(*args, **kwargs), e.g. a data path)."""
    from .aircraft.base import Aircraft

    known = aircraft_names()
    if not re.fullmatch(r"[A-Za-z_][A-Za-z0-9_]*", name or "") or name not in known:
        raise FtgcError(f"unknown model {name!r}; known models: {', '.join(known) or 'none'}")
    mod = model_module(name, "aircraft")
    make = getattr(mod, "make_aircraft", None)
    if make is None:
        raise FtgcError(f"models/{name}/aircraft.py has no make_aircraft()")
    ac = make(*args, **kwargs)
    if not isinstance(ac, Aircraft):
        raise FtgcError(f"models/{name}/aircraft.py make_aircraft() did not return an Aircraft")
    return ac


def scenario_modules() -> list[tuple[str, str]]:
    """(model, module name) of every model folder holding scenarios (scenarios.py or a scenarios/ package)."""
    out = []
    for t in _trees:
        for n in t.names():
            if (t.models / n / "scenarios.py").is_file() or (t.models / n / "scenarios" / "__init__.py").is_file():
                out.append((n, f"{t.package}.{n}.scenarios"))
    return out
