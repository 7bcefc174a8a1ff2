"""The landing flare's elevator law: the sink-rate regulator of the touchdown's floor, as a controller mode.

flare_bound.sink_rate_floor showed what limits a touchdown's sink-rate spread in turbulence: the elevator answers the
climb rate only after ~1.35 s (a non-minimum-phase zero) and the cascade of the SDRE loops (gamma -> vane alpha -> q
-> elevator) adds its own lags on top, ~3 s from a gamma command to the sink rate. This module designs the law that
replaces the cascade's pitch channel in the flare (model.py, gs_flare_law = 1): a linear-quadratic regulator on the
longitudinal model at the last second's trim (flaps 30, gear down, sinking), states (inertial alpha, theta, q, the
elevator behind its lag) and the integral of the climb-rate error, cost the climb-rate error's square and the
elevator's rate (flare_bound's floor regulator without its turbulence states, which no real controller has).

Not told the damage (passive fault tolerance, as the SDRE loops): designed once at the envelope's weakest elevator
(model.DAMAGE: half its effectiveness, the seed's damage), it stays damped on the healthy aircraft too (closed-loop
poles: the fastest pair 1.9 rad/s, zeta 0.45 with half the elevator; 3.5 rad/s, zeta 0.39 healthy). Designed on the
healthy aircraft instead, the half elevator's pair sits at 1.5 rad/s, zeta 0.28.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from . import flare_bound

# the regulator's weights (design): the climb-rate error's integral, and the elevator rate's weight, rho
# (rad/s)^-2 per (m/s)^2 of climb-rate error. A rho 3.3 or 10 times heavier calmed the elevator in moderate
# turbulence and gave the touchdown sink spread back (the issue-17 closing note, stop 34)
W_INT = 0.05
RHO = 0.45
DESIGN_SINK_MPS = 2.0  # the design point: the last second of a flare, sinking (flare_bound: 70 m/s, 2 m/s)
DESIGN_SPEED_MPS = 70.0
LAG_S = 0.1  # the actuator lag the design model carries (issue 17 item 5's)
DESIGN_DAMAGE = "elevator=0.5"  # the envelope's weakest elevator (model.DAMAGE lam_elevator_* down to 0.5)


@dataclass(frozen=True)
class FlareGains:
    """The flare law's gains on (inertial alpha, theta, q, elevator, the climb-rate error's integral) [rad of
    elevator per rad, per rad, per rad/s, per rad, per m], and z_alpha, the climb rate's acceleration per rad of
    inertial alpha at the design point [m/s^2] (the law's feed-forward: the alpha a climb-rate change needs)."""

    k_alpha: float
    k_theta: float
    k_q: float
    k_elevator: float
    k_int: float
    z_alpha: float

    def inputs(self) -> dict[str, float]:
        """The controller inputs that carry them (model.py's gs_flare_*)."""
        return {"gs_flare_k_alpha": self.k_alpha, "gs_flare_k_theta": self.k_theta, "gs_flare_k_q": self.k_q,
                "gs_flare_k_elevator": self.k_elevator, "gs_flare_k_int": self.k_int,
                "gs_flare_z_alpha": self.z_alpha}


def design_model(ac: Any, V: float = DESIGN_SPEED_MPS, sink_mps: float = DESIGN_SINK_MPS, lag_s: float = LAG_S,
                 damage: str = DESIGN_DAMAGE) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(A, b, c) of the longitudinal model at the landing trim, states (alpha, theta, q, elevator), the elevator's
    command as input, c the climb rate's row (flare_bound.gust_linear_model without the speed and the gusts: the
    autothrottle holds the speed, a second's speed change is small)."""
    tr = flare_bound.landing_trim(ac, V, sink_mps)
    m = flare_bound.gust_linear_model(ac, tr, "light", damage=damage, lag_s=lag_s)
    return m["A"][1:5, 1:5], m["B"][1:5, 0], m["C"][1:5]


def design(ac: Any, V: float = DESIGN_SPEED_MPS, sink_mps: float = DESIGN_SINK_MPS, w_int: float = W_INT,
           rho: float = RHO, lag_s: float = LAG_S, damage: str = DESIGN_DAMAGE) -> FlareGains:
    """The regulator: minimise int (h'_err^2 + w_int (int h'_err)^2 + rho delta_e'^2) dt on ``design_model``
    (the elevator's rate is (command - elevator) / lag, hence the cross term)."""
    for name, v in (("V", V), ("sink_mps", sink_mps), ("w_int", w_int), ("rho", rho), ("lag_s", lag_s)):
        if not (math.isfinite(v) and v > 0.0):
            raise ValueError(f"{name} must be a finite number > 0, got {v}")
    A4, b4, c4 = design_model(ac, V, sink_mps, lag_s, damage)
    n = 5
    A = np.zeros((n, n))
    A[:4, :4], A[4, :4] = A4, c4
    B = np.zeros((n, 1))
    B[:4, 0] = b4
    Q = np.zeros((n, n))
    Q[:4, :4] = np.outer(c4, c4)
    Q[4, 4] = w_int
    K = flare_bound.rate_weighted_lqr(A, B, Q, rho, lag_s, 3)
    return FlareGains(*(float(k) for k in K), z_alpha=float(-V * A4[0, 0]))


def closed_loop_poles(ac: Any, g: FlareGains, effectiveness: float = 1.0, **kw: Any) -> np.ndarray:
    """The closed-loop poles of the linear model at the design point under the gains ``g``, the aircraft's
    elevator at ``effectiveness`` (1: healthy; the gains' own design point: 0.5)."""
    A4, b4, c4 = design_model(ac, damage="", **kw)
    Ab = A4.copy()
    # the elevator state's column carries its effectiveness (the moment and the tail's lift per rad)
    Ab[:3, 3] *= effectiveness
    n = 5
    A = np.zeros((n, n))
    A[:4, :4], A[4, :4] = Ab, c4
    B = np.zeros((n, 1))
    B[:4, 0] = b4
    K = np.array([g.k_alpha, g.k_theta, g.k_q, g.k_elevator, g.k_int])
    return np.linalg.eigvals(A - B @ K[None, :])
