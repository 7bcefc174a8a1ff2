"""The GTM model's declared interface (model.py's controller, aircraft.py's inputs and parameters, the run-time
table vector); checked against the model at define() time, rendered into docs/interfaces/gtm.md. Surface sign
conventions: the plant's own derivatives on NASA's tables at the alpha = 3 deg trim (tests/interface checks them,
with FTGC_GTM_DATA). No NASA number is here: the 24 aero inputs are computed from the tables at run time."""

from ftgc_codegen.interface import Declarations, inp, measured_states, out, par

from .design import AERO_PARAMS

_ELEV = "+ = trailing edge down: nose-down pitching moment"
_AXES = {"CX": "body x force", "CY": "body y force", "CZ": "body z force", "Cl": "rolling moment",
         "Cm": "pitching moment", "Cn": "yawing moment"}
_WHAT = {"0": ("1", "value at the operating point"), "a": ("1/rad", "derivative in alpha"),
         "q": ("1", "derivative in qhat = q cbar / (2 V)"), "de": ("1/rad", "derivative in the symmetric elevator")}
_AERO = "local aero model (design.py; from NASA's tables at run time by models/gtm/design.design_values)"
_ADAPT = "adaptation (Gamma = 0: the baseline SDRE exactly)"
_SEG = {"elev_lob": "left outboard", "elev_lib": "left inboard", "elev_rib": "right inboard",
        "elev_rob": "right outboard"}


def _aero(name: str) -> object:
    coef, key = name.split("_")
    unit, what = _WHAT[key]
    return par(name, unit, f"{_AXES[coef]} coefficient {coef}: {what}", "body axes, about the moment reference "
               "ref_cg (25 % MAC)", group=_AERO)


SIGNALS = Declarations(
    controller_inputs=[
        *measured_states(names=("Vt", "alpha", "beta", "phi", "theta", "p", "q", "r", "h")),
        inp("alpha_cmd", "rad", "angle-of-attack command", group="command"),
        par("alpha0", "rad", "angle of attack of the operating point (the healthy trim)", group="operating point"),
        par("de0", "rad", "symmetric elevator of the operating point", _ELEV, group="operating point"),
        par("thr0", "1", "throttle of the operating point: fraction of 100 % throttle", group="operating point"),
        *[_aero(n) for n in AERO_PARAMS],
        *[par(f"gamma_{k}", "1", f"adaptation rate of the {w} regressor (diagonal of Gamma, seed eq. 5.16)",
              "SI units of eq. 5.16 (rad, s); >= 0", default=0.0, group=_ADAPT)
          for k, w in (("I", "alpha-integral"), ("alpha", "alpha"), ("q", "q"), ("z", "bias z"))],
        par("sigma", "1/s", "sigma-modification leakage of the adaptive gains (0 = the seed's law)", ">= 0",
            default=0.0, group=_ADAPT),
    ],
    controller_outputs=[
        out("elevator", "rad", "symmetric elevator command de0 + u_bl + u_ad (seed eq. 5.46), clamped to the "
            "travel -30..20 deg; drive all four segments with it", _ELEV),
        out("de_bl", "rad", "baseline SDRE elevator de0 + u_bl (before the adaptive increment)", _ELEV),
        out("de_ad", "rad", "adaptive increment u_ad = K_hat^T x_a (seed eq. 5.12)", _ELEV),
        out("de_ref", "rad", "the reference model's elevator de0 + u_ref (seed eq. 5.43)", _ELEV),
        out("alpha_ref", "rad", "the reference model's angle of attack alpha0 + x_ref"),
        out("q_ref", "rad/s", "the reference model's pitch rate", "+ = nose up"),
        out("lyap_residual", "1", "relative residual of the symbolic Lyapunov solve (seed eq. 5.17)"),
        out("training_signal", "1", "training signal e^T P_ref B(x) of the adaptive law (seed eq. 5.16)",
            "SI units of eq. 5.16"),
    ],
    controller_states=[
        out("xr_alpha", "rad", "reference-model angle of attack, deviation from alpha0"),
        out("xr_q", "rad/s", "reference-model pitch rate"),
        out("e_int", "rad*s", "integral of alpha - alpha_ref (the error's servo component, eq. 5.44)"),
        out("s_int", "rad*s", "integral of alpha - alpha_cmd (the servo state of x_a, eq. 5.42)"),
        out("Kh_I", "1/s", "adaptive gain on the alpha integral (eq. 5.16)"),
        out("Kh_alpha", "1", "adaptive gain on alpha"),
        out("Kh_q", "s", "adaptive gain on q"),
        out("Kh_z", "rad", "adaptive gain on the bias state z"),
    ],
    plant_inputs=[
        *[inp(n, "rad", f"{w} elevator segment", _ELEV) for n, w in _SEG.items()],
        inp("aileron", "rad", "aileron (right AILR = +aileron, left AILL = -aileron)",
            "+ = left-wing-down rolling moment (p' < 0) on NASA's tables"),
        inp("rudder", "rad", "rudder (both segments)", "+ = trailing edge left: nose-left yawing moment (r' < 0)"),
        inp("stabilizer", "rad", "horizontal stabilizer", "+ = nose-down pitching moment"),
        inp("flap", "rad", "flaps (all four segments)", "+ = down"),
        inp("throttle_l", "1", "left engine throttle: fraction of 100 % throttle (NASA's engine model)"),
        inp("throttle_r", "1", "right engine throttle: fraction of 100 % throttle"),
    ],
    plant_params=[
        par("case", "1", "structural damage case (integer 0..6, models/gtm/README.md; 6 = left elevator and "
            "stabilizer lost)", "0 = healthy", default=0.0),
        par("gear", "1", "landing gear position", "0 = up, 1 = down", default=0.0),
    ],
    plant_runtime=[
        par("tables", "1", "NASA's GTM aerodynamic database as one vector (models/gtm/aero.table_vector of "
            "T2_polynomial_aerodatabase.mat, read from FTGC_GTM_DATA); never in generated code"),
    ],
    notes="The controller needs no NASA table at run time: its 24 aero inputs are the local model's coefficients, "
          "computed once from the tables at the operating point (models/gtm/design.design_values). Only the "
          "generated plant takes the tables, as a run-time pointer.",
)
