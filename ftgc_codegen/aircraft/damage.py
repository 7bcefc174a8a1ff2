"""Composable damage with onset times; one string syntax shared by the CLI (--damage) and Python.

Syntax: comma-separated items ``KEY=VALUE[@ONSET]`` (ONSET in seconds, default 0; spaces ignored):

  elevator=0.5@5          effectiveness Lambda (0 < Lambda <= 1, seed eq. 2.47-2.48) of every elevator surface
  elevator_in=0.5         ... of one surface group (the aircraft's parameter lam_elevator_in)
  aileron=0.8@5, rudder=0.2
  rudder=stuck@3          surface stuck where it is at the onset (held at the value commanded then)
  rudder=stuck:2deg@3     stuck at a position (deg or rad suffix; a bare number is degrees)
  rudder=stuck:max@3      hard-over at the upper limit (stuck:min at the lower)
  engine1=out@10          engine 1 out (thrust factor 0); engine2=0.5 leaves half its thrust
  thrust=0.8@2            thrust factor on all engines (0..1)
  aero=1.2                scale on all aerodynamic coefficients (uncertainty, e.g. 0.8 or 1.2)
  case=6@10               GTM structural damage case (integer; the GTM model uses it)
  hyd3=out@8              hydraulic system 3 lost: every surface group loses the share of its panels that no
                          other live system drives (the aircraft's HYDRAULIC_PANELS; 'out' is the only value)
  d_lift=-0.04@8          aerodynamic increment added to a coefficient the aircraft declares as a parameter
                          named d_* (B747: d_lift, d_drag, d_roll, d_yaw = Delta CL, CD, Cl, Cn); any finite number
  rudder=runaway:max@3    runaway: from where it is at the onset the surface moves to max / min / a position
  rudder=runaway:10deg:5dps@3    (deg or rad) at a rate (dps or radps; default the actuator's rate limit), then
                          stays there; the controller's commands are ignored from the onset
  stabilizer=runaway:2deg:0.5dps@10   the same on a position parameter (B747 stabilizer [rad] off its trim
                          setting): from its healthy value at the rate given (required) to the position (required)

Engines lost by number are engine<N>=out (a separated engine: no thrust and no windmill drag; the model has no
windmill-drag or gyroscopic terms). A jam is stuck:POS (instantly) or runaway:POS:RATE (at a rate).

Factors that act on the same parameter compose by multiplication (thrust=0.8, engine1=0.5 gives engine 1 0.4);
a structural case replaces the previous one; increments (d_*) add; hydraulic losses combine (a panel is lost when
all its systems are). Refused: one keyword twice at the same onset (``rudder=0.5, rudder=0.7``: which one?), a
surface stuck or run away twice (``rudder=stuck:2deg, rudder=stuck:max``), a stuck or runaway position outside the
surface's range (write stuck:max for a hard-over), a case the aircraft does not have, and numbers written other
than plainly (``1_000``, ``inf``, ``1e400``). The damaged plant is f(x, u_eff, p(t)): ``Damage.params`` gives p(t)
(Lambda, thrust, aero, case live in the aircraft's parameter vector, so a controller built on f sees them), and
``Damage.effective_u`` turns the commanded input into the effective one (stuck surfaces). Lambda is applied in p, not in
u, because one command may drive several surfaces with separate Lambdas (B747 inboard/outboard elevators).
"""

from __future__ import annotations

import math
import re
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from ..errors import FtgcError
from .base import Aircraft

DEG = math.pi / 180.0
GENERIC_KEYWORDS = ("<surface>", "<surface>=stuck[:POS|:min|:max]", "<surface>=runaway:POS|min|max[:RATE]",
                    "engine<N>", "thrust", "aero", "case", "hyd<N>=out", "d_<coefficient>")


class DamageSpecError(FtgcError):
    """A damage string is malformed or names something the aircraft does not have."""


@dataclass(frozen=True)
class DamageItem:
    """One damage: what (key, kind), how much (value), stuck mode, onset time [s], and the token it came from."""

    key: str
    kind: str  # effectiveness | stuck | runaway | engine | thrust | aero | case | hydraulic | increment
    value: float | None
    onset: float = 0.0
    stuck_mode: str = ""  # hold | at | min | max (stuck and runaway)
    token: str = ""
    rate: float | None = None  # runaway rate [unit/s]; None: the actuator's rate limit


_NUM = r"[+-]?(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?"


def _number(text: str, token: str, what: str) -> float:
    # a plain decimal only: float() would also take '1_000', 'inf', 'nan', 'infinity' and ' 1e3 '
    if not re.fullmatch(_NUM, text.strip()):
        if re.fullmatch(r"[+-]?(inf(inity)?|nan)", text.strip()):
            raise DamageSpecError(f"{what} must be finite in damage item {token!r}")
        raise DamageSpecError(f"bad number {text!r} for {what} in damage item {token!r}")
    v = float(text)
    if not math.isfinite(v):
        raise DamageSpecError(f"{what} must be finite in damage item {token!r}")
    return v


def _parse_item(token: str) -> DamageItem:
    if "=" not in token:
        raise DamageSpecError(f"damage item {token!r} needs KEY=VALUE[@ONSET]; keywords: {', '.join(GENERIC_KEYWORDS)}")
    key, rest = token.split("=", 1)
    key = key.strip().lower()
    if not re.fullmatch(r"[a-z][a-z0-9_]*", key):
        raise DamageSpecError(f"bad damage keyword {key!r} in {token!r}; keywords: {', '.join(GENERIC_KEYWORDS)}")
    onset = 0.0
    if "@" in rest:
        rest, ot = rest.rsplit("@", 1)
        ot = ot.strip().lower().removesuffix("s")
        onset = _number(ot, token, "onset time")
        if onset < 0:
            raise DamageSpecError(f"onset time must be >= 0 s in damage item {token!r}")
    val = rest.strip().lower()
    if not val:
        raise DamageSpecError(f"damage item {token!r} has no value")
    if key == "case":
        if not re.fullmatch(r"\d{1,3}", val) or int(val) < 1:
            raise DamageSpecError(f"structural case must be a whole number >= 1 (e.g. case=6) in {token!r}")
        return DamageItem(key, "case", float(int(val)), onset, token=token)
    if key == "aero":
        v = _number(val, token, "aero scale")
        if v <= 0:
            raise DamageSpecError(f"aero scale must be > 0 in {token!r}")
        return DamageItem(key, "aero", v, onset, token=token)
    mh = re.fullmatch(r"hyd(\d+)", key)
    if mh:
        if val != "out":
            raise DamageSpecError(f"a hydraulic system is lost as hyd<N>=out; {val!r} in {token!r}")
        return DamageItem(key, "hydraulic", float(mh.group(1)), onset, token=token)
    if key.startswith("d_"):
        return DamageItem(key, "increment", _number(val, token, "coefficient increment"), onset, token=token)
    if val.startswith("runaway"):
        return _parse_runaway(key, val, onset, token)
    m = re.fullmatch(r"engine(\d+)", key)
    if m or key == "thrust":
        v = 0.0 if val == "out" else _number(val, token, "thrust factor")
        if not 0.0 <= v <= 1.0:
            raise DamageSpecError(f"thrust factor {v:g} outside 0..1 in {token!r} (use 'out' for an engine out)")
        return DamageItem(key, "engine" if m else "thrust", v, onset, token=token)
    if val.startswith("stuck"):
        pos = val[5:]
        if pos == "":
            return DamageItem(key, "stuck", None, onset, "hold", token)
        if not pos.startswith(":"):
            raise DamageSpecError(f"write stuck, stuck:POS, stuck:min or stuck:max in {token!r}")
        pos = pos[1:].strip()
        if pos in ("min", "max"):
            return DamageItem(key, "stuck", None, onset, pos, token)
        mm = re.fullmatch(rf"({_NUM})\s*(deg|rad)?", pos)
        if not mm:
            raise DamageSpecError(f"bad stuck position {pos!r} in {token!r} (e.g. stuck:2deg, stuck:0.03rad)")
        v = _number(mm.group(1), token, "stuck position") * (1.0 if mm.group(2) == "rad" else DEG)
        return DamageItem(key, "stuck", v, onset, "at", token)
    v = _number(val, token, "effectiveness")
    if not 0.0 < v <= 1.0:
        raise DamageSpecError(f"effectiveness {v:g} outside (0, 1] in damage item {token!r}")
    return DamageItem(key, "effectiveness", v, onset, token=token)


def _check_repeats(items: tuple[DamageItem, ...]) -> None:
    """One keyword twice at one onset is ambiguous, and a surface jams once: both are refused, not resolved."""
    seen: dict[tuple[str, float], DamageItem] = {}
    stuck: dict[str, DamageItem] = {}
    for it in items:
        if it.kind in ("stuck", "runaway"):
            if it.key in stuck:
                raise DamageSpecError(f"damage items {stuck[it.key].token!r} and {it.token!r} both jam {it.key}; "
                                      "a surface jams once (stuck or runaway)")
            stuck[it.key] = it
        first = seen.get((it.key, it.onset))
        if first is not None:
            raise DamageSpecError(f"damage items {first.token!r} and {it.token!r} both set {it.key} at "
                                  f"{it.onset:g} s; give each keyword once per onset time")
        seen[(it.key, it.onset)] = it


def _parse_runaway(key: str, val: str, onset: float, token: str) -> DamageItem:
    """runaway:POS[:RATE] with POS = min | max | a number with deg/rad, RATE a number with dps/radps."""
    parts = val.split(":")
    if parts[0] != "runaway" or len(parts) not in (2, 3):
        raise DamageSpecError(f"write runaway:POS or runaway:POS:RATE (e.g. runaway:max:10dps) in {token!r}")
    pos = parts[1].strip()
    value, mode = None, pos
    if pos not in ("min", "max"):
        mm = re.fullmatch(rf"({_NUM})\s*(deg|rad)?", pos)
        if not mm:
            raise DamageSpecError(f"bad runaway position {pos!r} in {token!r} (max, min, 5deg, 0.1rad)")
        value = _number(mm.group(1), token, "runaway position") * (1.0 if mm.group(2) == "rad" else DEG)
        mode = "at"
    rate = None
    if len(parts) == 3:
        mr = re.fullmatch(rf"({_NUM})\s*(dps|radps)?", parts[2].strip())
        if not mr:
            raise DamageSpecError(f"bad runaway rate {parts[2]!r} in {token!r} (e.g. 10dps, 0.2radps)")
        rate = _number(mr.group(1), token, "runaway rate") * (1.0 if mr.group(2) == "radps" else DEG)
        if not (math.isfinite(rate) and rate > 0):
            raise DamageSpecError(f"runaway rate must be > 0 in {token!r}")
    return DamageItem(key, "runaway", value, onset, mode, token, rate)


def allowed_keywords(aircraft: Aircraft) -> list[str]:
    """The damage keywords an aircraft accepts (from its input and parameter names)."""
    kws: set[str] = set()
    for n in aircraft.param_names:
        if n.startswith("lam_"):
            parts = n[4:].split("_")
            kws.update("_".join(parts[: i + 1]) for i in range(len(parts)))
        m = re.fullmatch(r"k_thrust_(\d+)", n)
        if m:
            kws.update({f"engine{m.group(1)}", "thrust"})
        if n == "k_thrust":
            kws.add("thrust")
        if n == "k_aero":
            kws.add("aero")
        if n == "case":
            kws.add("case")
        if n.startswith("d_"):
            kws.add(n)
    kws.update(f"hyd{k}" for k in _hydraulic_systems(aircraft))
    kws.update(i.name for i in aircraft.inputs if i.unit == "rad")
    kws.update(_position_params(aircraft))
    return sorted(kws)


def _hydraulic_systems(aircraft: Aircraft) -> set[int]:
    panels = getattr(aircraft, "HYDRAULIC_PANELS", {})
    return {k for group in panels.values() for panel in group for k in panel}


def _position_params(aircraft: Aircraft) -> list[str]:
    """Parameters that are a surface position [rad] a runaway can drive (B747: stabilizer)."""
    return [n for n in getattr(aircraft, "PLANT_ONLY_PARAMS", ()) if n == "stabilizer"]


def _ramp(start: float, target: float, rate: float, dt: float) -> float:
    """From start towards target at rate, dt after the onset; there after |target - start| / rate."""
    if dt <= 0.0:
        return start
    step = rate * dt
    return target if abs(target - start) <= step else start + math.copysign(step, target - start)


@dataclass
class Damage:
    """A set of damage items; stateless except for the latch of 'stuck where it is' surfaces (``reset`` clears)."""

    items: tuple[DamageItem, ...] = ()
    _held: dict[str, float] = field(default_factory=dict, repr=False)

    @classmethod
    def parse(cls, text: str | None, aircraft: Aircraft | None = None) -> Damage:
        """Parse the damage string; with an aircraft, also check every keyword against it."""
        if text is not None and not isinstance(text, str):
            raise DamageSpecError(f"a damage string is text, e.g. 'elevator=0.5@5', got {type(text).__name__}")
        if len(text or "") > 10_000:
            raise DamageSpecError("damage string longer than 10000 characters")
        items = tuple(_parse_item(t.strip()) for t in (text or "").split(",") if t.strip())
        _check_repeats(items)
        d = cls(items)
        if aircraft is not None:
            d.validate(aircraft)
        return d

    def validate(self, aircraft: Aircraft) -> None:
        allowed = allowed_keywords(aircraft)
        for it in self.items:
            ok = it.key in allowed
            if it.kind == "stuck":
                ok = it.key in aircraft.input_names
            elif it.kind == "runaway":
                ok = it.key in aircraft.input_names or it.key in _position_params(aircraft)
                if ok and it.key not in aircraft.input_names and (it.rate is None or it.stuck_mode != "at"):
                    raise DamageSpecError(f"a runaway of the parameter {it.key!r} needs a position and a rate "
                                          f"(e.g. {it.key}=runaway:2deg:0.5dps@10) in {it.token!r}")
            elif it.kind == "effectiveness":
                ok = bool(self._lam_params(it.key, aircraft))
            if not ok:
                raise DamageSpecError(f"{aircraft.name} has no {it.key!r} for damage item {it.token!r}; "
                                      f"allowed keywords: {', '.join(allowed)}")
            if it.kind in ("stuck", "runaway") and it.stuck_mode == "at" and it.key in aircraft.input_names:
                spec = aircraft.inputs[aircraft.input_names.index(it.key)]
                if not spec.lo <= it.value <= spec.hi:
                    raise DamageSpecError(f"{it.kind} position in {it.token!r} is outside the {it.key} range "
                                          f"{spec.lo / DEG:.4g}..{spec.hi / DEG:.4g} deg; write {it.kind}:min or "
                                          f"{it.kind}:max for a hard-over")
            cases = tuple(getattr(aircraft, "damage_cases", ()))
            if it.kind == "case" and int(it.value) not in cases:
                have = f"cases {cases[0]}..{cases[-1]}" if cases else "no structural damage cases"
                raise DamageSpecError(f"{aircraft.name} has {have}, not {int(it.value)} ({it.token!r})")

    @staticmethod
    def _lam_params(key: str, aircraft: Aircraft) -> list[int]:
        return [i for i, n in enumerate(aircraft.param_names) if n == f"lam_{key}" or n.startswith(f"lam_{key}_")]

    @property
    def onset_times(self) -> list[float]:
        return sorted({it.onset for it in self.items})

    def time_varying(self, aircraft: Aircraft) -> bool:
        """True when p(t) changes between onsets (a parameter runaway): p must then be evaluated every step."""
        return any(it.kind == "runaway" and it.key not in aircraft.input_names for it in self.items)

    def reset(self) -> None:
        """Forget held positions (call before each simulation)."""
        self._held.clear()

    def params(self, t: float, aircraft: Aircraft, p0: Sequence[float] | None = None) -> np.ndarray:
        """The parameter vector p(t): healthy values with every item whose onset has passed applied."""
        p = np.array(aircraft.param_defaults if p0 is None else p0, dtype=float)
        names = aircraft.param_names
        for it in sorted(self.items, key=lambda i: i.onset):
            if t < it.onset:
                continue
            if it.kind == "effectiveness":
                for i in self._lam_params(it.key, aircraft):
                    p[i] *= it.value
            elif it.kind == "engine":
                p[names.index(f"k_thrust_{it.key[6:]}")] *= it.value
            elif it.kind == "thrust":
                for i, n in enumerate(names):
                    if n.startswith("k_thrust"):
                        p[i] *= it.value
            elif it.kind == "aero":
                p[names.index("k_aero")] *= it.value
            elif it.kind == "case":
                p[names.index("case")] = it.value
            elif it.kind == "increment":
                p[names.index(it.key)] += it.value
            elif it.kind == "runaway" and it.key in names:
                i = names.index(it.key)
                p[i] = _ramp(float(p[i]), float(it.value), float(it.rate), t - it.onset)
        lost = {int(it.value) for it in self.items if it.kind == "hydraulic" and t >= it.onset}
        for group, panels in (getattr(aircraft, "HYDRAULIC_PANELS", {}) if lost else {}).items():
            if group in names:
                alive = sum(1 for panel in panels if set(panel) - lost)
                p[names.index(group)] *= alive / len(panels)
        return p

    def effective_u(self, t: float, u_cmd: Sequence[float], aircraft: Aircraft) -> np.ndarray:
        """Effective input: stuck surfaces replace their command (hold / position / hard-over) after onset."""
        u = np.array(u_cmd, dtype=float)
        for it in self.items:
            if it.kind not in ("stuck", "runaway") or t < it.onset or it.key not in aircraft.input_names:
                continue
            i = aircraft.input_names.index(it.key)
            spec = aircraft.inputs[i]
            if it.kind == "runaway":
                start = self._held.setdefault(it.key, float(u[i]))
                target = spec.hi if it.stuck_mode == "max" else spec.lo if it.stuck_mode == "min" else \
                    min(max(float(it.value), spec.lo), spec.hi)
                rate = it.rate if it.rate is not None else (spec.rate if spec.rate is not None else math.inf)
                u[i] = _ramp(start, target, rate, t - it.onset)
            elif it.stuck_mode == "hold":
                u[i] = self._held.setdefault(it.key, float(u[i]))
            elif it.stuck_mode == "at":
                u[i] = min(max(float(it.value), spec.lo), spec.hi)
            else:
                u[i] = spec.hi if it.stuck_mode == "max" else spec.lo
        return u

    def describe(self) -> str:
        return ", ".join(it.token for it in self.items) or "none"
