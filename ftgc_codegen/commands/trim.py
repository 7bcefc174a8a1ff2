"""ftgc-gen trim MODEL: trim an aircraft (optionally damaged) and print the trimmed state, controls, residuals."""

from __future__ import annotations

import argparse
import json
import math

from ..errors import FtgcError

HELP = "trim an aircraft for level, climbing or turning flight (optionally damaged)"


def configure(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("model", metavar="MODEL", help="aircraft model name (folder under models/, e.g. b747, uav)")
    parser.add_argument("--alt", type=float, required=True, metavar="M", help="altitude [m]")
    parser.add_argument("--speed", type=float, required=True, metavar="V", help="airspeed [m/s]")
    parser.add_argument("--speed-kind", choices=("tas", "eas"), default="tas",
                        help="speed is true (tas, default) or equivalent (eas) airspeed")
    parser.add_argument("--gamma", type=float, default=0.0, metavar="DEG", help="flight-path angle [deg]")
    parser.add_argument("--turn-rate", type=float, default=0.0, metavar="DEG_S", help="turn rate psi_dot [deg/s]")
    parser.add_argument("--damage", default="", metavar="STR",
                        help="damage, e.g. 'elevator=0.5, rudder=stuck:2deg, engine1=out, thrust=0.8, aero=1.2' "
                             "(onset times '@T' are ignored: trim uses the damage as if it had happened)")
    parser.add_argument("--method", choices=("lsq", "nelder-mead"), default="lsq",
                        help="least squares (default) or the seed's Nelder-Mead simplex (level flight only)")
    parser.add_argument("--json", action="store_true", help="print one JSON document (units in key names)")


def run(args: argparse.Namespace) -> int:
    import numpy as np

    from ..aircraft.damage import Damage
    from ..aircraft.registry import get_aircraft
    from ..aircraft.trim import trim

    ac = get_aircraft(args.model)
    for name in ("alt", "speed", "gamma", "turn_rate"):
        if not math.isfinite(getattr(args, name)):
            raise FtgcError(f"--{name.replace('_', '-')} must be a finite number")
    dmg = Damage.parse(args.damage, ac)
    t_all = max(dmg.onset_times, default=0.0)
    p = dmg.params(t_all, ac)
    stuck = [it for it in dmg.items if it.kind == "stuck"]
    if stuck:
        raise FtgcError(f"trim with a stuck surface ({stuck[0].token}) is not supported: trim first, then simulate "
                        "the stuck surface")
    r = trim(ac, args.alt, args.speed, args.speed_kind, math.radians(args.gamma), math.radians(args.turn_rate),
             p=np.asarray(p), method=args.method)
    d = r.as_dict()
    d["damage"] = dmg.describe()
    if args.json:
        print(json.dumps(d, indent=1))
        return 0
    s = d["state"]
    print(f"{ac.name} trim ({d['method']}), damage: {d['damage']}")
    print(f"  h {s['h_m']:.1f} m   V {s['V_mps']:.3f} m/s TAS ({s['V_eas_mps']:.3f} EAS, Mach {s['mach']:.3f})"
          f"   gamma {s['gamma_deg']:.3f} deg   turn {d['turn_rate_cmd_dps']:.3f} deg/s")
    print(f"  {'state':12s}{'value':>14s}    {'control':14s}{'value':>12s}")
    srows = [(k, v) for k, v in s.items() if k not in ("h_m", "V_eas_mps", "mach")]
    crows = list(d["controls"].items())
    for i in range(max(len(srows), len(crows))):
        left = f"  {srows[i][0]:12s}{srows[i][1]:14.6g}" if i < len(srows) else " " * 28
        right = f"    {crows[i][0]:14s}{crows[i][1]:12.6g}" if i < len(crows) else ""
        print(left + right)
    print(f"  max residual derivative {d['max_residual']:.2e}   cost J (eq. 2.59) {d['cost_J']:.2e}")
    return 0
