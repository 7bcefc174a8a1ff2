"""MRAC pieces of the SDRE+MRAC controller (seed eq. 5.10-5.17, 5.43-5.46) as CasADi expressions.

The state-dependent Lyapunov equation A_ref^T P_ref + P_ref A_ref = -Q_ref (eq. 5.17) is solved symbolically, so it is
code-generated with the controller step: the n(n+1)/2 unknowns of the symmetric P (half-vectorised Kronecker form
(I kron A^T + A^T kron I) vec P = -vec Q restricted to symmetric P) by ``ca.solve`` on an SX matrix (n = 4 here).
"""

from __future__ import annotations

import casadi as ca


def _vech_index(n: int) -> list[tuple[int, int]]:
    return [(i, j) for j in range(n) for i in range(j, n)]


def lyapunov(A: ca.SX, Q: ca.SX) -> ca.SX:
    """The symmetric P with A^T P + P A = -Q (eq. 5.17), unique when no two eigenvalues of A sum to zero (e.g. A
    Hurwitz: A_ref = A - B K of a stabilising SDRE gain, eq. 5.10)."""
    n = A.shape[0]
    idx = _vech_index(n)
    cols = []
    for i, j in idx:
        E = ca.SX.zeros(n, n)
        E[i, j] = 1.0
        E[j, i] = 1.0
        L = A.T @ E + E @ A
        cols.append(ca.vertcat(*[L[a, b] for a, b in idx]))
    M = ca.horzcat(*cols)
    rhs = -ca.vertcat(*[Q[a, b] for a, b in idx])
    p = ca.solve(M, rhs)
    P = ca.SX.zeros(n, n)
    for k, (i, j) in enumerate(idx):
        P[i, j] = p[k]
        P[j, i] = p[k]
    return P


def lyapunov_residual(A: ca.SX, P: ca.SX, Q: ca.SX) -> ca.SX:
    """||A^T P + P A + Q||_F / ||Q||_F (eq. 5.17 residual, relative)."""
    R = A.T @ P + P @ A + Q
    return ca.sqrt(ca.sumsqr(R)) / ca.sqrt(ca.sumsqr(Q))


def adaptive_rates(Kh: ca.SX, phi: ca.SX, e: ca.SX, P: ca.SX, B: ca.SX, gamma: ca.SX, sigma: ca.SX) -> ca.SX:
    """dK_hat/dt = -Gamma phi e^T P B - sigma K_hat (eq. 5.16/5.45 in the standard MRAC form, phi the regressor; the
    sigma-modification leakage term is ours, 0 gives the seed's law). Kh: n x m, Gamma = diag(gamma)."""
    return -ca.diag(gamma) @ phi @ (e.T @ P @ B) - sigma * Kh
