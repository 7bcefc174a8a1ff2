"""Declared interface of the scalar reference x' = x - x^3 + u (non-dimensional)."""

from ftgc_codegen.interface import Declarations, inp, out

SIGNALS = Declarations(
    controller_inputs=[inp("x", "1", "the state x of x' = x - x^3 + u (measured)")],
    controller_outputs=[out("u", "1", "the SDRE control u (equal to the HJB-optimal feedback)")],
)
