"""Reference (b): a scalar system where the SDRE law is the exact optimal control (seed Theorem 3, §4.2.2).

    x' = x - x^3 + u,   J = int (q x^2 + r u^2) dt
SDC a(x) = 1 - x^2 (exact); the scalar SDRE P = r (a + sqrt(a^2 + q/r)) solves the HJB equation, so
    u*(x) = -x (a(x) + sqrt(a(x)^2 + q/r))
is both the SDRE law and the optimal feedback (tests compare the generated controller with it).
"""

import casadi as ca

from ftgc_codegen.loop import Auto, Envelope, Loop
from ftgc_codegen.model import Controller, Model

Q_WEIGHT = 1.0
R_WEIGHT = 1.0


def define() -> Model:
    x, u = ca.SX.sym("x"), ca.SX.sym("u")
    loop = Loop(
        name="cubic",
        states=[x],
        inputs=[u],
        f=x - x**3 + u,
        Q=[Q_WEIGHT],
        R=[R_WEIGHT],
        factorisations={"exact": Auto(), "path": Auto(method="path", nodes=4)},
        envelope=Envelope(ranges={"x": (-3.0, 3.0), "u": (-50.0, 50.0)}, slice=("x", "u")),
    )
    from .signals import SIGNALS

    return Model("ref_scalar", [loop], Controller.single(loop, dt=0.001), signals=SIGNALS,
                 description="scalar cubic: SDRE equals the HJB-optimal feedback")
