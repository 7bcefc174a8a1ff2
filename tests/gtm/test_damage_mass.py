"""Damage case 6 (left stabilizer off): NASA's mass/CG/inertia deltas and the STAB/ELLOB/ELLIB gains of 0.

Numbers: data/gtm/README.md "Mass, geometry, CG" (DamageModels_T2.m, body axes): dW = -0.59 lb,
dCG = [+0.553, +0.088, +0.032] in, dI = [-0.00918 -0.27315 -0.28049 -0.01559 -0.00265 -0.04370] slug ft^2.
"""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest
from gtm_skip import GTM_PATH, skip_no_gtm

from ftgc_codegen.models.gtm import aero
from ftgc_codegen.models.gtm import data as gtm_data
from ftgc_codegen.models.gtm.mass import FT, LBM, SLUG_FT2, inertia_tensor, mass_props

W0, CG0 = 57.75, np.array([-4.74747447, -0.0118, -0.9761])
I0 = np.array([1.221, 4.655, 5.587, 0.274, 0.0, 0.006])
D_W6, D_CG6_IN = -0.59, np.array([0.553, 0.088, 0.032])
D_I6 = np.array([-0.00918, -0.27315, -0.28049, -0.01559, -0.00265, -0.04370])


def test_case6_mass_cg_inertia_source_units() -> None:
    mp = mass_props(6)
    assert mp.weight_lb == pytest.approx(W0 + D_W6, abs=1e-12)
    np.testing.assert_allclose(mp.cg_ft, CG0 + D_CG6_IN / 12.0, atol=1e-12)
    np.testing.assert_allclose(mp.inertia6_slugft2, I0 + D_I6, atol=1e-12)
    # CG moves forward (+x ARS), right (+y) and down (+z): thesis §2.4 text, body-axis signs.
    d = mp.cg_ft - mass_props(0).cg_ft
    assert d[0] > 0 and d[1] > 0 and d[2] > 0


def test_case6_si_and_tensor() -> None:
    mp = mass_props(6)
    assert mp.mass == pytest.approx((W0 + D_W6) * 0.45359237, rel=1e-14)
    i = I0 + D_I6  # [Ixx Iyy Izz Ixz Iyz Ixy]
    want = np.array([[i[0], -i[5], -i[3]], [-i[5], i[1], -i[4]], [-i[3], -i[4], i[2]]]) * 1.3558179483314004
    np.testing.assert_allclose(mp.inertia, want, rtol=1e-12)
    assert mp.inertia[0, 1] != 0 and mp.inertia[1, 2] != 0  # asymmetric damage: Ixy, Iyz non-zero
    np.testing.assert_allclose(mp.cg, (CG0 + D_CG6_IN / 12.0) * 0.3048, rtol=1e-14)
    assert (FT, LBM, SLUG_FT2) == (0.3048, 0.45359237, pytest.approx(1.3558179483314004, rel=1e-15))
    np.testing.assert_array_equal(inertia_tensor(I0), inertia_tensor(I0).T)


@pytest.mark.parametrize("case", range(7))
def test_symbolic_mass_matches_table(case: int) -> None:
    from ftgc_codegen.models.gtm.aircraft import make_aircraft

    ac = make_aircraft(tables=np.zeros(aero.N_TABLES))
    p = ca.SX.sym("p", 2)
    m, inertia = ac.mass_properties(p)
    cg = ac.cg_position(p)
    f = ca.Function("mp", [p], [m, inertia, cg])
    m_n, i_n, cg_n = f([case, 0])
    mp = mass_props(case)
    assert float(m_n) == pytest.approx(mp.mass, rel=1e-14)
    np.testing.assert_allclose(np.array(i_n), mp.inertia, rtol=1e-14)
    np.testing.assert_allclose(np.array(cg_n).ravel(), mp.cg, rtol=1e-14)


def test_bad_case_is_one_line_error() -> None:
    from ftgc_codegen.errors import FtgcError

    with pytest.raises(FtgcError, match="damage case"):
        mass_props(7)


@pytest.fixture(scope="module")
def fn_vec():
    return aero.aero_function(), ca.DM(aero.table_vector(gtm_data.load(GTM_PATH)))


def _surf(**kw: float) -> list[float]:
    s = np.zeros(aero.N_SURF)
    for k, v in kw.items():
        s[aero.SURFACES.index(k)] = v
    return list(s)


@pytest.mark.gtm
@skip_no_gtm
@pytest.mark.parametrize("alpha,beta", [(0.0, 0.0), (3.0, 2.0), (10.0, -5.0), (25.0, 8.0)])
def test_case6_left_elevator_and_stab_have_no_effect(fn_vec, alpha: float, beta: float) -> None:
    fn, vec = fn_vec

    def c(case: int, **kw: float) -> np.ndarray:
        return np.array(fn(alpha, beta, 0.0, 0.0, 0.0, _surf(**kw), case, vec)).ravel()

    for dl in (-25.0, -5.0, 15.0):
        np.testing.assert_array_equal(c(6, ELLOB=dl, ELLIB=dl), c(6))  # left elevator gone (gains 0)
        np.testing.assert_array_equal(c(5, ELLOB=dl, ELLIB=dl), c(5))  # case 5: left elevator off
        assert np.max(np.abs(c(0, ELLOB=dl, ELLIB=dl) - c(0))) > 1e-4  # healthy: it acts
        assert np.max(np.abs(c(6, ELRIB=dl, ELROB=dl) - c(6))) > 1e-4  # right elevator still acts
    for st in (-10.0, 3.0):
        np.testing.assert_array_equal(c(6, STAB=st), c(6))  # STAB gain 0, elevators at 0
        assert np.max(np.abs(c(0, STAB=st) - c(0))) > 1e-4
    # The damage changes the basic aero (dC6_damage.bas) and the pitch damping (ddscale on q).
    assert np.max(np.abs(c(6) - c(0))) > 1e-4
