"""The declared interface of a model: every controller input, output, state and telemetry item and every plant
state, input and parameter with its unit, sign/frame convention, meaning and default (or "required").

A model declares its signals once, beside its model.py (e.g. ``models/b747/signals.py``):

    SIGNALS = Declarations(
        controller_inputs=[inp("Vt", "m/s", "measured true airspeed"), ...,
                           par("est_lam_aileron", "1", "estimated aileron effectiveness", default=1.0)],
        controller_outputs=[out("throttle", "1", "throttle command"), ...], ...)

and passes it to ``Model(..., signals=SIGNALS)``. ``interface_of(model)`` assembles the ``Interface`` in the
generated layout's order and refuses (ModelDefinitionError, at define() time) a signal the model has but does not
declare, a declaration that names nothing, an unknown unit, or a plant declaration that disagrees with the aircraft
(unit of an InputSpec, a parameter's healthy value). Code generation writes ``Interface.to_dict()`` into the
manifest; the runtime, ``ftgc-gen list --json``, docs/interfaces/MODEL.md and the FMU / C exports read it from there.

Required vs default: ``default=None`` means required (no value is safe, e.g. a trim operating point); a required
input that was never set is an error in the named runtime API, the FMU and the exported C, never a silent zero.
``required_when="mode_x"`` makes a signal required only while the input ``mode_x`` is non-zero (its default is used
otherwise), e.g. the B747 glide-slope geometry, read only in guidance mode.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field, replace
from typing import Any

from .errors import ModelDefinitionError

# Units a signal may carry, as SI base-unit exponents (and a factor to SI) for the FMI UnitDefinitions.
UNITS: dict[str, dict[str, float]] = {
    "1": {},
    "m": {"m": 1},
    "s": {"s": 1},
    "m/s": {"m": 1, "s": -1},
    "m/s^2": {"m": 1, "s": -2},
    "rad": {"rad": 1},
    "deg": {"rad": 1, "factor": math.pi / 180.0},
    "rad/s": {"rad": 1, "s": -1},
    "rad/s^2": {"rad": 1, "s": -2},
    "rad*s": {"rad": 1, "s": 1},
    "rad*s/m": {"rad": 1, "s": 1, "m": -1},
    "rad/m": {"rad": 1, "m": -1},
    "1/rad": {"rad": -1},
    "1/s": {"s": -1},
}
KINDS = ("input", "parameter")  # parameter: set once per run (tunable between steps); input: every step

# What each telemetry field of a loop means (the C writes them each step).
TELEMETRY_MEANINGS: dict[str, tuple[str, str]] = {
    "status": ("1", "status of this step's Riccati solve: 0 warm start ok, 1 cold start ok, < 0 a FTGC_ERR_* code "
                    "(ftgc_common.h), the last valid gain was kept"),
    "iterations": ("1", "Riccati iterations (chord + Newton + sign) used by this step"),
    "residual": ("1", "relative CARE residual of the last accepted solution"),
    "fallbacks": ("1", "steps so far whose solve was rejected or whose inputs were non-finite (cumulative)"),
    "saturated": ("1", "output channels of this loop limited (rate or position) in this step"),
    "cold": ("1", "1 if this step used the cold start (sign function), else 0"),
    "rate_limited": ("1", "output channels of this loop held at their rate limit in this step"),
    "position_limited": ("1", "output channels of this loop held at a position limit in this step"),
}
# The order is the C's (templates/controller.c.j2 writes tel[0..7] in this order).
TELEMETRY_FIELDS: tuple[str, ...] = tuple(TELEMETRY_MEANINGS)

# The plant state of every aircraft (ftgc_codegen/aircraft/base.py, seed eq. 2.32).
_STATE_DOC = {
    "Vt": ("m/s", "true airspeed", "air-relative (no wind)"),
    "alpha": ("rad", "angle of attack", "body x to the velocity in the body x-z plane; + nose up relative to the "
                                        "velocity"),
    "beta": ("rad", "sideslip angle", "+ when the relative wind comes from the right (velocity to the right of "
                                      "body x)"),
    "phi": ("rad", "roll (bank) Euler angle", "3-2-1 Euler angles body to north-east-down; + right wing down"),
    "theta": ("rad", "pitch Euler angle", "3-2-1 Euler angles; + nose up"),
    "psi": ("rad", "heading (yaw) Euler angle", "3-2-1 Euler angles; 0 = north, + clockwise seen from above (east)"),
    "p": ("rad/s", "roll rate", "body x axis (forward); + right wing down"),
    "q": ("rad/s", "pitch rate", "body y axis (right wing); + nose up"),
    "r": ("rad/s", "yaw rate", "body z axis (down); + nose right"),
    "xe": ("m", "north position", "flat earth, from the scenario's origin"),
    "ye": ("m", "east position", "flat earth, from the scenario's origin"),
    "h": ("m", "altitude", "up positive, above the ground/sea-level datum (ISA)"),
}


@dataclass(frozen=True)
class Signal:
    """One named scalar: unit (a key of UNITS), meaning, frame/sign convention, default (None = required)."""

    name: str
    unit: str
    meaning: str
    convention: str = ""
    default: float | None = None
    kind: str = "input"
    required_when: str | None = None
    group: str = ""
    size: int = 1  # > 1 only for a run-time array (e.g. the GTM's NASA table vector)

    @property
    def required(self) -> bool:
        return self.default is None

    def to_dict(self) -> dict[str, Any]:
        d = {"name": self.name, "unit": self.unit, "meaning": self.meaning, "convention": self.convention,
             "default": self.default, "required": self.required and self.required_when is None,
             "required_when": self.required_when, "kind": self.kind, "group": self.group}
        if self.size != 1:
            d["size"] = self.size
        return d

    @staticmethod
    def from_dict(d: dict[str, Any]) -> Signal:
        return Signal(d["name"], d["unit"], d["meaning"], d.get("convention", ""), d.get("default"),
                      d.get("kind", "input"), d.get("required_when"), d.get("group", ""), d.get("size", 1))


def inp(name: str, unit: str, meaning: str, convention: str = "", default: float | None = None,
        group: str = "", required_when: str | None = None) -> Signal:
    """A controller input read every step (measurement, command, mode, time)."""
    return Signal(name, unit, meaning, convention, default, "input", required_when, group)


def par(name: str, unit: str, meaning: str, convention: str = "", default: float | None = None,
        group: str = "", required_when: str | None = None) -> Signal:
    """A controller input set once per run (estimate, operating point, geometry, gain); tunable between steps."""
    return Signal(name, unit, meaning, convention, default, "parameter", required_when, group)


def out(name: str, unit: str, meaning: str, convention: str = "") -> Signal:
    """A controller output, controller state or plant signal (no default)."""
    return Signal(name, unit, meaning, convention, None, "output")


def measured_states(group: str = "measured plant state", names: Sequence[str] | None = None) -> list[Signal]:
    """The plant state (or some of it) as required controller inputs, with the shared units and conventions."""
    return [inp(n, _STATE_DOC[n][0], f"measured {_STATE_DOC[n][1]}", _STATE_DOC[n][2], group=group)
            for n in (names or _STATE_DOC)]


@dataclass
class Declarations:
    """What a model's signals.py declares; sections are matched by name against the model (order free)."""

    controller_inputs: Sequence[Signal] = ()
    controller_outputs: Sequence[Signal] = ()
    controller_states: Sequence[Signal] = ()
    plant_inputs: Sequence[Signal] = ()
    plant_params: Sequence[Signal] = ()
    plant_runtime: Sequence[Signal] = ()
    notes: str = ""
    source: str = "signals.py"  # where the declarations live, for error messages


@dataclass
class Interface:
    """The assembled interface, in the generated layout's order."""

    model: str
    description: str = ""
    dt: float | None = None
    inputs: list[Signal] = field(default_factory=list)
    outputs: list[Signal] = field(default_factory=list)
    telemetry: list[Signal] = field(default_factory=list)
    states: list[Signal] = field(default_factory=list)
    plant_states: list[Signal] = field(default_factory=list)
    plant_inputs: list[Signal] = field(default_factory=list)
    plant_params: list[Signal] = field(default_factory=list)
    plant_runtime: list[Signal] = field(default_factory=list)
    plant_limits: dict[str, dict[str, float | None]] = field(default_factory=dict)
    notes: str = ""
    unread_inputs: list[str] = field(default_factory=list)  # inputs no output or state of the law depends on

    SECTIONS = ("inputs", "outputs", "telemetry", "states", "plant_states", "plant_inputs", "plant_params",
                "plant_runtime")

    def to_dict(self) -> dict[str, Any]:
        d: dict[str, Any] = {"model": self.model, "description": self.description, "dt": self.dt, "notes": self.notes}
        for s in self.SECTIONS:
            d[s] = [sig.to_dict() for sig in getattr(self, s)]
        d["plant_limits"] = self.plant_limits
        d["unread_inputs"] = self.unread_inputs
        return d

    @staticmethod
    def from_dict(d: dict[str, Any]) -> Interface:
        kw = {s: [Signal.from_dict(x) for x in d.get(s, [])] for s in Interface.SECTIONS}
        return Interface(d["model"], d.get("description", ""), d.get("dt"), plant_limits=d.get("plant_limits", {}),
                         notes=d.get("notes", ""), unread_inputs=d.get("unread_inputs", []), **kw)

    def signal(self, section: str, name: str) -> Signal:
        for s in getattr(self, section):
            if s.name == name:
                return s
        raise KeyError(name)


def _check_signal(model: str, where: str, s: Signal) -> None:
    if not isinstance(s, Signal):
        raise ModelDefinitionError(f"model '{model}': {where} must hold Signal(...) entries, got {s!r}")
    if s.unit not in UNITS:
        raise ModelDefinitionError(f"model '{model}': {where} '{s.name}' has unknown unit {s.unit!r}; "
                                   f"units: {', '.join(UNITS)}")
    if s.kind not in (*KINDS, "output"):
        raise ModelDefinitionError(f"model '{model}': {where} '{s.name}' has unknown kind {s.kind!r}")
    if not s.meaning.strip():
        raise ModelDefinitionError(f"model '{model}': {where} '{s.name}' needs a meaning")
    if s.default is not None and not math.isfinite(float(s.default)):
        raise ModelDefinitionError(f"model '{model}': {where} '{s.name}' has a non-finite default {s.default!r}")


def _match(model: str, section: str, declared: Iterable[Signal], names: Sequence[str], source: str) -> list[Signal]:
    """The declarations of ``names`` in that order; refuses missing, duplicate and unused declarations."""
    by_name: dict[str, Signal] = {}
    for s in declared:
        _check_signal(model, section, s)
        if s.name in by_name:
            raise ModelDefinitionError(f"model '{model}': {section} '{s.name}' is declared twice in {source}")
        by_name[s.name] = s
    missing = [n for n in names if n not in by_name]
    if missing:
        raise ModelDefinitionError(
            f"model '{model}': {section} {missing[0]!r} has no declaration in {source} ({section}=[...]); "
            f"declare its unit, meaning and default or required"
            + (f" (and {len(missing) - 1} more: {', '.join(missing[1:])})" if len(missing) > 1 else ""))
    unused = sorted(set(by_name) - set(names))
    if unused:
        raise ModelDefinitionError(f"model '{model}': {source} declares {section} {unused} that the model does not "
                                   f"have; remove them or fix the names")
    return [by_name[n] for n in names]


def _as_output(s: Signal) -> Signal:
    return replace(s, kind="output", default=None, required_when=None)


def _unread(ctrl: Any) -> list[str]:
    """Inputs that no stage, output or state rate of the controller depends on (found, not declared)."""
    import casadi as ca

    exprs = [ctrl.outputs, ctrl.state_rates] + [ca.vertcat(st.x, st.ref, st.params, st.setpoint) for st in ctrl.stages]
    e = ca.vertcat(*[ca.vec(ca.SX(x)) for x in exprs])
    return [s.name() for s in ctrl.inputs if not ca.depends_on(e, s)]


def interface_of(model: Any, ctrl: Any) -> Interface:
    """Assemble and check the Interface of ``model`` (its controller ``ctrl`` or None) from its ``signals``
    declarations; ModelDefinitionError if incomplete. A model without declarations gets an Interface whose
    signals say "undeclared" (every input required)."""
    from .aircraft.base import STATE_NAMES

    decl: Declarations | None = getattr(model, "signals", None)
    name = model.name
    src = f"models/{name}/{decl.source}" if decl is not None else ""
    itf = Interface(name, model.description, float(ctrl.dt) if ctrl is not None else None,
                    notes=decl.notes if decl is not None else "")

    def undeclared(names: Sequence[str], kind: str) -> list[Signal]:
        return [Signal(n, "1", "undeclared (the model has no signals.py)", kind=kind) for n in names]

    if ctrl is not None:
        in_names, out_names = list(ctrl.input_names), list(ctrl.output_names)
        st_names = [s.name() for s in ctrl.states]
        if decl is None:
            itf.inputs, itf.outputs = undeclared(in_names, "input"), undeclared(out_names, "output")
            itf.states = undeclared(st_names, "output")
        else:
            itf.inputs = _match(name, "controller input", decl.controller_inputs, in_names, src)
            itf.outputs = [_as_output(s) for s in _match(name, "controller output", decl.controller_outputs,
                                                         out_names, src)]
            itf.states = [_as_output(s) for s in _match(name, "controller state", decl.controller_states,
                                                        st_names, src)]
            for s in itf.inputs:
                if s.required_when is not None and (s.required_when not in in_names or s.required_when == s.name):
                    raise ModelDefinitionError(f"model '{name}': controller input '{s.name}' is required_when "
                                               f"{s.required_when!r}, which is not another controller input")
                if s.required_when is not None and s.default is None:
                    raise ModelDefinitionError(f"model '{name}': controller input '{s.name}' is required only when "
                                               f"'{s.required_when}' != 0, so it needs the default used otherwise")
        itf.unread_inputs = _unread(ctrl)
        itf.telemetry = [Signal(f"{st.loop.name}.{f}", TELEMETRY_MEANINGS[f][0],
                                f"loop '{st.loop.name}': {TELEMETRY_MEANINGS[f][1]}", kind="output",
                                group=f"loop {st.loop.name}")
                         for st in ctrl.stages for f in TELEMETRY_FIELDS]
    ac = model.plant
    if ac is not None:
        itf.plant_states = [Signal(n, *_STATE_DOC[n][:1], _STATE_DOC[n][1], _STATE_DOC[n][2], kind="output")
                            for n in STATE_NAMES]
        rts = [r.name for r in getattr(ac, "runtime_inputs", ()) or ()]
        if decl is None:
            itf.plant_inputs = undeclared(list(ac.input_names), "input")
            itf.plant_params = undeclared(list(ac.param_names), "parameter")
            itf.plant_runtime = undeclared(rts, "parameter")
        else:
            itf.plant_inputs = _match(name, "plant input", decl.plant_inputs, list(ac.input_names), src)
            itf.plant_params = _match(name, "plant parameter", decl.plant_params, list(ac.param_names), src)
            itf.plant_runtime = _match(name, "plant run-time input", decl.plant_runtime, rts, src)
            for s, spec in zip(itf.plant_inputs, ac.inputs):
                unit = "1" if spec.unit in ("-", "1") else spec.unit
                if s.unit != unit:
                    raise ModelDefinitionError(f"model '{name}': plant input '{s.name}' is declared in {s.unit!r} "
                                               f"but the aircraft's InputSpec says {spec.unit!r}")
            for s, v in zip(itf.plant_params, ac.param_defaults):
                if s.default is None or float(s.default) != float(v):
                    raise ModelDefinitionError(
                        f"model '{name}': plant parameter '{s.name}' must declare the aircraft's healthy value "
                        f"{float(v)!r} as its default, got {s.default!r}")
            for s, r in zip(itf.plant_runtime, getattr(ac, "runtime_inputs", ()) or ()):
                itf.plant_runtime[itf.plant_runtime.index(s)] = replace(s, size=int(r.symbol.numel()), default=None)
        itf.plant_limits = {s.name: {"lo": float(s.lo), "hi": float(s.hi),
                                     "rate": None if s.rate is None else float(s.rate)} for s in ac.inputs}
    return itf


# ---- the page a person reads (docs/interfaces/MODEL.md) ---------------------------------------------------------

def _fmt(v: float | None) -> str:
    return "" if v is None else repr(float(v))


def _req(s: Signal) -> str:
    if s.required_when is not None:
        return f"required when `{s.required_when}` ≠ 0, else {_fmt(s.default)}"
    return "**required**" if s.default is None else _fmt(s.default)


def _cell(text: str) -> str:
    return text.replace("|", "\\|").replace("\n", " ")


def render_markdown(itf: Interface) -> str:
    """The interface as one Markdown page (deterministic: the same Interface gives the same bytes)."""
    L = [f"# Interface of model `{itf.model}`", "",
         f"{itf.description}", "",
         f"Generated by `ftgc-gen build` from `models/{itf.model}/` (its signals.py and model.py); do not edit. "
         f"`ftgc-gen list {itf.model} --json` prints the same interface, `generated/{itf.model}/manifest.json` holds "
         "it, and the runtime (`set_inputs`, `step_named`, `output`, `telemetry`), the FMU and the standalone C export "
         "use these names.", ""]
    if itf.notes:
        L += [itf.notes.strip(), ""]
    if itf.dt is not None:
        L += [f"Controller period: dt = {itf.dt!r} s. Units are SI; angles in rad unless the unit says deg. "
              "\"required\": no default is safe, a value must be set (an unset required input is an error, never a "
              "silent zero).", ""]

    unread = set(itf.unread_inputs)

    def table(title: str, sigs: list[Signal], with_default: bool, note: str = "") -> None:
        if not sigs:
            return
        L.extend([f"## {title}", ""])
        if note:
            L.extend([note, ""])
        head = "| # | name | unit | " + ("kind | default | " if with_default else "") + "meaning | convention |"
        L.append(head)
        L.append("|" + "---|" * (head.count("|") - 1))
        for k, s in enumerate(sigs):
            size = f" ({s.size} values)" if s.size != 1 else ""
            row = f"| {k} | `{s.name}` | {s.unit} | "
            if with_default:
                row += f"{s.kind} | {_req(s)} | "
            idle = " (not read by the current law)" if with_default and title.startswith("Controller") and \
                s.name in unread else ""
            row += f"{_cell(s.meaning)}{size}{idle} | {_cell(s.convention)} |"
            L.append(row)
        L.append("")

    table("Controller inputs", itf.inputs, True,
          "In this order in the input array (`step(array)`, the C `in[]`); `parameter` = set once per run, tunable "
          "between steps (an FMI tunable parameter), `input` = read every step.")
    table("Controller outputs", itf.outputs, False, "The first entries of the C `out[]`, in this order.")
    table("Telemetry", itf.telemetry, False, "After the outputs in the C `out[]`; in Python `ctrl.telemetry[name]`.")
    table("Controller states", itf.states, False, "Integrated by the step (forward Euler); `ctrl.states`.")
    table("Plant states", itf.plant_states, False, "The generated plant's state vector x, in this order.")
    if itf.plant_inputs:
        L.extend(["## Plant inputs", "", "The generated plant's input vector u, in this order (limits from the "
                  "aircraft's InputSpec).", "", "| # | name | unit | lo | hi | rate /s | meaning | convention |",
                  "|---|---|---|---|---|---|---|---|"])
        for k, s in enumerate(itf.plant_inputs):
            lim = itf.plant_limits.get(s.name, {})
            L.append(f"| {k} | `{s.name}` | {s.unit} | {_fmt(lim.get('lo'))} | {_fmt(lim.get('hi'))} | "
                     f"{_fmt(lim.get('rate')) or 'none'} | {_cell(s.meaning)} | {_cell(s.convention)} |")
        L.append("")
    table("Plant parameters", itf.plant_params, True, "The plant's parameter vector p (damage); the default is the "
          "healthy aircraft.")
    table("Plant run-time inputs", itf.plant_runtime, True, "Passed to the generated plant at run time "
          "(`load_plant(..., runtime_values=...)`); never embedded in generated code.")
    return "\n".join(L).rstrip() + "\n"


# ---- the C view (generated/<model>/<model>_interface.{h,c}) ----------------------------------------------------

def c_identifier(name: str) -> str:
    """The C macro suffix of a signal name ("inner.status" -> "inner_status")."""
    return name.replace(".", "_")


def _c_comment(text: str) -> str:
    return text.replace("*/", "* /").replace("\n", " ")


def _c_string(text: str) -> str:
    return '"' + text.replace("\\", "\\\\").replace('"', '\\"') + '"'


def interface_c_context(itf: Interface) -> dict[str, Any]:
    """Template values of the named C interface: index macros, names, units, defaults, required conditions."""
    names = [s.name for s in itf.inputs]
    for sec in ("inputs", "outputs", "states", "telemetry"):
        ids = [c_identifier(s.name) for s in getattr(itf, sec)]
        bad = [n for n in ids if not (n.isidentifier() and n.isascii())]
        if bad or len(set(ids)) != len(ids):
            raise ModelDefinitionError(f"model '{itf.model}': {sec} names must be distinct C identifiers "
                                       f"(after '.' -> '_'), got {bad or ids}")

    def init_value(s: Signal) -> str:
        return "NAN" if (s.default is None or s.required_when is not None) else repr(float(s.default))

    ins = [{"id": c_identifier(s.name), "name": _c_string(s.name), "unit": _c_string(s.unit), "index": k,
            "init": init_value(s), "default": "NAN" if s.default is None else repr(float(s.default)),
            "when": names.index(s.required_when) if s.required_when else -1,
            "doc": _c_comment(f"[{s.unit}] {s.meaning}; " + ("required" if s.default is None else
                              f"required while {s.required_when} != 0, else {s.default!r}" if s.required_when
                              else f"default {s.default!r}"))}
           for k, s in enumerate(itf.inputs)]
    outs = [{"id": c_identifier(s.name), "name": _c_string(s.name), "unit": _c_string(s.unit), "index": k,
             "doc": _c_comment(f"[{s.unit}] {s.meaning}")} for k, s in enumerate(itf.outputs + itf.telemetry)]
    sts = [{"id": c_identifier(s.name), "name": _c_string(s.name), "index": k,
            "doc": _c_comment(f"[{s.unit}] {s.meaning}")} for k, s in enumerate(itf.states)]
    return {"itf_inputs": ins, "itf_outputs": outs[: len(itf.outputs)], "itf_telemetry": outs[len(itf.outputs):],
            "itf_states": sts}
