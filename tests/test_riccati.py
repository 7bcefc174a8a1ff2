"""Tests of the CARE / Lyapunov solver (ftgc_codegen/c/ftgc_riccati.c, compiled per (n, m) as code generation does).

Reference: scipy.linalg.solve_continuous_are / solve_continuous_lyapunov.
The P-vs-scipy comparison is made only where scipy's own solution is accurate
(its relative CARE residual <= 1e-12) and the problem is not extremely
ill-conditioned; the residual and closed-loop checks are made for every case.
"""

from __future__ import annotations

import numpy as np
import pytest
import scipy.linalg as sl
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from ftgc_codegen.loop import RiccatiSettings
from ftgc_codegen.riccati_standalone import build, care_residual, is_hurwitz

TOL = 1e-10
DIMS = [(n, m) for n in range(1, 9) for m in range(1, 4)] + [(7, 3)]


@pytest.fixture(scope="session")
def lib():
    return build(DIMS)


def random_system(rng, n, m, bad=False):
    """Random stabilizable (generically controllable) system; bad=True adds
    diag(10^k) similarity scaling of A, B and Q, R spanning 1e-4..1e4."""
    A = rng.standard_normal((n, n)) * rng.uniform(0.2, 3.0)
    B = rng.standard_normal((n, m))
    C = rng.standard_normal((n, n))
    Q = C @ C.T / n + 1e-3 * np.eye(n)
    Dr = rng.standard_normal((m, m))
    R = Dr @ Dr.T / m + 0.1 * np.eye(m)
    if bad:
        T = np.diag(10.0 ** rng.uniform(-2.5, 2.5, n))
        Ti = np.linalg.inv(T)
        A = T @ A @ Ti
        B = T @ B
        Q = 10.0 ** rng.uniform(-4, 4) * (Ti.T @ Q @ Ti)   # same cost in the new coordinates, rescaled
        R = 10.0 ** rng.uniform(-4, 4) * R
        if rng.random() < 0.5:  # additionally, diagonal weights with a wide spread
            Q = Q + np.diag(10.0 ** rng.uniform(-4, 4, n)) * np.linalg.norm(Q)
            R = R + np.diag(10.0 ** rng.uniform(-4, 4, m)) * np.linalg.norm(R)
    return A, B, (Q + Q.T) / 2, (R + R.T) / 2


def _exact_residual(A, B, Q, R, P) -> float:
    """Relative CARE residual of P in 40-digit arithmetic (mpmath), the independent route for rare cases."""
    import mpmath

    mpmath.mp.dps = 40
    Am, Bm, Qm, Rm, Pm = (mpmath.matrix(M.tolist()) for M in (A, B, Q, R, P))
    PA = Pm * Am
    PGP = Pm * Bm * mpmath.inverse(Rm) * Bm.T * Pm
    res = PA + PA.T - PGP + Qm

    def fro(M):
        return mpmath.sqrt(sum(x**2 for x in M))

    return float(fro(res) / (fro(Qm) + 2 * fro(PA) + fro(PGP)))


# ------------------------------------------------------------------ 1. random systems vs scipy
def test_random_systems_vs_scipy(lib):
    rng = np.random.default_rng(20240611)
    n_cases = n_compared = n_extreme_rejected = 0
    worst_res = worst_dev = 0.0
    failures = []
    for case in range(1200):
        n = 1 + case % 8
        m = 1 + (case // 8) % 3
        bad = case % 3 == 2
        A, B, Q, R = random_system(rng, n, m, bad)
        s = lib.solver(n, m)
        ws = s.new_ws()  # fresh workspace: cold start
        status = s.care(A, B, Q, R, ws)
        n_cases += 1
        if status != 1:
            # allowed only for problems beyond double precision: cond(P) > 1e12, or scipy's own solution misses
            # the tolerance when its residual is evaluated exactly (the solver checks the returned P's residual
            # in long double, so it rejects what no double-precision solver can deliver)
            Ps = sl.solve_continuous_are(A, B, Q, R)
            if (np.linalg.cond(Ps) > 1e12 or _exact_residual(A, B, Q, R, Ps) > TOL) and status < 0:
                n_extreme_rejected += 1
                assert ws.valid == 0 and np.all(ws.K == 0) and np.all(np.isfinite(ws.P))
            else:
                failures.append((case, n, m, bad, status))
            continue
        assert ws.cold == 1
        P, K = ws.P, ws.K
        assert np.all(np.isfinite(P)) and np.all(np.isfinite(K))
        res = care_residual(A, B, Q, R, P)
        if res > TOL:
            # numpy's double-precision residual has its own rounding error, which for cond(P) ~ 1e13 and the BLAS
            # kernel of the machine can exceed the tolerance (case 197 on AVX2: 1.55e-10 in double, 8.15e-11 in
            # 40 digits, as the solver's long-double figure): the exact residual decides
            res = _exact_residual(A, B, Q, R, P)
        worst_res = max(worst_res, res)
        assert res <= TOL, (case, res)
        assert ws.residual <= TOL  # C-side value; agrees with numpy to rounding level
        assert is_hurwitz(A - B @ K), case
        np.testing.assert_allclose(K, np.linalg.solve(R, B.T @ P), rtol=1e-7, atol=1e-12 * np.abs(K).max())
        try:
            Ps = sl.solve_continuous_are(A, B, Q, R)
        except (np.linalg.LinAlgError, ValueError):
            continue
        if care_residual(A, B, Q, R, Ps) <= 1e-12 and np.linalg.cond(Ps) < 1e8:
            dev = np.linalg.norm(P - Ps) / np.linalg.norm(Ps)
            worst_dev = max(worst_dev, dev)
            n_compared += 1
            assert dev <= 1e-8, (case, n, m, bad, dev)
    print(f"\n{n_cases} systems, {n_extreme_rejected} rejected with cond(P) > 1e12, {len(failures)} failures, "
          f"{n_compared} compared with scipy, "
          f"worst residual {worst_res:.2e}, worst ||P-Ps||/||Ps|| {worst_dev:.2e}")
    assert not failures, failures[:10]
    assert n_compared >= 0.7 * n_cases  # scipy itself is inaccurate (residual > 1e-12) on many badly scaled cases
    assert n_extreme_rejected <= 0.01 * n_cases


# ------------------------------------------------------------------ 2. drifting sequences
def drift(rng, n, m, steps, rel=1e-3):
    A0, B, Q, R = random_system(rng, n, m)
    As = [A0]
    for _ in range(steps - 1):
        E = rng.standard_normal((n, n))
        As.append(As[-1] + rel * np.linalg.norm(As[-1]) * E / np.linalg.norm(E))
    return As, B, Q, R


@pytest.mark.parametrize("n,m", [(4, 3), (7, 3)])
def test_drifting_warm_start(lib, n, m):
    rng = np.random.default_rng(100 + n)
    s = lib.solver(n, m)
    for seq in range(3):
        As, B, Q, R = drift(rng, n, m, 200)
        ws = s.new_ws()
        its, sweeps, full = [], [], []
        for k, A in enumerate(As):
            status = s.care(A, B, Q, R, ws)
            assert status == (1 if k == 0 else 0), (seq, k, status)
            res = care_residual(A, B, Q, R, ws.P)
            assert res <= TOL, (k, res)
            assert is_hurwitz(A - B @ ws.K)
            if k:
                its.append(ws.iterations)
                sweeps.append(ws.chord_iterations)
                full.append(ws.newton_iterations)
        print(f"\nn={n} seq {seq}: warm iterations mean {np.mean(its):.2f} max {max(its)}, "
              f"chord solves mean {np.mean(sweeps):.2f}, fresh factorisations mean {np.mean(full):.3f}")
        # a warm call is a few chord steps on the stored factorisation (each contracts by about the
        # operator's drift since it was factorised, ~1e-2 here, from a starting residual ~1e-4 down to
        # 1e-11) and at most one fresh factorisation, which is taken when the contraction degrades
        assert np.mean(sweeps) <= 5.0
        assert np.mean(full) <= 1.0
        assert max(full) <= 1
        assert max(its) <= 10
        assert ws.fallbacks == 0


# ------------------------------------------------------------------ 3. rejected inputs
def _solved(lib, n=4, m=2, seed=5):
    rng = np.random.default_rng(seed)
    A, B, Q, R = random_system(rng, n, m)
    s = lib.solver(n, m)
    ws = s.new_ws()
    assert s.care(A, B, Q, R, ws) == 1
    return s, ws, (A, B, Q, R)


def test_not_stabilizable_keeps_gain(lib):
    s, ws, (A, B, Q, R) = _solved(lib)
    before = ws.raw_PK()
    fb = ws.fallbacks
    n = 4
    # uncontrollable unstable mode: x0 decoupled, dx0/dt = +0.5 x0, no input
    A2 = A.copy()
    A2[0, :] = 0.0
    A2[:, 0] = 0.0
    A2[0, 0] = 0.5
    B2 = B.copy()
    B2[0, :] = 0.0
    status = s.care(A2, B2, Q, R, ws)
    assert status < 0
    assert ws.raw_PK() == before
    assert ws.fallbacks == fb + 1
    # also from a fresh workspace (cold start only): K stays zero
    ws2 = s.new_ws()
    status = s.care(A2, B2, Q, R, ws2)
    assert status < 0 and ws2.valid == 0
    assert np.all(ws2.K == 0) and np.all(np.isfinite(ws2.P))
    # the solver recovers on the next good input
    assert s.care(A, B, Q, R, ws) in (0, 1)
    assert care_residual(A, B, Q, R, ws.P) <= TOL
    del n


def test_imaginary_axis_eigenvalues(lib):
    # undamped uncontrollable oscillator, unobservable through Q: Hamiltonian eigenvalues on the axis
    s, ws, (A, B, Q, R) = _solved(lib)
    before = ws.raw_PK()
    A2 = np.zeros((4, 4))
    A2[0, 1], A2[1, 0] = 1.0, -1.0
    A2[2:, 2:] = A[2:, 2:]
    B2 = np.zeros((4, 2))
    B2[2:, :] = B[2:, :]
    Q2 = np.zeros((4, 4))
    Q2[2:, 2:] = Q[2:, 2:]
    status = s.care(A2, B2, Q2, R, ws)
    assert status < 0
    assert ws.raw_PK() == before


@pytest.mark.parametrize("which", ["A", "B", "Q", "R"])
@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
def test_nonfinite_inputs(lib, which, bad):
    s, ws, mats = _solved(lib)
    before = ws.raw_PK()
    mats = dict(zip("ABQR", (x.copy() for x in mats)))
    mats[which][0, 0] = bad
    status = s.care(mats["A"], mats["B"], mats["Q"], mats["R"], ws)
    assert status == -1
    assert ws.raw_PK() == before
    assert np.all(np.isfinite(ws.P)) and np.all(np.isfinite(ws.K))


@pytest.mark.parametrize("kind", ["indefinite", "zero", "asymmetric", "singular"])
def test_r_not_pd(lib, kind):
    s, ws, (A, B, Q, R) = _solved(lib)
    before = ws.raw_PK()
    R2 = {"indefinite": np.diag([1.0, -1.0]), "zero": np.zeros((2, 2)),
          "asymmetric": np.array([[1.0, 0.5], [0.0, 1.0]]),
          "singular": np.array([[1.0, 1.0], [1.0, 1.0]])}[kind]
    status = s.care(A, B, Q, R2, ws)
    assert status == -2
    assert ws.raw_PK() == before
    assert ws2_finite(ws)


def ws2_finite(ws):
    return bool(np.all(np.isfinite(ws.P)) and np.all(np.isfinite(ws.K)))


def test_previous_gain_not_stabilizing_falls_back_to_cold(lib):
    s, ws, (A, B, Q, R) = _solved(lib)
    # shift A so that the previous closed loop A - B K has an eigenvalue at +0.5: the warm start must notice
    shift = 0.5 - np.linalg.eigvals(A - B @ ws.K).real.max()
    A2 = A + shift * np.eye(4)
    assert not is_hurwitz(A2 - B @ ws.K)
    status = s.care(A2, B, Q, R, ws)
    assert status == 1 and ws.cold == 1
    assert care_residual(A2, B, Q, R, ws.P) <= TOL
    assert is_hurwitz(A2 - B @ ws.K)
    Ps = sl.solve_continuous_are(A2, B, Q, R)
    assert np.linalg.norm(ws.P - Ps) <= 1e-8 * np.linalg.norm(Ps)


def test_settings_reach_the_compiled_solver():
    """RiccatiSettings are the solver's compile-time settings (ftgc_riccati.c's FTGC_RIC_* macros): a cap of one
    sign-function iteration makes the cold start give up; the default cap solves the same problem."""
    A, B, Q, R = random_system(np.random.default_rng(5), 4, 2)
    for cfg, ok in ((None, True), (RiccatiSettings(max_sign=1), False)):
        s = build([(4, 2)], settings=cfg).solver(4, 2)
        ws = s.new_ws()
        status = s.care(A, B, Q, R, ws)
        if ok:
            assert status == 1 and ws.sign_iterations > 1
        else:
            assert status == -3 and ws.sign_iterations == 1 and ws.valid == 0


@pytest.mark.parametrize("rel", [1e-6, 1e-3, 1e-2, 1e-1, 0.3])
def test_warm_start_after_a_jump(lib, rel):
    """One step of relative size rel: small ones are chord steps on the kept factorisation, large ones make the
    chord contract poorly and take a fresh Newton step (or the cold start); every result is the stabilizing
    solution (scipy, independent)."""
    n, m = 7, 3
    rng = np.random.default_rng(int(-np.log10(rel) * 10))
    s = lib.solver(n, m)
    fresh = []
    for trial in range(6):
        A, B, Q, R = random_system(rng, n, m)
        ws = s.new_ws()
        assert s.care(A, B, Q, R, ws) == 1
        E = rng.standard_normal((n, n))
        A2 = A + rel * np.linalg.norm(A) * E / np.linalg.norm(E)
        status = s.care(A2, B, Q, R, ws)
        assert status in (0, 1), (trial, status)
        assert care_residual(A2, B, Q, R, ws.P) <= TOL
        assert is_hurwitz(A2 - B @ ws.K)
        Ps = sl.solve_continuous_are(A2, B, Q, R)
        assert np.linalg.norm(ws.P - Ps) <= 1e-7 * np.linalg.norm(Ps), (trial, rel)
        fresh.append(ws.newton_iterations + 10 * ws.cold)
    if rel <= 1e-3:
        assert max(fresh) <= 1  # the factorisation of the cold start serves
    if rel >= 0.1:
        assert max(fresh) >= 1  # the chord alone cannot absorb a 10 % change


def test_status_strings_compile(lib):
    # ftgc_status_string is a static inline in ftgc_common.h: just check the header renders it
    text = (lib.workdir / "ftgc_common.h").read_text()
    assert "ftgc_status_string" in text and "#ifndef FTGC_COMMON_H" in text


# ------------------------------------------------------------------ 4. Lyapunov
def test_lyapunov_vs_scipy(lib):
    rng = np.random.default_rng(7)
    for case in range(200):
        n = 1 + case % 8
        s = lib.solver(n, 1)
        ws = s.new_ws()
        A = rng.standard_normal((n, n)) - (0.5 + abs(rng.standard_normal())) * np.eye(n) * np.sqrt(n)
        C = rng.standard_normal((n, n))
        Q = C @ C.T
        status, X = s.lyap(A, Q, ws)
        assert status == 0
        Xs = sl.solve_continuous_lyapunov(A.T, -Q)
        assert np.linalg.norm(X - Xs) <= 1e-9 * np.linalg.norm(Xs), case
        scale = np.linalg.norm(Q) + 2 * np.linalg.norm(A) * np.linalg.norm(X)
        assert np.linalg.norm(A.T @ X + X @ A + Q) <= 1e-12 * scale
    # singular operator (eigenvalues +1, -1) and NaN input
    s = lib.solver(2, 1)
    ws = s.new_ws()
    st_, X = s.lyap(np.diag([1.0, -1.0]), np.eye(2), ws)
    assert st_ == -7 and np.all(X == 0)
    st_, X = s.lyap(np.array([[np.nan, 0], [0, -1.0]]), np.eye(2), ws)
    assert st_ == -1


# ------------------------------------------------------------------ 5. property test
@st.composite
def problems(draw):
    n = draw(st.integers(1, 8))
    m = draw(st.integers(1, 3))
    seed = draw(st.integers(0, 2**32 - 1))
    rng = np.random.default_rng(seed)
    scale = 10.0 ** draw(st.floats(-2, 2))
    A = rng.standard_normal((n, n)) * scale
    B = rng.standard_normal((n, m)) * (10.0 ** draw(st.floats(-2, 2)))
    if draw(st.booleans()):
        B[: draw(st.integers(0, n)), :] = 0.0  # often not stabilizable
    C = rng.standard_normal((draw(st.integers(1, n)), n))
    Q = C.T @ C * (10.0 ** draw(st.floats(-3, 3)))
    D = rng.standard_normal((m, m))
    R = D @ D.T + (10.0 ** draw(st.floats(-3, 1))) * np.eye(m)
    warm = draw(st.booleans())
    return n, m, A, B, Q, (R + R.T) / 2, warm


@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(problems())
def test_property_status_contract(lib, prob):
    n, m, A, B, Q, R, warm = prob
    s = lib.solver(n, m)
    ws = s.new_ws()
    if warm:  # start from some valid solution of a different, easy problem
        assert s.care(-np.eye(n), np.ones((n, m)), np.eye(n), np.eye(m), ws) == 1
    before = ws.raw_PK()
    fb = ws.fallbacks
    status = s.care(A, B, Q, R, ws)
    assert np.all(np.isfinite(ws.P)) and np.all(np.isfinite(ws.K))
    if status >= 0:
        assert ws.valid == 1
        assert care_residual(A, B, Q, R, ws.P) <= 1.01 * TOL + 1e-14
        assert is_hurwitz(A - B @ ws.K)
    else:
        assert ws.raw_PK() == before
        assert ws.fallbacks == fb + 1


# ------------------------------------------------------------------ build hygiene
SAN_DRIVER = r"""
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include "t7x3_riccati.h"
#include "t1x1_riccati.h"
static double rnd(void) { return rand() / (double)RAND_MAX - 0.5; }
int main(void)
{
    static t7x3_care_ws ws;
    static t1x1_care_ws w1;
    double A[49], B[21], Q[49], R[9], X[49], a = 1.0, b = 1.0, q = 1.0, r = 1.0;
    int i, k, st, bad = 0;
    srand(3);
    for (i = 0; i < 49; i++) { A[i] = rnd(); Q[i] = (i % 8 == 0); }
    for (i = 0; i < 21; i++) B[i] = rnd();
    for (i = 0; i < 9; i++) R[i] = (i % 4 == 0);
    t7x3_care_init(&ws);
    for (k = 0; k < 50; k++) {
        for (i = 0; i < 49; i++) A[i] += 1e-3 * rnd();
        st = t7x3_care_step(A, B, Q, R, &ws);
        if (st < 0) bad++;
    }
    for (i = 0; i < 3; i++) B[i * 7] = 0.0;                 /* x0 uncontrollable ... */
    for (i = 0; i < 7; i++) { A[i * 7] = 0.0; A[i] = 0.0; } /* ... decoupled ... */
    A[0] = 1.0;                                             /* ... and unstable */
    st = t7x3_care_step(A, B, Q, R, &ws);
    if (st >= 0) bad++;
    A[3] = NAN;
    if (t7x3_care_step(A, B, Q, R, &ws) != FTGC_ERR_NONFINITE) bad++;
    if (t7x3_lyap(A, Q, X, &ws) != FTGC_ERR_NONFINITE) bad++;
    R[0] = -1.0; A[3] = 0.0;
    if (t7x3_care_step(A, B, Q, R, &ws) != FTGC_ERR_R_NOT_PD) bad++;
    for (i = 0; i < 49; i++) if (!isfinite(ws.P[i])) bad++;
    t1x1_care_init(&w1);
    if (t1x1_care_step(&a, &b, &q, &r, &w1) != FTGC_OK_COLD) bad++;
    printf("%s %d\n", ftgc_status_string(st), bad);
    return bad != 0;
}
"""


def test_sanitizers(tmp_path):
    import shutil
    import subprocess

    from ftgc_codegen.riccati_standalone import INCLUDE, prefix_for, render
    if shutil.which("gcc") is None:
        pytest.skip("no gcc")
    srcs = []
    for n, m in [(7, 3), (1, 1)]:
        srcs += [str(p) for p in render(n, m, prefix_for(n, m), tmp_path)][:1]
    drv = tmp_path / "driver.c"
    drv.write_text(SAN_DRIVER)
    exe = tmp_path / "san"
    cmd = ["gcc", "-std=c99", "-O1", "-g", "-Wall", "-Wextra", "-Werror", "-pedantic",
           "-fsanitize=address,undefined", "-fno-sanitize-recover=all", "-I", str(tmp_path), *INCLUDE,
           str(drv), *srcs, "-o", str(exe), "-lm"]
    r = subprocess.run(cmd, capture_output=True, text=True)
    if r.returncode != 0 and "asan" in (r.stderr or "").lower():
        pytest.skip("sanitizer runtime not available")
    assert r.returncode == 0, r.stderr
    r = subprocess.run([str(exe)], capture_output=True, text=True, timeout=60)
    assert r.returncode == 0, r.stdout + r.stderr
