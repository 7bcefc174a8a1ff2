"""Thread safety (issue 13, group 3): one controller (or plant) object stepped from 4 threads at once gives every
thread its own result. The issue's run: 205 of 80 000 outputs belonged to another thread's input.

ref_scalar's SDRE law is the exact optimal feedback u*(x) = -x (a + sqrt(a^2 + q/r)), a = 1 - x^2 (no integrator,
the Riccati solution a function of x alone), so each output can be checked against its own input independently."""

from __future__ import annotations

import threading

import numpy as np

from ftgc_codegen.models.ref_scalar.model import Q_WEIGHT, R_WEIGHT

THREADS = 4
STEPS = 20_000  # per thread: 80 000 steps in all, as in the issue


def u_star(x: float) -> float:
    a = 1.0 - x * x
    return -x * (a + np.sqrt(a * a + Q_WEIGHT / R_WEIGHT))


def _run_threads(work) -> list:
    results: list = [None] * THREADS
    start = threading.Barrier(THREADS)

    def body(i: int) -> None:
        start.wait()
        results[i] = work(i)

    threads = [threading.Thread(target=body, args=(i,)) for i in range(THREADS)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    return results


def test_one_controller_stepped_from_four_threads_has_no_cross_talk(controller) -> None:
    ctrl = controller("ref_scalar")
    xs = [0.1, -0.5, 0.9, 1.7]
    want = [u_star(x) for x in xs]

    def work(i: int) -> int:
        wrong = 0
        for _ in range(STEPS):
            u = ctrl.step([xs[i]])
            wrong += abs(u[0] - want[i]) > 1e-8 * max(1.0, abs(want[i]))
        return wrong

    assert _run_threads(work) == [0] * THREADS


def test_one_plant_shared_by_four_threads_integrates_each_threads_state() -> None:
    from ftgc_codegen.build import build
    from ftgc_codegen.runtime import load_plant

    build("uav")
    plant = load_plant("uav")
    rng = np.random.default_rng(3)
    x0 = [np.r_[18.0 + i, rng.uniform(-0.05, 0.05, 8), 0.0, 0.0, 100.0] for i in range(THREADS)]
    u = np.array([0.5, 0.0, 0.0, 0.0])  # throttle, elevator, aileron, rudder
    assert list(plant.input_names) == ["throttle", "elevator", "aileron", "rudder"]
    p = plant.param_defaults
    want = [plant.step(x, u, p, 0.2, 40).copy() for x in x0]  # single-threaded reference

    def work(i: int) -> int:
        return sum(not np.array_equal(plant.step(x0[i], u, p, 0.2, 40), want[i]) for _ in range(2000))

    assert _run_threads(work) == [0] * THREADS
