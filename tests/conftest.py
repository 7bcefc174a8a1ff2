"""Shared test fixtures: the repository root and built reference controllers."""

from __future__ import annotations

import os
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

# Where the shared public data lives (../shared/data beside the repository unless told otherwise).
SHARED_DATA = Path(os.environ.get("FTGC_SHARED_DATA", ROOT.parent / "shared" / "data"))
if "FTGC_GTM_DATA" not in os.environ and (SHARED_DATA / "gtm").exists():
    os.environ["FTGC_GTM_DATA"] = str(SHARED_DATA / "gtm")


@pytest.fixture(scope="session")
def repo_root() -> Path:
    return ROOT


@pytest.fixture(scope="session")
def controller():
    """controller(model) -> a loaded GeneratedController, built once per session."""
    from ftgc_codegen.build import build
    from ftgc_codegen.runtime import load_controller

    cache = {}

    def get(model: str):
        if model not in cache:
            build(model)
            cache[model] = load_controller(model)
        return cache[model]

    return get
