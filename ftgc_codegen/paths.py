"""Where the toolchain's own folders are. Everything the toolchain ships sits inside this package (templates, the
hand-written C, the shipped models and their generated code), so a wheel carries it; a user's own models are a
folder of their own (ftgc_codegen/registry.py: ModelTree)."""

from __future__ import annotations

import os
from pathlib import Path

PACKAGE = Path(__file__).resolve().parent
ROOT = PACKAGE.parent  # the folder holding the package: a checkout, or site-packages (file keys are relative to it)
TEMPLATES = PACKAGE / "templates"
C_SOURCES = PACKAGE / "c"  # hand-written C every generated model compiles (the Riccati solver)
SHIPPED_MODELS = PACKAGE / "models"
SHIPPED_GENERATED = PACKAGE / "generated"
# a source checkout (tests, docs, pyproject beside the package) builds into its own build/ and keeps the interface
# pages in docs/; an installed package never writes into itself
CHECKOUT = (ROOT / "pyproject.toml").is_file() and (ROOT / "tests").is_dir()


def user_cache() -> Path:
    """Where an installed toolchain compiles the shipped models: the user's cache (XDG), never site-packages."""
    base = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(base) / "ftgc" / "build"


BUILD = ROOT / "build" if CHECKOUT else user_cache()  # the shipped models' libraries
INTERFACE_DOCS = ROOT / "docs" / "interfaces" if CHECKOUT else None  # one generated page per shipped model
