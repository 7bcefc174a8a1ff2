"""The CasADi build-up (parametric tables) equals an independent NumPy/SciPy implementation of data/gtm/README.md.

The reference reads the .mat with scipy.io directly and interpolates with scipy RegularGridInterpolator on NASA's own
arrays, so a layout error in models/gtm/aero.table_vector would show here.
"""

from __future__ import annotations

import numpy as np
import pytest
import scipy.io
from gtm_skip import GTM_PATH, needs_gtm
from scipy.interpolate import RegularGridInterpolator

from ftgc_codegen.models.gtm import data as gtm_data

pytestmark = needs_gtm

SURF = (
    "STAB", "ELLOB", "ELLIB", "ELRIB", "ELROB", "AILL", "AILR", "SPOLOB", "SPOLIB", "SPORIB", "SPOROB",
    "RUDU", "RUDL", "FLAPLOB", "FLAPLIB", "FLAPRIB", "FLAPROB", "GEAR",
)  # fmt: skip
MIR = np.array([1, -1, 1, -1, 1, -1.0])
# DamageModels_T2.m surface gains (README "Damage on surfaces"; params.json damage_models).
GAINS = {1: {"RUDU": 0, "RUDL": 0}, 2: {"RUDU": 0, "RUDL": 0}, 3: {"FLAPLOB": 0}, 4: {"AILL": 0},
         5: {"ELLOB": 0, "ELLIB": 0}, 6: {"STAB": 0, "ELLOB": 0, "ELLIB": 0}}  # fmt: skip


class Reference:
    """README build-up in NumPy, straight from NASA's arrays."""

    def __init__(self, path: str) -> None:
        m = scipy.io.loadmat(path, squeeze_me=True, struct_as_record=False)
        self.m = m

        def rgi(grids: list[np.ndarray], data: np.ndarray) -> RegularGridInterpolator:
            return RegularGridInterpolator(
                [np.asarray(g, float) for g in grids],
                np.asarray(data, float),
                method="linear",
                bounds_error=False,
                fill_value=None,
            )

        b = m["C6_bas"]
        self.bas = rgi([b.alpha, b.beta], b.data)
        e = m["dC3_ele"]
        self.ele = rgi([e.alpha, e.beta, e.stab, e.elev], e.data)
        a = m["dC6_ail"]
        self.ail = rgi([a.alpha, a.beta, a.ail], a.data)
        r = m["dC6_rud"]
        self.rud = rgi([r.alpha, r.beta, r.rud], r.data)
        s = m["dC6_spo"]
        self.spo = rgi([s.alpha, s.beta, s.spo], s.data)
        g = m["dC3_lgr"]
        self.lgr = rgi([g.alpha, [0.0, 1.0]], g.data)
        self.p = rgi([m["dC3_p"].alpha, m["dC3_p"].phat], m["dC3_p"].data)
        self.q = rgi([m["dC3_q"].alpha, m["dC3_q"].qhat], m["dC3_q"].data)
        self.r = rgi([m["dC3_r"].alpha, m["dC3_r"].rhat], m["dC3_r"].data)
        self.grids = {k: (float(m[k].alpha.min()), float(m[k].alpha.max())) for k in ("dC3_p", "dC3_q", "dC3_r")}
        self.rate_rng = {"dC3_p": m["dC3_p"].phat, "dC3_q": m["dC3_q"].qhat, "dC3_r": m["dC3_r"].rhat}
        d = m["dC6_damage"]
        self.dbas = d.bas
        self.ddscale = d.ddscale
        self.ddinc = d.ddinc
        self.dbas_case = {
            k: RegularGridInterpolator(
                [d.bas.alpha.astype(float), d.bas.beta.astype(float)], d.bas.data[:, :, k - 1, :]
            )
            for k in range(1, 7)
        }
        self.flaps = [np.asarray(getattr(m["flaps"], k), float) for k in ("flaplob", "flaplib", "flaprib", "flaprob")]

    def _fo(self, key: str, interp: RegularGridInterpolator, a: float, x: float, clip: bool) -> np.ndarray:
        if clip:
            a = float(np.clip(a, *self.grids[key]))
            x = float(np.clip(x, self.rate_rng[key][0], self.rate_rng[key][-1]))
        return interp([a, x])[0]

    def c6(self, a: float, b: float, ph: float, qh: float, rh: float, s: dict[str, float], case: int) -> np.ndarray:
        gain = {k: 1.0 for k in SURF}
        gain.update(GAINS.get(case, {}))
        c = self.bas([a, b])[0].copy()
        if case > 0:  # damage bas, clipped (README "Interpolation")
            db = self.dbas
            ac = np.clip(a, db.alpha.min(), db.alpha.max())
            bc = np.clip(b, db.beta.min(), db.beta.max())
            c += self.dbas_case[case]([ac, bc])[0]
        st = s["STAB"]
        e0 = self.ele([a, b, st, 0.0])[0]
        c += gain["STAB"] * np.array([e0[0], 0, e0[1], 0, e0[2], 0])
        for seg, arm in (("ELLOB", -0.07), ("ELLIB", -0.03), ("ELRIB", 0.03), ("ELROB", 0.07)):
            e = 0.25 * (self.ele([a, b, st, s[seg]])[0] - e0)
            c += gain[seg] * np.array([e[0], 0, e[1], arm * e[1], e[2], -arm * e[0]])
        c += gain["AILR"] * self.ail([a, b, s["AILR"]])[0]
        c += gain["AILL"] * MIR * self.ail([a, -b, s["AILL"]])[0]
        gin = np.array([0.45, 0.45, 0.45, 0.26, 0.45, 0.26])
        gout = np.array([0.55, 0.55, 0.55, 0.74, 0.55, 0.74])
        c += gain["SPORIB"] * gin * self.spo([a, b, s["SPORIB"]])[0]
        c += gain["SPOROB"] * gout * self.spo([a, b, s["SPOROB"]])[0]
        c += gain["SPOLIB"] * gin * MIR * self.spo([a, -b, s["SPOLIB"]])[0]
        c += gain["SPOLOB"] * gout * MIR * self.spo([a, -b, s["SPOLOB"]])[0]
        for seg, gr in (("RUDU", [0.5, 0.5, 0.5, 0.67, 0.67, 0.5]), ("RUDL", [0.5, 0.5, 0.5, 0.33, 0.33, 0.5])):
            d = s[seg]
            sg = -1.0 if d >= 0 else 1.0
            c += gain[seg] * np.array(gr) * np.array([1, sg, 1, sg, 1, sg]) * self.rud([a, sg * b, -abs(d)])[0]
        for k, seg in enumerate(("FLAPLOB", "FLAPLIB", "FLAPRIB", "FLAPROB")):
            c += gain[seg] * self.flaps[k] * s[seg]
        lg = self.lgr([a, s["GEAR"]])[0]
        c += gain["GEAR"] * np.array([lg[0], 0, lg[1], 0, lg[2], 0])

        clip = case > 0
        p = self._fo("dC3_p", self.p, a, ph, clip)
        q = self._fo("dC3_q", self.q, a, qh, clip)
        r = self._fo("dC3_r", self.r, a, rh, clip)
        dp = np.array([0, p[0], 0, p[1], 0, p[2]])
        dq = np.array([q[0], 0, q[1], 0, q[2], 0])
        dr = np.array([0, r[0], 0, r[1], 0, r[2]])
        if case == 0:
            return c + dp + dq + dr
        sc = self.ddscale
        asc = np.clip(a, sc.alpha.min(), sc.alpha.max())
        scale = [np.array([np.interp(asc, sc.alpha, sc.data[:, case - 1, k, j]) for j in range(6)]) for k in range(3)]
        c = c + scale[0] * dp + scale[1] * dq + scale[2] * dr
        inc = self.ddinc
        cy = 0.0
        for k, kh in enumerate((ph, qh, rh)):  # only the CY slice; linear extrapolation in alpha
            col = inc.data[:, case - 1, k, 1]
            lin = RegularGridInterpolator([inc.alpha.astype(float)], col, bounds_error=False, fill_value=None)
            cy += lin([a])[0] * kh
        c[1] += cy
        return c


@pytest.fixture(scope="module")
def ref() -> Reference:
    return Reference(str(GTM_PATH))


@pytest.fixture(scope="module")
def model():
    import casadi as ca

    from ftgc_codegen.models.gtm import aero

    # DM once: numpy->DM per call costs ~12 ms
    return aero.aero_function(), ca.DM(aero.table_vector(gtm_data.load(GTM_PATH)))


def _random_points(n: int, rng: np.random.Generator) -> list[tuple]:
    pts = []
    for i in range(n):
        a = rng.uniform(-8, 50)
        b = rng.uniform(-25, 25)
        ph, qh, rh = rng.uniform(-0.14, 0.14), rng.uniform(-0.01, 0.01), rng.uniform(-0.14, 0.14)
        s = {
            "STAB": rng.uniform(-14, 6),
            **{k: rng.uniform(-32, 22) for k in ("ELLOB", "ELLIB", "ELRIB", "ELROB")},
            "AILR": rng.uniform(-32, 32), "AILL": rng.uniform(-32, 32),
            **{k: rng.uniform(0, 70) * (rng.random() < 0.5) for k in ("SPOLOB", "SPOLIB", "SPORIB", "SPOROB")},
            "RUDU": rng.uniform(-48, 48), "RUDL": rng.uniform(-48, 48),
            **{k: rng.uniform(0, 40) for k in ("FLAPLOB", "FLAPLIB", "FLAPRIB", "FLAPROB")},
            "GEAR": float(rng.random() < 0.3),
        }  # fmt: skip
        if i % 10 == 0:  # exact breakpoints and zero deflections
            a, b = float(rng.choice([-5, 0, 4, 10, 16, 30])), float(rng.choice([-20, -2, 0, 2, 15]))
            s["RUDU"] = 0.0
            s["AILR"] = 0.0
        pts.append((a, b, ph, qh, rh, s, i % 7))
    return pts


def test_casadi_equals_numpy_reference(ref: Reference, model) -> None:
    fn, vec = model
    pts = _random_points(700, np.random.default_rng(20240611))
    worst = 0.0
    for a, b, ph, qh, rh, s, case in pts:
        got = np.array(fn(a, b, ph, qh, rh, [s[k] for k in SURF], case, vec)).ravel()
        want = ref.c6(a, b, ph, qh, rh, s, case)
        err = float(np.max(np.abs(got - want)))
        worst = max(worst, err)
        assert err <= 1e-10, (a, b, ph, qh, rh, s, case, got, want)
    print(f"worst |C6 casadi - numpy| = {worst:.3g}")
    assert worst <= 1e-10
    assert {p[-1] for p in pts} == set(range(7))


def test_table_vector_is_parametric(model) -> None:
    """The Function takes the tables as an input: changing the vector changes the output (nothing baked in)."""
    from ftgc_codegen.models.gtm import aero

    fn, vec = model
    blank = np.array(vec).ravel()
    for t in aero.TABLES:  # keep the breakpoints, zero every table value
        v0 = aero.OFFSETS[t.name][1]
        blank[v0 : v0 + t.n_values] = 0.0
    blank[aero.FLAP_OFFSET :] = 0.0
    for case in (0, 6):
        args = (3.0, 1.0, 0.01, 0.001, 0.01, np.full(18, 5.0), case)
        c_ok = np.array(fn(*args, vec)).ravel()
        c_zero = np.array(fn(*args, blank)).ravel()
        assert np.any(np.abs(c_ok) > 1e-3) and np.allclose(c_zero, 0.0, atol=1e-15)
