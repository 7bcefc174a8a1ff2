"""JSBSim's B747 (pip ``jsbsim``, its shipped ``aircraft/B747/B747.xml``) as a plant for the generated B747 controller.

The mapping (docs/plants.md has it as a table, with what differs from the project's own plant):

- state: the 12 ftgc states from JSBSim's properties: Vt = velocities/vt-fps, alpha = aero/alpha-rad, beta =
  aero/beta-rad (air-relative, as ftgc's Vt, alpha, beta are relative to the air mass), phi/theta/psi =
  attitude/*-rad (Euler angles to the local NED frame; psi unwrapped to be continuous), p/q/r =
  velocities/*-rad_sec (body rates), xe/ye = arc lengths north/east of the origin (latitude 0, longitude 0) along
  the WGS84 sea-level ellipsoid (meridian radius a(1-e^2), prime-vertical radius a), h = position/h-sl-meters.
  Feet, slugs and lbf are converted to SI at this boundary only.
- earth: JSBSim's WGS84 ellipsoid with J2 gravity, its rotation set to zero (a <planet> element in the loaded
  copy), so neither Coriolis nor the earth's rate appears, as on ftgc's flat non-rotating earth.
- surfaces: each command goes through JSBSim's own flight-control system: fcs/elevator-cmd-norm,
  fcs/aileron-cmd-norm, fcs/rudder-cmd-norm, each normalised to the stops of its ``aerosurface_scale`` (read from
  the XML: elevator -0.35 .. +0.175 rad, aileron and rudder +-0.35 rad; zero-centred, so a negative command is
  divided by the lower stop and a positive one by the upper). Signs agree with ftgc's (elevator trailing edge down
  +, nose-down moment; aileron + rolls right; rudder + yaws left): tests/plants check each surface's moment.
  JSBSim's FCS has no actuator for the surfaces, so the own plant's rate limits (models/b747/data.json) are applied
  here before the command is sent; positions are limited at JSBSim's stops (narrower than ftgc's on the elevator,
  +10 deg trailing edge down instead of +17).
- JSBSim's trim norms (fcs/pitch/roll/yaw-trim-cmd-norm) are held at 0: JSBSim's trim sets pitch-trim, which is
  read back as the elevator position, and from then on the controller commands the whole deflection (its
  ``elevator_trim`` input is JSBSim's trim elevator).
- the yaw damper (``Yaw Damper *`` components, r feedback into ``Rudder Sum``) is disabled: the loaded copy of the
  XML removes its input to ``Rudder Sum``. Kept, it would add a rate feedback the controller neither designs with
  nor sees in ``rudder_applied``.
- throttle: the controller's throttle is a fraction of ftgc's engine law T = throttle T_SL (rho/rho0)^0.75 per
  engine (models/b747/aircraft.py); the thrust it asks for is turned into JSBSim's fcs/throttle-cmd-norm through
  the thrust map measured from JSBSim (ftgc_codegen.plants.thrust_map), at the current altitude and Mach.
  ``applied`` reports the thrust the engines give (after JSBSim's spool dynamics) in the same fraction.
- configuration: flaps [deg] -> fcs/flap-cmd-norm = flaps / 30 (the B747's kinematic travels 0-15-30 deg; 747
  detents are flap degrees on both sides), gear -> gear/gear-cmd-norm, speedbrake -> fcs/speedbrake-cmd-norm;
  JSBSim moves them at its own rates.
- damage: effectiveness Lambda scales the surface's command before JSBSim (the surface deflects Lambda delta: the
  moment, and every other term in the surface position, scale by Lambda; ftgc scales the derivative; the elevator's
  two Lambdas combine with the model's inboard share); ``applied`` divides by Lambda, so the controller sees the
  actuator position as on the own plant. Stuck surfaces: ftgc_codegen.aircraft.damage at JSBSim's stops. Thrust
  factors and the aero scale: external forces and moments in the loaded copy (the engine's thrust times
  (k - 1) at the engine along body x; the aero forces and moments times (k_aero - 1) at the CG).
- ground: the terrain is put the main gear's depth below the CG (4.9 m) below h = 0, so the main wheels touch where
  ftgc's touchdown (h = 0, gear not modelled) is.
- time: JSBSim runs at the controller's period with an integer number of sub-steps of at most 1/120 s.
"""

from __future__ import annotations

import atexit
import math
import shutil
import tempfile
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ..aircraft.base import STATE_NAMES, InputSpec
from ..closed_loop import NonFiniteState
from ..errors import FtgcError

FT = 0.3048  # m
IN = 0.0254  # m
LBF = 4.4482216152605  # N
MODEL = "B747"
WGS84_A = 6378137.0  # m
WGS84_E2 = 6.69437999014e-3
R_NORTH = WGS84_A * (1.0 - WGS84_E2)  # meridian radius of curvature at latitude 0 (sea level)
R_EAST = WGS84_A  # prime-vertical radius at latitude 0
MAX_DT = 1.0 / 120.0  # JSBSim's default rate; sub-steps are never longer
SURFACE_COMPONENTS = {"elevator": "Elevator Control", "aileron": "Left Aileron Control", "rudder": "Rudder Control"}
SURFACE_COMMANDS = {"elevator": "fcs/elevator-cmd-norm", "aileron": "fcs/aileron-cmd-norm",
                    "rudder": "fcs/rudder-cmd-norm"}
SURFACE_POSITIONS = {"elevator": "fcs/elevator-pos-rad", "aileron": "fcs/left-aileron-pos-rad",
                     "rudder": "fcs/rudder-pos-rad"}


class JSBSimError(FtgcError):
    """JSBSim is missing, its B747 is not the one this mapping was written for, or a JSBSim call failed."""


def _jsbsim():
    try:
        import jsbsim
    except ImportError as exc:  # a core dependency; say so in one line if the environment lacks it
        raise JSBSimError(f"the JSBSim plant needs the 'jsbsim' package (pip install jsbsim): {exc}") from None
    jsbsim.FGJSBBase().debug_lvl = 0  # no start-up banner on stdout (the CLI's --json output is parsed)
    return jsbsim


# ------------------------------------------------------------------------------------------------ the model files
@dataclass(frozen=True)
class ModelFacts:
    """What the mapping reads from B747.xml: stops, flap travel, engine positions, gear depth, mass."""

    stops: dict[str, tuple[float, float]]  # surface -> (lower, upper) [rad], aerosurface_scale range
    domains: dict[str, tuple[float, float]]  # surface -> normalised command domain (default -1 .. 1)
    flap_max_deg: float
    engines: tuple[tuple[float, float, float], ...]  # thruster locations, structural frame [in]
    gear_depth_m: float  # main-gear contact below the empty CG
    source: Path


def _find(root: ET.Element, tag: str, name: str) -> ET.Element:
    for el in root.iter(tag):
        if el.get("name") == name:
            return el
    raise JSBSimError(f"JSBSim's {MODEL}.xml has no <{tag} name='{name}'>; the mapping in "
                      "ftgc_codegen/plants/jsbsim.py was written for JSBSim 1.3's B747 and must be revised")


def _num(el: ET.Element | None, what: str) -> float:
    if el is None or el.text is None:
        raise JSBSimError(f"JSBSim's {MODEL}.xml: {what} missing")
    return float(el.text)


def read_facts(root: ET.Element, source: Path) -> ModelFacts:
    stops, domains = {}, {}
    for s, comp in SURFACE_COMPONENTS.items():
        el = _find(root, "aerosurface_scale", comp)
        rng = el.find("range")
        stops[s] = (_num(rng.find("min") if rng is not None else None, f"{comp} range min"),
                    _num(rng.find("max") if rng is not None else None, f"{comp} range max"))
        dom = el.find("domain")
        domains[s] = (-1.0, 1.0) if dom is None else (_num(dom.find("min"), "domain"), _num(dom.find("max"), "domain"))
    flaps = _find(root, "kinematic", "Flaps Control")
    flap_max = max(_num(s.find("position"), "flap setting") for s in flaps.iter("setting"))
    engines = []
    for th in root.iter("thruster"):
        loc = th.find("location")
        if loc is None or loc.get("unit", "IN") != "IN":
            raise JSBSimError(f"JSBSim's {MODEL}.xml: a thruster location is not in inches")
        ori = th.find("orient")
        if ori is not None and any(abs(_num(ori.find(a), "orient")) > 0 for a in ("roll", "pitch", "yaw")):
            raise JSBSimError(f"JSBSim's {MODEL}.xml: a thruster is not along body x (the thrust-loss force "
                              "assumes it)")
        engines.append(tuple(_num(loc.find(a), "thruster location") for a in ("x", "y", "z")))
    cg = root.find("mass_balance/location")
    z_cg = _num(cg.find("z") if cg is not None else None, "CG z")
    mains = [c for c in root.iter("contact") if c.get("name", "").endswith("MLG")]
    z_main = min(_num(c.find("location/z"), "gear z") for c in mains)
    return ModelFacts(stops, domains, flap_max, tuple(engines), (z_cg - z_main) * IN, source)


def _external_reactions(facts: ModelFacts) -> ET.Element:
    """Forces and moments that emulate thrust factors and the aero scale (module docstring, damage)."""
    ext = ET.Element("external_reactions")
    for i in range(len(facts.engines)):
        ET.SubElement(ext, "property").text = f"ftgc/thrust-loss-{i + 1}"
    ET.SubElement(ext, "property").text = "ftgc/aero-scale-minus-1"
    for i, (x, y, z) in enumerate(facts.engines):
        f = ET.SubElement(ext, "force", name=f"ftgc-thrust-loss-{i + 1}", frame="BODY", unit="LBS")
        prod = ET.SubElement(ET.SubElement(f, "function"), "product")
        ET.SubElement(prod, "property").text = f"propulsion/engine[{i}]/thrust-lbs"
        ET.SubElement(prod, "property").text = f"ftgc/thrust-loss-{i + 1}"
        loc = ET.SubElement(f, "location", unit="IN")
        for a, v in zip("xyz", (x, y, z)):
            ET.SubElement(loc, a).text = repr(v)
        d = ET.SubElement(f, "direction")
        for a, v in zip("xyz", (-1, 0, 0)):
            ET.SubElement(d, a).text = str(v)
    axes = (("x", "forces/fbx-aero-lbs"), ("y", "forces/fby-aero-lbs"), ("z", "forces/fbz-aero-lbs"))
    for k, (ax, prop) in enumerate(axes):
        f = ET.SubElement(ext, "force", name=f"ftgc-aero-{ax}", frame="BODY", unit="LBS")
        prod = ET.SubElement(ET.SubElement(f, "function"), "product")
        ET.SubElement(prod, "property").text = prop
        ET.SubElement(prod, "property").text = "ftgc/aero-scale-minus-1"
        loc = ET.SubElement(f, "location", unit="IN")  # moved to the CG once the model is loaded
        for a in "xyz":
            ET.SubElement(loc, a).text = "0"
        d = ET.SubElement(f, "direction")
        for j, a in enumerate("xyz"):
            ET.SubElement(d, a).text = "1" if j == k else "0"
    for k, (ax, prop) in enumerate((("l", "moments/l-aero-lbsft"), ("m", "moments/m-aero-lbsft"),
                                    ("n", "moments/n-aero-lbsft"))):
        m = ET.SubElement(ext, "moment", name=f"ftgc-aero-{ax}", frame="BODY", unit="LBSFT")
        prod = ET.SubElement(ET.SubElement(m, "function"), "product")
        ET.SubElement(prod, "property").text = prop
        ET.SubElement(prod, "property").text = "ftgc/aero-scale-minus-1"
        d = ET.SubElement(m, "direction")
        for j, a in enumerate("xyz"):
            ET.SubElement(d, a).text = "1" if j == k else "0"
    return ext


_PREPARED: dict[str, Any] = {}


def prepared_model() -> tuple[Path, ModelFacts]:
    """The aircraft folder holding the loaded copy of JSBSim's B747.xml and the facts read from the original.

    The copy differs from the shipped file only by: the yaw damper's input to 'Rudder Sum' removed, a non-rotating
    <planet>, the trim's alpha range (<alphalimits>) and the external reactions of the damage emulation (all zero
    when healthy). Written once per process
    into a temporary folder (removed at exit)."""
    if "dir" in _PREPARED:
        return _PREPARED["dir"], _PREPARED["facts"]
    jsbsim = _jsbsim()
    src = Path(jsbsim.get_default_root_dir()) / "aircraft" / MODEL / f"{MODEL}.xml"
    try:
        tree = ET.parse(src)
    except (OSError, ET.ParseError) as exc:
        raise JSBSimError(f"cannot read JSBSim's {src}: {exc}") from None
    root = tree.getroot()
    facts = read_facts(root, src)
    rudder_sum = _find(root, "summer", "Rudder Sum")
    damper = [i for i in rudder_sum.findall("input") if (i.text or "").strip() == "fcs/yaw-damper-final"]
    if len(damper) != 1:
        raise JSBSimError(f"JSBSim's {MODEL}.xml: 'Rudder Sum' has no yaw-damper input to disable")
    rudder_sum.remove(damper[0])
    if root.find("planet") is not None or root.find("external_reactions") is not None:
        raise JSBSimError(f"JSBSim's {MODEL}.xml already has a <planet> or <external_reactions>; revise the mapping")
    # JSBSim's trim searches alpha in -5 .. 20 deg unless <alphalimits> say otherwise; this B747's flap lift (dCL
    # 0.05 per deg) needs alpha below -5 deg at flaps 20 on the landing's speed schedule, so the range is opened to
    # the lift table's lower end (-0.2 rad) and JSBSim's own upper limit (20 deg); nothing else reads them here
    aero = root.find("aerodynamics")
    if aero is None or aero.find("alphalimits") is not None:
        raise JSBSimError(f"JSBSim's {MODEL}.xml: no <aerodynamics>, or it already has <alphalimits>")
    lim = ET.Element("alphalimits", unit="RAD")
    ET.SubElement(lim, "min").text = "-0.2"
    ET.SubElement(lim, "max").text = repr(math.radians(20.0))
    aero.insert(0, lim)
    planet = ET.Element("planet", name="WGS84 earth, not rotating")
    ET.SubElement(planet, "rotation_rate", unit="RAD/SEC").text = "0.0"
    at = list(root).index(root.find("propulsion"))
    root.insert(at, _external_reactions(facts))
    root.insert(at, planet)
    tmp = Path(tempfile.mkdtemp(prefix="ftgc-jsbsim-"))
    atexit.register(shutil.rmtree, tmp, True)
    (tmp / MODEL).mkdir()
    tree.write(tmp / MODEL / f"{MODEL}.xml")
    _PREPARED.update(dir=tmp, facts=facts)
    return tmp, facts


def load_fdm(dt: float = MAX_DT) -> tuple[Any, ModelFacts]:
    """A new FGFDMExec with the prepared B747 loaded, quiet, engines' fuel frozen (ftgc's mass is constant)."""
    jsbsim = _jsbsim()
    folder, facts = prepared_model()
    fdm = jsbsim.FGFDMExec(jsbsim.get_default_root_dir())
    fdm.set_debug_level(0)
    fdm.set_aircraft_path(str(folder))
    try:
        ok = fdm.load_model(MODEL)
    except Exception as exc:  # JSBSim raises its own types (BaseException subclasses in some versions)
        raise JSBSimError(f"JSBSim could not load {MODEL}: {exc}") from None
    if not ok:
        raise JSBSimError(f"JSBSim could not load {MODEL}")
    fdm.set_dt(dt)
    fdm["propulsion/fuel_freeze"] = 1
    for i in range(len(facts.engines)):
        fdm[f"ftgc/thrust-loss-{i + 1}"] = 0.0
    fdm["ftgc/aero-scale-minus-1"] = 0.0
    # a first IC computes the mass balance; the aero-scale forces then go to the CG (fuel frozen: it stays), so
    # they add no moment of their own
    write_state(fdm, np.array([100.0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 1000.0]), np.zeros(3), -facts.gear_depth_m)
    for ax in "xyz":
        for c in "xyz":
            fdm[f"external_reactions/ftgc-aero-{ax}/location-{c}-in"] = fdm[f"inertia/cg-{c}-in"]
    return fdm, facts


# ------------------------------------------------------------------------------------------------ the mapping
def surface_norm(delta: float, stops: tuple[float, float], domain: tuple[float, float] = (-1.0, 1.0)) -> float:
    """JSBSim's normalised command that puts a zero-centred aerosurface_scale at ``delta`` [rad] (clipped)."""
    lo, hi = stops
    d = min(max(float(delta), lo), hi)
    return d / hi * domain[1] if d > 0 else (d / lo * domain[0] if d < 0 else 0.0)


def position_to_latlon(xe: float, ye: float) -> tuple[float, float]:
    """(geodetic latitude, longitude) [rad] of a point xe north, ye east of the origin (arc lengths at sea level)."""
    return xe / R_NORTH, ye / R_EAST


def latlon_to_position(lat: float, lon: float) -> tuple[float, float]:
    return lat * R_NORTH, lon * R_EAST


def _wrap(a: float) -> float:
    return (a + math.pi) % (2 * math.pi) - math.pi


def write_state(fdm: Any, x: np.ndarray, wind_ned: np.ndarray, terrain_m: float) -> None:
    """Put JSBSim at ftgc state x (air-relative Vt, alpha, beta in the wind ``wind_ned`` [m/s]) and run its IC.

    Engines, FCS components and the sim time keep their state (run_ic re-initialises the rigid body only)."""
    Vt, al, be, ph, th, ps, p, q, r, xe, ye, h = (float(v) for v in x)
    lat, lon = position_to_latlon(xe, ye)
    fdm["ic/terrain-elevation-ft"] = terrain_m / FT
    fdm["ic/lat-geod-rad"] = lat
    fdm["ic/long-gc-rad"] = lon
    fdm["ic/h-sl-ft"] = h / FT
    fdm["ic/phi-rad"] = ph
    fdm["ic/theta-rad"] = th
    fdm["ic/psi-true-rad"] = ps % (2 * math.pi)
    # body velocity over the ground = air-relative velocity (eq. A.1) + the wind in body axes
    cf, sf, ct, st, cp, sp = math.cos(ph), math.sin(ph), math.cos(th), math.sin(th), math.cos(ps), math.sin(ps)
    C = np.array([[ct * cp, sf * st * cp - cf * sp, cf * st * cp + sf * sp],
                  [ct * sp, sf * st * sp + cf * cp, cf * st * sp - sf * cp],
                  [-st, sf * ct, cf * ct]])  # body -> NED (rigid_body.body_to_ned)
    uvw = np.array([Vt * math.cos(al) * math.cos(be), Vt * math.sin(be), Vt * math.sin(al) * math.cos(be)])
    uvw = uvw + C.T @ np.asarray(wind_ned, float)
    fdm["ic/u-fps"], fdm["ic/v-fps"], fdm["ic/w-fps"] = (float(v) / FT for v in uvw)
    fdm["ic/p-rad_sec"], fdm["ic/q-rad_sec"], fdm["ic/r-rad_sec"] = p, q, r
    if not fdm.run_ic():
        raise JSBSimError("JSBSim's run_ic failed")
    # run_ic took the IC's (zero) wind; the air mass's wind goes in now, and one frame of zero length evaluates
    # the air-relative quantities in it without moving anything
    set_wind(fdm, wind_ned)
    fdm.suspend_integration()
    fdm.run()
    fdm.resume_integration()


def set_wind(fdm: Any, wind_ned: np.ndarray) -> None:
    w = np.asarray(wind_ned, float) / FT
    fdm["atmosphere/wind-north-fps"], fdm["atmosphere/wind-east-fps"], fdm["atmosphere/wind-down-fps"] = w


def read_state(fdm: Any, psi_prev: float | None = None) -> np.ndarray:
    """The 12 ftgc states from JSBSim's properties (module docstring); psi continued from psi_prev."""
    psi = float(fdm["attitude/psi-rad"])
    if psi_prev is not None:
        psi = psi_prev + _wrap(psi - psi_prev)
    else:
        psi = _wrap(psi)
    xe, ye = latlon_to_position(float(fdm["position/lat-geod-rad"]), float(fdm["position/long-gc-rad"]))
    return np.array([fdm["velocities/vt-fps"] * FT, fdm["aero/alpha-rad"], fdm["aero/beta-rad"],
                     fdm["attitude/phi-rad"], fdm["attitude/theta-rad"], psi, fdm["velocities/p-rad_sec"],
                     fdm["velocities/q-rad_sec"], fdm["velocities/r-rad_sec"], xe, ye,
                     fdm["position/h-sl-meters"]], dtype=float)


# ------------------------------------------------------------------------------------------------ trim
@dataclass(frozen=True)
class TrimPoint:
    """JSBSim's own trim in ftgc's terms: state x (12) and inputs u (throttle fraction, surfaces [rad], config)."""

    x: np.ndarray
    u: np.ndarray
    jsbsim_throttle: float
    thrust_per_engine_N: float


_TRIMMER: dict[str, Any] = {}


def engine_law(aircraft: Any, h: float) -> float:
    """ftgc's full-throttle thrust per engine at altitude h: T_SL (rho/rho0)^n (models/b747/aircraft.py)."""
    from ..aircraft.atmosphere import isa

    return float(aircraft.T_sl * (isa(h)[2] / 1.225) ** aircraft.lapse)


def _b747() -> Any:
    if "ac" not in _TRIMMER:
        from ..registry import load_aircraft

        _TRIMMER["ac"] = load_aircraft("b747")
    return _TRIMMER["ac"]


def jsbsim_trim(h: float, V: float, gamma: float = 0.0, flaps: float = 0.0, gear: float = 0.0,
                speedbrake: float = 0.0, aircraft: Any = None) -> TrimPoint:
    """Trim JSBSim's B747 with JSBSim's own full trim (simulation/do_simple_trim = 1) at altitude h [m], true
    airspeed V [m/s], flight-path angle gamma [rad], heading north, wings level, in the given configuration."""
    ac = aircraft if aircraft is not None else _b747()
    if "fdm" not in _TRIMMER:
        _TRIMMER["fdm"] = load_fdm()
    fdm, facts = _TRIMMER["fdm"]
    for n in ("pitch", "roll", "yaw"):
        fdm[f"fcs/{n}-trim-cmd-norm"] = 0.0
    for n in SURFACE_COMMANDS.values():
        fdm[n] = 0.0
    fdm["fcs/flap-cmd-norm"] = flaps / facts.flap_max_deg
    fdm["gear/gear-cmd-norm"] = gear
    fdm["fcs/speedbrake-cmd-norm"] = speedbrake
    x0 = np.array([V, 0.0, 0, 0, gamma, 0, 0, 0, 0, 0, 0, h])
    write_state(fdm, x0, np.zeros(3), -facts.gear_depth_m)
    fdm["ic/gamma-rad"] = gamma
    fdm["ic/vt-fps"] = V / FT
    fdm.run_ic()
    fdm["propulsion/set-running"] = -1
    try:
        fdm["simulation/do_simple_trim"] = 1
    except Exception as exc:  # jsbsim.TrimFailureError and friends
        raise FtgcError(f"JSBSim's trim failed at h = {h:g} m, V = {V:g} m/s, gamma = {math.degrees(gamma):.2f} deg, "
                        f"flaps {flaps:g}: {str(exc).strip().splitlines()[0] if str(exc).strip() else exc}") from None
    x = read_state(fdm)
    x[9:11] = 0.0
    thrust = float(np.mean([fdm[f"propulsion/engine[{i}]/thrust-lbs"] for i in range(len(facts.engines))])) * LBF
    u = np.array([thrust / engine_law(ac, h), fdm[SURFACE_POSITIONS["elevator"]], fdm[SURFACE_POSITIONS["aileron"]],
                  fdm[SURFACE_POSITIONS["rudder"]], fdm["fcs/flap-pos-deg"], fdm["gear/gear-pos-norm"],
                  fdm["fcs/speedbrake-pos-norm"]], dtype=float)
    return TrimPoint(x, u, float(fdm["fcs/throttle-cmd-norm"]), thrust)


# ------------------------------------------------------------------------------------------------ the plant
class _Limits:
    """The B747's damage keywords with JSBSim's stops (stuck:min / stuck:max / stuck:POS clip there)."""

    def __init__(self, aircraft: Any, inputs: tuple[InputSpec, ...]) -> None:
        self.inputs = inputs
        self.input_names = aircraft.input_names
        self.name = aircraft.name


class JSBSimPlant:
    """JSBSim's B747 behind the Plant protocol of ftgc_codegen.closed_loop (state_names, input_names, reset, step,
    applied, wind_ned); the factory of ``ftgc-gen sim NAME --plant jsbsim``. See the module docstring."""

    name = "jsbsim"

    def __init__(self, damage: str = "", aircraft: Any = None, environment: Any = None) -> None:
        from ..aircraft.damage import Damage
        from .thrust_table import ThrustMap

        self.aircraft = aircraft if aircraft is not None else _b747()
        ac = self.aircraft
        self.fdm, self.facts = load_fdm()
        self.thrust_map = ThrustMap.load()
        self.state_names = list(STATE_NAMES)
        self.input_names = list(ac.input_names)
        spec = {s.name: s for s in ac.inputs}
        st = self.facts.stops
        # the actuators flown: JSBSim's stops, the own plant's surface rates (JSBSim's FCS has no actuator)
        self.inputs = (
            InputSpec("throttle", "-", 0.0, 1.0, None),
            *(InputSpec(n, "rad", st[n][0], st[n][1], spec[n].rate) for n in ("elevator", "aileron", "rudder")),
            InputSpec("flaps", "deg", 0.0, self.facts.flap_max_deg, None),
            InputSpec("gear", "-", 0.0, 1.0, None),
            InputSpec("speedbrake", "-", 0.0, 1.0, None),
        )
        if tuple(s.name for s in self.inputs) != tuple(self.input_names):
            raise JSBSimError(f"the B747's inputs {self.input_names} are not the ones this mapping knows")
        self._lo = np.array([s.lo for s in self.inputs])
        self._hi = np.array([s.hi for s in self.inputs])
        self._rate = np.array([np.inf if s.rate is None else s.rate for s in self.inputs])
        self._limits = _Limits(ac, self.inputs)
        self.damage = Damage.parse(damage, ac)
        self.environment = environment
        self.terrain_m = -self.facts.gear_depth_m
        self._onsets = sorted(set(self.damage.onset_times))
        self._p_cache: dict[int, np.ndarray] = {}
        self._n_engines = len(self.facts.engines)
        self._x = np.zeros(12)
        self._pos = np.zeros(len(self.inputs))
        self.applied = np.zeros(len(self.inputs))
        self._wind = np.zeros(3)
        self._fresh = True
        self._dt = None
        self._n_sub = 1
        self._lam = np.ones(3)

    # the operating point (the controller's *_trim inputs and the start state), JSBSim's own trim
    trim = staticmethod(jsbsim_trim)

    @property
    def wind_ned(self) -> np.ndarray:
        return self._wind

    @property
    def x(self) -> np.ndarray:
        return self._x

    @x.setter
    def x(self, value: np.ndarray) -> None:
        """A state jump (closed_loop.fly's perturbations): JSBSim is re-initialised there, engines and FCS kept."""
        value = np.asarray(value, dtype=float)
        if np.array_equal(value, self._x):
            return
        self._x = value.copy()
        write_state(self.fdm, self._x, self._wind, self.terrain_m)

    def params(self, t: float) -> np.ndarray:
        k = int(np.searchsorted(self._onsets, t, side="right"))
        if k not in self._p_cache:
            self._p_cache[k] = np.asarray(self.damage.params(t, self.aircraft), dtype=float)
        return self._p_cache[k]

    def _effectiveness(self, p: np.ndarray) -> np.ndarray:
        """Lambda of elevator (inboard/outboard combined by the model's share), aileron, rudder."""
        share = float(self.aircraft.ei_share)
        return np.array([share * p[0] + (1 - share) * p[1], p[2], p[3]])

    def reset(self, x0: np.ndarray, u0: np.ndarray) -> None:
        self.damage.reset()
        self._p_cache.clear()
        self._x = np.array(x0, dtype=float)
        self._pos = np.clip(np.array(u0, dtype=float), self._lo, self._hi)
        self.applied = self._pos.copy()
        self._wind = np.zeros(3)
        if self.environment is not None and hasattr(self.environment, "reset"):
            self.environment.reset()
        f = self.fdm
        for n in ("pitch", "roll", "yaw"):
            f[f"fcs/{n}-trim-cmd-norm"] = 0.0
        self._command(0.0, self._pos)
        # trim status: JSBSim's kinematics (flaps, gear) and engines jump to their commands instead of travelling
        f.set_trim_status(True)
        write_state(f, self._x, self._wind, self.terrain_m)
        f["propulsion/set-running"] = -1
        f.run_ic()
        f.set_trim_status(False)
        self._fresh = True

    def _substeps(self, dt: float) -> int:
        if dt != self._dt:
            if not (np.isfinite(dt) and dt > 0):
                raise FtgcError(f"the JSBSim plant needs a step > 0 s, got {dt}")
            self._n_sub = max(1, math.ceil(dt / MAX_DT - 1e-9))
            self.fdm.set_dt(dt / self._n_sub)
            self._dt = dt
        return self._n_sub

    def _command(self, t: float, pos: np.ndarray) -> None:
        """Send actuator positions (ftgc units) to JSBSim with the damage of time t."""
        f, st, dom = self.fdm, self.facts.stops, self.facts.domains
        eff = np.asarray(self.damage.effective_u(t, pos, self._limits), dtype=float)
        p = self.params(t)
        lam = self._effectiveness(p)
        for k, s in enumerate(("elevator", "aileron", "rudder")):
            f[SURFACE_COMMANDS[s]] = surface_norm(lam[k] * eff[1 + k], st[s], dom[s])
        h, mach = float(f["position/h-sl-meters"]), float(f["velocities/mach"])
        T = eff[0] * engine_law(self.aircraft, max(h, -400.0))
        thr = self.thrust_map.throttle_for(T, h, mach)
        for i in range(self._n_engines):
            f[f"fcs/throttle-cmd-norm[{i}]"] = thr
            f[f"ftgc/thrust-loss-{i + 1}"] = 1.0 - p[4 + i]
        f["ftgc/aero-scale-minus-1"] = p[8] - 1.0
        f["fcs/flap-cmd-norm"] = eff[4] / self.facts.flap_max_deg
        f["gear/gear-cmd-norm"] = eff[5]
        f["fcs/speedbrake-cmd-norm"] = eff[6]
        self._lam = lam

    def step(self, t: float, u: np.ndarray, dt: float) -> np.ndarray:
        n = self._substeps(dt)
        u = np.asarray(u, dtype=float)
        du = np.clip(u - self._pos, -self._rate * dt, self._rate * dt)
        self._pos = np.clip(self._pos + du, self._lo, self._hi)
        if self.environment is not None:
            w, _, _ = self.environment.environment(t, self._x, dt)  # translational wind (rotational gusts: no input)
            self._wind = np.array(w, dtype=float)
        f = self.fdm
        if self._fresh:  # the start state is air-relative in the wind of t = 0
            write_state(f, self._x, self._wind, self.terrain_m)
            self._fresh = False
        else:
            set_wind(f, self._wind)
        self._command(t, self._pos)
        for _ in range(n):
            if not f.run():
                raise JSBSimError(f"JSBSim stopped at t = {t:.2f} s")
        x = read_state(f, self._x[5])
        if not np.all(np.isfinite(x)):
            raise NonFiniteState(f"JSBSim plant: non-finite state at t = {t:.2f} s; the run is stopped")
        self._x = x
        self.applied = self._read_applied()
        return self._x.copy()

    def _read_applied(self) -> np.ndarray:
        f = self.fdm
        h = float(self._x[11])
        T = np.mean([f[f"propulsion/engine[{i}]/thrust-lbs"] for i in range(self._n_engines)]) * LBF
        lam = self._lam
        return np.array([T / engine_law(self.aircraft, max(h, -400.0)),
                         f[SURFACE_POSITIONS["elevator"]] / lam[0], f[SURFACE_POSITIONS["aileron"]] / lam[1],
                         f[SURFACE_POSITIONS["rudder"]] / lam[2], f["fcs/flap-pos-deg"], f["gear/gear-pos-norm"],
                         f["fcs/speedbrake-pos-norm"]], dtype=float)
