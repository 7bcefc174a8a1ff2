"""Shared fixtures: the B747 plant is built once per session (its CasADi graph takes a moment)."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

from ftgc_codegen.aircraft import rigid_body as rb
from ftgc_codegen.aircraft.trim import trim

SHARED = Path(os.environ.get("FTGC_SHARED_DATA", Path(__file__).resolve().parents[2].parent / "shared" / "data"))


@pytest.fixture(scope="session")
def b747():
    from ftgc_codegen.models.b747.aircraft import make_aircraft

    return make_aircraft()


@pytest.fixture(scope="session")
def b747_f(b747):
    return rb.dynamics(b747)


@pytest.fixture(scope="session")
def b747_trim(b747, b747_f):
    return trim(b747, 3000.0, 150.0, f=b747_f)


@pytest.fixture(scope="session")
def uav():
    from ftgc_codegen.models.uav.aircraft import make_aircraft

    return make_aircraft()


@pytest.fixture(scope="session")
def shared_data() -> Path:
    """The shared data folder (env FTGC_SHARED_DATA, default <repo>/../shared/data)."""
    return SHARED
