"""ftgc-gen trim MODEL: trim an aircraft (optionally damaged) and print the trimmed state, controls, residuals.

Units: altitude in --alt-unit (m default, ft), speed in --speed-unit (m/s default, kt) of --speed-kind (TAS default,
EAS); GTM conditions are usually quoted in ft and knots EAS (data/gtm/README.md, nasa_trim_locus.png: 800 ft, EAS kt).
The output (text and --json) is SI with units in the key names, plus the request echoed in its own units.
"""

from __future__ import annotations

import argparse
import json
import math

from ..errors import FtgcError

HELP = "trim an aircraft for level, climbing or turning flight (optionally damaged)"
KT = 1852.0 / 3600.0  # m/s per knot (international knot)
FT = 0.3048  # m per ft
SPEED_UNITS = {"mps": 1.0, "kt": KT}
ALT_UNITS = {"m": 1.0, "ft": FT}


def configure(parser: argparse.ArgumentParser) -> None:
    parser.formatter_class = argparse.RawDescriptionHelpFormatter
    parser.epilog = (
        "examples:\n"
        "  ftgc-gen trim b747 --alt 3000 --speed 150\n"
        "  ftgc-gen trim gtm --alt 800 --alt-unit ft --speed 100 --speed-kind eas --speed-unit kt "
        "--gtm-data PATH\n"
        "  ftgc-gen trim gtm --alt 800 --alt-unit ft --speed 95 --speed-unit kt --alpha 3 "
        "--damage case=6 --lateral phi0\n"
        "The gtm model reads NASA's T2_polynomial_aerodatabase.mat (github.com/nasa/GTM_DesignSim, NOSA 1.3) from "
        "--gtm-data or $FTGC_GTM_DATA; its trim moves the four elevator segments together and both throttles "
        "together, holds stabilizer 0 and flaps 0 (gear up)."
    )
    parser.add_argument("model", metavar="MODEL",
                        help="aircraft model name (folder under models/, e.g. b747, uav, gtm)")
    parser.add_argument("--alt", type=float, required=True, metavar="H", help="altitude in --alt-unit")
    parser.add_argument("--alt-unit", choices=tuple(ALT_UNITS), default="m", help="altitude unit: m (default) or ft")
    parser.add_argument("--speed", type=float, required=True, metavar="V",
                        help="airspeed in --speed-unit, of --speed-kind; with --alpha only the starting guess "
                             "(the speed is then solved for)")
    parser.add_argument("--speed-kind", choices=("tas", "eas"), default="tas",
                        help="speed is true (tas, default) or equivalent (eas) airspeed")
    parser.add_argument("--speed-unit", choices=tuple(SPEED_UNITS), default="mps",
                        help="speed unit: mps = m/s (default) or kt = international knots (1852 m/h)")
    parser.add_argument("--gamma", type=float, default=0.0, metavar="DEG", help="flight-path angle [deg]")
    parser.add_argument("--turn-rate", type=float, default=0.0, metavar="DEG_S", help="turn rate psi_dot [deg/s]")
    parser.add_argument("--alpha", type=float, default=None, metavar="DEG",
                        help="trim to this angle of attack [deg] and solve for the speed (lsq only; thesis Table 5.1 "
                             "trims the GTM to alpha and gamma)")
    parser.add_argument("--lateral", choices=("beta0", "phi0"), default="beta0",
                        help="lateral condition (lsq): beta0 = zero sideslip, bank solved (default); phi0 = wings "
                             "level, sideslip solved")
    parser.add_argument("--damage", default="", metavar="STR",
                        help="damage, e.g. 'elevator=0.5, rudder=stuck:2deg, engine1=out, thrust=0.8, aero=1.2', GTM "
                             "'case=6' (onset times '@T' are ignored: trim uses the damage as if it had happened)")
    parser.add_argument("--method", choices=("lsq", "nelder-mead"), default="lsq",
                        help="least squares (default) or the seed's Nelder-Mead simplex (level flight only)")
    parser.add_argument("--gtm-data", default=None, metavar="PATH",
                        help="gtm only: NASA's T2_polynomial_aerodatabase.mat, its folder or a GTM_DesignSim checkout "
                             "(default $FTGC_GTM_DATA)")
    parser.add_argument("--json", action="store_true", help="print one JSON document (units in key names)")


def _aircraft(args: argparse.Namespace):  # -> Aircraft
    from ..registry import load_aircraft

    if args.model != "gtm":
        if args.gtm_data is not None:
            raise FtgcError(f"--gtm-data applies to the gtm model only, not {args.model}")
        return load_aircraft(args.model)
    from ._data import gtm_data

    # --gtm-data PATH, else $FTGC_GTM_DATA, passed to the model; missing/altered file -> one-line DataFileError
    ac = load_aircraft("gtm", gtm_data(args.gtm_data))
    ac.table_values()
    return ac


def _check_numbers(args: argparse.Namespace) -> None:
    """Every number within what the models can mean, before the aircraft (or NASA's data) is loaded."""
    from ..aircraft.atmosphere import H_MAX, H_MIN
    from ..argcheck import ANGLE_DEG, SPEED_MPS, TURN_RATE_DPS, check_range

    for name in ("alt", "speed", "gamma", "turn_rate", "alpha"):
        v = getattr(args, name)
        if v is not None and not math.isfinite(v):
            raise FtgcError(f"--{name.replace('_', '-')} must be a finite number")
    au, su = args.alt_unit, args.speed_unit
    su_text = {"mps": "m/s"}.get(su, su)
    check_range(args.alt, "--alt", H_MIN / ALT_UNITS[au], H_MAX / ALT_UNITS[au], au,
                "the ISA atmosphere model's range")
    check_range(args.speed, "--speed", SPEED_MPS[0] / SPEED_UNITS[su], SPEED_MPS[1] / SPEED_UNITS[su], su_text,
                "the aircraft models are subsonic: up to Mach 1 at sea level", lo_open=True)
    check_range(args.gamma, "--gamma", *ANGLE_DEG, "deg", lo_open=True, hi_open=True)
    check_range(args.turn_rate, "--turn-rate", *TURN_RATE_DPS, "deg/s", "at most a quarter turn per second")
    if args.alpha is not None:
        check_range(args.alpha, "--alpha", *ANGLE_DEG, "deg", lo_open=True, hi_open=True)


def run(args: argparse.Namespace) -> int:
    import numpy as np

    from ..aircraft.damage import Damage
    from ..aircraft.trim import trim

    _check_numbers(args)
    if args.alpha is not None and args.method != "lsq":
        raise FtgcError("--alpha needs --method lsq (the Nelder-Mead trim is at a given speed)")
    ac = _aircraft(args)
    dmg = Damage.parse(args.damage, ac)
    t_all = max(dmg.onset_times, default=0.0)
    p = dmg.params(t_all, ac)
    stuck = [it for it in dmg.items if it.kind == "stuck"]
    if stuck:
        raise FtgcError(f"trim with a stuck surface ({stuck[0].token}) is not supported: trim first, then simulate "
                        "the stuck surface")
    alt_m = args.alt * ALT_UNITS[args.alt_unit]
    speed_mps = args.speed * SPEED_UNITS[args.speed_unit]
    alpha = None if args.alpha is None else math.radians(args.alpha)
    r = trim(ac, alt_m, speed_mps, args.speed_kind, math.radians(args.gamma), math.radians(args.turn_rate),
             p=np.asarray(p), method=args.method, lateral=args.lateral, alpha=alpha)
    d = r.as_dict()
    d["damage"] = dmg.describe()
    d["request"] = {"alt": args.alt, "alt_unit": args.alt_unit, "speed": args.speed, "speed_unit": args.speed_unit,
                    "speed_kind": args.speed_kind, "alpha_deg": args.alpha, "lateral": args.lateral}
    s = d["state"]
    s_kt = {"V_tas_kt": s["V_mps"] / KT, "V_eas_kt": s["V_eas_mps"] / KT}
    if args.json:
        d["state"].update(s_kt)
        print(json.dumps(d, indent=1))
        return 0
    print(f"{ac.name} trim ({d['method']}), damage: {d['damage']}")
    print(f"  h {s['h_m']:.1f} m ({s['h_m'] / FT:.0f} ft)   V {s['V_mps']:.3f} m/s TAS ({s['V_eas_mps']:.3f} EAS, "
          f"Mach {s['mach']:.3f}) = {s_kt['V_tas_kt']:.2f} kt TAS, {s_kt['V_eas_kt']:.2f} kt EAS")
    print(f"  gamma {s['gamma_deg']:.3f} deg   turn {d['turn_rate_cmd_dps']:.3f} deg/s   lateral {args.lateral}"
          + (f"   alpha held at {args.alpha:g} deg" if args.alpha is not None else ""))
    print(f"  {'state':12s}{'value':>14s}    {'control':14s}{'value':>12s}")
    srows = [(k, v) for k, v in s.items() if k not in ("h_m", "V_eas_mps", "mach")]
    crows = list(d["controls"].items())
    for i in range(max(len(srows), len(crows))):
        left = f"  {srows[i][0]:12s}{srows[i][1]:14.6g}" if i < len(srows) else " " * 28
        right = f"    {crows[i][0]:14s}{crows[i][1]:12.6g}" if i < len(crows) else ""
        print(left + right)
    print(f"  max residual derivative {d['max_residual']:.2e}   cost J (eq. 2.59) {d['cost_J']:.2e}")
    return 0
