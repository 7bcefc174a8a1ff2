"""The Disturbances bundle: off means identity; wind rates that integrate to the wind's change; frames; the
per-step protocol; reproducibility by seed."""

from __future__ import annotations

import argparse
import json
import math

import numpy as np
import pytest

from ftgc_codegen.environment import DrydenTurbulence, add_arguments, from_args, spec_from_args
from ftgc_codegen.environment.bundle import dcm_body_from_ned
from ftgc_codegen.environment.turbulence import level_parameters
from ftgc_codegen.errors import FtgcError

DEG, FT, KT = math.pi / 180, 0.3048, 1852 / 3600
INPUTS = ("throttle", "elevator", "aileron", "rudder")
SURFACES = ("elevator", "aileron", "rudder")


def _args(*argv: str) -> argparse.Namespace:
    p = argparse.ArgumentParser()
    add_arguments(p)
    return p.parse_args(list(argv))


def _dist(*argv: str, dt: float = 0.01, track: float = 0.0):
    return from_args(_args(*argv), dt=dt, input_names=INPUTS, wingspan=59.64, track_rad=track, surfaces=SURFACES)


def _fly(d, x0: np.ndarray, n: int, dt: float):
    """A kinematic stand-in for the plant: constant air-relative state, position integrated with the ground
    velocity (air velocity + wind). Returns times, positions, winds, wind rates, gust rates."""
    x = x0.copy()
    C_bn = dcm_body_from_ned(*x[3:6])
    Vt, al, be = x[:3]
    v_air = C_bn.T @ np.array([Vt * math.cos(al) * math.cos(be), Vt * math.sin(be), Vt * math.sin(al) * math.cos(be)])
    W, Wd, G, X = [], [], [], []
    for k in range(n):
        w, wd, g = d.environment(k * dt, x, dt)
        W.append(w), Wd.append(wd), G.append(g), X.append(x.copy())
        v = v_air + w
        x[9] += v[0] * dt
        x[10] += v[1] * dt
        x[11] -= v[2] * dt
    return np.array(W), np.array(Wd), np.array(G), np.array(X)


X0 = np.array([70.0, 0.05, 0.0, 0.0, -0.02, 0.3, 0.0, 0.0, 0.0, 0.0, 0.0, 300.0])


def test_off_is_identity_bit_for_bit():
    d = _dist()
    assert not d.active and d.describe() == {} and spec_from_args(_args()).is_empty
    rng = np.random.default_rng(0)
    for k in range(50):
        x = rng.standard_normal(12)
        u = rng.standard_normal(4)
        w, wd, g = d.environment(k * 0.01, x, 0.01)
        assert not (w.any() or wd.any() or g.any())
        assert np.array_equal(d.measure(x), x) and d.perturb(k * 0.01, x) is x
        assert np.array_equal(d.actuators.step(u), u)


def test_wind_rate_integrates_to_the_wind_change():
    """Along the flown path the rates sum to the change of the wind exactly (telescoping, since the kinematic
    plant moves where the prediction said), and match dW/dh * hdot for the shear layer."""
    d = _dist("--wind", "from=200deg,speed=20kt", "--shear", "log", "--shear",
              "linear,from=90deg,speed=8mps,h0=250m,h1=150m", "--gust", "amp=4mps,length=90m,axis=w,shape=pulse@1",
              "--shear", "microburst,north=400m,east=0m,radius=300m,outflow=10mps", "--turbulence", "light")
    dt, n = 0.02, 400
    W, Wd, _, X = _fly(d, X0, n, dt)
    assert np.abs(np.cumsum(Wd[:-1] * dt, axis=0) - (W[1:] - W[0])).max() < 1e-9
    # shear alone, descending at constant ground-path rate: the rate is the profile's slope times hdot
    d2 = _dist("--shear", "linear,from=90deg,speed=8mps,h0=250m,h1=150m", dt=dt)
    x = X0.copy()
    x[11] = 255.0
    W2, Wd2, _, X2 = _fly(d2, x, 1200, dt)
    hdot = np.diff(X2[:, 11]) / dt
    inside = (X2[:-1, 11] < 245) & (X2[1:, 11] > 155)
    assert inside.sum() > 50
    slope_e = -8.0 / (150.0 - 250.0)  # from the east: W_E = -8 (h - h0)/(h1 - h0), dW_E/dh = -8/(h1 - h0)
    assert Wd2[:-1][inside, 1] == pytest.approx(slope_e * hdot[inside], rel=1e-9)


def test_gust_follows_the_distance_flown():
    """amp 5 m/s over 120 m from t = 2 s at 60 m/s: half at 3 s, full at 4 s, along the body w axis (down)."""
    d = _dist("--gust", "amp=5mps,length=120m,axis=w@2", dt=0.01)
    x = X0.copy()
    x[0], x[1], x[4] = 60.0, 0.0, 0.0
    W, *_ = _fly(d, x, 501, 0.01)
    assert W[199, 2] == 0.0 and W[300, 2] == pytest.approx(2.5, abs=1e-9) and W[400, 2] == pytest.approx(5.0)
    assert np.all(W[:, :2] == 0.0)


def test_turbulence_frames():
    """heading frame: NED = Rz(psi) (u, v, w), gust_pqr = C_bn Rz(psi) (p, q, r); body frame: NED = C_nb (u, v, w),
    gust_pqr = (p, q, r). Checked against the bare generator with the same seed."""
    w20, row = level_parameters("moderate")
    x = X0.copy()
    x[3], x[4], x[5] = 0.1, 0.15, 90 * DEG
    h = x[11]
    for frame in ("heading", "body"):
        d = _dist("--turbulence", f"moderate,seed=5,frame={frame}")
        ref = DrydenTurbulence(w20=w20, poe_row=row, wingspan=59.64, seed=5)
        C_bn = dcm_body_from_ned(*x[3:6])
        for k in range(20):
            w, _, g = d.environment(k * 0.01, x, 0.01)
            uvw, pqr = ref.outputs(h)
            ref.advance(x[0] * 0.01, h)
            if frame == "heading":
                assert w == pytest.approx([-uvw[1], uvw[0], uvw[2]], abs=1e-12)  # psi = 90: u east, v south
                Rz = np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])
                assert g == pytest.approx(C_bn @ Rz @ pqr, abs=1e-15)
            else:
                assert w == pytest.approx(C_bn.T @ uvw, abs=1e-12) and g == pytest.approx(pqr, abs=1e-15)


def test_protocol_and_reproducibility():
    argv = ("--turbulence", "severe", "--sensor-noise", "typical", "--seed", "3")
    a, b, c = _dist(*argv), _dist(*argv), _dist("--turbulence", "severe", "--sensor-noise", "typical", "--seed", "4")
    Wa, Wb, Wc = (_fly(d, X0, 100, 0.01)[0] for d in (a, b, c))
    assert np.array_equal(Wa, Wb) and not np.allclose(Wa, Wc)
    with pytest.raises(FtgcError, match="once per step in time order"):
        a.environment(0.5, X0, 0.01)  # after t = 0.99 s
    a.reset()
    assert np.array_equal(_fly(a, X0, 100, 0.01)[0], Wa)
    # the sensor stream is separate: noise on or off does not change the turbulence of a seed
    assert np.array_equal(_fly(_dist("--turbulence", "severe", "--seed", "3"), X0, 100, 0.01)[0], Wa)
    y1, y2 = _dist(*argv).measure(X0), _dist(*argv).measure(X0)
    assert np.array_equal(y1, y2) and not np.array_equal(y1, X0)
    # turbulence's own seed overrides --seed for the turbulence only
    own = _dist("--turbulence", "severe,seed=3", "--seed", "99")
    assert np.array_equal(_fly(own, X0, 100, 0.01)[0], Wa)


def test_crosswind_track_and_describe():
    d = _dist("--crosswind", "15kt", "--actuator-lag", "0.1", "--delay", "0.04", "--perturb", "alpha=1.5deg@5",
              track=90 * DEG)
    w, _, _ = d.environment(0.0, X0, 0.01)
    assert w == pytest.approx([15 * KT, 0.0, 0.0], abs=1e-12)  # runway 090, wind from 180 (the right)
    desc = d.describe()
    json.dumps(desc, allow_nan=False)
    assert desc["actuators"] == {"lag_s": {"elevator": 0.1, "aileron": 0.1, "rudder": 0.1}, "delay_s": 0.04,
                                 "delay_steps": 4}
    assert desc["args"] == ["--crosswind", "15kt", "--actuator-lag", "0.1", "--delay", "0.04", "--perturb",
                            "alpha=1.5deg@5"]
    with pytest.raises(FtgcError, match="wingspan"):
        from_args(_args("--turbulence", "light"), dt=0.01, input_names=INPUTS)


@pytest.mark.parametrize("wind", [("--crosswind", "15kt"), ("--wind", "from=250deg,speed=25kt"),
                                  ("--wind", "from=90deg,speed=10mps")])
def test_established_start_keeps_its_track_in_the_wind(wind):
    """Disturbances.established turns the heading by the wind-correction angle: the ground velocity (kinematics
    written out here, not the bundle's) keeps the azimuth the air velocity had, and nothing else in x changes."""
    x0 = X0.copy()
    x0[2], x0[3] = 0.02, 0.1  # some sideslip and bank: the track is the air velocity's, not the heading
    d = _dist(*wind, track=90 * DEG)
    x = d.established(x0)
    assert np.array_equal(np.delete(x, 5), np.delete(x0, 5))

    def v_air(s):
        Vt, al, be = s[:3]
        return dcm_body_from_ned(*s[3:6]).T @ np.array([Vt * math.cos(al) * math.cos(be), Vt * math.sin(be),
                                                        Vt * math.sin(al) * math.cos(be)])

    w, _, _ = d.environment(0.0, x, 0.01)
    v_g = v_air(x) + w
    chi0 = math.atan2(v_air(x0)[1], v_air(x0)[0])
    assert math.atan2(v_g[1], v_g[0]) == pytest.approx(chi0, abs=1e-12)
    assert abs(x[5] - x0[5]) > 1 * DEG  # the wind has a cross component in every case here
    d.reset()
    _, _, _, X = _fly(d, x, 200, 0.01)  # 2 s: no drift off the track
    cross = -(X[:, 9] - x[9]) * math.sin(chi0) + (X[:, 10] - x[10]) * math.cos(chi0)
    assert np.abs(cross).max() < 1e-9


def test_established_start_without_cross_wind_is_unchanged():
    for argv in [(), ("--actuator-lag", "0.1"), ("--wind", "from=0deg,speed=20kt")]:
        x0 = X0.copy()
        x0[5] = 0.0  # heading north, the wind from the north: no cross component
        assert np.array_equal(_dist(*argv).established(x0), x0)
    x0 = X0.copy()
    x0[0] = 10.0
    with pytest.raises(FtgcError, match="no heading keeps the track"):
        _dist("--crosswind", "25kt", track=x0[5]).established(x0)
