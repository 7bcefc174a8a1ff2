"""The UAV model's declared interface (model.py's controller inputs and outputs, aircraft.py's inputs and damage
parameters); checked against the model at define() time, rendered into docs/interfaces/uav.md. models/uav_ndi reuses
the inputs and the plant part. Surface sign conventions: the aircraft's own derivatives at the 20 m/s trim
(tests/interface checks them); the motor law from aircraft.py (input voltage V_in = V_max throttle)."""

from ftgc_codegen.interface import Declarations, inp, measured_states, out, par

# The seed's approach (seed §4.4.1), the values the UAV scenarios fly (model.py re-exports them).
TRAJ_DEFAULTS = {"traj_x_gs": 100.0, "traj_h0": 50.0, "traj_gamma_deg": -4.0, "traj_h_flare": 5.0,
                 "traj_tau_flare": 5.0, "traj_V": 20.0}

_THR = "fraction 0..1 of the motor's maximum input voltage (V_in = V_max throttle, models/uav/aircraft.py)"
SURF = {
    "elevator": ("elevator deflection", "+ = trailing edge down: nose-down pitching moment"),
    "aileron": ("aileron deflection", "+ = right-wing-down rolling moment (p' > 0)"),
    "rudder": ("rudder deflection", "+ = nose-left yawing moment (r' < 0)"),
}
_TRAJ = "approach trajectory (level at traj_h0, then the glide slope and flare, northbound from x = 0)"
_SEED = " (the seed's approach, scenarios: {})"

CONTROLLER_INPUTS = [
    *measured_states(),
    inp("t", "s", "time since the start of the run; the ideal virtual target is at x = 0 at t = 0", group="time"),
    par("traj_x_gs", "m", "north distance of the level segment before the glide slope" + _SEED.format(
        TRAJ_DEFAULTS["traj_x_gs"]), group=_TRAJ),
    par("traj_h0", "m", "altitude of the level segment" + _SEED.format(TRAJ_DEFAULTS["traj_h0"]), group=_TRAJ),
    par("traj_gamma_deg", "deg", "glide-slope angle" + _SEED.format(TRAJ_DEFAULTS["traj_gamma_deg"]),
        "negative = descending", group=_TRAJ),
    par("traj_h_flare", "m", "flare start height" + _SEED.format(TRAJ_DEFAULTS["traj_h_flare"]), group=_TRAJ),
    par("traj_tau_flare", "s", "flare time constant" + _SEED.format(TRAJ_DEFAULTS["traj_tau_flare"]), group=_TRAJ),
    par("traj_V", "m/s", "airspeed of the virtual target" + _SEED.format(TRAJ_DEFAULTS["traj_V"]), group=_TRAJ),
    inp("damaged_target", "1", "> 0.5: the virtual target at the aircraft's along-track projection flying at its "
        "airspeed (seed eq. 3.31-3.32); otherwise the ideal target", default=0.0, group="modes"),
]
PLANT_INPUTS = [
    inp("throttle", "1", "throttle: " + _THR),
    *[inp(s, "rad", SURF[s][0], SURF[s][1]) for s in ("elevator", "aileron", "rudder")],
]
PLANT_PARAMS = [
    par("lam_elevator", "1", "elevator effectiveness Lambda (seed eq. 2.47-2.48)", "1 = healthy", default=1.0),
    par("lam_aileron", "1", "aileron effectiveness Lambda", "1 = healthy", default=1.0),
    par("lam_rudder", "1", "rudder effectiveness Lambda", "1 = healthy", default=1.0),
    par("k_thrust", "1", "thrust factor (0 = motor out)", "1 = healthy", default=1.0),
    par("k_aero", "1", "scale on all aerodynamic coefficients (uncertainty)", "1 = the data", default=1.0),
]

SIGNALS = Declarations(
    controller_inputs=CONTROLLER_INPUTS,
    controller_outputs=[
        out("throttle", "1", "throttle command: " + _THR),
        out("elevator", "rad", "elevator command (rate and position limited, -25..+5 deg)", SURF["elevator"][1]),
        out("v_c", "m/s", "airspeed command of the ZEM guidance"),
        out("gamma_c", "rad", "the path's flight-path angle at the aircraft's projection (fed to eq. 4.32)",
            "+ = climb"),
        out("d_gamma", "m", "perpendicular distance above the path", "+ = above"),
        out("gamma_zem", "rad", "flight-path angle command of the ZEM guidance (used by the NDI baseline)",
            "+ = climb"),
    ],
    plant_inputs=PLANT_INPUTS,
    plant_params=PLANT_PARAMS,
    notes="The controller commands throttle and elevator only; the plant's aileron and rudder are its other inputs "
          "(the scenarios hold them at 0).",
)
