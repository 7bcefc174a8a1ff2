"""The B747 model, its loaded controller and the seed's 3000 m / 150 m/s trim, once per test module."""

import pytest

from ftgc_codegen.aircraft.trim import trim
from ftgc_codegen.build import build
from ftgc_codegen.registry import load_model
from ftgc_codegen.runtime import load_controller


@pytest.fixture(scope="module")
def setup():
    build("b747")
    m = load_model("b747")
    return m, load_controller("b747"), trim(m.plant, 3000.0, 150.0)
