"""Wind-frame variables of the seed's loops: attitude from (alpha, beta, mu, gamma, chi) and the rates of
gamma, chi, mu.

The loops of seed §4.4.2 are written in wind-axis variables (mu, gamma, chi; Fig. 2.1: F_W = R1(mu) R2(gamma)
R3(chi) F_O). Rather than the hand derivation of eq. A.24-A.26 (which has typos), their rates are obtained by the
chain rule from the one 6-DOF definition: d/dt gamma(x) = (d gamma / dx) f(x, u, p).
"""

from __future__ import annotations

from typing import Any

import casadi as ca

from .rigid_body import flight_path_angles


def _r1(a: Any) -> ca.SX:
    c, s = ca.cos(a), ca.sin(a)
    return ca.vertcat(ca.horzcat(1, 0, 0), ca.horzcat(0, c, s), ca.horzcat(0, -s, c))


def _r2(a: Any) -> ca.SX:
    c, s = ca.cos(a), ca.sin(a)
    return ca.vertcat(ca.horzcat(c, 0, -s), ca.horzcat(0, 1, 0), ca.horzcat(s, 0, c))


def _r3(a: Any) -> ca.SX:
    c, s = ca.cos(a), ca.sin(a)
    return ca.vertcat(ca.horzcat(c, s, 0), ca.horzcat(-s, c, 0), ca.horzcat(0, 0, 1))


def attitude_from_wind(alpha: Any, beta: Any, mu: Any, gamma: Any, chi: Any) -> tuple[Any, Any, Any]:
    """Euler angles (phi, theta, psi) of the body for given wind angles: C_be = F_WB^T C_we (seed eq. 2.2)."""
    C_we = _r1(mu) @ _r2(gamma) @ _r3(chi)
    # F_WB of eq. 2.2 maps body to wind; its transpose maps wind to body
    ca_, sa, cb, sb = ca.cos(alpha), ca.sin(alpha), ca.cos(beta), ca.sin(beta)
    F_wb = ca.vertcat(ca.horzcat(ca_ * cb, sb, sa * cb), ca.horzcat(-ca_ * sb, cb, -sa * sb), ca.horzcat(-sa, 0, ca_))
    C_be = F_wb.T @ C_we
    theta = ca.asin(ca.fmin(ca.fmax(-C_be[0, 2], -1.0), 1.0))
    phi = ca.atan2(C_be[1, 2], C_be[2, 2])
    psi = ca.atan2(C_be[0, 1], C_be[0, 0])
    return phi, theta, psi


def state_from_wind(Vt: Any, alpha: Any, beta: Any, mu: Any, gamma: Any, chi: Any, p: Any, q: Any, r: Any,
                    h: Any, xe: Any = 0.0, ye: Any = 0.0) -> ca.SX:
    """The seed state x (eq. 2.32) from wind-frame variables."""
    phi, theta, psi = attitude_from_wind(alpha, beta, mu, gamma, chi)
    return ca.vertcat(Vt, alpha, beta, phi, theta, psi, p, q, r, xe, ye, h)


def wind_rates(x: ca.SX, xdot: ca.SX) -> ca.SX:
    """[gamma_dot, chi_dot, mu_dot] by the chain rule through flight_path_angles (exact, any attitude)."""
    xs = ca.SX.sym("xs", 12)
    g, c, m = flight_path_angles(xs)
    J = ca.Function("J_wind", [xs], [ca.jacobian(ca.vertcat(g, c, m), xs)])
    return ca.mtimes(J(x), xdot)
