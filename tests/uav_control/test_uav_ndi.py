"""NDI baseline (models/uav_ndi, seed §4.4.1 refs 53-54): exact pitch inversion on the nominal model, closed loop."""

from __future__ import annotations

import casadi as ca
import numpy as np

from ftgc_codegen.aircraft import rigid_body as rb
from ftgc_codegen.models.uav.aircraft import UAV
from ftgc_codegen.models.uav.model import TRAJ_DEFAULTS, TRAJ_INPUTS, TRIM, approach_trajectory
from ftgc_codegen.models.uav_ndi.ndi_model import NdiController, ndi_law


def test_inverted_pitch_dynamics_follow_the_pseudo_control() -> None:
    """On the nominal plant, q' achieved with the (unlimited) NDI elevator equals the commanded nu_q to 1e-9 at random
    states (q' is affine in delta_e, so the inversion is exact up to rounding); where the throttle inversion is not
    clamped, Vt' = nu_v to 1e-6 (8 Newton steps on the propeller model)."""
    ac = UAV()
    f = rb.dynamics(ac)
    x, gc, vc, ie = ca.SX.sym("x", 12), ca.SX.sym("gc"), ca.SX.sym("vc"), ca.SX.sym("ie")
    thr, _, _, de_raw, nu_q, nu_v = ndi_law(ac, x, gc, vc, ie)
    xd = f(x, ca.vertcat(thr, de_raw, 0.0, 0.0), ca.DM(ac.param_defaults))
    F = ca.Function("F", [x, gc, vc, ie], [xd[7], nu_q, xd[0], nu_v, thr])
    rng = np.random.default_rng(11)
    n_v = 0
    for _ in range(300):
        xs = np.zeros(12)
        xs[0], xs[1], xs[2] = rng.uniform(14, 25), rng.uniform(-0.05, 0.2), rng.uniform(-0.05, 0.05)
        xs[3], xs[4], xs[6:9] = rng.uniform(-0.3, 0.3), rng.uniform(-0.2, 0.3), rng.normal(0, 0.2, 3)
        xs[11] = rng.uniform(0, 300)
        qd, nq, vd, nv, th = (float(v) for v in F(xs, rng.uniform(-0.2, 0.1), rng.uniform(14, 24), rng.normal()))
        assert abs(qd - nq) <= 1e-9 * max(1.0, abs(nq))
        if 0.02 < th < 0.98:
            n_v += 1
            assert abs(vd - nv) <= 1e-6 * max(1.0, abs(nv))
    assert n_v > 30


def test_ndi_glide_slope_capture() -> None:
    """Same capture as the SDRE test (level at 50 m onto -4 deg at x = 100 m): after 15 s the distance stays within
    1 m (the outer loop returns to the path in T_RETURN = 3 s with integral action), no NaN."""
    from ftgc_codegen.build import build
    from ftgc_codegen.runtime import load_plant

    build("uav")
    plant = load_plant("uav")
    c = NdiController()
    tp = [TRAJ_DEFAULTS[k] for k in TRAJ_INPUTS]
    traj = approach_trajectory(*tp)
    x = np.zeros(12)
    x[0], x[1], x[4], x[11] = TRIM["Vt"], TRIM["alpha"], TRIM["theta"], TRIM["h"]
    p = np.array(UAV().param_defaults, float)
    ds, ts = [], []
    for k in range(5000):
        t = k * c.dt
        out = c.step(np.r_[x, t, tp, 0.0])
        x = plant.step(x, np.r_[out[0], out[1], 0.0, 0.0], p, c.dt).copy()
        assert np.all(np.isfinite(x)) and np.all(np.isfinite(out))
        ds.append(float(traj.distance(ca.DM(x[9:12]))[0]))
        ts.append(t)
        if x[11] < 0.3:
            break
    ds, ts = np.array(ds), np.array(ts)
    print(f"NDI: max |d| after 15 s {np.abs(ds[ts > 15]).max():.3f} m, saturated {c.saturated_steps * c.dt:.2f} s")
    assert np.abs(ds[ts > 15.0]).max() < 1.0 and ts[-1] > 35.0
