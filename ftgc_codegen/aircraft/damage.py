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

Factors that act on the same parameter compose by multiplication (thrust=0.8, engine1=0.5 gives engine 1 0.4);
a structural case replaces the previous one. Refused: one keyword twice at the same onset (``rudder=0.5,
rudder=0.7``: which one?), a surface stuck twice (``rudder=stuck:2deg, rudder=stuck:max``), a stuck position outside
the surface's range (write stuck:max for a hard-over), a case the aircraft does not have, and numbers written other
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
GENERIC_KEYWORDS = ("<surface>", "<surface>=stuck[:POS|:min|:max]", "engine<N>", "thrust", "aero", "case")


class DamageSpecError(FtgcError):
    """A damage string is malformed or names something the aircraft does not have."""


@dataclass(frozen=True)
class DamageItem:
    """One damage: what (key, kind), how much (value), stuck mode, onset time [s], and the token it came from."""

    key: str
    kind: str  # effectiveness | stuck | engine | thrust | aero | case
    value: float | None
    onset: float = 0.0
    stuck_mode: str = ""  # hold | at | min | max
    token: str = ""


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
        if it.kind == "stuck":
            if it.key in stuck:
                raise DamageSpecError(f"damage items {stuck[it.key].token!r} and {it.token!r} both stick {it.key}; "
                                      "a surface sticks once")
            stuck[it.key] = it
        first = seen.get((it.key, it.onset))
        if first is not None:
            raise DamageSpecError(f"damage items {first.token!r} and {it.token!r} both set {it.key} at "
                                  f"{it.onset:g} s; give each keyword once per onset time")
        seen[(it.key, it.onset)] = it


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
    kws.update(i.name for i in aircraft.inputs if i.unit == "rad")
    return sorted(kws)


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
            elif it.kind == "effectiveness":
                ok = bool(self._lam_params(it.key, aircraft))
            if not ok:
                raise DamageSpecError(f"{aircraft.name} has no {it.key!r} for damage item {it.token!r}; "
                                      f"allowed keywords: {', '.join(allowed)}")
            if it.kind == "stuck" and it.stuck_mode == "at":
                spec = aircraft.inputs[aircraft.input_names.index(it.key)]
                if not spec.lo <= it.value <= spec.hi:
                    raise DamageSpecError(f"stuck position in {it.token!r} is outside the {it.key} range "
                                          f"{spec.lo / DEG:.4g}..{spec.hi / DEG:.4g} deg; write stuck:min or "
                                          "stuck:max for a hard-over")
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
        return p

    def effective_u(self, t: float, u_cmd: Sequence[float], aircraft: Aircraft) -> np.ndarray:
        """Effective input: stuck surfaces replace their command (hold / position / hard-over) after onset."""
        u = np.array(u_cmd, dtype=float)
        for it in self.items:
            if it.kind != "stuck" or t < it.onset:
                continue
            i = aircraft.input_names.index(it.key)
            spec = aircraft.inputs[i]
            if it.stuck_mode == "hold":
                u[i] = self._held.setdefault(it.key, float(u[i]))
            elif it.stuck_mode == "at":
                u[i] = min(max(float(it.value), spec.lo), spec.hi)
            else:
                u[i] = spec.hi if it.stuck_mode == "max" else spec.lo
        return u

    def describe(self) -> str:
        return ", ".join(it.token for it in self.items) or "none"
