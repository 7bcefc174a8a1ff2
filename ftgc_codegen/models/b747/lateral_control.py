"""Roll capability of the B747 model against the transport-category criterion, and the size of the flight spoilers'
share of the lateral control that the criterion asks for.

Criterion (EASA AMC 25.147(f), the same figure as FAA AC 25-7 for 14 CFR 25.147(f), "lateral control, all engines
operating"): in the approach condition (each landing flap setting, gear down, the approach speed, power for a 5 %
descent gradient) the aeroplane rolls from a steady 30 deg bank through 60 deg, reversing the turn, in not more than
7 s; rudder may be used to minimise sideslip.

CR-2144's lateral derivative (FC1/FC2 Cl_da) on the model's +-20 deg inboard-aileron travel (data.json "controls")
falls well short of that: the lateral control of the 747 is the inboard and outboard ailerons and the flight
spoilers, mixed from the wheel, while the model's one lateral input moves one derivative over the inboard aileron's
travel. The model adds the flight spoilers' share with the flaps out as an increment of Cl_da
(data.json configurations.roll_spoilers_dCl_da), sized here as the smallest that meets the criterion at the
landing flap setting: a lower bound on a certified 747's roll power, not a tuned figure. The clean aircraft keeps the
seed's eq. 2.42 (inboard ailerons only), so the seed's scenarios are unchanged.

The check flies the linearised lateral-directional model (beta, phi, p, r) at the approach trim from wings level
(the steady 30 deg turn's own trim is left out) with the lateral control driven at its rate limit to its stop and
the rudder holding the sideslip at zero. tests/aircraft/test_b747_roll_capability.py flies the same input on the
nonlinear generated plant.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from scipy.linalg import expm

DEG = math.pi / 180.0
CRITERION_BANK_DEG = 60.0  # AMC 25.147(f): 30 deg to 30 deg the other way
CRITERION_TIME_S = 7.0
APPROACH_GAMMA_DEG = -2.86  # a 5 % descent gradient
LAT = (2, 3, 6, 8)  # beta, phi, p, r (aircraft.linearize.LAT)


def approach_trim(ac: Any, V: float, flaps: float = 30.0, h: float = 300.0) -> Any:
    from ftgc_codegen.aircraft.trim import trim

    return trim(ac, h, V, gamma=APPROACH_GAMMA_DEG * DEG, controls=ac.trim_controls(flaps=flaps, gear=1.0))


def bank_after(ac: Any, tr: Any, t_s: float = CRITERION_TIME_S, dt: float = 0.01, rudder: str = "coordinated") -> float:
    """Bank angle change [deg] t_s seconds after full lateral control (ramped at the aileron's rate limit to its
    stop) from the trim ``tr``, on the linearised lateral-directional model; ``rudder``: "coordinated" (holds the
    sideslip at zero within its travel and rate) or "held" (at trim)."""
    if rudder not in ("coordinated", "held"):
        raise ValueError(f"rudder must be 'coordinated' or 'held', got {rudder!r}")
    from ftgc_codegen.aircraft.linearize import linearize

    A, B = linearize(ac, np.asarray(tr.x, float), np.asarray(tr.u, float))
    names = list(ac.input_names)
    ia, ir = names.index("aileron"), names.index("rudder")
    Al, Bl = A[np.ix_(LAT, LAT)], B[np.ix_(LAT, [ia, ir])]
    sa, sr = ac.inputs[ia], ac.inputs[ir]
    n = len(LAT)
    # exact zero-order-hold steps of x' = A x + B [da, dr]
    M = expm(np.block([[Al, Bl], [np.zeros((2, n + 2))]]) * dt)
    Ad, Bd = M[:n, :n], M[:n, n:]
    x, dr = np.zeros(n), 0.0
    for k in range(int(round(t_s / dt))):
        da = min(sa.rate * (k + 0.5) * dt, sa.hi)
        # the rudder holds the sideslip at zero where its travel and rate allow ("rudder may be used to minimise
        # sideslip"): the dr that makes beta(t + dt) = 0
        want = -(Ad[0] @ x + Bd[0, 0] * da) / Bd[0, 1] if rudder == "coordinated" else 0.0
        dr = float(np.clip(np.clip(want, dr - sr.rate * dt, dr + sr.rate * dt), sr.lo, sr.hi))
        x = Ad @ x + Bd @ np.array([da, dr])
    return abs(float(x[1])) / DEG


def size_roll_spoilers(ac: Any, V: float, flaps: float = 30.0) -> float:
    """The smallest flaps-out Cl_da increment [1/rad] with which the healthy model meets AMC 25.147(f) at speed V in
    the landing configuration: the bank after 7 s is linear in the increment (it enters B only), so two
    evaluations give it exactly."""
    tr = approach_trim(ac, V, flaps)
    saved = ac.sp_dCl_da
    try:
        ac.sp_dCl_da = 0.0
        b0 = bank_after(ac, tr)
        ac.sp_dCl_da = 0.05
        b1 = bank_after(ac, tr)
    finally:
        ac.sp_dCl_da = saved
    return max(0.0, 0.05 * (CRITERION_BANK_DEG - b0) / (b1 - b0))


def gust_roll_authority(ac: Any, tr: Any, level: str = "moderate", lam_aileron: float = 1.0,
                        h_agl: float | None = None) -> dict[str, float]:
    """The lateral control's largest roll acceleration against the 1-sigma roll accelerations of Dryden turbulence
    (environment/turbulence.py, MIL-F-8785C) at the trim ``tr``, on the linearised model (primed body-axis
    derivatives, the Ixz coupling included): the rolling gust p_g through L'_p (sigma_p) and the side gust v_g
    through L'_beta (sigma_v / V); p_g (from w_g's spanwise gradient) and v_g are independent. ``lam_aileron``: the
    aileron's effectiveness (the seed's damage: 0.8); ``h_agl``: the height for the turbulence (default the trim's).

    ratio = L'_da da_max / sqrt((L'_p sigma_p)^2 + (L'_beta sigma_v / V)^2); a controller that cancelled every gust
    moment exactly would hold its lateral control at a stop the fraction erfc(ratio / sqrt 2) of the time (a normal
    moment; more in practice, since a loop also has to roll the aircraft back)."""
    from ftgc_codegen.aircraft.linearize import linearize
    from ftgc_codegen.environment.turbulence import dryden_parameters, level_parameters, sigma_p

    x, u = np.asarray(tr.x, float), np.asarray(tr.u, float)
    A, B = linearize(ac, x, u)
    ia = list(ac.input_names).index("aileron")
    V, h = float(x[0]), float(x[11] if h_agl is None else h_agl)
    w20, row = level_parameters(level)
    P = dryden_parameters(h, w20, row)
    sp = sigma_p(P.sigma_w, P.L_w, ac.b)
    Lp, Lb, Lda = float(A[6, 6]), float(A[6, 2]), float(B[6, ia])
    da_max = min(abs(ac.inputs[ia].lo), abs(ac.inputs[ia].hi))
    gust_p, gust_v = abs(Lp) * sp, abs(Lb) * P.sigma_v / V
    control = abs(Lda) * lam_aileron * da_max
    ratio = control / math.hypot(gust_p, gust_v)
    return {"sigma_p_radps": sp, "sigma_v_mps": P.sigma_v, "L_p": Lp, "L_beta": Lb, "L_da": Lda,
            "gust_p_radps2": gust_p, "gust_v_radps2": gust_v, "control_radps2": control, "ratio": ratio,
            "at_stop_frac": math.erfc(ratio / math.sqrt(2.0))}
