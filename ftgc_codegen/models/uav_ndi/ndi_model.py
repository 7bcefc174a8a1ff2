"""NDI baseline for the UAV glide slope (seed §4.4.1, refs 53-54) as a CasADi controller with zero SDRE stages.

models/uav_ndi/model.py registers this as the generated model "uav_ndi"; NdiController below is the same law
evaluated in Python (CasADi), the independent route its generated C is checked against.

Inputs: the 12 aircraft states, t, the trajectory (as models/uav); the controller state int_e_gamma is the outer
loop's integral of (gamma_c - gamma), held while the elevator saturates (anti-windup). Guidance: the ZEM speed
command of models/uav
(same gains, limits and trajectory); gamma is tracked directly in the outer loop (seed: "in the DI case it is
tracked directly in the outer loop"), commanded as the path angle plus a return to the path in T_RETURN s. Outputs:
throttle, elevator (position-limited as the SDRE's: throttle 0..1, elevator -25..+5 deg), e_gamma, and the unlimited
elevator and the pseudo-controls nu_q, nu_v for the tests. Rate limits are not applied (no state to hold the
previous output in a stage-less controller).
"""

from __future__ import annotations

import casadi as ca
import numpy as np

from ftgc_codegen.aircraft import rigid_body as rb
from ftgc_codegen.aircraft.base import STATE_NAMES
from ftgc_codegen.model import Controller, Model

from ..uav.aircraft import UAV
from ..uav.model import LIMITS, TRAJ_INPUTS, U_HI, U_LO, approach_trajectory, guidance
from .ndi import NdiGains, elevator_for, throttle_for, thrust_required

DT = 0.01
T_RETURN = 3.0  # s, time to return to the path in the outer loop
GAINS = NdiGains()


def ndi_law(ac: UAV, x: ca.SX, gamma_c: ca.SX, v_c: ca.SX, int_e_gamma: ca.SX, g: NdiGains = GAINS):
    """(throttle, elevator, e_gamma, elevator_raw, nu_q, nu_v) of the NDI."""
    gam, _, _ = rb.flight_path_angles(x)
    e_gamma = gamma_c - gam
    q_cmd = g.k_gamma * e_gamma + g.k_i * int_e_gamma  # desired gamma' ~ q
    nu_q = g.k_q * (q_cmd - x[7])
    nu_v = g.k_v * (v_c - x[0])
    # throttle first (thrust does not enter q' here: thrust line through the CG), at the trim-ish elevator of
    # the previous inversion's order: Vt' depends on delta_e only through the small CD_de term
    de_guess = elevator_for(ac, x, 0.0, nu_q)
    T_des = thrust_required(ac, x, de_guess, nu_v)
    thr = throttle_for(ac, x[0], x[11], T_des, g.newton_steps)
    de_raw = elevator_for(ac, x, thr, nu_q)
    de = ca.fmin(ca.fmax(de_raw, U_LO[1]), U_HI[1])
    return thr, de, e_gamma, de_raw, nu_q, nu_v


def controller() -> Controller:
    """The stage-less Controller description (what model.py would generate)."""
    return define().controller


def define() -> Model:
    ac = UAV()
    xs = [ca.SX.sym(n) for n in STATE_NAMES]
    t = ca.SX.sym("t")
    tp = [ca.SX.sym(n) for n in TRAJ_INPUTS]
    damaged = ca.SX.sym("damaged_target")
    ie = ca.SX.sym("int_e_gamma")
    x = ca.vertcat(*xs)
    v_c, _, above, _ = guidance(x, t, ca.vertcat(*tp), damaged)
    # flight-path command: the path angle plus a return to the path in T_RETURN seconds (eq. 4.32 inverted:
    # d' = V sin(gamma - gamma_path) = -d / T_RETURN). The ZEM gamma command itself (N / t_go^2 = 32 /s^2) makes
    # the inversion chatter between the limits (distance errors of 7 m), see the report.
    g_path = approach_trajectory(*tp).path_angles(ca.vertcat(x[9], x[10], x[11]))[0]
    gamma_c = ca.fmin(ca.fmax(g_path - ca.asin(ca.fmin(ca.fmax(above / (T_RETURN * x[0]), -0.2), 0.2)),
                              -LIMITS.gamma_max), LIMITS.gamma_max)
    outs = ndi_law(ac, x, gamma_c, v_c, ie)
    # the outer loop's integrator is a controller state; conditional integration (anti-windup): it holds while the
    # elevator, the gamma loop's actuator, is at a limit
    de_raw = outs[3]
    at_limit = ca.logic_or(de_raw <= U_LO[1], de_raw >= U_HI[1])
    ctrl = Controller([*xs, t, *tp, damaged], [], ca.vertcat(*outs),
                      ["throttle", "elevator", "e_gamma", "elevator_raw", "nu_q", "nu_v"], dt=DT,
                      states=[ie], state_rates=ca.if_else(at_limit, 0.0, outs[2]), state_init=[0.0])
    from .signals import SIGNALS

    return Model("uav_ndi", [], ctrl, signals=SIGNALS,
                 description="UAV glide slope: NDI baseline with ZEM guidance (zero SDRE stages)")


class NdiController:
    """Python reference NDI with the interface of a generated controller: step(inputs) -> outputs; it integrates
    int_e_gamma itself (conditional integration: held while an output is at a limit)."""

    def __init__(self) -> None:
        c = controller()
        self.input_names = list(c.input_names)
        self.output_names = list(c.output_names)
        self.dt = c.dt
        self._f = ca.Function("uav_ndi", [ca.vertcat(*c.inputs, *c.states)], [c.outputs])
        self.reset()

    def reset(self) -> None:
        self.int_e_gamma = 0.0
        self.saturated_steps = 0

    def step(self, inputs) -> np.ndarray:
        import numpy as np

        out = np.array(self._f(np.r_[np.asarray(inputs, float), self.int_e_gamma])).ravel()
        sat = out[1] <= U_LO[1] or out[1] >= U_HI[1] or out[0] <= U_LO[0] or out[0] >= U_HI[0]
        self.saturated_steps += int(sat)
        if not (out[1] <= U_LO[1] or out[1] >= U_HI[1]):  # the gamma loop's actuator is the elevator
            self.int_e_gamma += self.dt * out[2]
        return out
