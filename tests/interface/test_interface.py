"""The declared interface: complete for every shipped model, checked at define() time, the same in the manifest,
`list --json` and docs/interfaces/, and its sign conventions true of the aircraft's own equations."""

from __future__ import annotations

import dataclasses
import json
import os
import subprocess
import sys

import casadi as ca
import numpy as np
import pytest

from ftgc_codegen.aircraft import rigid_body as rb
from ftgc_codegen.aircraft.base import STATE_NAMES
from ftgc_codegen.build import docs_page, generated_dir
from ftgc_codegen.errors import ModelDefinitionError
from ftgc_codegen.interface import _STATE_DOC, UNITS, Declarations, inp, out, par, render_markdown
from ftgc_codegen.loop import Auto, Envelope, Loop
from ftgc_codegen.manifest import read_manifest
from ftgc_codegen.model import Controller, Model
from ftgc_codegen.registry import load_model, model_names

MODELS = model_names()


@pytest.mark.parametrize("name", MODELS)
def test_every_model_declares_every_signal_and_the_manifest_and_docs_hold_it(name):
    m = load_model(name)
    itf = m.interface
    assert m.signals is not None, f"models/{name} has no signals.py"
    for s in itf.inputs + itf.outputs + itf.states + itf.plant_inputs + itf.plant_params + itf.plant_runtime:
        assert s.unit in UNITS and s.meaning and not s.meaning.startswith("undeclared"), (name, s)
    if m.controller is not None:
        assert [s.name for s in itf.inputs] == m.controller.input_names
        assert [s.name for s in itf.outputs] == list(m.controller.output_names)
    assert read_manifest(generated_dir(name))["layout"]["interface"] == json.loads(json.dumps(itf.to_dict()))
    assert docs_page(name).read_text() == render_markdown(itf), f"run `ftgc-gen build {name}`"


def test_state_conventions_cover_the_state():
    assert tuple(_STATE_DOC) == STATE_NAMES


def test_b747_estimates_trims_and_throttle_are_declared_as_the_code_uses_them():
    m = load_model("b747")
    ins = {s.name: s for s in m.interface.inputs}
    for k, v in zip(m.plant.param_names, m.plant.param_defaults):
        if k in m.plant.ESTIMATED_PARAMS:
            assert ins[f"est_{k}"].default == v == 1.0 and ins[f"est_{k}"].kind == "parameter"
        else:  # issue 14's plant-only damage (wing increments, stabilizer): healthy at 0, never told to the controller
            assert v == 0.0 and f"est_{k}" not in ins
    for t in ("throttle_trim", "alpha_trim", "elevator_trim", "aileron_trim", "rudder_trim"):
        assert ins[t].required  # a zero operating point is not a safe default
    assert "engine law" in ins["throttle_trim"].meaning and "engine law" in m.interface.outputs[0].meaning
    assert ins["gs_speed"].required_when == "mode_guidance"
    assert set(m.interface.unread_inputs) <= set(ins)


def _tiny(signals: Declarations | None) -> Model:
    x, u, d = ca.SX.sym("x"), ca.SX.sym("u"), ca.SX.sym("d")
    lp = Loop(name="demo", states=[x], inputs=[u], params=[d], f=-x + u + d, Q=[1.0], R=[1.0], bias=True,
              factorisations={"exact": Auto()},
              envelope=Envelope(ranges={"x": (-1.0, 1.0), "u": (-1.0, 1.0), "d": (-1.0, 1.0)}, slice=("x", "u")))
    return Model("demo", [lp], Controller.single(lp), signals=signals)


GOOD = dict(controller_inputs=[inp("x", "m", "position"), par("d", "m/s", "drift", default=0.0)],
            controller_outputs=[out("u", "m/s", "velocity command")])


def test_an_undeclared_input_is_refused_at_define_time_with_its_name():
    assert _tiny(Declarations(**GOOD)).interface.inputs[1].default == 0.0
    with pytest.raises(ModelDefinitionError, match=r"controller input 'd' has no declaration in "
                                                   r"models/demo/signals.py \(controller input=\[\.\.\.\]\)"):
        _tiny(Declarations(**{**GOOD, "controller_inputs": GOOD["controller_inputs"][:1]}))


@pytest.mark.parametrize("change, message", [
    (dict(controller_inputs=[*GOOD["controller_inputs"], inp("wind", "m/s", "wind")]),
     r"declares controller input \['wind'\] that the model does not have"),
    (dict(controller_inputs=[inp("x", "furlong", "position"), GOOD["controller_inputs"][1]]),
     r"'x' has unknown unit 'furlong'"),
    (dict(controller_inputs=[inp("x", "m", "position"), par("d", "m/s", "drift", default=0.0,
                                                             required_when="mode")]),
     r"'d' is required_when 'mode', which is not another controller input"),
    (dict(controller_inputs=[inp("x", "m", "position"), par("d", "m/s", "drift", required_when="x")]),
     r"needs the default used otherwise"),
    (dict(controller_outputs=[out("u", "m/s", "")]), r"'u' needs a meaning"),
    (dict(controller_inputs=[inp("x", "m", "position"), inp("x", "m", "again"), GOOD["controller_inputs"][1]]),
     r"'x' is declared twice"),
])
def test_bad_declarations_are_refused(change, message):
    with pytest.raises(ModelDefinitionError, match=message):
        _tiny(Declarations(**{**GOOD, **change}))


def test_plant_declarations_must_agree_with_the_aircraft():
    from ftgc_codegen.models.b747.signals import SIGNALS

    m = load_model("b747")
    bad_unit = [dataclasses.replace(SIGNALS.plant_inputs[0], unit="rad"), *SIGNALS.plant_inputs[1:]]
    with pytest.raises(ModelDefinitionError, match="plant input 'throttle' is declared in 'rad'"):
        Model("b747", m.loops, m.controller, plant=m.plant, signals=dataclasses.replace(SIGNALS,
                                                                                       plant_inputs=bad_unit))
    bad_default = [dataclasses.replace(SIGNALS.plant_params[0], default=0.5), *SIGNALS.plant_params[1:]]
    with pytest.raises(ModelDefinitionError, match="healthy value 1.0 as its default, got 0.5"):
        Model("b747", m.loops, m.controller, plant=m.plant, signals=dataclasses.replace(SIGNALS,
                                                                                       plant_params=bad_default))


def test_a_model_without_declarations_says_so():
    itf = _tiny(None).interface
    assert all(s.meaning.startswith("undeclared") and s.required for s in itf.inputs)


def _jacobian(ac, x, u, p, rt=()):
    f = rb.dynamics(ac)
    xs, us = ca.SX.sym("x", 12), ca.SX.sym("u", len(ac.inputs))
    ps = ca.SX.sym("p", len(ac.param_names))
    rts = [ca.SX.sym("t", r.symbol.sparsity()) for r in getattr(ac, "runtime_inputs", ())]
    J = ca.Function("J", [xs, us, ps, *rts], [ca.jacobian(f(xs, us, ps, *rts), us)])
    return np.array(J(x, u, p, *rt))


# rows of x_dot that a declared convention speaks about, and the sign it claims
CLAIMS = {"nose-down pitching moment": (7, -1), "(p' > 0)": (6, 1), "(p' < 0)": (6, -1), "(r' < 0)": (8, -1)}


def _check_conventions(model: str, J: np.ndarray) -> int:
    checked = 0
    for k, s in enumerate(load_model(model).interface.plant_inputs):
        for text, (row, sign) in CLAIMS.items():
            if text in s.convention:
                assert np.sign(J[row, k]) == sign, (model, s.name, s.convention, J[row, k])
                checked += 1
    return checked


@pytest.mark.parametrize("model, alt, speed", [("b747", 3000.0, 150.0), ("uav", 50.0, 20.0)])
def test_declared_surface_conventions_are_the_aircraft_s_own(model, alt, speed):
    from ftgc_codegen.aircraft.trim import trim

    ac = load_model(model).plant
    tr = trim(ac, alt, speed)
    assert _check_conventions(model, _jacobian(ac, tr.x, tr.u, ac.param_defaults)) == 3


@pytest.mark.gtm
def test_declared_gtm_surface_conventions_on_nasa_tables():
    from ftgc_codegen.models.gtm.data import find_path

    path = find_path(os.environ.get("FTGC_GTM_DATA"))
    if path is None:
        pytest.skip("NASA GTM database not found")
    from ftgc_codegen.models.gtm.scenarios import setup

    s = setup(path)
    J = _jacobian(s.ac, s.trim.x, s.trim.u, [0.0, 0.0], [s.ac.table_dm()])
    assert _check_conventions("gtm", J) >= 7  # four elevator segments, stabilizer, aileron, rudder


def test_list_json_shows_the_interface():
    r = subprocess.run([sys.executable, "-m", "ftgc_codegen.cli", "list", "b747", "--json"], capture_output=True,
                       text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    itf = json.loads(r.stdout)["models"][0]["interface"]
    ins = {s["name"]: s for s in itf["inputs"]}
    assert ins["est_lam_rudder"]["default"] == 1.0 and not ins["est_lam_rudder"]["required"]
    assert ins["alpha_trim"]["required"] and ins["alpha_trim"]["unit"] == "rad"
    assert itf["telemetry"][0]["name"] == "speed.status"
