"""Checks of user-given numbers and folders, shared by the commands (and new options): each bound says why it is
what it is, and each check runs before any work, with one line that names the option.

    p.add_argument("--duration", type=bounded("--duration", *SIM_DURATION_S, unit="s", why=DURATION_WHY))
    out = check_out_dir(args.out, "--out")     # a folder we can write, made if missing
"""

from __future__ import annotations

import argparse
import math
import os
import re
import tempfile
from collections.abc import Callable
from pathlib import Path

from .errors import FtgcError

# One simulated flight: at least 1 s (every scenario's metrics need a second of flight: shorter runs are all
# empty windows; a control step is 5-20 ms) and at most one hour (3600 s: ~720 000 steps at 5 ms, a few hundred MB
# of time series; longer is a campaign's job, not one run's).
SIM_DURATION_S = (1.0, 3600.0)
DURATION_WHY = "shorter flights have no metrics; an hour is the most one flight may take"
# Airspeed: the aircraft models are subsonic (no compressibility in their aerodynamics): up to Mach 1 at sea level.
SPEED_MPS = (0.0, 340.0)
# Angles [deg]: flight-path and angle of attack strictly inside +-90; turn rate up to a quarter turn per second
# (transport aircraft turn at 3 deg/s).
ANGLE_DEG = (-90.0, 90.0)
TURN_RATE_DPS = (-90.0, 90.0)
_NUMBER = re.compile(r"[+-]?(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?")


def parse_number(text: str, what: str) -> float:
    """A decimal number written the usual way (inf/nan are read, for check_range to refuse with the range); no
    '1_000' or hex (float() takes the first)."""
    t = text.strip()
    if not (_NUMBER.fullmatch(t) or t.lower().lstrip("+-") in ("inf", "infinity", "nan")):
        raise FtgcError(f"{what}: expected a number, got {text!r}")
    return float(t)


def check_range(v: float, what: str, lo: float, hi: float, unit: str = "", why: str = "", lo_open: bool = False,
                hi_open: bool = False) -> float:
    """v in [lo, hi] (or open at either end), finite; the message states the range and why."""
    u = f" {unit}" if unit else ""
    ok = math.isfinite(v) and (lo < v if lo_open else lo <= v) and (v < hi if hi_open else v <= hi)
    if not ok:
        rng = f"{'(' if lo_open else '['}{lo:g}, {hi:g}{')' if hi_open else ']'}{u}"
        raise FtgcError(f"{what} must be in {rng}" + (f" ({why})" if why else "") + f", got {v:g}{u}")
    return v


def bounded(what: str, lo: float, hi: float, unit: str = "", why: str = "", lo_open: bool = False,
            hi_open: bool = False) -> Callable[[str], float]:
    """An argparse type: a number in the range, else argparse's one-line usage error naming the option."""
    def parse(text: str) -> float:
        try:
            return check_range(parse_number(text, what), what, lo, hi, unit, why, lo_open, hi_open)
        except FtgcError as exc:
            raise argparse.ArgumentTypeError(str(exc).removeprefix(f"{what}: ").removeprefix(f"{what} ")) from None
    parse.__name__ = what  # argparse names the type in some messages
    return parse


def bounded_int(what: str, lo: int, hi: int, why: str = "") -> Callable[[str], int]:
    """An argparse type: a whole number in lo..hi (written plainly: no '1_000', '1e3' or '0x10')."""
    def parse(text: str) -> int:
        t = text.strip()
        if not re.fullmatch(r"[+-]?\d+", t):
            raise argparse.ArgumentTypeError(f"expected a whole number, got {text!r}")
        v = int(t)
        if not lo <= v <= hi:
            raise argparse.ArgumentTypeError(f"must be in {lo}..{hi}" + (f" ({why})" if why else "") + f", got {v}")
        return v
    parse.__name__ = what
    return parse


def check_out_dir(path: Path, what: str = "--out") -> Path:
    """A folder we can write into: made if missing; a file, a read-only folder or a name too long for the file
    system is refused before any work is done."""
    path = Path(path)
    for part in path.parts:
        if len(os.fsencode(part)) > 255:
            raise FtgcError(f"{what}: a folder name of {len(os.fsencode(part))} bytes is longer than the file "
                            "system allows (255)")
    if path.exists() and not path.is_dir():
        raise FtgcError(f"{what} {path} is a file, not a folder; give a folder")
    try:
        path.mkdir(parents=True, exist_ok=True)
        with tempfile.NamedTemporaryFile(dir=path, prefix=".ftgc-probe-"):
            pass
    except FileExistsError:
        raise FtgcError(f"{what} {path}: a part of the path is a file, not a folder") from None
    except NotADirectoryError:
        raise FtgcError(f"{what} {path}: a part of the path is a file, not a folder") from None
    except PermissionError:
        raise FtgcError(f"{what} {path} is not writable; give a folder you can write to") from None
    except OSError as exc:
        raise FtgcError(f"{what} {path} cannot be written ({exc.strerror})") from None
    return path


SIM_OUTPUTS = ("timeseries.csv", "metrics.json", "run.json")  # and *.png: what a run writes (scenarios/base.py)


def previous_outputs(out: Path) -> set[str]:
    """Files of ``out`` an earlier run wrote: those its run.json lists (or, for a run.json without the list, the
    names every run writes and its PNGs)."""
    import json

    if not out.is_dir():
        return set()
    try:
        doc = json.loads((out / "run.json").read_text())
        listed = doc.get("files") if isinstance(doc, dict) else None
    except (OSError, ValueError):
        doc, listed = None, None
    if isinstance(listed, list) and all(isinstance(n, str) and Path(n).name == n for n in listed):
        return set(listed) | {"run.json"}
    if doc is None:
        return set()
    return {p.name for p in out.iterdir() if p.is_file() and (p.name in SIM_OUTPUTS or p.suffix == ".png")}


def check_sim_out(out: Path, what: str = "--out") -> Path:
    """check_out_dir, and the folder holds nothing but an earlier run's outputs (which the new run replaces):
    a folder of other files is refused, so a run neither mixes its files with another's nor overwrites yours."""
    out = check_out_dir(out, what)
    prev = previous_outputs(out)
    other = sorted(p.name for p in out.iterdir() if p.name not in prev and not p.name.startswith(".ftgc-probe-"))
    if other:
        more = f" and {len(other) - 3} more" if len(other) > 3 else ""
        raise FtgcError(f"{what} {out} holds files that are not an earlier run's outputs "
                        f"({', '.join(other[:3])}{more}); give an empty or new folder")
    return out

