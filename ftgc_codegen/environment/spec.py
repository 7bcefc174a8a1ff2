"""Parsing of the disturbance flags of ``ftgc-gen sim`` and of a campaign's disturbance entries.

One ``DisturbanceSpec`` holds what was asked for (validated, SI); ``DisturbanceSpec.build(dt=..., input_names=...,
wingspan=..., track_rad=...)`` binds it to an aircraft and returns the ``Disturbances`` bundle a run steps. The
syntax of each flag is in docs/disturbances.md; every malformed value gives one line (``DisturbanceSpecError``).
"""

from __future__ import annotations

import argparse
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

from .perturb import Perturbation
from .sensors import DIMENSION, STATE_NAMES
from .turbulence import LEVELS, level_parameters
from .units import (
    DEG,
    FT,
    SI_UNIT,
    DisturbanceSpecError,
    check_range,
    choice,
    fields,
    number,
    quantity,
    require,
    split_items,
    split_onset,
)
from .wind import BoundaryLayer, Crosswind, Gust, LinearShear, Microburst, SteadyWind

MAX_SEED = 2**63 - 1


@dataclass(frozen=True)
class TurbulenceSpec:
    level: str
    w20: float  # m/s, wind at 20 ft (low-altitude intensity)
    poe_row: int  # exceedance row (medium/high-altitude intensity)
    seed: int | None = None  # None: the bundle's seed
    frame: str = "heading"
    spec: str = ""


@dataclass(frozen=True)
class SensorSpec:
    values: Mapping[str, float]  # channel -> SI (noise sigma or bias)
    typical: bool = False
    spec: str = ""


@dataclass(frozen=True)
class LagSpec:
    all_surfaces: float | None  # s
    per_input: Mapping[str, float]  # input name -> s
    spec: str = ""


# --- one parser per item kind -------------------------------------------------------------------------------------

def _angle_deg(text: str, label: str, what: str, lo: float, hi: float) -> float:
    v = quantity(text, "angle", label, what)
    check_range(v / DEG, lo, hi, label, what, " deg")
    return v


def _speed(text: str, label: str, what: str, lo: float | None, hi: float | None) -> float:
    v = quantity(text, "speed", label, what)
    check_range(v, lo, hi, label, what, " m/s")
    return v


def _length(text: str, label: str, what: str, lo: float | None, hi: float | None, *, open_lo: bool = False) -> float:
    v = quantity(text, "length", label, what)
    if open_lo and lo is not None and v <= lo:
        raise DisturbanceSpecError(f"{label}: {what} must be > {lo:g} m, got {text!r}")
    check_range(v, lo, hi, label, what, " m")
    return v


def parse_wind(text: str, label: str) -> SteadyWind:
    f = fields(text, label, ("from", "speed", "up"))
    require(f, ("from", "speed"), label)
    return SteadyWind(_angle_deg(f["from"], label, "from", 0.0, 360.0), _speed(f["speed"], label, "speed", 0.0, 100.0),
                      _speed(f["up"], label, "up", -30.0, 30.0) if "up" in f else 0.0, text)


def parse_crosswind(text: str, label: str) -> Crosswind:
    f = fields(text, label, ("speed", "side", "track"), positional="speed")
    require(f, ("speed",), label)
    v = _speed(f["speed"], label, "speed", -100.0, 100.0)
    if "side" in f and choice(f["side"], ("right", "left"), label, "side") == "left":
        v = -v
    trk = _angle_deg(f["track"], label, "track", 0.0, 360.0) if "track" in f else None
    return Crosswind(v, trk, text)


def parse_turbulence(text: str, label: str) -> TurbulenceSpec:
    f = fields(text, label, ("level", "seed", "frame", "w20"), positional="level")
    require(f, ("level",), label)
    level = choice(f["level"], LEVELS, label, "level")
    w20, row = level_parameters(level)
    if "w20" in f:
        w20 = _speed(f["w20"], label, "w20", 0.0, 100.0)
    seed = parse_seed(f["seed"], label) if "seed" in f else None
    frame = choice(f["frame"], ("heading", "body"), label, "frame") if "frame" in f else "heading"
    return TurbulenceSpec(level, w20, row, seed, frame, text)


def parse_gust(text: str, label: str) -> Gust:
    body, onset = split_onset(text, label)
    f = fields(body, label, ("amp", "length", "axis", "shape"))
    require(f, ("amp", "length", "axis"), label)
    amp = _speed(f["amp"], label, "amp", -50.0, 50.0)
    length = _length(f["length"], label, "length", 0.0, 10000.0, open_lo=True)
    axis = choice(f["axis"], ("u", "v", "w", "n", "e", "d"), label, "axis")
    shape = choice(f["shape"], ("ramp", "pulse"), label, "shape") if "shape" in f else "ramp"
    return Gust(amp, length, axis, 0.0 if onset is None else onset, shape, text)


def parse_shear(text: str, label: str) -> BoundaryLayer | LinearShear | Microburst:
    kinds = ("log", "power", "linear", "microburst")
    head = text.split(",", 1)[0].strip().lower()
    kind = head.split("=", 1)[1].strip() if head.startswith("kind=") else head
    kind = choice(kind, kinds, label, "shear kind")
    if kind in ("log", "power"):
        f = fields(text, label, ("kind", "z0", "category", "exp", "href", "top") if kind == "log"
                   else ("kind", "exp", "href", "top"), positional="kind")
        href = _length(f["href"], label, "href", 0.0, 3000.0, open_lo=True) if "href" in f else 20.0 * FT
        top = _length(f["top"], label, "top", 0.0, 10000.0, open_lo=True) if "top" in f else 1000.0 * FT
        if top < href:
            raise DisturbanceSpecError(f"{label}: top {top:g} m is below href {href:g} m")
        if kind == "log":
            if "z0" in f and "category" in f:
                raise DisturbanceSpecError(f"{label}: give z0 or category, not both")
            z0 = 0.15 * FT  # MIL-F-8785C: Category C (terminal) flight phases
            if "category" in f:
                z0 = {"c": 0.15 * FT, "other": 2.0 * FT}[choice(f["category"], ("c", "other"), label, "category")]
            if "z0" in f:
                z0 = _length(f["z0"], label, "z0", 0.0, None, open_lo=True)
            if not z0 < min(href, 3.0 * FT):
                raise DisturbanceSpecError(f"{label}: z0 {z0:g} m must be below 3 ft and below href")
            return BoundaryLayer("log", z0=z0, href=href, top=top, spec=text)
        n = number(f["exp"], label, "exp") if "exp" in f else 1.0 / 7.0
        check_range(n, 0.0, 1.0, label, "exp")
        if n == 0.0:
            raise DisturbanceSpecError(f"{label}: exp must be > 0")
        return BoundaryLayer("power", exponent=n, href=href, top=top, spec=text)
    if kind == "linear":
        f = fields(text, label, ("kind", "from", "speed", "h0", "h1"), positional="kind")
        require(f, ("from", "speed", "h0", "h1"), label)
        h0 = _length(f["h0"], label, "h0", 0.0, 20000.0)
        h1 = _length(f["h1"], label, "h1", 0.0, 20000.0)
        if h0 == h1:
            raise DisturbanceSpecError(f"{label}: h0 and h1 must differ")
        return LinearShear(_angle_deg(f["from"], label, "from", 0.0, 360.0),
                           _speed(f["speed"], label, "speed", -100.0, 100.0), h0, h1, text)
    f = fields(text, label, ("kind", "north", "east", "radius", "outflow", "zstar", "eps"), positional="kind")
    require(f, ("north", "east", "radius", "outflow"), label)
    zstar = _length(f["zstar"], label, "zstar", 0.0, 5000.0, open_lo=True) if "zstar" in f else 600.0
    eps = _length(f["eps"], label, "eps", 0.0, 5000.0, open_lo=True) if "eps" in f else 30.0
    if not eps < zstar:
        raise DisturbanceSpecError(f"{label}: eps {eps:g} m must be below zstar {zstar:g} m")
    return Microburst(_length(f["north"], label, "north", -1e6, 1e6), _length(f["east"], label, "east", -1e6, 1e6),
                      _length(f["radius"], label, "radius", 0.0, 20000.0, open_lo=True),
                      _speed(f["outflow"], label, "outflow", 0.0, 100.0), zstar, eps, text)


STATE_NAMES_LOWER = tuple(n.lower() for n in STATE_NAMES)
_CHANNEL = {n.lower(): n for n in STATE_NAMES}
# bounds of a sensor value per dimension, in display units
_SENSOR_MAX = {"speed": (20.0, "m/s", 1.0), "angle": (30.0, "deg", DEG), "rate": (30.0, "deg/s", DEG),
               "length": (1000.0, "m", 1.0)}


def parse_sensor(text: str, label: str, *, bias: bool) -> SensorSpec:
    f = fields(text, label, ("preset",) + STATE_NAMES_LOWER, positional="preset")
    typical = False
    if "preset" in f:
        typical = choice(f.pop("preset"), ("typical",), label, "preset") == "typical"
    vals: dict[str, float] = {}
    for k, v in f.items():
        ch = _CHANNEL[k]
        dim = DIMENSION[ch]
        x = quantity(v, dim, label, ch)
        hi, unit, scale = _SENSOR_MAX[dim]
        check_range(x / scale, -hi if bias else 0.0, hi, label, ch, " " + unit)
        vals[ch] = x
    if not typical and not vals:
        raise DisturbanceSpecError(f"{label}: give 'typical' or CHANNEL=VALUE items; channels: "
                                   f"{', '.join(STATE_NAMES)}")
    return SensorSpec(vals, typical, text)


def _seconds(text: str, label: str, what: str, hi: float) -> float:
    v = quantity(text, "time", label, what, bare_ok=True)
    check_range(v, 0.0, hi, label, what, " s")
    return v


def parse_lag(text: str, label: str) -> LagSpec:
    allv: float | None = None
    per: dict[str, float] = {}
    for tok in (t.strip() for t in text.split(",")):
        if not tok:
            continue
        if "=" in tok:
            k, v = (s.strip() for s in tok.split("=", 1))
            if not k:
                raise DisturbanceSpecError(f"{label}: {tok!r} has no actuator name")
        else:
            k, v = "all", tok
        if k == "all":
            if allv is not None:
                raise DisturbanceSpecError(f"{label}: the lag of all surfaces given twice")
            allv = _seconds(v, label, "lag", 10.0)
        else:
            if k in per:
                raise DisturbanceSpecError(f"{label}: {k!r} given twice")
            per[k] = _seconds(v, label, f"lag of {k}", 10.0)
    if allv is None and not per:
        raise DisturbanceSpecError(f"{label}: give a time constant in s (all surfaces) or NAME=TAU items")
    return LagSpec(allv, per, text)


def parse_delay(text: str, label: str) -> float:
    return _seconds(text, label, "delay", 2.0)


_PERTURB_MAX = {"Vt": 50.0, "alpha": 30.0, "beta": 30.0, "phi": 90.0, "theta": 90.0, "psi": 360.0, "p": 60.0,
                "q": 60.0, "r": 60.0, "xe": 10000.0, "ye": 10000.0, "h": 10000.0}


def parse_perturb(text: str, label: str) -> list[Perturbation]:
    out: list[Perturbation] = []
    for tok in (t.strip() for t in text.split(",")):
        if not tok:
            continue
        body, onset = split_onset(tok, f"{label} item {tok!r}")
        if "=" not in body:
            raise DisturbanceSpecError(f"{label}: {tok!r} needs STATE=VALUE[@ONSET]; states: {', '.join(STATE_NAMES)}")
        k, v = (s.strip() for s in body.split("=", 1))
        ch = _CHANNEL.get(k.lower())
        if ch is None:
            raise DisturbanceSpecError(f"{label}: unknown state {k!r}; states: {', '.join(STATE_NAMES)}")
        dim = DIMENSION[ch]
        x = quantity(v, dim, label, ch)
        scale = 1.0 if dim in ("speed", "length") else DEG
        unit = {"speed": " m/s", "length": " m", "angle": " deg", "rate": " deg/s"}[dim]
        check_range(x / scale, -_PERTURB_MAX[ch], _PERTURB_MAX[ch], label, ch, unit)
        out.append(Perturbation(ch, x, 0.0 if onset is None else onset, tok))
    if not out:
        raise DisturbanceSpecError(f"{label}: give STATE=VALUE[@ONSET] items, e.g. alpha=1.5deg@5")
    return out


def parse_seed(text: str, label: str) -> int:
    t = text.strip()
    if not t.isdigit():
        raise DisturbanceSpecError(f"{label}: seed must be a whole number >= 0, got {text!r}")
    v = int(t)
    if v > MAX_SEED:
        raise DisturbanceSpecError(f"{label}: seed {v} above {MAX_SEED}")
    return v


# --- the spec -----------------------------------------------------------------------------------------------------

# name, CLI flag, several items allowed, metavar, help
KINDS: tuple[tuple[str, str, bool, str, str], ...] = (
    ("wind", "--wind", True, "SPEC", "steady wind, e.g. 'from=270deg,speed=15kt[,up=1mps]'"),
    ("crosswind", "--crosswind", True, "SPEC",
     "wind across the runway/track: 15kt (from the right), -15kt or '15kt,side=left' (from the left), "
     "[track=DEG]"),
    ("turbulence", "--turbulence", False, "LEVEL",
     "Dryden turbulence (MIL-F-8785C): light|moderate|severe[,seed=N][,frame=heading|body][,w20=SPEED]"),
    ("gust", "--gust", True, "SPEC",
     "1-cosine discrete gust: 'amp=5mps,length=120m,axis=u|v|w|n|e|d[,shape=ramp|pulse]@ONSET_S'"),
    ("shear", "--shear", True, "SPEC",
     "wind shear: 'log[,z0=..|category=c|other]', 'power[,exp=1/7]', 'linear,from=..,speed=..,h0=..,h1=..', "
     "'microburst,north=..,east=..,radius=..,outflow=..'"),
    ("sensor_noise", "--sensor-noise", False, "SPEC",
     "white measurement noise (one sample's sigma): typical or 'alpha=0.1deg,q=0.05degps'"),
    ("sensor_bias", "--sensor-bias", False, "SPEC",
     "constant measurement bias: 'alpha=0.2deg,...' or typical (drawn once per run from the typical sigmas)"),
    ("actuator_lag", "--actuator-lag", False, "TAU", "first-order actuator lag [s]: 0.1 (all surfaces) or "
     "'elevator=0.1,aileron=0.08,throttle=0.5'"),
    ("delay", "--delay", False, "SECONDS", "transport delay of every input [s], a whole number of steps"),
    ("perturb", "--perturb", True, "SPEC", "state jumps: 'alpha=1.5deg@5, q=3degps@5' (deg, rad, degps, radps, "
     "mps, kt, m, ft)"),
    ("seed", "--seed", False, "N", "seed of every random disturbance (default 0)"),
)
NAMES = tuple(k[0] for k in KINDS)
FLAG = {k[0]: k[1] for k in KINDS}
_MULTI = {k[0]: k[2] for k in KINDS}


@dataclass(frozen=True)
class DisturbanceSpec:
    """What disturbances a run gets (SI, validated); empty = none. ``args`` reproduces it on the CLI."""

    winds: tuple[SteadyWind, ...] = ()
    crosswinds: tuple[Crosswind, ...] = ()
    turbulence: TurbulenceSpec | None = None
    gusts: tuple[Gust, ...] = ()
    profile: BoundaryLayer | None = None
    layers: tuple[LinearShear, ...] = ()
    microbursts: tuple[Microburst, ...] = ()
    sensor_noise: SensorSpec | None = None
    sensor_bias: SensorSpec | None = None
    lag: LagSpec | None = None
    delay_s: float = 0.0
    perturbations: tuple[Perturbation, ...] = ()
    seed: int | None = None
    args: tuple[tuple[str, str], ...] = field(default=())

    @property
    def is_empty(self) -> bool:
        return not (self.winds or self.crosswinds or self.turbulence or self.gusts or self.profile or self.layers
                    or self.microbursts or self.sensor_noise or self.sensor_bias or self.lag or self.delay_s
                    or self.perturbations)

    @property
    def has_wind(self) -> bool:
        """Any air-mass motion: steady wind, crosswind, turbulence, gust, shear layer or microburst."""
        return bool(self.winds or self.crosswinds or self.turbulence or self.gusts or self.layers
                    or self.microbursts)

    def cli_args(self) -> list[str]:
        """The ``ftgc-gen sim`` arguments that give this spec (for a rerun command)."""
        return [a for flag, text in self.args for a in (flag, text)]

    def build(self, *, dt: float, input_names: Sequence[str], wingspan: float | None = None,
              track_rad: float = 0.0, surfaces: Sequence[str] | None = None, ground_altitude: float = 0.0):
        """The ``Disturbances`` of one run: ``dt`` the plant/controller step [s]; ``input_names`` the plant's inputs
        in order; ``wingspan`` [m] (needed by turbulence); ``track_rad`` the runway/track heading for --crosswind;
        ``surfaces`` the inputs a single --actuator-lag value applies to (default: every input);
        ``ground_altitude`` [m] the ground's h (heights above ground drive shear and turbulence)."""
        from .bundle import Disturbances

        return Disturbances(self, dt=dt, input_names=input_names, wingspan=wingspan, track_rad=track_rad,
                            surfaces=surfaces, ground_altitude=ground_altitude)


def _assemble(texts: Mapping[str, list[str]], label_of) -> DisturbanceSpec:
    kw: dict = {}
    args: list[tuple[str, str]] = []
    for name in NAMES:
        items = texts.get(name, [])
        if not items:
            continue
        if not _MULTI[name] and len(items) > 1:
            raise DisturbanceSpecError(f"{label_of(name, items[1])}: given twice (once is allowed)")
        parsed = []
        for text in items:
            lab = label_of(name, text)
            args.append((FLAG[name], text))
            if name == "wind":
                parsed.append(parse_wind(text, lab))
            elif name == "crosswind":
                parsed.append(parse_crosswind(text, lab))
            elif name == "turbulence":
                kw["turbulence"] = parse_turbulence(text, lab)
            elif name == "gust":
                parsed.append(parse_gust(text, lab))
            elif name == "shear":
                parsed.append(parse_shear(text, lab))
            elif name == "sensor_noise":
                kw["sensor_noise"] = parse_sensor(text, lab, bias=False)
            elif name == "sensor_bias":
                kw["sensor_bias"] = parse_sensor(text, lab, bias=True)
            elif name == "actuator_lag":
                kw["lag"] = parse_lag(text, lab)
            elif name == "delay":
                kw["delay_s"] = parse_delay(text, lab)
            elif name == "perturb":
                parsed.extend(parse_perturb(text, lab))
            elif name == "seed":
                kw["seed"] = parse_seed(text, lab)
        # the same item twice is a mistake, not a doubling
        seen: dict = {}
        for p in parsed:
            key = (type(p).__name__,) + tuple(v for k, v in vars(p).items() if k != "spec")
            if name == "perturb":
                key = (p.state, p.onset)
            if key in seen:
                what = f"{p.state} at {p.onset:g} s" if name == "perturb" else repr(p.spec)
                raise DisturbanceSpecError(f"{label_of(name, p.spec)}: duplicate item ({what} given twice)")
            seen[key] = p
        if name == "wind":
            kw["winds"] = tuple(parsed)
        elif name == "crosswind":
            kw["crosswinds"] = tuple(parsed)
        elif name == "gust":
            kw["gusts"] = tuple(parsed)
        elif name == "perturb":
            kw["perturbations"] = tuple(parsed)
        elif name == "shear":
            prof = [p for p in parsed if isinstance(p, BoundaryLayer)]
            if len(prof) > 1:
                raise DisturbanceSpecError(f"{label_of(name, prof[1].spec)}: one boundary-layer profile (log or "
                                           "power) at most")
            kw["profile"] = prof[0] if prof else None
            kw["layers"] = tuple(p for p in parsed if isinstance(p, LinearShear))
            kw["microbursts"] = tuple(p for p in parsed if isinstance(p, Microburst))
    if kw.get("profile") is not None and not (kw.get("winds") or kw.get("crosswinds")):
        raise DisturbanceSpecError(f"{label_of('shear', kw['profile'].spec)}: a {kw['profile'].kind} profile shapes "
                                   "the steady wind; give --wind or --crosswind too")
    return DisturbanceSpec(**kw, args=tuple(args))


# --- CLI ----------------------------------------------------------------------------------------------------------

def add_arguments(parser: argparse.ArgumentParser) -> None:
    """The disturbance flags, in their own help group (all off by default)."""
    g = parser.add_argument_group("disturbances (off by default; units and sources: docs/disturbances.md)")
    for name, flag, multi, metavar, help_ in KINDS:
        g.add_argument(flag, dest=f"dist_{name}", action="append", metavar=metavar,
                       help=help_ + (" (repeatable; ';' separates items)" if multi else ""))


def spec_from_args(args: argparse.Namespace) -> DisturbanceSpec:
    texts: dict[str, list[str]] = {}
    for name in NAMES:
        vals = getattr(args, f"dist_{name}", None) or []
        out: list[str] = []
        for v in vals:
            out.extend(split_items(v) if _MULTI[name] else [v.strip()])
            if not _MULTI[name] and not v.strip():
                raise DisturbanceSpecError(f"{FLAG[name]}: empty value")
        texts[name] = out
    return _assemble(texts, lambda name, text: f"{FLAG[name]} {text!r}")


def from_args(args: argparse.Namespace, **build_kw):
    """``Disturbances`` from parsed CLI arguments (``add_arguments``) and the run's aircraft data (see
    ``DisturbanceSpec.build``)."""
    return spec_from_args(args).build(**build_kw)


# --- campaign tables ----------------------------------------------------------------------------------------------

def _value_text(v: object, where: str) -> str:
    if isinstance(v, bool) or not isinstance(v, (str, int, float)):
        raise DisturbanceSpecError(f"{where}: expected a string or a number, got {type(v).__name__} {v!r}")
    if isinstance(v, float) and not math.isfinite(v):
        raise DisturbanceSpecError(f"{where}: must be finite, got {v!r}")
    return v.strip() if isinstance(v, str) else repr(v)


def _item_text(name: str, v: object, where: str) -> list[str]:
    if isinstance(v, Mapping):
        onset = None
        toks = []
        for k, x in v.items():
            k = str(k).strip().lower()
            if k == "onset" and name in ("gust", "perturb"):
                onset = _value_text(x, f"{where}.onset")
                continue
            toks.append(f"{k}={_value_text(x, f'{where}.{k}')}")
        if name == "perturb":
            return [",".join(t + (f"@{onset}" if onset is not None else "") for t in toks)]
        return [",".join(toks) + (f"@{onset}" if onset is not None else "")]
    t = _value_text(v, where)
    return split_items(t) if _MULTI[name] else [t]


def spec_from_mapping(d: Mapping[str, object], where: str = "disturbances") -> DisturbanceSpec:
    """A spec from a campaign table: keys as the flags without '--' (sensor_noise or sensor-noise), values the
    flags' strings, numbers (seconds, seed), tables of KEY = VALUE (one item) or lists of those."""
    if not isinstance(d, Mapping):
        raise DisturbanceSpecError(f"{where}: expected a table of disturbances, got {type(d).__name__}")
    texts: dict[str, list[str]] = {}
    for key, v in d.items():
        name = str(key).strip().lower().replace("-", "_")
        if name not in NAMES:
            raise DisturbanceSpecError(f"{where}: unknown disturbance {key!r}; disturbances: {', '.join(NAMES)}")
        w = f"{where}.{name}"
        if name in texts:
            raise DisturbanceSpecError(f"{w}: given twice")
        vals = v if isinstance(v, (list, tuple)) else [v]
        if not _MULTI[name] and len(vals) != 1:
            raise DisturbanceSpecError(f"{w}: takes one value, got {len(vals)}")
        out: list[str] = []
        for i, x in enumerate(vals):
            out.extend(_item_text(name, x, f"{w}[{i}]" if len(vals) > 1 else w))
        texts[name] = out
    return _assemble(texts, lambda name, text: f"{where}.{name} {text!r}")


def from_mapping(d: Mapping[str, object], where: str = "disturbances", **build_kw):
    """``Disturbances`` from a campaign table (``spec_from_mapping``) and the run's aircraft data."""
    return spec_from_mapping(d, where).build(**build_kw)


__all__ = ["DisturbanceSpec", "TurbulenceSpec", "SensorSpec", "LagSpec", "add_arguments", "spec_from_args",
           "from_args", "spec_from_mapping", "from_mapping", "SI_UNIT"]
