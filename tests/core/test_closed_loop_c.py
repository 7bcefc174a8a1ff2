"""The closed loop stepped in C (closed_loop_c, templates/loop.c.j2) equals the Python-stepped loop bit for bit.

Each case flies the same flight twice, stepping="python" and stepping="c", from fresh controller and plant objects,
and compares every logged array bitwise (0.0 and -0.0 differ), the error raised, and the state both leave the
controller (its whole workspace) and the plant in.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from ftgc_codegen.closed_loop import AircraftPlant, FtgcError, NonFiniteState, StateBelow, fly
from ftgc_codegen.runtime import load_controller

FIELDS = ("t", "x", "u_cmd", "u", "out", "tel", "status", "wind")


def bits(a: np.ndarray) -> np.ndarray:
    return np.ascontiguousarray(a).view(np.uint8)


def assert_same(a, b) -> None:
    for f in FIELDS:
        va, vb = getattr(a, f), getattr(b, f)
        assert va.shape == vb.shape, f
        assert np.array_equal(bits(va), bits(vb)), f"{f} differs (first row {np.argwhere(va != vb)[:1]})"


@pytest.fixture(scope="module")
def b747():
    from ftgc_codegen.build import build
    from ftgc_codegen.models.b747.scenarios.flights import b747_trim, operating_inputs

    build("b747")
    ac, tr = b747_trim()
    return ac, tr, operating_inputs(tr)


def twice(model_kw: dict, make_kw, duration: float, model: str = "b747", aircraft=None, **plant_kw):
    """The same flight in Python and in C: (python flight, c flight, [(ctrl, plant)] of each)."""
    out, objs = [], []
    for mode in ("python", "c"):
        ctrl = load_controller(model)
        plant = AircraftPlant(model, aircraft=aircraft, **plant_kw)
        kw = make_kw()
        out.append(fly(ctrl, plant, duration, stepping=mode, **{**model_kw, **kw}))
        objs.append((ctrl, plant))
    return out[0], out[1], objs


def assert_same_end(objs, inputs: dict | None = None) -> None:
    """Both leave controller and plant in the same state: the visible parts bitwise, and the hidden ones (warm-start
    data, latches) by flying on from there, in Python, and comparing that too."""
    (c1, p1), (c2, p2) = objs
    assert np.array_equal(bits(c1.dynamic_state), bits(c2.dynamic_state)), "controller states differ"
    assert np.array_equal(bits(c1.buffer_in), bits(c2.buffer_in)), "controller input buffers differ"
    for a in ("x", "applied", "_pos"):
        assert np.array_equal(bits(getattr(p1, a)), bits(getattr(p2, a))), f"plant.{a} differs"
    assert p1.damage._held == p2.damage._held
    assert c1.status == c2.status
    on = [fly(c, p, 0.4, x0=p.x.copy(), u0=p.applied.copy(), reset=False, stepping="python") for c, p in objs]
    assert_same(on[0], on[1])


def test_approach_with_damage_and_stop_bitwise(b747):
    """Damage with onsets (effectiveness, thrust) and every kind of stuck surface, a constant configuration and a
    stop inside a block: the seed's approach setting, shortened."""
    ac, tr, inputs = b747
    from ftgc_codegen.models.b747.scenarios.landing import APPROACH

    inputs = {**inputs, "mode_guidance": 1.0, **APPROACH}
    dmg = "elevator=0.5@2, thrust=0.8@4, rudder=stuck@3, aileron=stuck:2deg@6, aileron=0.8@1"
    h_stop = float(tr.x[11]) - 25.0
    py, c, objs = twice(dict(x0=np.array(tr.x), u0=np.array(tr.u), inputs=inputs), lambda: dict(
        configure=lambda t, x: {"speedbrake": 1.0}, stop=lambda t, x: x[11] <= h_stop), 40.0, aircraft=ac,
        damage=dmg, substeps=2)
    assert py.stepping == "python" and c.stepping == "c"
    assert py.t[-1] < 39.0, "the stop must fall inside the run"
    assert_same(py, c)
    assert objs[0][1].damage._held  # the stuck-where-it-is latch was taken (and handed back from C)
    assert_same_end(objs)


def test_declared_stop_and_constant_configuration_bitwise(b747):
    """StateBelow and a constant configure mapping: no Python call per row in C (the approach's form), the same
    rows as the Python loop's lambda forms, bit for bit, the stop inside a block; bad names are refused."""
    ac, tr, inputs = b747
    from ftgc_codegen.models.b747.scenarios.landing import APPROACH

    inputs = {**inputs, "mode_guidance": 1.0, **APPROACH}
    h_stop = float(tr.x[11]) - 25.0
    kw = dict(x0=np.array(tr.x), u0=np.array(tr.u), inputs=inputs)
    ref = fly(load_controller("b747"), AircraftPlant("b747", aircraft=ac, damage="elevator=0.5@2"), 40.0,
              stepping="python", configure=lambda t, x: {"speedbrake": 1.0}, stop=lambda t, x: x[11] <= h_stop, **kw)
    objs = []
    for mode in ("python", "c"):
        ctrl, plant = load_controller("b747"), AircraftPlant("b747", aircraft=ac, damage="elevator=0.5@2")
        f = fly(ctrl, plant, 40.0, stepping=mode, configure={"speedbrake": 1.0}, stop=StateBelow("h", h_stop),
                **kw)
        assert f.stepping == mode
        assert ref.t[-1] < 39.0 and len(f.t) == len(ref.t)
        assert_same(ref, f)
        objs.append((ctrl, plant))
    assert_same_end(objs)
    with pytest.raises(FtgcError, match="StateBelow names state 'height'"):
        fly(load_controller("b747"), AircraftPlant("b747", aircraft=ac), 1.0, stop=StateBelow("height", 0.0), **kw)
    with pytest.raises(FtgcError, match="configure names 'flap'"):
        fly(load_controller("b747"), AircraftPlant("b747", aircraft=ac), 1.0, configure={"flap": 1.0}, **kw)
    with pytest.raises(FtgcError, match="not bound"):
        StateBelow("h", 0.0)(0.0, np.zeros(12))


def test_stuck_hard_over_and_no_stop_bitwise(b747):
    ac, tr, inputs = b747
    py, c, objs = twice(dict(x0=np.array(tr.x), u0=np.array(tr.u), inputs=inputs), dict, 12.0, aircraft=ac,
                        damage="rudder=stuck:max@1, elevator=stuck:min@30, engine1=out@2")
    assert len(py.t) == int(round(12.0 / 0.02)) + 1
    assert_same(py, c)
    assert_same_end(objs)


def test_asymmetric_damage_bitwise_and_runaways_in_python(b747):
    """Hydraulic losses, wing-damage increments and engines by number are p(t) steps: stepped in C, bit for bit. A
    runaway ramps a surface or a parameter between onsets, which the C loop does not model: Python, and stepping="c"
    says why instead of flying it wrong."""
    ac, tr, inputs = b747
    kw = dict(x0=np.array(tr.x), u0=np.array(tr.u), inputs=inputs)
    py, c, objs = twice(kw, dict, 8.0, aircraft=ac,
                        damage="engine3=out@1, engine4=out@1, hyd3=out@2, hyd4=out@2, d_lift=-0.04@2, d_roll=0.01@2")
    assert c.stepping == "c"
    assert_same(py, c)
    assert_same_end(objs)
    for dmg in ("rudder=runaway:max@1", "stabilizer=runaway:2deg:0.5dps@1"):
        f = fly(load_controller("b747"), AircraftPlant("b747", aircraft=ac, damage=dmg), 3.0, **kw)
        assert f.stepping == "python", dmg
        with pytest.raises(FtgcError, match="cannot be stepped in C: the damage has a runaway"):
            fly(load_controller("b747"), AircraftPlant("b747", aircraft=ac, damage=dmg), 1.0, stepping="c", **kw)
    i = ac.input_names.index("rudder")
    f = fly(load_controller("b747"), AircraftPlant("b747", aircraft=ac, damage="rudder=runaway:max@1"), 6.0, **kw)
    rud = f.u[:, i]
    assert rud[f.t < 1.0].max() < 0.5 * ac.inputs[i].hi  # it runs away only from the onset
    assert abs(rud[-1] - ac.inputs[i].hi) < 1e-12  # and ends at the stop


def test_callbacks_that_change_are_rolled_back_exactly(b747):
    """A doublet schedule, a configuration event and two state jumps: each changes a few times, so the C blocks are
    rolled back and re-run at the change; a callback keeping its own state (counting its calls) sees each row once,
    in order."""
    ac, tr, inputs = b747
    seen: list[list] = [[], []]

    def make():
        log = seen[0] if not seen[0] else seen[1]
        jumps = {int(round(1.5 / 0.02)): (1, 0.02), int(round(4.0 / 0.02)): (7, 0.01)}

        def perturb(t, x):
            log.append(("p", t))
            k = int(round(t / 0.02))
            if k in jumps:
                x = x.copy()
                x[jumps[k][0]] += jumps[k][1]
            return x

        def schedule(t, cmd):
            log.append(("s", t))
            cmd["mode_rates"] = 1.0
            cmd["q_cmd"] = 0.03 if 1.0 <= t < 2.0 else (-0.03 if 2.0 <= t < 3.0 else 0.0)
            if t >= 5.0:
                cmd["p_cmd"] = -0.0  # a signed zero is a change too

        def configure(t, x):
            log.append(("c", t, float(x[0])))
            return {"gear": 1.0 if t >= 2.5 else 0.0}

        def stop(t, x):
            log.append(("x", t))
            return False

        return dict(perturb=perturb, schedule=schedule, configure=configure, stop=stop)

    py, c, objs = twice(dict(x0=np.array(tr.x), u0=np.array(tr.u), inputs=inputs), make, 8.0, aircraft=ac,
                        damage="elevator=0.7@3")
    assert_same(py, c)
    assert_same_end(objs)
    assert seen[0] == seen[1]
    assert py.x[int(round(1.5 / 0.02)), 1] - py.x[int(round(1.5 / 0.02)) - 1, 1] > 0.015  # the jump was flown


def test_callback_changing_every_row(b747):
    """The landing's kind of crew schedule: a command depending on the state every row (blocks of one row)."""
    ac, tr, inputs = b747
    state = {}

    def make():
        state["x"] = np.array(tr.x)

        def configure(t, x):
            state["x"] = x
            return {"speedbrake": min(1.0, t / 3.0)}

        return dict(configure=configure, schedule=lambda t, c: c.update(V_cmd=150.0 - 0.01 * state["x"][11]
                                                                        + 0.1 * t))

    py, c, objs = twice(dict(x0=np.array(tr.x), u0=np.array(tr.u), inputs=inputs), make, 4.0, aircraft=ac)
    assert_same(py, c)
    assert_same_end(objs)


def test_continued_flight_reset_false(b747):
    ac, tr, inputs = b747
    res = []
    for mode in ("python", "c"):
        ctrl = load_controller("b747")
        plant = AircraftPlant("b747", aircraft=ac, damage="rudder=stuck@0.5")
        a = fly(ctrl, plant, 2.0, x0=np.array(tr.x), u0=np.array(tr.u), inputs=inputs, stepping=mode)
        b = fly(ctrl, plant, 2.0, x0=a.x[-1], u0=a.u[-1], inputs=inputs, reset=False, stepping=mode)
        res.append((a, b, ctrl, plant))
    assert_same(res[0][0], res[1][0])
    assert_same(res[0][1], res[1][1])
    assert_same_end([(r[2], r[3]) for r in res])


def test_errors_are_the_python_loops(b747):
    ac, tr, inputs = b747
    msgs = []
    for x_bad in (np.nan, 1e200):
        got = []
        for mode in ("python", "c"):
            x0 = np.array(tr.x)
            x0[0 if x_bad > 1 else 2] = x_bad
            with pytest.raises(NonFiniteState) as e:
                fly(load_controller("b747"), AircraftPlant("b747", aircraft=ac), 1.0, x0=x0, u0=np.array(tr.u),
                    inputs=inputs, stepping=mode)
            got.append(str(e.value))
        assert got[0] == got[1]
        msgs.append(got[0])
    assert "closed loop" in msgs[0] and "plant" in msgs[1]
    for mode in ("python", "c"):
        with pytest.raises(FtgcError, match="configure names 'flap'"):
            fly(load_controller("b747"), AircraftPlant("b747", aircraft=ac), 1.0, x0=np.array(tr.x),
                u0=np.array(tr.u), inputs=inputs, configure=lambda t, x: {"flap": 1.0}, stepping=mode)


def test_what_is_not_stepped_in_c(b747):
    ac, tr, inputs = b747
    from ftgc_codegen.environment import spec_from_mapping

    kw = dict(x0=np.array(tr.x), u0=np.array(tr.u), inputs=inputs)
    windy = spec_from_mapping({"wind": "from=270deg,speed=10mps"}).build(dt=0.02, input_names=ac.input_names,
                                                                        wingspan=ac.b)
    f = fly(load_controller("b747"), AircraftPlant("b747", aircraft=ac), 0.5, disturbances=windy, **kw)
    assert f.stepping == "python"
    with pytest.raises(FtgcError, match="cannot be stepped in C: the plant's environment has wind"):
        fly(load_controller("b747"), AircraftPlant("b747", aircraft=ac), 0.5, disturbances=windy, stepping="c", **kw)
    with pytest.raises(FtgcError, match="stepping must be"):
        fly(load_controller("b747"), AircraftPlant("b747", aircraft=ac), 0.5, stepping="fast", **kw)
    # disturbances with only a state jump (no sensor, actuator or wind model) are stepped in C, bit for bit
    res = []
    for mode in ("python", "auto"):
        jump = spec_from_mapping({"perturb": "q=2degps@0.3"}).build(dt=0.02, input_names=ac.input_names,
                                                                   wingspan=ac.b)
        res.append(fly(load_controller("b747"), AircraftPlant("b747", aircraft=ac), 1.0, disturbances=jump,
                       stepping=mode, **kw))
    assert res[1].stepping == "c"
    assert_same(res[0], res[1])


def test_uav_bitwise():
    """A second model (other inputs, no wind inputs, time input) through the same template."""
    from ftgc_codegen.build import build
    from ftgc_codegen.models.uav.model import TRAJ_DEFAULTS, TRIM

    build("uav")
    x0 = np.zeros(12)
    x0[0], x0[1], x0[4], x0[11] = TRIM["Vt"], TRIM["alpha"], TRIM["theta"], TRIM["h"]
    inputs = {**TRAJ_DEFAULTS, "damaged_target": 0.0}
    py, c, objs = twice(dict(x0=x0, u0=np.zeros(4), inputs=inputs), dict, 10.0, model="uav", damage="thrust=0.5@2",
                        substeps=1)
    assert_same(py, c)
    assert_same_end(objs)
    assert math.isfinite(py.x[-1, 11])
