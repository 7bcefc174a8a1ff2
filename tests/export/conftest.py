"""Models whose controllers the export tests cover (the GTM needs NASA's tables for its trace)."""

from __future__ import annotations

import pytest

from ftgc_codegen.registry import load_model, model_names

CONTROLLER_MODELS = [m for m in model_names() if load_model(m).controller is not None or load_model(m).loops]


def model_param(m: str):
    if m != "gtm":
        return m
    from ftgc_codegen.models.gtm.data import find_path

    return pytest.param(m, marks=[pytest.mark.gtm, pytest.mark.skipif(find_path() is None,
                                                                       reason="NASA GTM database not found")])


MODELS = [model_param(m) for m in CONTROLLER_MODELS]
