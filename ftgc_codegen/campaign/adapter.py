"""How a campaign calls a registered scenario: parameters -> (damage string, keyword arguments).

Any registered scenario can be named. What it accepts is its declaration (``Scenario.accepts``): ``duration_s``
(every scenario), ``damage`` (a damage string, ftgc_codegen.aircraft.damage syntax), ``controller`` (a controller
variant, where the scenario offers several), ``disturbances`` and any other keyword argument (initial offsets, ...);
``gtm_data`` (a path on this machine) is not a parameter: the campaign passes it from --gtm-data.
Campaign parameters map onto those:

  <damage keyword>      elevator, aileron, rudder, elevator_in, thrust, engine1, aero, ... (the aircraft's own list):
                        the value goes into the damage string as ``keyword=value`` (engineN may be "out")
  <surface>_stuck       stuck surface: a number (degrees), or "hold", "min", "max" -> ``surface=stuck:...``
  onset_s               onset time [s] of every damage item made from parameters; <keyword>_onset_s for one item
  <disturbance>         wind, crosswind, turbulence, gust, shear, sensor_noise, sensor_bias, actuator_lag, delay,
                        perturb, seed (scenarios taking ``disturbances``): merged over the file's [disturbances]
                        table and given to the run as one disturbance table (environment.spec_from_mapping)
  <argument>            any other keyword argument of the scenario's run function, passed through as is

Which models a scenario flies (built before the runs) and which aircraft's damage keywords apply (the first of them)
come from the scenario's declaration (``Scenario.models``); a campaign file can say ``models = [...]`` to build more.
"""

from __future__ import annotations

import math
import re
import shlex
from dataclasses import dataclass, field
from typing import Any

from ..errors import FtgcError

RESERVED = ("duration_s", "damage", "controller")
DATA = ("gtm_data",)  # paths of external data: given to every run by the campaign, never swept
STUCK_WORDS = ("hold", "min", "max")


class CampaignError(FtgcError):
    """A campaign file or its runs are malformed (unknown scenario or parameter, bad ranges, ...)."""


def _fmt(v: Any) -> str:
    if isinstance(v, bool):
        return str(v).lower()
    if isinstance(v, float):
        return f"{v:.10g}"
    return str(v)


@dataclass
class ScenarioAdapter:
    """What one scenario accepts, and how a point of parameters becomes its call."""

    name: str
    description: str
    default_duration_s: float
    accepts_damage: bool
    accepts_controller: bool
    arguments: dict[str, Any]  # other keyword arguments -> their defaults
    models: list[str]
    damage_keywords: list[str] = field(default_factory=list)
    surfaces: list[str] = field(default_factory=list)
    accepts_disturbances: bool = False
    data: list[str] = field(default_factory=list)  # external data paths it takes (gtm_data), from the campaign
    aircraft: Any = field(default=None, repr=False)  # built once: validating 400 damage strings must not rebuild it

    @classmethod
    def for_scenario(cls, name: str, models: list[str] | None = None) -> ScenarioAdapter:
        from ..scenarios import get_scenario, scenario_names

        try:
            s = get_scenario(name)
        except FtgcError:
            raise CampaignError(f"unknown scenario {name!r}; scenarios: {', '.join(scenario_names())}") from None
        from ..registry import aircraft_names, load_aircraft, model_names

        acc = tuple(s.accepts)
        # disturbances: a table, not a parameter ([disturbances] and the disturbance parameters); data: paths
        args: dict[str, Any] = {k: s.defaults.get(k) for k in acc if k not in RESERVED + DATA + ("disturbances",)}
        found = list(dict.fromkeys([*s.models, *(models or [])]))
        for m in found:
            if m not in model_names():
                raise CampaignError(f"scenario {name!r}: model {m!r} not found; models: {', '.join(model_names())}")
        ad = cls(name, s.description, float(s.duration_s), "damage" in acc, "controller" in acc, args, found,
                 accepts_disturbances="disturbances" in acc)
        ad.data = [k for k in DATA if k in acc]
        if ad.accepts_damage:
            ac = ad.aircraft = load_aircraft(s.models[0]) if s.models and s.models[0] in aircraft_names() else None
            if ac is not None:
                from ..aircraft.damage import allowed_keywords

                ad.damage_keywords = allowed_keywords(ac)
                ad.surfaces = [i.name for i in ac.inputs if i.unit == "rad"]
        return ad

    def parameter_names(self) -> list[str]:
        names = list(self.arguments)
        if self.accepts_disturbances:
            from ..environment.spec import NAMES

            names += list(NAMES)
        if self.accepts_damage:
            names += self.damage_keywords + [f"{s}_stuck" for s in self.surfaces] + ["onset_s"]
            names += [f"{k}_onset_s" for k in self.damage_keywords + self.surfaces]
        return names

    def kind(self, param: str) -> str:
        """'argument', 'damage', 'stuck', 'onset' or 'item_onset'; a one-line error for anything else."""
        if param in self.arguments:
            return "argument"
        if self.accepts_disturbances:
            from ..environment.spec import NAMES

            if param.replace("-", "_") in NAMES:
                return "disturbance"
        if self.accepts_damage:
            if param in self.damage_keywords:
                return "damage"
            if param.endswith("_stuck") and param[:-6] in self.surfaces:
                return "stuck"
            if param == "onset_s":
                return "onset"
            if param.endswith("_onset_s") and param[:-8] in self.damage_keywords + self.surfaces:
                return "item_onset"
        if param in RESERVED:
            raise CampaignError(f"parameter {param!r} is set by the campaign itself "
                                f"({'[campaign] duration_s' if param == 'duration_s' else param + ' in [campaign]'})")
        hint = ", ".join(self.parameter_names()) or "none (it takes only duration_s)"
        raise CampaignError(f"unknown parameter {param!r} for scenario {self.name!r}; parameters: {hint}")

    def call(self, point: dict[str, Any], base_damage: str = "",
             base_disturbances: dict[str, Any] | None = None) -> tuple[str, dict[str, Any]]:
        """(damage string, keyword arguments) for one point of parameters (insertion order is kept); the
        disturbances are one plain table in kwargs["disturbances"] (picklable, hashable into the run key)."""
        items: list[str] = [base_damage] if base_damage else []
        kwargs: dict[str, Any] = {}
        dist = {k.replace("-", "_"): v for k, v in (base_disturbances or {}).items()}
        onset = point.get("onset_s", 0.0)
        for p, v in point.items():
            k = self.kind(p)
            if k == "argument":
                kwargs[p] = v
            elif k == "disturbance":
                dist[p.replace("-", "_")] = v
            elif k in ("damage", "stuck"):
                key = p if k == "damage" else p[:-6]
                t = point.get(f"{key}_onset_s", onset)
                if k == "stuck":
                    val = "stuck" if v == "hold" else (f"stuck:{v}" if v in STUCK_WORDS else f"stuck:{_fmt(v)}deg")
                else:
                    val = _fmt(v)
                items.append(f"{key}={val}" + (f"@{_fmt(float(t))}" if float(t) != 0.0 else ""))
        if dist:
            kwargs["disturbances"] = dist
        return ", ".join(items), kwargs

    def validate_damage(self, damage: str) -> None:
        if not damage:
            return
        from ..aircraft.damage import Damage

        Damage.parse(damage, self.aircraft)  # DamageSpecError (one line) names the bad item

    def sim_command(self, damage: str, kwargs: dict[str, Any], duration_s: float, controller: str | None) -> str | None:
        """The `ftgc-gen sim` line that reruns this call alone, where sim can express it."""
        if set(kwargs) - {"disturbances"} or controller is not None:
            return None
        cmd = f"ftgc-gen sim {shlex.quote(self.name)} --duration {_fmt(duration_s)}"
        # always said (quoted: safe to paste into a shell), '' too: a scenario's own default damage may not be
        # healthy (b747-landing flies the seed's), and the campaign's run was flown with exactly this string
        cmd += f" --damage {shlex.quote(damage)}" if self.accepts_damage else ""
        if "disturbances" in kwargs:
            cmd += " " + " ".join(shlex.quote(a) for a in disturbance_spec(kwargs["disturbances"]).cli_args())
        return cmd

    def bad_argument(self, name: str, value: Any) -> str:
        """Why ``value`` cannot be the scenario's keyword argument ``name`` ('' if it can): its type follows the
        argument's default (a number where the default is a number, finite), checked at load, not per run."""
        default = self.arguments.get(name)
        if default is None:
            return ""
        if isinstance(default, bool):
            return "" if isinstance(value, bool) else f"{value!r} is not true or false (the default is {default!r})"
        if isinstance(default, (int, float)):
            if isinstance(value, bool) or not isinstance(value, (int, float)):
                return f"{value!r} is not a number (the default is {default!r})"
            if not math.isfinite(value):
                return f"{value!r} is not a finite number"
            if isinstance(default, int) and not isinstance(value, int):
                return f"{value!r} is not a whole number (the default is {default!r})"
            return ""
        if isinstance(default, str) and not isinstance(value, str):
            return f"{value!r} is not text (the default is {default!r})"
        return ""


def disturbance_spec(table: dict[str, Any] | None, where: str = "[disturbances]") -> Any:
    """The DisturbanceSpec of a run's disturbance table (validated; CampaignError names the entry)."""
    from ..environment.spec import spec_from_mapping

    try:
        return spec_from_mapping(table or {}, where)
    except FtgcError as exc:
        raise CampaignError(str(exc)) from None


def scenario_kwargs(kwargs: dict[str, Any]) -> dict[str, Any]:
    """A run's keyword arguments as the scenario takes them: the disturbance table becomes its spec."""
    if "disturbances" not in kwargs:
        return dict(kwargs)
    return {**kwargs, "disturbances": disturbance_spec(kwargs["disturbances"])}


def check_name(text: str, what: str) -> str:
    if not isinstance(text, str) or not re.fullmatch(r"[A-Za-z][A-Za-z0-9_.-]*", text):
        raise CampaignError(f"{what} must be a name of letters, digits, '_', '-' or '.', got {text!r}")
    return text
