"""Reference (a): the seed's eq. 4.14 coupling x3' = x1 x2 with two exact factorisations and their blend.

    x1' = u1,  x2' = u2,  x3' = x1 x2                                    (seed eq. 4.14)
Ordering x2 first gives the seed's A1 = [x2 0 0] (eq. 4.15), ordering x1 first gives A2 = [0 x1 0]; the blend
A3 = [a x2, (1-a) x1, 0] is the seed's A3. Known answer: the PBH stabilizability margin at lambda = 0 is
min(1, |a3|)/max(1, |a3|) with a3 = (a x2, (1-a) x1), so A1 fails on x2 = 0, A2 on x1 = 0, and over the annulus
0.5 <= |(x1, x2)| <= 2*sqrt(2) the worst margin of the blend is maximised at a = 1/2 (value 0.25).
"""

import casadi as ca

from ftgc_codegen.loop import Auto, Blend, Envelope, Loop
from ftgc_codegen.model import Controller, Model


def define() -> Model:
    x1, x2, x3 = ca.SX.sym("x1"), ca.SX.sym("x2"), ca.SX.sym("x3")
    u1, u2 = ca.SX.sym("u1"), ca.SX.sym("u2")
    loop = Loop(
        name="coupled",
        states=[x1, x2, x3],
        inputs=[u1, u2],
        f=ca.vertcat(u1, u2, x1 * x2),
        Q=[1.0, 1.0, 1.0],
        R=[1.0, 1.0],
        factorisations={
            "x2_first": Auto(order=("x2", "x1", "x3")),  # seed A1(x)
            "x1_first": Auto(order=("x1", "x2", "x3")),  # seed A2(x)
            "blend": Blend(("x2_first", "x1_first")),  # seed A3(x, alpha), alpha by the margin search
        },
        default="blend",
        u_lo=[-5.0, -5.0],
        u_hi=[5.0, 5.0],
        envelope=Envelope(
            ranges={"x1": (-2.0, 2.0), "x2": (-2.0, 2.0), "x3": (-2.0, 2.0), "u1": (-1.0, 1.0), "u2": (-1.0, 1.0)},
            where=[x1**2 + x2**2 - 0.25],  # the origin is not linearly controllable for any factorisation
            slice=("x1", "x2"),
        ),
    )
    from .signals import SIGNALS

    return Model("ref_blend", [loop], Controller.single(loop, dt=0.01), signals=SIGNALS,
                 description="seed eq. 4.14: two exact factorisations and their margin-optimal blend")
