"""Design decisions recorded in a model's own files: made once by a command, verified by `ftgc-gen check`, read by
code generation, which decides nothing itself.

models/<name>/blend.json holds the weights of every Blend(alpha="optimize") of the model (seed eq. 4.15):
    {"weights": {loop: {blend: {part: alpha}}}, "search": {loop: {blend: {what the search found}}}}
written by `ftgc-gen check <name> --optimise-blend` (ftgc_codegen.blend.optimize_blend). Being a file beside the
model, it is an input of the model's generated code (manifest.input_files).
"""

from __future__ import annotations

import json
import math
from collections.abc import Mapping
from pathlib import Path

from .errors import ModelDefinitionError
from .loop import Blend, Loop

BLEND_FILE = "blend.json"
SUM_TOL = 1e-12  # the weights of a blend sum to 1 (exactness of the blended factorisation)


def blend_path(model: str) -> Path:
    from .registry import tree_of

    return tree_of(model).models / model / BLEND_FILE


def _how(model: str) -> str:
    return f"run `ftgc-gen check {model} --optimise-blend`"


def read_record(model: str) -> tuple[dict[str, dict[str, dict[str, float]]], dict]:
    """(weights {loop: {blend: {part: alpha}}}, what the search found) of models/<model>/blend.json, or ({}, {})."""
    path = blend_path(model)
    if not path.exists():
        return {}, {}
    try:
        doc = json.loads(path.read_text())
        weights = {lp: {b: {p: float(a) for p, a in w.items()} for b, w in bl.items()}
                   for lp, bl in doc["weights"].items()}
        return weights, dict(doc.get("search", {}))
    except (json.JSONDecodeError, KeyError, TypeError, ValueError, AttributeError) as exc:
        raise ModelDefinitionError(f"models/{model}/{BLEND_FILE} is not a blend record ({exc}); {_how(model)}") \
            from None


def read_blend(model: str) -> dict[str, dict[str, dict[str, float]]]:
    """The recorded weights {loop: {blend: {part: alpha}}} ({} when the model has no blend.json)."""
    return read_record(model)[0]


def check_weights(model: str, loop: Loop, name: str, alpha: Mapping[str, float]) -> None:
    """The weights are the blend's parts, finite, >= 0 and sum to 1."""
    fac = loop.factorisations[name]
    assert isinstance(fac, Blend)
    where = f"models/{model}/{BLEND_FILE}: loop '{loop.name}' blend '{name}'"
    if sorted(alpha) != sorted(fac.parts):
        raise ModelDefinitionError(f"{where} weighs {sorted(alpha)}, the blend's parts are {sorted(fac.parts)}; "
                                   f"{_how(model)}")
    if not all(math.isfinite(a) and a >= 0.0 for a in alpha.values()) or abs(sum(alpha.values()) - 1.0) > SUM_TOL:
        raise ModelDefinitionError(f"{where}: weights {dict(alpha)} must be >= 0 and sum to 1; {_how(model)}")


def blend_weights(model: str, loop: Loop) -> dict[str, dict[str, float]]:
    """Weights of every Blend factorisation of the loop: given in the loop, or recorded in models/<model>/."""
    recorded = read_blend(model).get(loop.name, {})
    out = {}
    for name, fac in loop.factorisations.items():
        if not isinstance(fac, Blend):
            continue
        if isinstance(fac.alpha, Mapping):
            out[name] = dict(fac.alpha)
            continue
        if name not in recorded:
            raise ModelDefinitionError(f"loop '{loop.name}' blend '{name}' has alpha='optimize' and no weights in "
                                       f"models/{model}/{BLEND_FILE}; {_how(model)}")
        check_weights(model, loop, name, recorded[name])
        out[name] = dict(recorded[name])
    return out


def write_blend(model: str, weights: dict[str, dict[str, dict[str, float]]], search: dict) -> Path:
    """Record the weights (and what the search found, for the reader); deterministic text."""
    path = blend_path(model)
    doc = {"about": f"blend weights of models/{model} (seed eq. 4.15): written by `ftgc-gen check {model} "
                    "--optimise-blend`, verified by `ftgc-gen check`, read by `ftgc-gen build`",
           "weights": weights, "search": search}
    path.write_text(json.dumps(doc, indent=2, sort_keys=True) + "\n")
    return path
