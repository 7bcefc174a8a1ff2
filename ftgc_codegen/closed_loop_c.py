"""The closed loop stepped in C: what closed_loop.fly runs when the plant is the generated AircraftPlant.

generated/<model>/<model>_loop.c (templates/loop.c.j2) steps controller, actuator limits, damage and plant for a block
of rows in one foreign call, logging into fly()'s arrays; its results equal the Python-stepped loop's bit for bit
(tests/test_closed_loop_c.py). Python callbacks stay exact by speculation: the callbacks of a block's first row are
called before the block and their results held over it; after the block each later row's callbacks are called, in
the Python loop's order (perturb, schedule, configure, stop) and exactly once per row, and compared bit for bit with
what was held. At the first row that differs, the block is rolled back (controller workspace, input buffer and loop
state were saved at its start) and re-run up to that row, and the next block starts there with the new values. A
callback that changes rarely (a doublet, a configuration event, a state jump) costs one re-run per change; one that
changes every row (a crew schedule) runs blocks of one row. ``stop`` is checked on each row after the block; the last
block is re-run up to the stop row, so the controller and the plant end as the Python loop leaves them.

Not stepped in C (the Python loop runs): plants other than AircraftPlant, controllers other than a generated one,
an active sensor or actuator model, an environment with wind (its turbulence has Python state advanced per step),
a runaway in the damage (ftgc_codegen.aircraft.damage: a ramp the C loop does not model).
"""

from __future__ import annotations

import ctypes
import math
from collections.abc import Callable, Mapping
from typing import Any

import numpy as np

from .errors import FtgcError

BLOCK_MAX = 1024  # rows per foreign call when nothing is speculated (logs are written in place: no copy per block)
BLOCK_START = 32  # first block with callbacks to verify
ONE_ROW_PROBE = 8  # after this many one-row blocks, try two rows again (a callback may have stopped changing)

OK, ERR_CONTROL, ERR_PLANT, ERR_ARGS = 0, 1, 2, 3

_vp, _int, _long, _double = ctypes.c_void_p, ctypes.c_int, ctypes.c_long, ctypes.c_double


class _Log(ctypes.Structure):
    _fields_ = [(n, _vp) for n in ("t", "x", "u_cmd", "u", "out", "tel", "status", "wind")]


def _cfg_type(runtime: list[str]) -> type[ctypes.Structure]:
    fields = [("dt", _double), ("n", _long), ("n_sub", _int),
              ("n_meas", _int), ("meas_c", _vp), ("meas_s", _vp),
              ("n_app", _int), ("app_c", _vp), ("app_u", _vp),
              ("t_in", _int),
              ("n_wind", _int), ("wind_in", _vp),
              ("n_sched", _int), ("sched_c", _vp), ("sched_v", _vp),
              ("n_cmd", _int), ("cmd_u", _vp), ("cmd_o", _vp),
              ("n_conf", _int), ("conf_u", _vp), ("conf_v", _vp),
              ("lo", _vp), ("hi", _vp), ("rate", _vp),
              ("n_onsets", _int), ("onsets", _vp), ("p_table", _vp),
              ("n_stuck", _int), ("stuck_u", _vp), ("stuck_hold", _vp), ("stuck_t", _vp), ("stuck_v", _vp),
              ("env", _vp)] + [(r, _vp) for r in runtime]
    return type("LoopCfg", (ctypes.Structure,), {"_fields_": fields})


_LIBS: dict[str, tuple] = {}


def _loop_functions(ctrl: Any, runtime: list[str]) -> tuple:
    key = str(ctrl.library)
    if key not in _LIBS:
        lib, m = ctrl._lib, ctrl.model
        run = getattr(lib, f"{m}_loop_run")
        run.argtypes = [_vp] * 7 + [_long, _long, _int, _vp]
        run.restype = _int
        cfg_t = _cfg_type(runtime)
        for name, size in (("cfg", ctypes.sizeof(cfg_t)), ("state", None)):
            f = getattr(lib, f"{m}_loop_{name}_size")
            f.restype = _long
            if size is not None and f() != size:
                raise FtgcError(f"generated/{m}/{m}_loop.h: its configuration is {f()} bytes, the runtime's {size}; "
                                f"run `ftgc-gen build {m}`")
        _LIBS[key] = (run, cfg_t, getattr(lib, f"{m}_loop_state_size")())
    return _LIBS[key]


def unsupported(controller: Any, plant: Any, sensors: Any, actuators: Any, aircraft_plant: type) -> str | None:
    """Why this flight cannot be stepped in C (None: it can); aircraft_plant: closed_loop.AircraftPlant."""
    from .runtime import GeneratedController

    AircraftPlant = aircraft_plant  # noqa: N806 (passed in: closed_loop imports this module, not the reverse)

    if not isinstance(controller, GeneratedController):
        return "the controller is not a loaded generated controller"
    if not isinstance(plant, AircraftPlant):
        return "the plant is not the generated AircraftPlant"
    if type(plant).step is not AircraftPlant.step or type(plant).reset is not AircraftPlant.reset:
        return f"{type(plant).__name__} overrides AircraftPlant's step or reset"
    if plant.model != controller.model or not controller.manifest["layout"].get("loop"):
        return f"generated/{controller.model} has no closed loop for plant {plant.model}"
    if getattr(plant._plant._lib, "_name", None) != controller._lib._name:
        return "controller and plant come from different libraries"
    if sensors is not None and not _inactive(sensors, "sensors"):
        return "a sensor model is active"
    if actuators is not None and getattr(actuators, "active", True):
        return "an actuator model is active"
    if any(it.kind == "runaway" for it in plant.damage.items):
        return "the damage has a runaway (a surface or parameter moving at a rate, stepped in Python)"
    env = plant.environment
    if env is not None and (not hasattr(env, "_has_wind") or env._has_wind):
        return "the plant's environment has wind (stepped in Python)"
    return None


def _inactive(fn: Any, part: str) -> bool:
    """fn is a Disturbances method whose model is switched off (it returns its argument's values)."""
    from .environment.bundle import Disturbances

    owner = getattr(fn, "__self__", None)
    return isinstance(owner, Disturbances) and not getattr(owner, part).active


def identity_perturb(perturb: Any) -> bool:
    return perturb is not None and _inactive(perturb, "perturbations")


def _ptr(a: np.ndarray) -> int:
    return a.ctypes.data


def _same(a: np.ndarray, b: np.ndarray) -> bool:
    """Equal bit for bit (0.0 and -0.0 differ, NaN equals the same NaN)."""
    return a.shape == b.shape and bool(np.array_equal(a.view(np.uint64), b.view(np.uint64)))


def _same_writes(a: dict[int, Any], b: dict[int, Any]) -> bool:
    """The same input writes: equal values (which convert to the same double) and the same sign of every zero."""
    if a != b:
        return False
    for i, v in b.items():
        if v == 0 and math.copysign(1.0, v) != math.copysign(1.0, a[i]):
            return False
    return True


EMPTY: dict[int, Any] = {}


def run(controller: Any, plant: Any, *, n: int, dt: float, x: np.ndarray, applied: np.ndarray, u_cmd: np.ndarray,
        meas_c: np.ndarray, meas_s: np.ndarray, app_c: np.ndarray, app_u: np.ndarray, t_in: int | None,
        wind_in: np.ndarray, cmd_u: np.ndarray, cmd_o: np.ndarray, idx: Mapping[str, int], u_idx: Mapping[str, int],
        perturb: Callable | None, schedule: Callable | None, configure: Callable | None, stop: Callable | None,
        logs: dict[str, np.ndarray], nonfinite: type[Exception], configure_const: Mapping[str, float] | None = None,
        stop_below: tuple[int, float] | None = None) -> int:
    """Fly rows 0..n into ``logs`` (fly()'s arrays); returns the last row flown (stop or n). Raises what the Python
    loop raises, with the same messages (nonfinite: closed_loop.NonFiniteState). configure_const: a constant
    configuration (held, never called); stop_below: (state index, value) of a closed_loop.StateBelow stop, checked
    over each block's logged states (no Python call per row when nothing else is speculated)."""
    NonFiniteState = nonfinite  # noqa: N806

    gp = plant._plant
    runtime = list(controller.manifest["layout"]["plant"]["runtime"])
    fn, cfg_t, state_size = _loop_functions(controller, runtime)
    nx, nu = len(plant.state_names), len(plant.input_names)
    if state_size != 8 * (nx + 5 * nu):
        raise FtgcError(f"generated/{controller.model}: loop state of {state_size} bytes, expected {8 * (nx + 5 * nu)}"
                        f"; run `ftgc-gen build {controller.model}`")
    if identity_perturb(perturb):
        perturb = None
    # the loop state: x, pos, applied, u_cmd, held, held_set (templates/loop.h.j2)
    state = np.zeros(nx + 5 * nu)
    sx, spos, sapp, scmd = (state[:nx], state[nx:nx + nu], state[nx + nu:nx + 2 * nu], state[nx + 2 * nu:nx + 3 * nu])
    sheld, sheld_set = state[nx + 3 * nu:nx + 4 * nu], state[nx + 4 * nu:]
    sx[:] = x
    spos[:] = plant._pos
    sapp[:] = applied
    scmd[:] = u_cmd

    keep: list[np.ndarray] = []  # every array the configuration points into stays alive here

    def iarr(v: Any) -> np.ndarray:
        a = np.ascontiguousarray(np.asarray(v, dtype=np.intc).ravel())
        keep.append(a)
        return a

    def darr(v: Any) -> np.ndarray:
        a = np.ascontiguousarray(np.asarray(v, dtype=float).ravel())
        keep.append(a)
        return a

    ac = plant.aircraft
    onsets = darr(plant._onsets)
    # p(t) of each damage interval: Damage.params at the interval's first onset (what AircraftPlant.params caches)
    p_rows = [plant.damage.params(-1.0, ac)] + [plant.damage.params(t, ac) for t in onsets]
    p_table = darr(np.array(p_rows, dtype=float))
    stuck = [(ac.input_names.index(it.key), it) for it in plant.damage.items if it.kind == "stuck"]
    stuck_v = []
    for i, it in stuck:
        spec = ac.inputs[i]
        if it.stuck_mode == "at":
            stuck_v.append(min(max(float(it.value), spec.lo), spec.hi))
        elif it.stuck_mode in ("max", "min"):
            stuck_v.append(spec.hi if it.stuck_mode == "max" else spec.lo)
        else:
            stuck_v.append(0.0)
    held_keys = {it.key: i for i, it in stuck if it.stuck_mode == "hold"}
    for key, i in held_keys.items():  # a latch carried in (reset() clears it; fly(reset=False) may not)
        if key in plant.damage._held:
            sheld[i], sheld_set[i] = plant.damage._held[key], 1.0
    env = darr(plant.env)
    sched_c, sched_v = np.zeros(len(idx) + 1, dtype=np.intc), np.zeros(len(idx) + 1)
    conf_u, conf_v = np.zeros(nu + 1, dtype=np.intc), np.zeros(nu + 1)
    cfg = cfg_t(dt=dt, n=n, n_sub=plant.substeps,
                n_meas=len(meas_c), meas_c=_ptr(iarr(meas_c)), meas_s=_ptr(iarr(meas_s)),
                n_app=len(app_c), app_c=_ptr(iarr(app_c)), app_u=_ptr(iarr(app_u)),
                t_in=-1 if t_in is None else int(t_in),
                n_wind=len(wind_in), wind_in=_ptr(iarr(wind_in)),
                n_sched=0, sched_c=_ptr(sched_c), sched_v=_ptr(sched_v),
                n_cmd=len(cmd_u), cmd_u=_ptr(iarr(cmd_u)), cmd_o=_ptr(iarr(cmd_o)),
                n_conf=0, conf_u=_ptr(conf_u), conf_v=_ptr(conf_v),
                lo=_ptr(darr(plant._lo)), hi=_ptr(darr(plant._hi)), rate=_ptr(darr(plant._rate)),
                n_onsets=len(onsets), onsets=_ptr(onsets), p_table=_ptr(p_table),
                n_stuck=len(stuck), stuck_u=_ptr(iarr([i for i, _ in stuck])),
                stuck_hold=_ptr(iarr([it.stuck_mode == "hold" for _, it in stuck])),
                stuck_t=_ptr(darr([it.onset for _, it in stuck])), stuck_v=_ptr(darr(stuck_v)),
                env=_ptr(env), **{r: _ptr(a) for r, a in zip(runtime, gp._rt)})
    X = logs["x"]
    log = _Log(*(_ptr(logs[k]) for k in ("t", "x", "u_cmd", "u", "out", "tel", "status")),
               _ptr(logs["wind"]) if logs.get("wind") is not None else None)
    k_end = ctypes.c_long(0)
    args = (_vp(controller._ws.ctypes.data), _vp(controller._in.ctypes.data), _vp(controller._out.ctypes.data),
            _vp(gp._ws.ctypes.data), ctypes.byref(cfg), _vp(state.ctypes.data), ctypes.byref(log))

    def block(k0: int, k1: int, plant_last: bool) -> tuple[int, int]:
        code = fn(*args, k0, k1, int(plant_last), ctypes.byref(k_end))
        if code == ERR_ARGS:
            raise FtgcError(f"{controller.model} closed loop in C: bad arguments (rows {k0}..{k1 - 1})")
        return code, k_end.value

    speculative = perturb is not None or schedule is not None or configure is not None
    saved = [controller._ws.copy(), controller._in.copy(), controller._out.copy(), state.copy()]
    live = [controller._ws, controller._in, controller._out, state]

    def save() -> None:
        for s, a in zip(saved, live):
            np.copyto(s, a)

    def restore() -> None:
        for s, a in zip(saved, live):
            np.copyto(a, s)

    cmd: dict[str, float] = {}
    conf_const = EMPTY if not configure_const else {u_idx[name]: v for name, v in configure_const.items()}

    def callbacks(k: int, xk: np.ndarray) -> tuple[np.ndarray | None, dict, dict]:
        """Row k's callbacks, in the Python loop's order: the perturbed state (None: unchanged) and the writes."""
        t = k * dt
        xp = None
        if perturb is not None:
            xq = np.asarray(perturb(t, xk.copy()), dtype=float)
            if not _same(xq, xk):
                xp, xk = xq.copy(), xq
        sw, cw = EMPTY, conf_const
        if schedule is not None:
            cmd.clear()
            schedule(t, cmd)
            sw = {idx[name]: v for name, v in cmd.items()}
        if configure is not None:
            pairs = {}
            for name, v in configure(t, xk.copy()).items():
                if name not in u_idx:
                    raise FtgcError(f"configure names '{name}', which is not an input of the plant "
                                    f"({', '.join(plant.input_names)})")
                pairs[u_idx[name]] = v
            cw = pairs
        return xp, sw, cw

    def hold(sw: dict, cw: dict) -> None:
        for j, (i, v) in enumerate(sw.items()):
            sched_c[j], sched_v[j] = i, v  # the same conversion as buf[i] = v in the Python loop
        for j, (i, v) in enumerate(cw.items()):
            conf_u[j], conf_v[j] = i, v
        cfg.n_sched, cfg.n_conf = len(sw), len(cw)

    def fail(code: int, k: int) -> None:
        t = k * dt
        if code == ERR_CONTROL:
            raise NonFiniteState(f"{controller.model} closed loop: non-finite state or output at t = {t:.2f} s "
                                 f"(state {np.array2string(X[k], precision=3)}); the run is stopped")
        raise NonFiniteState(f"{plant.model} plant: non-finite state at t = {t:.2f} s; the run is stopped")

    k = 0
    length = BLOCK_START if speculative else BLOCK_MAX
    one_rows = 0
    pending: tuple | None = None  # (xp, sw, cw) of row k, already called
    last = n
    while k <= n:
        xp, sw, cw = pending if pending is not None else callbacks(k, sx)
        pending = None
        if xp is not None:
            sx[:] = xp
        hold(sw, cw)
        k1 = min(k + length, n + 1)
        if speculative or stop is not None:
            save()
        code, k_fail = block(k, k1, True)
        rows_end = k1 if code == OK else k_fail + 1  # rows k..rows_end-1 are logged
        j, stopped = k, False
        if stop_below is not None and not speculative:  # the per-row checks below, over the block at once
            hit = np.flatnonzero(X[k:rows_end, stop_below[0]] <= stop_below[1])
            j_stop = k + int(hit[0]) if hit.size else None
            if code == ERR_CONTROL and (j_stop is None or k_fail <= j_stop):
                fail(code, k_fail)
            if j_stop is not None:
                j, stopped = j_stop, True
            elif code == ERR_PLANT:
                fail(code, k_fail)
            else:
                j = rows_end
        while j < rows_end and not stopped:
            if j > k and speculative:
                got = callbacks(j, X[j])
                if got[0] is not None or not (_same_writes(got[1], sw) and _same_writes(got[2], cw)):
                    pending = got
                    break
            if code == ERR_CONTROL and j == k_fail:
                fail(code, j)
            if stop is not None and stop(j * dt, X[j].copy()):
                stopped = True
                break
            if code == ERR_PLANT and j == k_fail:
                fail(code, j)
            j += 1
        if stopped:  # re-run to the stop row without its plant step: the state the Python loop ends in
            restore()
            block(k, j + 1, False)
            if logs.get("wind") is not None:
                logs["wind"][j] = 0.0  # the Python loop does not log the wind of its stop row
            last = j
            break
        if pending is not None:  # roll back and re-run to the row whose callbacks differ
            restore()
            block(k, j, True)
            length = max(1, (j - k) // 2)
            k = j
            continue
        if rows_end > k1 or code != OK:  # pragma: no cover (a failing row always raises above)
            raise FtgcError(f"{controller.model} closed loop in C: row {k_fail} failed without a message")
        if k1 - k == 1:
            one_rows += 1
            if one_rows >= ONE_ROW_PROBE:
                length, one_rows = 2, 0
        elif speculative:
            length = min(2 * length, BLOCK_MAX)
        k = k1
    # hand the state back to the Python objects, as the Python loop leaves them
    plant.x = sx.copy()
    plant._pos = spos.copy()
    plant.applied = sapp.copy()
    for key, i in held_keys.items():
        if sheld_set[i]:
            plant.damage._held[key] = float(sheld[i])
    u_cmd[:] = scmd
    controller.status = int(logs["status"][last])
    return last
