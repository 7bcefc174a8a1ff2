"""The UAV NDI baseline's declared interface: the UAV SDRE's inputs (models/uav/signals.py), its own outputs and
the outer loop's integrator state."""

from ftgc_codegen.interface import Declarations, out

from ..uav.signals import CONTROLLER_INPUTS, SURF

SIGNALS = Declarations(
    controller_inputs=CONTROLLER_INPUTS,
    controller_outputs=[
        out("throttle", "1", "throttle command by thrust inversion: fraction 0..1 of the motor's maximum input "
            "voltage"),
        out("elevator", "rad", "elevator command by dynamic inversion, position limited to -25..+5 deg (no rate "
            "limit)", SURF["elevator"][1]),
        out("e_gamma", "rad", "flight-path angle error gamma_c - gamma of the outer loop"),
        out("elevator_raw", "rad", "elevator before the position limit", SURF["elevator"][1]),
        out("nu_q", "rad/s^2", "pseudo-control: desired pitch acceleration"),
        out("nu_v", "m/s^2", "pseudo-control: desired airspeed rate"),
    ],
    controller_states=[
        out("int_e_gamma", "rad*s", "integral of the flight-path angle error (held while the elevator saturates)"),
    ],
)
