"""Models whose controllers the export tests cover (the GTM needs NASA's tables for its trace)."""

from __future__ import annotations

import os

import pytest

from ftgc_codegen.registry import load_model, model_names

CONTROLLER_MODELS = [m for m in model_names() if load_model(m).controller is not None or load_model(m).loops]


def model_param(m: str):
    if m != "gtm":
        return m
    from ftgc_codegen.models.gtm.data import find_path

    missing = find_path(os.environ.get("FTGC_GTM_DATA")) is None
    return pytest.param(m, marks=[pytest.mark.gtm, pytest.mark.skipif(missing, reason="NASA GTM database not found")])


MODELS = [model_param(m) for m in CONTROLLER_MODELS]
