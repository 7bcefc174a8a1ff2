"""Campaign definition files (TOML) and their expansion into runs.

A campaign names a registered scenario, the parameters to sweep on a grid or to sample (Monte Carlo, seeded), the
controllers to compare, and the success criteria; see docs/campaigns.md for the format. Every run is
scenario + parameters -> one call ``scenario.run(duration_s=..., damage="...", **kwargs)``, keyed by a hash of that
call, so a finished run is recognised again after a restart or in another campaign that asks for the same run.
"""

from __future__ import annotations

import hashlib
import itertools
import json
import math
import re
import shlex
import sys
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ..argcheck import DURATION_WHY, SIM_DURATION_S, check_range
from ..errors import FtgcError
from .adapter import CampaignError, ScenarioAdapter, check_name, disturbance_spec, scenario_kwargs
from .criteria import Criteria

if sys.version_info >= (3, 11):
    import tomllib
else:  # Python 3.10: the same parser, as a package
    import tomli as tomllib

MAX_RUNS = 100_000
MAX_FILE_BYTES = 1_000_000  # a campaign file is a page or two; a grid of 100 000 runs takes a few lines
SAMPLINGS = ("grid", "monte-carlo")
CAMPAIGN_KEYS = {"name", "description", "scenario", "sampling", "samples", "seed", "duration_s", "damage",
                 "success", "controllers", "models"}
REPORT_KEYS = {"map", "histograms", "worst_by", "worst_order", "worst", "bins", "dispersion", "dispersion_by",
               "criteria"}
GRID_FORMS = ("values", "linspace", "same_as", "value")
MC_FORMS = ("values", "choice", "uniform", "normal", "linspace", "same_as", "value")


def _keys(keys: list[str]) -> str:
    """Keys for a one-line message: plain ones as they are, anything else quoted (a key may hold a newline)."""
    return ", ".join(k if re.fullmatch(r"[\w.-]+", k) else repr(k) for k in keys)


def _is_num(v: Any) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool)


@dataclass
class Parameter:
    """One parameter of the campaign: fixed, a list of values, a linspace, a distribution, or tied to another."""

    name: str
    form: str  # value | values | linspace | choice | uniform | normal | same_as
    values: list[Any] = field(default_factory=list)
    lo: float = 0.0
    hi: float = 0.0
    mean: float = 0.0
    sd: float = 0.0
    clip: tuple[float | None, float | None] = (None, None)
    same_as: str = ""

    @property
    def swept(self) -> bool:
        return self.form not in ("value", "same_as") and not (self.form in ("values", "choice")
                                                               and len(self.values) == 1)

    def sample(self, rng: np.random.Generator) -> Any:
        if self.form in ("values", "choice", "linspace", "value"):
            return self.values[int(rng.integers(len(self.values)))] if len(self.values) > 1 else self.values[0]
        if self.form == "uniform":
            v = rng.uniform(self.lo, self.hi)
        else:
            v = rng.normal(self.mean, self.sd)
            lo, hi = self.clip
            v = max(v, lo) if lo is not None else v
            v = min(v, hi) if hi is not None else v
        return float(f"{v:.6g}")  # 6 digits: short damage strings, and what they carry is what is flown and stored

    def endpoints(self) -> list[Any]:
        """Values whose validity stands for the whole parameter (all listed values, or a range's ends)."""
        if self.form == "uniform":
            return [self.lo, self.hi]
        if self.form == "normal":
            return [c for c in self.clip if c is not None]
        return list(self.values)


def _parameter(name: str, spec: Any, sampling: str) -> Parameter:
    where = f"[parameters] {name}"
    if isinstance(spec, list):
        spec = {"values": spec}
    elif not isinstance(spec, dict):
        spec = {"value": spec}
    forms = [k for k in spec if k in MC_FORMS]
    extra = sorted(set(spec) - set(MC_FORMS) - {"min", "max"})
    if extra or len(forms) != 1:
        raise CampaignError(f"{where}: give exactly one of {', '.join(MC_FORMS)} (plus min/max for normal); "
                            f"got {_keys(sorted(spec)) or 'nothing'}")
    form = forms[0]
    allowed = GRID_FORMS if sampling == "grid" else MC_FORMS
    if form not in allowed:
        raise CampaignError(f"{where}: {form} needs sampling = \"monte-carlo\" (a grid takes {', '.join(GRID_FORMS)})")
    v = spec[form]
    if (("min" in spec or "max" in spec) and form != "normal"):
        raise CampaignError(f"{where}: min/max clip only a normal distribution")
    if form == "value":
        if isinstance(v, (list, dict)):
            raise CampaignError(f"{where}: value must be one number, string or boolean")
        return Parameter(name, "value", [v])
    if form in ("values", "choice"):
        if not isinstance(v, list) or not v:
            raise CampaignError(f"{where}: {form} must be a non-empty list")
        if any(isinstance(x, (list, dict)) for x in v):
            raise CampaignError(f"{where}: {form} must list numbers, strings or booleans")
        if len({json.dumps(x) for x in v}) != len(v):
            raise CampaignError(f"{where}: {form} lists a value twice")
        return Parameter(name, form, list(v))
    if form == "same_as":
        if not isinstance(v, str):
            raise CampaignError(f"{where}: same_as must name another parameter")
        return Parameter(name, "same_as", same_as=v)
    if not (isinstance(v, list) and all(_is_num(x) and math.isfinite(x) for x in v)):
        raise CampaignError(f"{where}: {form} must be a list of finite numbers")
    if form == "linspace":
        if len(v) != 3 or v[2] != int(v[2]) or v[2] < 1:
            raise CampaignError(f"{where}: linspace = [first, last, count] with an integer count >= 1, got {v}")
        if v[2] == 1 and v[0] != v[1]:
            raise CampaignError(f"{where}: linspace with count 1 needs first == last, got {v}")
        vals = [float(f"{x:.10g}") for x in np.linspace(v[0], v[1], int(v[2]))]
        return Parameter(name, "linspace", vals)
    if len(v) != 2:
        raise CampaignError(f"{where}: {form} = [{'low, high' if form == 'uniform' else 'mean, sd'}], got {v}")
    if form == "uniform":
        if not v[0] < v[1]:
            raise CampaignError(f"{where}: uniform range needs low < high, got {v}")
        return Parameter(name, "uniform", lo=float(v[0]), hi=float(v[1]))
    if not v[1] > 0:
        raise CampaignError(f"{where}: normal sd must be > 0, got {v[1]}")
    lo, hi = spec.get("min"), spec.get("max")
    for c in (lo, hi):
        if c is not None and not (_is_num(c) and math.isfinite(c)):
            raise CampaignError(f"{where}: min/max must be finite numbers")
    if lo is not None and hi is not None and not lo < hi:
        raise CampaignError(f"{where}: normal clip needs min < max, got min = {lo}, max = {hi}")
    return Parameter(name, "normal", mean=float(v[0]), sd=float(v[1]),
                     clip=(None if lo is None else float(lo), None if hi is None else float(hi)))


@dataclass(frozen=True)
class Variant:
    """A controller variant: a label, the scenario that flies it and the arguments that select it.

    ``metrics_suffix``: for scenarios that fly every controller in one call and suffix each one's metrics
    (uav-thrust-loss: ``landed_sdre``, ``landed_di``); the call is made once and gives one row per controller.
    """

    label: str
    scenario: str
    args: dict[str, Any]
    metrics_suffix: str = ""


@dataclass(frozen=True)
class Run:
    """One run (one row): which scenario with which call; ``key`` hashes the call (and the controller's metric
    suffix, where one call serves several controllers: those runs share ``call_key``)."""

    index: int
    key: str
    scenario: str
    controller: str
    params: dict[str, Any]
    damage: str
    kwargs: dict[str, Any]
    duration_s: float
    accepts_damage: bool
    call_key: str = ""
    metrics_suffix: str = ""

    def call_kwargs(self) -> dict[str, Any]:
        kw: dict[str, Any] = {"duration_s": self.duration_s, **scenario_kwargs(self.kwargs)}
        if self.accepts_damage:
            kw["damage"] = self.damage
        return kw

    def to_dict(self) -> dict[str, Any]:
        return {"index": self.index, "key": self.key, "scenario": self.scenario, "controller": self.controller,
                "params": dict(self.params), "damage": self.damage, "kwargs": dict(self.kwargs),
                "duration_s": self.duration_s, "accepts_damage": self.accepts_damage, "call_key": self.call_key,
                "metrics_suffix": self.metrics_suffix}


def code_identity() -> str:
    """A hash of what flies a run: every file of the toolchain package (scenarios, closed loop, models, their data
    and generated code, templates, the C) and of the user's models folders, documentation and bytecode excepted.
    It is part of each run's key, so a results folder's rows are reused only by the code that flew them: after a
    change to the controller, a scenario or a model, the same campaign flies every run again instead of reporting
    the old results as the new code's. About 20 ms for the shipped tree."""
    from ..paths import PACKAGE
    from ..registry import trees

    h = hashlib.sha256()
    for root in [PACKAGE] + [Path(t.models) for t in trees() if not t.shipped]:
        for f in sorted(root.rglob("*")):
            if f.is_file() and "__pycache__" not in f.parts and f.suffix not in (".pyc", ".md"):
                h.update(f.relative_to(root).as_posix().encode() + b"\0" + f.read_bytes() + b"\0")
    return h.hexdigest()[:16]


def run_key(scenario: str, damage: str, kwargs: dict[str, Any], duration_s: float) -> str:
    doc = json.dumps({"scenario": scenario, "damage": damage, "kwargs": kwargs, "duration_s": duration_s},
                     sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(doc.encode()).hexdigest()[:16]


@dataclass
class ReportSpec:
    map: list[str]
    histograms: list[str]
    worst_by: str | None
    worst_order: str
    worst: int
    bins: int
    # metric -> (lo, hi) limits whose dispersion the report tabulates (campaign/dispersion.py), grouped by the
    # listed values of dispersion_by
    dispersion: dict[str, tuple[float, float]] = field(default_factory=dict)
    dispersion_by: str | None = None
    # name -> criteria the report counts beside the success criteria (campaign/counts.py), grouped as dispersion_by
    criteria: dict[str, Criteria] = field(default_factory=dict)


@dataclass
class Campaign:
    path: Path | None
    name: str
    description: str
    scenario: str
    sampling: str
    samples: int
    seed: int
    duration_s: float
    damage: str
    success: Criteria
    parameters: list[Parameter]
    controllers: list[Variant]
    report: ReportSpec
    adapters: dict[str, ScenarioAdapter]
    runs: list[Run] = field(default_factory=list)
    disturbances: dict[str, Any] = field(default_factory=dict)  # the [disturbances] table every run gets
    code: str = ""  # code_identity() when the file was loaded: part of every run's key

    @property
    def models(self) -> list[str]:
        return sorted({m for a in self.adapters.values() for m in a.models})

    @property
    def swept(self) -> list[str]:
        return [p.name for p in self.parameters if p.swept]

    def rerun_command(self, run: Run) -> str:
        # one call that flies every controller (metrics_suffix) is rerun by sim as it is
        ctrl = None if len(self.controllers) == 1 or run.metrics_suffix else run.controller
        sim = self.adapters[run.scenario].sim_command(run.damage, run.kwargs, run.duration_s, ctrl)
        where = shlex.quote(str(self.path)) if self.path is not None else "CAMPAIGN.toml"
        return sim or f"ftgc-gen campaign {where} --rerun {shlex.quote(run.key)}"  # quoted: safe to paste


def load_campaign(path: str | Path) -> Campaign:
    """Read and check a campaign file; every error is one line that names the file and the offending entry."""
    path = Path(path)
    try:
        raw = path.read_bytes()
    except OSError as exc:
        raise CampaignError(f"cannot read campaign file {path}: {exc.strerror}") from None
    if len(raw) > MAX_FILE_BYTES:
        raise CampaignError(f"{path}: a campaign file is at most {MAX_FILE_BYTES // 1000} kB, this one "
                            f"{len(raw) // 1000} kB")
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError:
        enc = "UTF-16" if raw[:2] in (b"\xff\xfe", b"\xfe\xff") else "not UTF-8"
        raise CampaignError(f"{path}: TOML files are UTF-8 text, this one is {enc}; save it as UTF-8") from None
    try:
        doc = tomllib.loads(text.removeprefix("\ufeff"))
    except tomllib.TOMLDecodeError as exc:
        raise CampaignError(f"{path}: not valid TOML ({str(exc).splitlines()[0]})") from None
    except RecursionError:
        raise CampaignError(f"{path}: not valid TOML (nested too deeply)") from None
    try:
        return from_dict(doc, path)
    except FtgcError as exc:
        raise CampaignError(f"{path}: {exc}") from None


def from_dict(doc: dict[str, Any], path: Path | None = None) -> Campaign:
    """The Python API: the same checks as a file, from a dict of the file's tables."""
    unknown = sorted(set(doc) - {"campaign", "parameters", "report", "disturbances"})
    if unknown:
        raise CampaignError(f"unknown table(s) {_keys(unknown)}; a campaign has [campaign], [parameters], "
                            "[report] and optionally [disturbances]")
    c = doc.get("campaign")
    if not isinstance(c, dict):
        raise CampaignError("missing [campaign] table (name, scenario, success, ...)")
    bad = sorted(set(c) - CAMPAIGN_KEYS)
    if bad:
        raise CampaignError(f"unknown [campaign] key(s) {_keys(bad)}; keys: {', '.join(sorted(CAMPAIGN_KEYS))}")
    for k in ("name", "scenario", "success"):
        if k not in c:
            raise CampaignError(f"[campaign] needs {k}")
    name = check_name(c["name"], "[campaign] name")
    sampling = c.get("sampling", "grid")
    if sampling not in SAMPLINGS:
        raise CampaignError(f"[campaign] sampling must be one of {', '.join(SAMPLINGS)}, got {sampling!r}")
    samples, seed = c.get("samples"), c.get("seed", 0)
    if sampling == "monte-carlo":
        if not (isinstance(samples, int) and not isinstance(samples, bool) and 1 <= samples <= MAX_RUNS):
            raise CampaignError(f"[campaign] samples must be an integer in 1..{MAX_RUNS} for monte-carlo, "
                                f"got {samples!r}")
    elif samples is not None:
        raise CampaignError("[campaign] samples applies to sampling = \"monte-carlo\" only")
    if not (isinstance(seed, int) and not isinstance(seed, bool) and seed >= 0):
        raise CampaignError(f"[campaign] seed must be a non-negative integer, got {seed!r}")
    try:
        success = Criteria(c["success"])
    except FtgcError as exc:
        raise CampaignError(f"[campaign] success: {exc}") from None
    base_damage = c.get("damage", "")
    if not isinstance(base_damage, str):
        raise CampaignError("[campaign] damage must be a damage string, e.g. \"rudder=stuck:2deg@3\"")
    models = c.get("models")
    if models is not None and not (isinstance(models, list) and all(isinstance(m, str) for m in models)):
        raise CampaignError("[campaign] models must be a list of model names (folders under models/)")

    controllers = _controllers(c.get("controllers"), c["scenario"])
    adapters = {s: ScenarioAdapter.for_scenario(s, models) for s in dict.fromkeys(k.scenario for k in controllers)}
    for k in controllers:
        ad = adapters[k.scenario]
        if "controller" in k.args and not ad.accepts_controller:
            raise CampaignError(f"controller {k.label!r}: scenario {k.scenario!r} takes no controller argument "
                                f"(name a scenario per controller: {{label = ..., scenario = ...}})")
        for a in k.args:
            if a != "controller" and a not in ad.arguments:
                raise CampaignError(f"controller {k.label!r}: scenario {k.scenario!r} has no argument {a!r}")
        if base_damage and not ad.accepts_damage:
            raise CampaignError(f"[campaign] damage: scenario {k.scenario!r} takes no damage")
    base_dist = doc.get("disturbances", {})
    if base_dist:
        disturbance_spec(base_dist)  # one line naming the bad entry
        for k in controllers:
            if not adapters[k.scenario].accepts_disturbances:
                raise CampaignError(f"[disturbances]: scenario {k.scenario!r} takes no disturbances")
    duration = c.get("duration_s", adapters[controllers[0].scenario].default_duration_s)
    if not _is_num(duration):
        raise CampaignError(f"[campaign] duration_s must be a number of seconds, got {duration!r}")
    try:
        check_range(float(duration), "[campaign] duration_s", *SIM_DURATION_S, "s", DURATION_WHY)
    except (FtgcError, OverflowError) as exc:
        raise CampaignError(str(exc) if isinstance(exc, FtgcError) else
                            f"[campaign] duration_s must be a number of seconds, got {duration!r}") from None

    raw = doc.get("parameters", {})
    if not isinstance(raw, dict):
        raise CampaignError("[parameters] must be a table of name = values")
    params = [_parameter(check_name(n, "parameter name"), v, sampling) for n, v in raw.items()]
    by_name = {p.name: p for p in params}
    for p in params:
        if p.form == "same_as":
            t = by_name.get(p.same_as)
            if t is None or t.form == "same_as" or t is p:
                raise CampaignError(f"[parameters] {p.name}: same_as {p.same_as!r} must name another parameter "
                                    f"that is not itself tied")
        for ad in adapters.values():
            try:
                ad.kind(p.name)
            except FtgcError as exc:
                raise CampaignError(f"[parameters] {exc}") from None
    report = _report(doc.get("report", {}), params, success)
    camp = Campaign(path, name, str(c.get("description", "")), c["scenario"], sampling, samples or 0, seed,
                    float(duration), base_damage, success, params, controllers, report, adapters,
                    disturbances=dict(base_dist))
    _check_values(camp)
    camp.code = code_identity()
    camp.runs = _expand(camp)
    return camp


def _controllers(spec: Any, scenario: str) -> list[Variant]:
    if not isinstance(scenario, str):
        raise CampaignError("[campaign] scenario must be a scenario name")
    if spec is None:
        return [Variant("default", scenario, {})]
    if not isinstance(spec, list) or not spec:
        raise CampaignError("[campaign] controllers must be a non-empty list of names or "
                            "{label = ..., scenario = ..., controller = ..., args = {...}} tables")
    out = []
    for e in spec:
        if isinstance(e, str):
            out.append(Variant(check_name(e, "controller"), scenario, {"controller": e}))
            continue
        if not isinstance(e, dict) or "label" not in e:
            raise CampaignError(f"[campaign] controllers: each entry is a name or a table with a label, got {e!r}")
        bad = sorted(set(e) - {"label", "scenario", "controller", "args", "metrics_suffix"})
        if bad:
            raise CampaignError(f"[campaign] controllers: unknown key(s) {_keys(bad)} in {e['label']!r}")
        label = check_name(e["label"], "controller label")
        args = e.get("args", {})
        if not isinstance(args, dict):
            raise CampaignError(f"[campaign] controllers: args of {label!r} must be a table of scenario arguments")
        args = dict(args)
        if "controller" in e:
            if not isinstance(e["controller"], str):
                raise CampaignError(f"[campaign] controllers: controller of {label!r} must be a name")
            args["controller"] = e["controller"]
        if not isinstance(e.get("scenario", scenario), str):
            raise CampaignError(f"[campaign] controllers: scenario of {label!r} must be a scenario name")
        suffix = e.get("metrics_suffix", "")
        if not isinstance(suffix, str):
            raise CampaignError(f"[campaign] controllers: metrics_suffix of {e['label']!r} must be a string")
        out.append(Variant(label, e.get("scenario", scenario), args, suffix))
    if len({k.label for k in out}) != len(out):
        raise CampaignError("[campaign] controllers: labels must differ")
    if any(k.metrics_suffix for k in out) and not all(k.metrics_suffix for k in out):
        raise CampaignError("[campaign] controllers: give every controller a metrics_suffix, or none")
    return out


def _report(r: Any, params: list[Parameter], success: Criteria) -> ReportSpec:
    if not isinstance(r, dict):
        raise CampaignError("[report] must be a table")
    bad = sorted(set(r) - REPORT_KEYS)
    if bad:
        raise CampaignError(f"unknown [report] key(s) {_keys(bad)}; keys: {', '.join(sorted(REPORT_KEYS))}")
    swept = [p.name for p in params if p.swept]
    m = r.get("map", swept[:2])
    if not (isinstance(m, list) and len(m) <= 2 and all(isinstance(x, str) for x in m)):
        raise CampaignError("[report] map must list one or two swept parameters")
    for x in m:
        if x not in swept:
            raise CampaignError(f"[report] map: {x!r} is not a swept parameter; swept: {', '.join(swept) or 'none'}")
    hist = r.get("histograms", sorted(success.thresholds()))
    if not (isinstance(hist, list) and all(isinstance(x, str) for x in hist)):
        raise CampaignError("[report] histograms must list metric names")
    order = r.get("worst_order", "max")
    if order not in ("max", "min"):
        raise CampaignError(f"[report] worst_order must be \"max\" or \"min\", got {order!r}")
    worst, bins = r.get("worst", 10), r.get("bins", 6)
    for k, v in (("worst", worst), ("bins", bins)):
        if not (isinstance(v, int) and not isinstance(v, bool) and 1 <= v <= 1000):
            raise CampaignError(f"[report] {k} must be an integer in 1..1000, got {v!r}")
    wb = r.get("worst_by", hist[0] if hist else None)
    if wb is not None and not isinstance(wb, str):
        raise CampaignError("[report] worst_by must name a metric")
    disp, by = _dispersion(r, params)
    return ReportSpec(list(m), list(hist), wb, order, worst, bins, disp, by, _criteria(r))


def _criteria(r: dict[str, Any]) -> dict[str, Criteria]:
    """[report] criteria = { name = "expression" }: more criteria the report counts (the success grammar)."""
    d = r.get("criteria", {})
    if not isinstance(d, dict):
        raise CampaignError('[report] criteria must be a table: name = "expression" (the success grammar)')
    out = {}
    for k, v in d.items():
        if not isinstance(v, str):
            raise CampaignError(f"[report] criteria.{k}: expected an expression as text, got {v!r}")
        try:
            out[k] = Criteria(v)
        except FtgcError as exc:
            raise CampaignError(f"[report] criteria.{k}: {exc}") from None
    return out


def _dispersion(r: dict[str, Any], params: list[Parameter]) -> tuple[dict[str, tuple[float, float]], str | None]:
    """[report] dispersion = { metric = [lo, hi] } (inf / -inf for one side) and dispersion_by = a parameter (it
    groups the criteria counts too)."""
    d = r.get("dispersion", {})
    if not isinstance(d, dict):
        raise CampaignError("[report] dispersion must be a table: metric = [lo, hi] (inf or -inf for no limit)")
    out = {}
    for k, v in d.items():
        ok = isinstance(v, list) and len(v) == 2 and all(_is_num(x) for x in v)
        if not ok or math.isnan(float(v[0])) or math.isnan(float(v[1])) or float(v[0]) > float(v[1]) \
                or (math.isinf(float(v[0])) and math.isinf(float(v[1]))):
            raise CampaignError(f"[report] dispersion.{k}: expected [lo, hi] with lo <= hi and at least one of them "
                                f"finite (inf or -inf for no limit), got {v!r}")
        out[k] = (float(v[0]), float(v[1]))
    by = r.get("dispersion_by")
    if by is not None:
        listed = [p.name for p in params if p.swept and p.form in ("values", "choice", "linspace")]
        if by not in listed:
            raise CampaignError(f"[report] dispersion_by: {by!r} is not a swept parameter with listed values; "
                                f"those are: {', '.join(listed) or 'none'}")
        if not out and not r.get("criteria"):
            raise CampaignError("[report] dispersion_by needs a [report] dispersion or criteria table")
    return out, by


def _check_values(c: Campaign) -> None:
    """Each parameter's values (or range ends) one at a time, so a bad range names its parameter."""
    for p in c.parameters:
        for ad in c.adapters.values():
            k = ad.kind(p.name)
            if k == "argument":
                for v in p.endpoints():
                    why = ad.bad_argument(p.name, v)
                    if why:
                        raise CampaignError(f"[parameters] {p.name}: {why}")
            if k in ("onset", "item_onset"):
                for v in p.endpoints():
                    if not (_is_num(v) and math.isfinite(v) and v >= 0):
                        raise CampaignError(f"[parameters] {p.name}: onset times must be numbers >= 0 s, got {v!r}")
            elif k == "disturbance":
                for v in p.endpoints():
                    disturbance_spec({**c.disturbances, p.name: v}, f"[parameters] {p.name} = {v!r}")
            elif k in ("damage", "stuck"):
                words = ("hold", "min", "max") if k == "stuck" else ("out",) if p.name.startswith("engine") else ()
                for v in p.endpoints():
                    # a number, or one of the words: text is never spliced into the damage string as it is
                    if isinstance(v, bool) or not (_is_num(v) or v in words):
                        what = f"a number or {', '.join(map(repr, words))}" if words else "a number"
                        raise CampaignError(f"[parameters] {p.name}: bad value {v!r} ({what})")
                    try:
                        ad.validate_damage(ad.call({p.name: v})[0])
                    except FtgcError as exc:
                        raise CampaignError(f"[parameters] {p.name}: {exc}") from None


def _points(c: Campaign) -> list[dict[str, Any]]:
    order = [p.name for p in c.parameters]

    def fill(pt: dict[str, Any]) -> dict[str, Any]:
        for p in c.parameters:
            if p.form == "same_as":
                pt[p.name] = pt[p.same_as]
        return {n: pt[n] for n in order}

    if c.sampling == "grid":
        free = [p for p in c.parameters if p.form != "same_as"]
        n = math.prod(len(p.values) for p in free)
        if n > MAX_RUNS:
            raise CampaignError(f"the grid has {n} points, more than {MAX_RUNS}")
        names = [p.name for p in free]
        return [fill(dict(zip(names, combo))) for combo in itertools.product(*(p.values for p in free))]
    pts = []
    for i in range(c.samples):
        # one generator per sample index: sample i does not depend on how many samples there are
        rng = np.random.default_rng([c.seed, i])
        pts.append(fill({p.name: p.sample(rng) for p in c.parameters if p.form != "same_as"}))
    return pts


def _expand(c: Campaign) -> list[Run]:
    pts = _points(c)
    if len(pts) * len(c.controllers) > MAX_RUNS:
        raise CampaignError(f"{len(pts)} points x {len(c.controllers)} controllers is more than {MAX_RUNS} runs")
    runs: list[Run] = []
    checked: set[tuple[str, str]] = set()
    for pt in pts:
        for k in c.controllers:
            ad = c.adapters[k.scenario]
            damage, kwargs = ad.call(pt, c.damage, c.disturbances if ad.accepts_disturbances else None)
            kwargs = {**kwargs, **k.args}
            if (k.scenario, damage) not in checked:
                try:
                    ad.validate_damage(damage)
                    disturbance_spec(kwargs.get("disturbances"))
                except FtgcError as exc:
                    raise CampaignError(f"run {len(runs)} ({', '.join(f'{a}={b}' for a, b in pt.items())}): "
                                        f"{exc}") from None
                checked.add((k.scenario, damage))
            call = run_key(k.scenario, damage if ad.accepts_damage else "", kwargs, c.duration_s)
            # the row's key: the call, the controller's share of it and the code that flies it
            key = hashlib.sha256(f"{call} {k.metrics_suffix} {c.code}".encode()).hexdigest()[:16]
            runs.append(Run(len(runs), key, k.scenario, k.label, dict(pt), damage, kwargs, c.duration_s,
                            ad.accepts_damage, call, k.metrics_suffix))
    keys = [r.key for r in runs]
    if len(set(keys)) != len(keys):
        dup = next(r for r in runs if keys.count(r.key) > 1)
        raise CampaignError(f"two runs make the same call (e.g. run {dup.index}: {dup.damage or dup.kwargs}); "
                            "a parameter has no effect or values repeat")
    return runs
