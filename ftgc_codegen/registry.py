"""Find models: every models/<name>/model.py defining ``define() -> Model``."""

from __future__ import annotations

import importlib

from . import paths
from .errors import FtgcError, ModelDefinitionError
from .model import Model

_cache: dict[str, Model] = {}


def model_names() -> list[str]:
    return sorted(p.parent.name for p in paths.MODELS.glob("*/model.py"))


def load_model(name: str) -> Model:
    if name in _cache:
        return _cache[name]
    known = model_names()
    if name not in known:
        raise FtgcError(f"unknown model '{name}'; known models: {', '.join(known) or '(none)'}")
    mod = importlib.import_module(f"models.{name}.model")
    if not hasattr(mod, "define"):
        raise ModelDefinitionError(f"models/{name}/model.py must define define() -> Model")
    model = mod.define()
    if not isinstance(model, Model) or model.name != name:
        raise ModelDefinitionError(f"models/{name}/model.py: define() must return Model(name='{name}', ...)")
    _cache[name] = model
    return model
