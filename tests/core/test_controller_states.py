"""Controller states (Euler-integrated, e.g. MRAC reference model and adaptive gains) and stage-gain symbols."""

import os
import subprocess
import sys

from .repo_copy import add_model, make_copy, run_cli

MODEL = '''
import casadi as ca
from ftgc_codegen.loop import Envelope, Loop
from ftgc_codegen.model import Controller, Model, Stage

def define():
    x, u = ca.SX.sym("x"), ca.SX.sym("u")
    lp = Loop("lin", [x], [u], -x + 2 * u, Q=[3.0], R=[1.0], envelope=Envelope(ranges={"x": (-1, 1), "u": (-1, 1)}))
    xi, w = ca.SX.sym("x_in"), ca.SX.sym("w")
    st = Stage(lp, x=xi)
    acc = ca.SX.sym("acc")
    # outputs: the loop's control, and its gain K (seed eq. 4.8) read back through the stage-gain symbols
    return Model("xc_demo", [lp], Controller([xi, w], [st], ca.vertcat(st.u, st.K[0, 0], acc), ["u", "K", "acc"],
                 dt=0.1, states=[acc], state_rates=ca.vertcat(w + st.K[0, 0]), state_init=[1.0]))
'''

CHECK = '''
import numpy as np
from ftgc_codegen import load_controller
c = load_controller("xc_demo")
assert c.state_names == ["acc"] and c.states[0] == 1.0
K = None
for k in range(10):
    out = c.step([0.5, 2.0])
    K = out[1]
# K from the scalar CARE: 2 P a + ... with a = -1, b = 2, q = 3, r = 1: P = (a + sqrt(a^2 + b^2 q / r)) r / b^2
P = (-1 + np.sqrt(1 + 4 * 3)) / 4
assert abs(K - 2 * P) < 1e-12, K
assert abs(c.gain(0)[0, 0] - K) == 0.0
# acc' = w + K, Euler with dt = 0.1 over 10 steps from 1.0 (output shows the value before each update)
assert abs(c.states[0] - (1.0 + 10 * 0.1 * (2.0 + K))) < 1e-12, c.states
assert abs(out[2] - (1.0 + 9 * 0.1 * (2.0 + K))) < 1e-12
c.states = [5.0]
assert c.states[0] == 5.0
c.reset()
assert c.states[0] == 1.0
print("ok")
'''


def test_controller_states_and_stage_gains(tmp_path):
    repo = make_copy(tmp_path)
    add_model(repo, "xc_demo", MODEL)
    p = run_cli(repo, "build", "xc_demo")
    assert p.returncode == 0, p.stderr
    q = subprocess.run([sys.executable, "-c", CHECK], cwd=repo, capture_output=True, text=True,
                       env=dict(os.environ, PYTHONPATH=str(repo)))
    assert q.returncode == 0 and "ok" in q.stdout, q.stderr
