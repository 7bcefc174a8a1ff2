"""The B747 model's declared interface: units, conventions, meanings and defaults of every signal (model.py's INPUTS
and outputs, aircraft.py's inputs and damage parameters). ftgc_codegen/interface.py checks it against the model at
define() time; docs/interfaces/b747.md is generated from it.

Where the facts come from: the state and units from ftgc_codegen/aircraft/base.py and rigid_body.py; the surface
sign conventions from the aircraft's own derivatives at the 3000 m / 150 m/s trim (tests/interface checks them);
the engine law from aircraft.py (T_i = k_i throttle T_SL (rho/rho0)^n); damage estimates from aircraft/damage.py.
"""

from ftgc_codegen.interface import Declarations, inp, measured_states, out, par

_EST = {
    "lam_elevator_in": "inboard elevator pair effectiveness Lambda (seed eq. 2.47-2.48)",
    "lam_elevator_out": "outboard elevator pair effectiveness Lambda",
    "lam_aileron": "aileron effectiveness Lambda",
    "lam_rudder": "rudder effectiveness Lambda",
    "k_thrust_1": "thrust factor of engine 1 (left outboard; 0 = engine out)",
    "k_thrust_2": "thrust factor of engine 2 (left inboard)",
    "k_thrust_3": "thrust factor of engine 3 (right inboard)",
    "k_thrust_4": "thrust factor of engine 4 (right outboard)",
    "k_aero": "scale on all aerodynamic coefficients (uncertainty; 1 = the data)",
}
_ENGINE = "fraction 0..1 of the model's own engine law T_i = k_i throttle T_SL (rho/rho0)^n per engine " \
          "(models/b747/aircraft.py, data.json engines); not a lever angle or N1"
_SURF = {
    "elevator": ("elevator deflection (all four panels; inboard/outboard Lambda apply separately)",
                 "+ = trailing edge down: nose-down pitching moment"),
    "aileron": ("aileron deflection (antisymmetric)", "+ = right-wing-down rolling moment (p' > 0)"),
    "rudder": ("rudder deflection", "+ = trailing edge left: nose-left yawing moment (r' < 0)"),
}
_GS = "glide-slope guidance (mode_guidance = 1)"
_CFG = {"flaps": "trailing-edge flap setting (0 clean .. 30 landing; CR-2144 FC2 = 20, FC1 = 30)",
        "gear": "landing gear position (0 up .. 1 down)",
        "speedbrake": "speedbrake (flight spoilers) position (0 stowed .. 1 flight detent)"}

_WING = [("d_lift", "Delta CL added to the lift coefficient (eq. 2.39)", "- = lift lost"),
         ("d_drag", "Delta CD added to the drag coefficient (eq. 2.40)", "+ = more drag"),
         ("d_roll", "Delta Cl added to the rolling-moment coefficient (eq. 2.42)", "+ = right wing down"),
         ("d_yaw", "Delta Cn added to the yawing-moment coefficient (eq. 2.44)", "+ = nose right")]

SIGNALS = Declarations(
    controller_inputs=[
        *measured_states(),
        inp("throttle_applied", "1", "throttle applied to the plant over the last period (after any damage such "
            "as a stuck or failed actuator): " + _ENGINE, group="last applied controls"),
        *[inp(f"{s}_applied", "rad", f"{_SURF[s][0]} applied to the plant over the last period (the surface's "
              "actual position, e.g. where a stuck actuator holds it)", _SURF[s][1], group="last applied controls")
          for s in ("elevator", "aileron", "rudder")],
        *[inp(f"{c}_applied", u, f"{_CFG[c]} where it is (a scheduling parameter of every loop's design model)",
              group="configuration") for c, u in (("flaps", "deg"), ("gear", "1"), ("speedbrake", "1"))],
        *[par(f"est_{k}", "1", f"estimate of the {v}", "1 = healthy; the design models use it, the plant does not",
              default=1.0, group="damage estimates (passive FTC keeps 1)") for k, v in _EST.items()],
        par("throttle_trim", "1", "trim throttle of the operating point (speed loop u0, seed eq. 4.43): " + _ENGINE,
            group="operating point"),
        par("alpha_trim", "rad", "trim angle of attack of the operating point (path loop u0)", group="operating point"),
        *[par(f"{s}_trim", "rad", f"trim {_SURF[s][0]} of the operating point (inner loop u0)", _SURF[s][1],
              group="operating point") for s in ("elevator", "aileron", "rudder")],
        inp("V_cmd", "m/s", "airspeed command (used while mode_guidance = 0)", group="flight-path commands"),
        inp("gamma_cmd", "rad", "flight-path angle command (used while mode_guidance = 0)", "+ = climb",
            default=0.0, group="flight-path commands"),
        inp("chi_cmd", "rad", "course (ground-track) command (used while mode_guidance = 0)",
            "0 = north, + clockwise (east); the servo wraps the error to (-pi, pi]", group="flight-path commands"),
        inp("mode_rates", "1", "1: the inner loop tracks p_cmd, q_cmd, r_cmd directly (path and outer loops "
            "bypassed); 0: the full cascade", default=0.0, group="modes"),
        *[inp(f"{a}_cmd", "rad/s", f"{a} body-rate command (used while mode_rates = 1)", c, default=0.0,
              group="modes", required_when="mode_rates")
          for a, c in (("p", "+ = right wing down"), ("q", "+ = nose up"), ("r", "+ = nose right"))],
        inp("mode_guidance", "1", "1: V, gamma, chi commands from ZEM guidance along the glide slope with flare "
            "(seed §3.5, eq. 3.31-3.32); 0: from V_cmd, gamma_cmd, chi_cmd", default=0.0, group="modes"),
        inp("t", "s", "time since the start of the run", group="time"),
        par("gs_x0", "m", "north position of the glide slope's start point", default=0.0, group=_GS,
            required_when="mode_guidance"),
        par("gs_y0", "m", "east position of the glide slope's start point", default=0.0, group=_GS,
            required_when="mode_guidance"),
        par("gs_h0", "m", "altitude of the glide slope's start point", default=0.0, group=_GS,
            required_when="mode_guidance"),
        par("gs_heading", "deg", "ground-track heading of the approach path", "0 = north, + clockwise",
            default=0.0, group=_GS, required_when="mode_guidance"),
        par("gs_gamma_deg", "deg", "glide-slope angle", "negative = descending (e.g. -4)", default=0.0, group=_GS,
            required_when="mode_guidance"),
        par("gs_h_flare", "m", "flare start height (exponential flare to the ground)", default=0.0, group=_GS,
            required_when="mode_guidance"),
        par("gs_tau_flare", "s", "flare time constant", default=0.0, group=_GS, required_when="mode_guidance"),
        par("gs_speed", "m/s", "reference airspeed along the path", default=0.0, group=_GS,
            required_when="mode_guidance"),
        par("gs_t0", "s", "time at which the virtual target leaves the start point", default=0.0, group=_GS,
            required_when="mode_guidance"),
        *[inp(f"wind_{c}_est", "m/s", f"{w} wind component as measured (INS minus air data): the guidance and the "
              "flight-path loop fly the ground-referenced path", "NED: the air mass's velocity over the ground",
              default=0.0, group="wind") for c, w in (("n", "north"), ("e", "east"), ("d", "down"))],
        par("gs_damaged_target", "1", "1: the virtual target flies at the aircraft's own airspeed (seed eq. "
            "3.31-3.32 literally); 0: at gs_speed", default=0.0, group=_GS),
        par("gs_flare_sink_gain", "rad*s/m", "flare sink-rate path: in the flare the alpha command also gets this "
            "times (the flare's climb rate - the inertial climb rate), and near the ground the flight-path "
            "integral's weight fades with the height (model.int_gamma_scale); 0: none", default=0.0, group=_GS),
        par("gs_lift_ff_share", "1", "lift feed-forward on the final: with the flaps at 25-30 the alpha command "
            "also gets this share of the alpha that holds the lift at the measured airspeed, 2 (alpha - alpha_0) "
            "(V_cmd - Vt) / V_cmd with CR-2144 FC1's alpha - alpha_0 (model.LIFT_FF_ALPHA_RAD); 0: none", default=0.0,
            group=_GS),
        par("gs_capture_length", "m", "glide-slope capture from level flight: the path starts level at "
            "(gs_x0, gs_y0, gs_h0) and blends onto the slope over this ground length, its curvature rising and "
            "falling as 1 - cos, the slope line through the corner at half of it (guidance.GlideSlope); 0: the "
            "slope starts at the start point (the seed's corner)", default=0.0, group=_GS),
        par("gs_flare_law", "1", "1: in the flare the elevator is the sink-rate regulator (model._flare_elevator, "
            "gains from flare_law.design) and the cascade's pitch channels are held; 0: the cascade flies the flare "
            "(the seed's approach)", default=0.0, group=_GS),
        *[par(f"gs_flare_k_{n}", u, f"flare regulator's gain on {w} (flare_law.FlareGains)", default=0.0,
              group=_GS)
          for n, u, w in (("alpha", "1", "the inertial alpha"), ("theta", "1", "theta"), ("q", "s", "q"),
                          ("elevator", "1", "the elevator's last applied value"),
                          ("int", "rad/m", "the climb-rate error's integral"))],
        par("gs_flare_z_alpha", "m/s^2", "flare regulator's feed-forward: the climb acceleration per rad of "
            "inertial alpha at its design point (flare_law.FlareGains.z_alpha)", default=30.0, group=_GS),
        par("gs_flare_alpha_max", "rad", "flare regulator's alpha protection: nose-down elevator on the inertial "
            "alpha above this (model.FLARE_ALPHA_PROT_GAIN), the integral held", default=0.3, group=_GS),
    ],
    controller_states=[
        out("flare_alpha0", "rad", "inertial alpha at the flare regulator's entry (follows it before)"),
        out("flare_theta0", "rad", "pitch angle at the flare regulator's entry"),
        out("flare_elevator0", "rad", "elevator at the flare regulator's entry"),
        out("flare_hdot0", "m/s", "inertial climb rate at the flare regulator's entry"),
        out("flare_int", "m", "integral of the climb-rate error h' - h'_flare in the flare regulator's mode"),
        out("flare_time", "s", "time since the flare regulator's entry (0 before)"),
        out("flare_h_off", "m", "the flare law's h_off (h' = -(h - h_off) / tau), held from the regulator's entry"),
        out("flare_cmd", "rad", "the elevator command of the last step (the flare regulator's rate limit's reference)"),
        out("flare_vg0", "m/s", "ground speed at the flare regulator's entry"),
    ],
    controller_outputs=[
        out("throttle", "1", "throttle command: " + _ENGINE),
        *[out(s, "rad", f"{_SURF[s][0]} command (rate and position limited to the actuator)", _SURF[s][1])
          for s in ("elevator", "aileron", "rudder")],
        out("alpha_cmd", "rad", "angle-of-attack command of the path loop to the outer loop"),
        out("mu_cmd", "rad", "wind-axis bank angle command of the path loop", "+ = right wing down"),
        out("p_cmd_out", "rad/s", "roll-rate command into the inner loop (outer loop, or p_cmd in rate mode)"),
        out("q_cmd_out", "rad/s", "pitch-rate command into the inner loop"),
        out("r_cmd_out", "rad/s", "yaw-rate command into the inner loop"),
        out("V_cmd_out", "m/s", "airspeed command flown (guidance or V_cmd)"),
        out("gamma_cmd_out", "rad", "flight-path angle command flown (guidance or gamma_cmd)", "+ = climb"),
        out("chi_cmd_out", "rad", "course command flown (guidance or chi_cmd)", "0 = north, + clockwise"),
        out("gs_above_m", "m", "perpendicular distance above the gs_* path", "+ = above"),
        out("gs_right_m", "m", "cross-track distance right of the gs_* path", "+ = right of the ground track"),
    ],
    plant_inputs=[
        inp("throttle", "1", "common throttle of the four engines: " + _ENGINE),
        *[inp(s, "rad", _SURF[s][0], _SURF[s][1]) for s in ("elevator", "aileron", "rudder")],
        *[inp(c, u, _CFG[c]) for c, u in (("flaps", "deg"), ("gear", "1"), ("speedbrake", "1"))],
    ],
    plant_params=[*[par(k, "1", v, "1 = healthy", default=1.0, group="damage") for k, v in _EST.items()],
                  *[par(k, "1", f"damaged-wing increment {v} (stability axes; the controller is not told it)",
                        s, default=0.0, group="damage (plant only)") for k, v, s in _WING],
                  par("stabilizer", "rad", "horizontal stabilizer deflection from its trim setting (acts as "
                      "STABILIZER_PER_ELEVATOR x elevator, aircraft.py; the controller is not told it)",
                      "+ = as elevator +: nose-down pitching moment", default=0.0, group="damage (plant only)")],
)
