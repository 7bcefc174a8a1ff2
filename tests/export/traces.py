"""Recorded input traces of every controller, flown by name through the Python runtime (closed loop on the generated
plant where the model has one), for the FMU and standalone-C exports to reproduce. Columns left out of a trace take
their declared defaults (e.g. the B747's est_* damage estimates), so the defaults path is exercised too."""

from __future__ import annotations

import os
from functools import cache

import numpy as np

from ftgc_codegen.build import build
from ftgc_codegen.runtime import load_controller, load_plant

STATES = ("Vt", "alpha", "beta", "phi", "theta", "psi", "p", "q", "r", "xe", "ye", "h")


def _record(rows: list[dict]) -> tuple[list[str], np.ndarray]:
    cols = list(rows[0])
    return cols, np.array([[r[c] for c in cols] for r in rows])


def _reference(model: str, n: int) -> tuple[list[str], np.ndarray]:
    k = np.arange(n)
    if model == "ref_scalar":
        return ["x"], (1.5 * np.cos(0.05 * k) * np.exp(-0.01 * k))[:, None]
    if model == "ref_servo":
        return ["theta", "q", "ref_theta"], np.column_stack([0.3 * np.sin(0.02 * k), 0.3 * 0.02 / 0.005
                                                             * np.cos(0.02 * k), np.where(k < n // 2, 0.2, -0.4)])
    # ref_blend: stays out of the uncontrollable disc |(x1, x2)| < 0.5
    return ["x1", "x2", "x3"], np.column_stack([np.cos(0.03 * k), np.sin(0.03 * k), 0.5 * np.sin(0.01 * k)])


def _uav(model: str, n: int) -> tuple[list[str], np.ndarray]:
    from ftgc_codegen.models.uav.model import TRAJ_DEFAULTS, TRIM

    ctrl, plant = load_controller(model), load_plant("uav")
    x = np.zeros(12)
    x[0], x[1], x[4], x[11] = TRIM["Vt"], TRIM["alpha"], TRIM["theta"], TRIM["h"] + 2.0  # 2 m above the path
    p = plant.param_vector({"lam_elevator": 0.6})
    rows = []
    for k in range(n):
        row = {**dict(zip(STATES, x)), "t": k * ctrl.dt, **TRAJ_DEFAULTS}
        out = ctrl.step_named(row)
        rows.append(row)
        x = plant.step(x, [out["throttle"], out["elevator"], 0.0, 0.0], p, ctrl.dt).copy()
    return _record(rows)


def _b747(n: int) -> tuple[list[str], np.ndarray]:
    from ftgc_codegen.aircraft.trim import trim
    from ftgc_codegen.models.b747.aircraft import make_aircraft
    from ftgc_codegen.models.b747.scenarios.landing import APPROACH

    ac = make_aircraft()
    tr = trim(ac, 3000.0, 150.0)
    ctrl, plant = load_controller("b747"), load_plant("b747")
    x, u = np.array(tr.x, float), np.array(tr.u, float)
    x[7] += 0.01  # a pitch-rate kick
    trims = {"throttle_trim": tr.u[0], "alpha_trim": tr.x[1], "elevator_trim": tr.u[1], "aileron_trim": tr.u[2],
             "rudder_trim": tr.u[3]}
    p = plant.param_vector({"lam_rudder": 0.5})
    rows = []
    for k in range(n):
        t = k * ctrl.dt
        row = {**dict(zip(STATES, x)), **dict(zip(("throttle_applied", "elevator_applied", "aileron_applied",
                                                   "rudder_applied", "flaps_applied", "gear_applied",
                                                   "speedbrake_applied"), u)),
               **trims, "V_cmd": 150.0, "gamma_cmd": 0.03 if 0.4 <= t < 1.2 else 0.0, "chi_cmd": 0.0, "t": t,
               "mode_guidance": float(k >= 2 * n // 3), **APPROACH}
        out = ctrl.step_named(row)
        rows.append(row)
        u[:4] = [out[nm] for nm in ("throttle", "elevator", "aileron", "rudder")]  # flaps, gear, sb: clean
        x = plant.step(x, u, p, ctrl.dt, 2).copy()
    return _record(rows)


def _gtm(n: int) -> tuple[list[str], np.ndarray]:
    from ftgc_codegen.models.gtm.model import ADAPT
    from ftgc_codegen.models.gtm.scenarios import GAMMA, controller_inputs, setup

    s = setup(os.environ.get("FTGC_GTM_DATA"))  # the tests' edge reads the environment and passes the path on
    ctrl = load_controller("gtm")
    plant = load_plant("gtm", runtime_values={"tables": s.ac.table_values()})
    const = dict(zip(ctrl.input_names, controller_inputs(s, ctrl.input_names)))
    const.update(zip(ADAPT, (*GAMMA, 0.0)))
    x, u = np.array(s.trim.x, float), np.array(s.trim.u, float)
    meas = {"Vt": 0, "alpha": 1, "beta": 2, "phi": 3, "theta": 4, "p": 6, "q": 7, "r": 8, "h": 11}
    rows = []
    for k in range(n):
        t = k * ctrl.dt
        row = {**const, **{m: x[i] for m, i in meas.items()},
               "alpha_cmd": s.trim.x[1] + (0.02 if t >= 0.2 else 0.0)}
        out = ctrl.step_named(row)
        rows.append(row)
        u[:4] = out["elevator"]
        x = plant.step(x, u, [6.0 if t >= 0.5 else 0.0, 0.0], ctrl.dt, 2).copy()
    return _record(rows)


@cache
def trace(model: str, n: int = 120) -> tuple[tuple[str, ...], np.ndarray]:
    """(columns, rows) of a trace of ``n`` control steps of ``model``'s controller."""
    build(model)
    if model.startswith("ref_"):
        cols, rows = _reference(model, n)
    elif model in ("uav", "uav_ndi"):
        cols, rows = _uav(model, n)
    elif model == "b747":
        cols, rows = _b747(n)
    elif model == "gtm":
        cols, rows = _gtm(n)
    else:
        raise KeyError(model)
    rows.setflags(write=False)
    return tuple(cols), rows
