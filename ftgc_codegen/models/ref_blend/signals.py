"""Declared interface of the seed's eq. 4.14 reference x1' = u1, x2' = u2, x3' = x1 x2 (non-dimensional)."""

from ftgc_codegen.interface import Declarations, inp, out

SIGNALS = Declarations(
    controller_inputs=[inp(n, "1", f"measured state {n} of seed eq. 4.14") for n in ("x1", "x2", "x3")],
    controller_outputs=[out(n, "1", f"control {n} of seed eq. 4.14, limited to -5..5") for n in ("u1", "u2")],
)
