"""NASA GTM scenarios of seed Ch. 5: trim hold, damage-case-6 stabilisation and an alpha doublet, SDRE vs SDRE+MRAC.

Each run flies the generated GTM plant (C RK4, NASA's tables passed at run time by pointer) with the generated
controller (baseline SDRE + reference model + Lyapunov solve + adaptive law in one C call, models/gtm/model.py) at
100 Hz. The controller's design-model coefficients are computed once, in Python, from the tables at the healthy
alpha = 3 deg trim (models/gtm/design.py); the damage acts on the plant only (passive fault tolerance, as the seed).
"SDRE" is the same controller with Gamma = 0 (identical to the baseline, tests/gtm_control); "SDRE+MRAC" uses GAMMA.

The seed designs the short period only. The lateral-directional axes here are held by a fixed LQR stability
augmentation (aileron, rudder on beta, phi, p, r; designed on the healthy trim's linearisation at scenario start) and
the throttle is held at trim, so the phugoid and speed drift are free, as in a short-period study.
"""

from __future__ import annotations

import os
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from ftgc_codegen.aircraft.damage import Damage
from ftgc_codegen.errors import FtgcError
from ftgc_codegen.runtime import load_controller, load_plant
from ftgc_codegen.scenarios.base import Scenario, SimResult, register

DEG = np.pi / 180.0
FT = 0.3048
ALT0 = 800.0 * FT  # NASA's trim locus altitude (models/gtm/README.md); the seed does not state its altitude
ALPHA0 = 3.0 * DEG  # seed Table 5.1
V_GUESS_KT = 95.0  # start of the alpha-trim's speed search (Table 5.1: 93 kt)
SUBSTEPS = 2  # plant RK4 steps per control period (dt = 0.01 s -> 0.005 s integration)
# Adaptation rates diag(Gamma) over [int(alpha - alpha_cmd), dalpha, q, z] and sigma-leakage of the SDRE+MRAC runs
# (tuning: tests/gtm_control and the report; Gamma = 0 is the baseline SDRE).
GAMMA = (20.0, 20.0, 20.0, 20.0)
SIGMA = 0.0
SDRE = (0.0, 0.0, 0.0, 0.0)


class NonFiniteState(FtgcError):
    """The simulation produced a non-finite state or control."""


@dataclass
class Setup:
    """The aircraft with its tables, the healthy trim, the controller's design values and the lateral SAS."""

    ac: object
    trim: object
    design: dict[str, float]
    k_lat: np.ndarray


_SETUP: dict[str, Setup] = {}


def setup(gtm_data: str | os.PathLike[str] | None = None) -> Setup:
    """Load NASA's tables from ``gtm_data`` (a path: the CLI's --gtm-data or $FTGC_GTM_DATA, read at the edge and
    passed down; a missing file or none raises the one-line DataFileError), trim the healthy GTM at alpha = 3 deg,
    gamma = 0 (Table 5.1) and compute the design coefficients and the lateral SAS gain there. Cached per data file;
    None reuses the last setup."""
    from .data import resolve_path

    if gtm_data is None and _SETUP:
        return _SETUP[next(reversed(_SETUP))]
    key = str(resolve_path(gtm_data).resolve())
    if key in _SETUP:
        return _SETUP[key]
    from scipy.linalg import solve_continuous_are

    from ftgc_codegen.aircraft import rigid_body as rb
    from ftgc_codegen.aircraft.linearize import linearize
    from ftgc_codegen.aircraft.trim import trim

    from .aircraft import KT, make_aircraft
    from .design import design_values

    ac = make_aircraft(key)
    ac.table_values()  # DataFileError here when the database is not NASA's file
    f = rb.dynamics(ac)
    tr = trim(ac, ALT0, V_GUESS_KT * KT, "tas", p=[0, 0], f=f, alpha=ALPHA0, lateral="beta0",
              controls=ac.trim_controls())
    dv = design_values(ac, tr.x, tr.u, case=0.0)
    A, B = linearize(ac, tr.x, tr.u, [0, 0], f=f)
    lat, lat_u = [2, 3, 6, 8], [4, 5]  # beta, phi, p, r; aileron, rudder
    Al, Bl = A[np.ix_(lat, lat)], B[np.ix_(lat, lat_u)]
    # lateral SAS weights (rad, rad/s): hold wings level and beta ~ 0 with < 1 s time constants; not the seed's
    Ql, Rl = np.diag([10.0, 10.0, 1.0, 1.0]), np.diag([1.0, 1.0])
    P = solve_continuous_are(Al, Bl, Ql, Rl)
    s = Setup(ac, tr, dv, np.linalg.solve(Rl, Bl.T @ P))
    _SETUP[key] = s
    return s


def controller_inputs(s: Setup, names: list[str]) -> np.ndarray:
    """The controller's inputs at the trim: flight condition, operating point, design coefficients (Gamma = 0)."""
    const = {**s.design, "alpha_cmd": s.trim.x[1]}
    return np.array([const.get(n, 0.0) for n in names])


def fly(duration_s: float, alpha_cmd: Callable[[float], float] | None = None, damage: str = "",
        gamma: tuple[float, ...] = SDRE, sigma: float = SIGMA,
        probe: Callable[[float, object, np.ndarray], None] | None = None,
        gtm_data: str | os.PathLike[str] | None = None) -> dict[str, np.ndarray]:
    """Fly the GTM closed loop from the healthy trim; alpha_cmd(t) [rad] (default: hold trim alpha).

    probe(t, controller, x), if given, is called after each controller step (tests read gains and inputs there)."""
    from .model import ADAPT, MEASURED

    s = setup(gtm_data)
    ac = s.ac
    ctrl = load_controller("gtm")
    plant = load_plant("gtm", runtime_values={"tables": ac.table_values()})
    dmg = Damage.parse(damage, ac)
    dmg.reset()
    dt = ctrl.dt
    names = ctrl.input_names
    idx = {n: k for k, n in enumerate(names)}
    out_idx = {n: k for k, n in enumerate(ctrl.output_names)}
    inp = ctrl.buffer_in
    inp[:] = controller_inputs(s, names)
    for k, g in zip(ADAPT, (*gamma, sigma), strict=True):
        inp[idx[k]] = g
    meas = [idx[n] for n in MEASURED]
    meas_x = [0, 1, 2, 3, 4, 6, 7, 8, 11]
    x = np.array(s.trim.x, dtype=float)
    u = np.array(s.trim.u, dtype=float)
    lat, x_lat0, u_lat0 = [2, 3, 6, 8], s.trim.x[[2, 3, 6, 8]], s.trim.u[[4, 5]]
    n = int(round(duration_s / dt))
    cols = ["t_s", "Vt_mps", "alpha_rad", "beta_rad", "phi_rad", "theta_rad", "q_radps", "h_m", "alpha_cmd_rad",
            "elevator_rad", "aileron_rad", "rudder_rad", *[f"ctrl_{o}" for o in ctrl.output_names],
            *[f"xc_{c}" for c in ctrl.state_names], "case", "fallbacks", "status", "sp_iterations",
            "sp_ref_iterations"]
    rows = np.zeros((n + 1, len(cols)))
    a_cmd0 = float(s.trim.x[1])
    for k in range(n + 1):
        t = k * dt
        p = dmg.params(t, ac)
        ac_cmd = a_cmd0 if alpha_cmd is None else float(alpha_cmd(t))
        inp[meas] = x[meas_x]
        inp[idx["alpha_cmd"]] = ac_cmd
        ctrl.step_buffer()
        out = ctrl.outputs
        if probe is not None:
            probe(t, ctrl, x)
        de = float(out[out_idx["elevator"]])
        u[:4] = de  # the four elevator segments tied (case 6: only the right ones act)
        u[4:6] = u_lat0 - s.k_lat @ (x[lat] - x_lat0)
        tel = ctrl.telemetry
        rows[k, :12] = [t, x[0], x[1], x[2], x[3], x[4], x[7], x[11], ac_cmd, de, u[4], u[5]]
        no = len(ctrl.output_names)
        rows[k, 12:12 + no] = out
        rows[k, 12 + no:12 + no + len(ctrl.state_names)] = ctrl.states
        rows[k, -5:] = [p[0], tel["sp.fallbacks"] + tel["sp_ref.fallbacks"], ctrl.status, tel["sp.iterations"],
                        tel["sp_ref.iterations"]]
        if not (np.all(np.isfinite(x)) and np.all(np.isfinite(u)) and np.all(np.isfinite(out))):
            raise NonFiniteState(f"gtm closed loop: non-finite state or control at t = {t:.2f} s "
                                 f"(state {np.array2string(x, precision=3)}); the run is stopped")
        if k < n:
            x = plant.step(x, u, p, dt, SUBSTEPS).copy()
            if plant.status < 0:
                raise NonFiniteState(f"gtm plant: non-finite state at t = {t:.2f} s; the run is stopped")
    return {c: rows[:, j] for j, c in enumerate(cols)}


def _rms(e: np.ndarray) -> float:
    return float(np.sqrt(np.mean(e**2))) if e.size else float("nan")


def _maxabs(e: np.ndarray) -> float:
    return float(np.abs(e).max()) if e.size else float("nan")


def _gamma_rad(r: dict[str, np.ndarray]) -> np.ndarray:
    from ftgc_codegen.aircraft.rigid_body import flight_path_angles

    v, ph, th, a, b = r["Vt_mps"], r["phi_rad"], r["theta_rad"], r["alpha_rad"], r["beta_rad"]
    out = np.empty_like(a)
    for k in range(a.size):
        x = np.zeros(12)
        x[0], x[1], x[2], x[3], x[4] = v[k], a[k], b[k], ph[k], th[k]
        out[k] = float(flight_path_angles(x)[0])
    return out


def _actuator_metrics(r: dict[str, np.ndarray], prefix: str = "") -> dict:
    """Saturation, excursion and oscillation of the elevator, aileron and rudder (flight_metrics) against the
    GTM's travel (the database's breakpoint ranges; NASA gives no rate limits, so no rate figure)."""
    from ftgc_codegen.scenarios.flight_metrics import actuators_report

    spec = {s.name: s for s in setup().ac.inputs}
    lim = {"elevator": (spec["elev_lob"].lo, spec["elev_lob"].hi, None, "rad"),
           "aileron": (spec["aileron"].lo, spec["aileron"].hi, None, "rad"),
           "rudder": (spec["rudder"].lo, spec["rudder"].hi, None, "rad")}
    return actuators_report(r["t_s"], {k: r[f"{k}_rad"] for k in lim}, lim, prefix=prefix)


def _kh_max(r: dict[str, np.ndarray]) -> float:
    return float(max(np.abs(r[f"xc_Kh_{c}"]).max() for c in ("I", "alpha", "q", "z")))


def _trim_hold(duration_s: float = 30.0, gtm_data: str | os.PathLike[str] | None = None) -> SimResult:
    """Seed Table 5.1, Fig. 5.2-5.3: the healthy GTM trimmed at alpha = 3 deg, gamma = 0, held for 30 s."""
    s = setup(gtm_data)
    r = fly(duration_s)
    gam = _gamma_rad(r)
    series = {"t_s": r["t_s"], "alpha_deg": np.degrees(r["alpha_rad"]), "gamma_deg": np.degrees(gam),
              "elevator_deg": np.degrees(r["elevator_rad"]), "Vt_mps": r["Vt_mps"], "q_degps": np.degrees(r["q_radps"])}
    tr = s.trim.as_dict()
    metrics = {
        "trim_alpha_deg": tr["state"]["alpha_deg"], "trim_gamma_deg": tr["state"]["gamma_deg"],
        "trim_elevator_deg": tr["controls"]["elev_lob_deg"], "trim_tas_kt": s.trim.x[0] / 0.514444,
        "trim_altitude_ft": ALT0 / FT, "trim_throttle_frac": tr["controls"]["throttle_l_frac"],
        "trim_max_residual": s.trim.max_residual,
        "seed_table_5_1": {"alpha_deg": 3.0, "gamma_deg": 0.0, "elevator_deg": 2.66, "tas_kt": 93.0},
        "alpha_max_deviation_deg": _maxabs(series["alpha_deg"] - 3.0),
        "gamma_max_abs_deg": _maxabs(series["gamma_deg"]),
        "elevator_max_deviation_deg": _maxabs(series["elevator_deg"] - series["elevator_deg"][0]),
        "riccati_fallbacks": int(r["fallbacks"][-1]),
        **_actuator_metrics(r),
    }
    figs = [{"file": "alpha.png", "title": "GTM trim hold: angle of attack (seed Fig. 5.2)", "y": ["alpha_deg"],
             "ylabel": "alpha (deg)"},
            {"file": "gamma.png", "title": "GTM trim hold: flight-path angle (seed Fig. 5.3)", "y": ["gamma_deg"],
             "ylabel": "gamma (deg)"}]
    return SimResult(series, metrics, figs)


def _stabilize(duration_s: float = 30.0, damage: str = "case=6@10",
               gtm_data: str | os.PathLike[str] | None = None) -> SimResult:
    """Seed Fig. 5.4-5.6: damage case 6 (left stabilizer and elevator gone) at 10 s, SDRE vs SDRE+MRAC. Claim: both
    hold alpha within 0.5 deg of trim from 10 s after the damage on."""
    setup(gtm_data)
    base = fly(duration_s, damage=damage)
    adap = fly(duration_s, damage=damage, gamma=GAMMA, sigma=SIGMA)
    t = base["t_s"]
    t_d = min(Damage.parse(damage).onset_times or [0.0])
    series = {"t_s": t}
    for lab, r in (("sdre", base), ("mrac", adap)):
        series[f"alpha_{lab}_deg"] = np.degrees(r["alpha_rad"])
        series[f"q_{lab}_degps"] = np.degrees(r["q_radps"])
        series[f"elevator_{lab}_deg"] = np.degrees(r["elevator_rad"])
    a0 = ALPHA0 / DEG
    after = t >= t_d + 10.0
    metrics: dict = {"damage": damage, "claim_window_start_s": t_d + 10.0}
    for lab, r in (("sdre", base), ("mrac", adap)):
        ea = series[f"alpha_{lab}_deg"] - a0
        metrics[f"{lab}_alpha_max_dev_after_damage_deg"] = _maxabs(ea[t >= t_d])
        metrics[f"{lab}_alpha_max_dev_from_10s_after_deg"] = _maxabs(ea[after])
        metrics[f"{lab}_alpha_final_dev_deg"] = float(ea[-1])
        metrics[f"{lab}_elevator_final_deg"] = float(series[f"elevator_{lab}_deg"][-1])
        metrics[f"{lab}_q_max_degps"] = _maxabs(series[f"q_{lab}_degps"])
        metrics[f"{lab}_riccati_fallbacks"] = int(r["fallbacks"][-1])
    # the elevator's ringing after the damage: content above 1 Hz (faster than the loops' own modes) over 6 s
    from ftgc_codegen.scenarios.flight_metrics import ringing

    w6 = (t >= t_d) & (t < t_d + 6.0)
    for lab, r in (("sdre", base), ("mrac", adap)):
        rg = ringing(t, series[f"elevator_{lab}_deg"], 1.0, w6)
        metrics[f"{lab}_elevator_ringing_rms_deg"] = rg["rms"]
        metrics[f"{lab}_elevator_ringing_peak_deg"] = rg["peak"]
        metrics[f"{lab}_elevator_ringing_hz"] = rg["hz"]
        metrics.update(_actuator_metrics(r, f"{lab}_"))
    metrics["mrac_gain_max_abs"] = _kh_max(adap)
    metrics["mrac_lyap_residual_max"] = float(adap["ctrl_lyap_residual"].max())
    metrics["claim_both_within_0p5deg"] = bool(metrics["sdre_alpha_max_dev_from_10s_after_deg"] <= 0.5
                                               and metrics["mrac_alpha_max_dev_from_10s_after_deg"] <= 0.5)
    metrics["gamma_diag"] = list(GAMMA)
    metrics["sigma"] = SIGMA
    figs = [{"file": "alpha.png", "title": "GTM case 6 at 10 s: angle of attack (seed Fig. 5.4)",
             "y": ["alpha_sdre_deg", "alpha_mrac_deg"], "ylabel": "alpha (deg)"},
            {"file": "q.png", "title": "GTM case 6 at 10 s: pitch rate (seed Fig. 5.5)",
             "y": ["q_sdre_degps", "q_mrac_degps"], "ylabel": "q (deg/s)"},
            {"file": "elevator.png", "title": "GTM case 6 at 10 s: elevator (seed Fig. 5.6)",
             "y": ["elevator_sdre_deg", "elevator_mrac_deg"], "ylabel": "elevator (deg)"}]
    return SimResult(series, metrics, figs)


DOUBLET = dict(t0=5.0, amp_deg=2.0, width=5.0)


def alpha_doublet(t: float, t0: float = DOUBLET["t0"], amp_deg: float = DOUBLET["amp_deg"],
                  width: float = DOUBLET["width"]) -> float:
    """alpha command [rad]: trim alpha, +amp for `width` s from t0, -amp for the next `width` s, then trim."""
    if t0 <= t < t0 + width:
        return ALPHA0 + amp_deg * DEG
    if t0 + width <= t < t0 + 2 * width:
        return ALPHA0 - amp_deg * DEG
    return ALPHA0


def _aoa_doublet(duration_s: float = 30.0, damage: str = "case=6",
                 gtm_data: str | os.PathLike[str] | None = None) -> SimResult:
    """Seed Fig. 5.7-5.11: damage case 6 from t = 0, an alpha doublet from 5 s; the undamaged reference response
    (the healthy GTM flown by the SDRE), the damaged GTM by the SDRE and by SDRE+MRAC. Claim: SDRE+MRAC's alpha error
    RMS against the reference response is lower than the SDRE's."""
    setup(gtm_data)
    perfect = fly(duration_s, alpha_doublet)
    base = fly(duration_s, alpha_doublet, damage=damage)
    adap = fly(duration_s, alpha_doublet, damage=damage, gamma=GAMMA, sigma=SIGMA)
    t = base["t_s"]
    series = {"t_s": t, "alpha_cmd_deg": np.degrees(base["alpha_cmd_rad"]),
              "alpha_ref_deg": np.degrees(perfect["alpha_rad"]),
              "alpha_refmodel_deg": np.degrees(adap["ctrl_alpha_ref"]),
              "alpha_sdre_deg": np.degrees(base["alpha_rad"]), "alpha_mrac_deg": np.degrees(adap["alpha_rad"]),
              "elevator_ref_deg": np.degrees(perfect["elevator_rad"]),
              "elevator_sdre_deg": np.degrees(base["elevator_rad"]),
              "elevator_mrac_deg": np.degrees(adap["elevator_rad"]),
              "elevator_mrac_ad_deg": np.degrees(adap["ctrl_de_ad"]),
              **{f"Kh_{c}": adap[f"xc_Kh_{c}"] for c in ("I", "alpha", "q", "z")}}
    win = t >= DOUBLET["t0"]
    metrics: dict = {"damage": damage, "doublet": DOUBLET, "gamma_diag": list(GAMMA), "sigma": SIGMA}
    for lab in ("sdre", "mrac"):
        e = series[f"alpha_{lab}_deg"] - series["alpha_ref_deg"]
        em = series[f"alpha_{lab}_deg"] - series["alpha_refmodel_deg"]
        ec = series[f"alpha_{lab}_deg"] - series["alpha_cmd_deg"]
        metrics[f"{lab}_alpha_rms_vs_reference_deg"] = _rms(e[win])
        metrics[f"{lab}_alpha_max_vs_reference_deg"] = _maxabs(e[win])
        metrics[f"{lab}_alpha_rms_vs_reference_model_deg"] = _rms(em[win])
        metrics[f"{lab}_alpha_rms_vs_command_deg"] = _rms(ec[win])
        metrics[f"{lab}_elevator_max_abs_deg"] = _maxabs(series[f"elevator_{lab}_deg"])
    for lab, r in (("reference", perfect), ("sdre", base), ("mrac", adap)):
        metrics.update(_actuator_metrics(r, f"{lab}_"))
    metrics["reference_alpha_rms_vs_command_deg"] = _rms((series["alpha_ref_deg"] - series["alpha_cmd_deg"])[win])
    metrics["rms_ratio_mrac_over_sdre"] = (metrics["mrac_alpha_rms_vs_reference_deg"]
                                           / metrics["sdre_alpha_rms_vs_reference_deg"])
    metrics["rms_ratio_mrac_over_sdre_vs_reference_model"] = (metrics["mrac_alpha_rms_vs_reference_model_deg"]
                                                              / metrics["sdre_alpha_rms_vs_reference_model_deg"])
    metrics["claim_mrac_lower_rms"] = bool(metrics["rms_ratio_mrac_over_sdre"] < 1.0)
    metrics["mrac_gain_max_abs"] = _kh_max(adap)
    metrics["mrac_lyap_residual_max"] = float(adap["ctrl_lyap_residual"].max())
    metrics["riccati_fallbacks"] = int(perfect["fallbacks"][-1] + base["fallbacks"][-1] + adap["fallbacks"][-1])
    figs = [{"file": "alpha_sdre.png", "title": "GTM case 6: alpha, SDRE vs undamaged reference (seed Fig. 5.7)",
             "y": ["alpha_cmd_deg", "alpha_ref_deg", "alpha_sdre_deg"], "ylabel": "alpha (deg)"},
            {"file": "elevator_sdre.png", "title": "GTM case 6: elevator, SDRE (seed Fig. 5.8-5.9)",
             "y": ["elevator_ref_deg", "elevator_sdre_deg"], "ylabel": "elevator (deg)"},
            {"file": "alpha.png", "title": "GTM case 6: alpha, reference vs SDRE vs SDRE+MRAC (seed Fig. 5.10)",
             "y": ["alpha_cmd_deg", "alpha_ref_deg", "alpha_sdre_deg", "alpha_mrac_deg"], "ylabel": "alpha (deg)"},
            {"file": "elevator.png", "title": "GTM case 6: elevator (seed Fig. 5.11)",
             "y": ["elevator_ref_deg", "elevator_sdre_deg", "elevator_mrac_deg"], "ylabel": "elevator (deg)"},
            {"file": "adaptive_gains.png", "title": "GTM case 6: adaptive gains K_hat (eq. 5.45)",
             "y": ["Kh_I", "Kh_alpha", "Kh_q", "Kh_z"], "ylabel": "K_hat (-)"}]
    return SimResult(series, metrics, figs)


register(Scenario("gtm-trim", "GTM trimmed at alpha = 3 deg, gamma = 0 (Table 5.1), 30 s hold", _trim_hold, 30.0,
                  "Table 5.1, Fig. 5.2-5.3", accepts=("gtm_data",)))
register(Scenario("gtm-stabilize", "GTM damage case 6 at 10 s, SDRE vs SDRE+MRAC", _stabilize, 30.0,
                  "Fig. 5.4-5.6", accepts=("damage", "gtm_data")))
register(Scenario("gtm-aoa-doublet", "GTM damage case 6 from t = 0, alpha doublet: reference vs SDRE vs SDRE+MRAC",
                  _aoa_doublet, 30.0, "Fig. 5.7-5.11", accepts=("damage", "gtm_data")))
