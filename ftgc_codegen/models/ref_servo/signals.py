"""Declared interface of the pendulum reference theta' = q, q' = -w2 sin(theta) - c q + b u + d."""

from ftgc_codegen.interface import Declarations, inp, out, par

SIGNALS = Declarations(
    controller_inputs=[
        inp("theta", "rad", "measured pendulum angle"),
        inp("q", "rad/s", "measured angular rate theta'"),
        inp("ref_theta", "rad", "angle command (tracked with an integral servo)"),
        par("d", "rad/s^2", "constant moment per inertia (a trim or damage moment)", default=0.0),
    ],
    controller_outputs=[out("u", "1", "control command, limited to -5..5 (q' gains b u)")],
)
