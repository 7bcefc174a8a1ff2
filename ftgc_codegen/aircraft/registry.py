"""Resolve a model name to its aircraft: ``models.<name>.aircraft.make_aircraft()``."""

from __future__ import annotations

import importlib
import re

from ..errors import FtgcError
from ..paths import MODELS
from .base import Aircraft


class UnknownModel(FtgcError):
    """No aircraft model of that name."""


def known_models() -> list[str]:
    """Model folders that hold an aircraft.py."""
    return sorted(p.parent.name for p in MODELS.glob("*/aircraft.py"))


def get_aircraft(name: str) -> Aircraft:
    """The aircraft of models/<name>/aircraft.py (its make_aircraft())."""
    known = known_models()
    if not re.fullmatch(r"[A-Za-z_][A-Za-z0-9_]*", name or "") or name not in known:
        raise UnknownModel(f"unknown model {name!r}; known models: {', '.join(known) or 'none'}")
    mod = importlib.import_module(f"models.{name}.aircraft")
    make = getattr(mod, "make_aircraft", None)
    if make is None:
        raise UnknownModel(f"models/{name}/aircraft.py has no make_aircraft()")
    ac = make()
    if not isinstance(ac, Aircraft):
        raise UnknownModel(f"models/{name}/aircraft.py make_aircraft() did not return an Aircraft")
    return ac
