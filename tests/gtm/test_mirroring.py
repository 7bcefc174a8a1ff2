"""Aileron, spoiler and rudder mirroring and sign conventions (README "Sign conventions", "Ailerons", "Rudder").

Positive aileron = right TE down, left TE up (AILR = +ail, AILL = -ail) -> roll left, Cl < 0.
Positive rudder = TE left -> side force right (CY > 0), nose left (Cn < 0).
Mirroring: a left-side surface at β is the right-side table at -β with CY, Cl, Cn negated.
"""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest
from gtm_skip import GTM_PATH, needs_gtm

from ftgc_codegen.models.gtm import aero
from ftgc_codegen.models.gtm import data as gtm_data

pytestmark = needs_gtm
MIR = np.array([1, -1, 1, -1, 1, -1.0])


@pytest.fixture(scope="module")
def c6():
    fn, vec = aero.aero_function(), ca.DM(aero.table_vector(gtm_data.load(GTM_PATH)))

    def c(alpha: float, beta: float, case: int = 0, **kw: float) -> np.ndarray:
        s = np.zeros(aero.N_SURF)
        for k, v in kw.items():
            s[aero.SURFACES.index(k)] = v
        return np.array(fn(alpha, beta, 0.0, 0.0, 0.0, list(s), case, vec)).ravel()

    return c


ALPHAS = (-2.0, 0.0, 3.0, 6.0, 10.0)


@pytest.mark.parametrize("alpha", ALPHAS)
@pytest.mark.parametrize("ail", (5.0, 10.0, 20.0))
def test_positive_aileron_rolls_left(c6, alpha: float, ail: float) -> None:
    d = c6(alpha, 0.0, AILR=ail, AILL=-ail) - c6(alpha, 0.0)
    assert d[3] < 0  # Cl
    dneg = c6(alpha, 0.0, AILR=-ail, AILL=ail) - c6(alpha, 0.0)
    assert dneg[3] > 0


@pytest.mark.parametrize("alpha", ALPHAS)
@pytest.mark.parametrize("beta", (-8.0, 0.0, 5.0))
@pytest.mark.parametrize("ur,ul", [(10.0, -10.0), (20.0, 5.0), (-15.0, 25.0)])
def test_aileron_left_is_mirror_of_right(c6, alpha: float, beta: float, ur: float, ul: float) -> None:
    d = c6(alpha, beta, AILR=ur, AILL=ul) - c6(alpha, beta)
    d_swapped = c6(alpha, -beta, AILR=ul, AILL=ur) - c6(alpha, -beta)
    np.testing.assert_allclose(d, MIR * d_swapped, atol=1e-13)


@pytest.mark.parametrize("alpha", ALPHAS)
@pytest.mark.parametrize("beta", (-8.0, 0.0, 5.0))
def test_spoiler_left_is_mirror_of_right(c6, alpha: float, beta: float) -> None:
    d = c6(alpha, beta, SPORIB=20.0, SPOROB=40.0) - c6(alpha, beta)
    d_left = c6(alpha, -beta, SPOLIB=20.0, SPOLOB=40.0) - c6(alpha, -beta)
    np.testing.assert_allclose(d, MIR * d_left, atol=1e-13)
    assert d[3] > 0  # right spoiler up -> right wing loses lift -> roll right


@pytest.mark.parametrize("alpha", ALPHAS)
@pytest.mark.parametrize("rud", (5.0, 15.0, 30.0))
def test_positive_rudder_yaws_left(c6, alpha: float, rud: float) -> None:
    d = c6(alpha, 0.0, RUDU=rud, RUDL=rud) - c6(alpha, 0.0)
    assert d[1] > 0 and d[5] < 0


@pytest.mark.parametrize("alpha", ALPHAS)
@pytest.mark.parametrize("beta", (-8.0, 0.0, 5.0))
@pytest.mark.parametrize("rud", (7.0, 30.0))
def test_rudder_mirroring(c6, alpha: float, beta: float, rud: float) -> None:
    d_pos = c6(alpha, beta, RUDU=rud, RUDL=rud) - c6(alpha, beta)
    d_neg = c6(alpha, -beta, RUDU=-rud, RUDL=-rud) - c6(alpha, -beta)
    np.testing.assert_allclose(d_pos, MIR * d_neg, atol=1e-13)


def test_rudder_off_cases_1_2(c6) -> None:
    for case in (1, 2):
        np.testing.assert_array_equal(c6(3.0, 2.0, case, RUDU=20.0, RUDL=20.0), c6(3.0, 2.0, case))


def test_elevator_segment_roll_coupling(c6) -> None:
    # README: Cl += arm*CZ_s (arms LOB -0.07 ... ROB +0.07): left TE down -> more left lift -> roll right.
    d_l = c6(3.0, 0.0, ELLOB=10.0) - c6(3.0, 0.0)
    d_r = c6(3.0, 0.0, ELROB=10.0) - c6(3.0, 0.0)
    assert d_l[3] > 0 and d_r[3] < 0
    assert d_l[3] == pytest.approx(-0.07 * d_l[2], rel=1e-12)
