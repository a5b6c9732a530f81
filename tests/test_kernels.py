"""The compiled kernels: a fresh process loads every one from the venv's numba cache (none compiles), and they
are deterministic (identical inputs, identical bits, in another process)."""

from __future__ import annotations

import json
import os
import subprocess
import sys

from conftest import ROOT

REPORT = """
import json, sys, numba
import mm_dynamics.kernels as dk
import mm_controller.kernels as ck
import mm_object_fem.kernels as ok
print(json.dumps({"dir": numba.config.CACHE_DIR, "prefix": sys.prefix,
                  "kernels": dk.cache_report() + dk.cache_report(ok.KERNELS) + dk.cache_report(ck.KERNELS)}))
"""


def _fresh_report() -> dict:
    env = {k: v for k, v in os.environ.items() if k != "NUMBA_CACHE_DIR"}
    out = subprocess.run([sys.executable, "-c", REPORT], env=env, cwd=ROOT, capture_output=True, text=True,
                         timeout=300, check=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


def test_a_fresh_process_loads_every_kernel_from_the_venv_cache():
    _fresh_report()                      # a kernel source newer than the cache recompiles here, once
    rep = _fresh_report()
    assert rep["dir"] == os.path.join(rep["prefix"], "var", "numba-cache")
    assert len(rep["kernels"]) >= 10
    for name, hits, misses in rep["kernels"]:
        assert hits >= 1 and misses == 0, f"{name}: {hits} cache hits, {misses} misses (compiled in this process)"


STATE = """
import numpy as np
from mm_dynamics.config import load_robot_spec
from mm_dynamics.dynamics import actuator_names, forward_dynamics, operational_space, wheel_ground_reactions
from mm_dynamics.model import build_mobile_manipulator
from mm_dynamics.state import evaluated
mm = build_mobile_manipulator(load_robot_spec("config/robots/field_carrier_ackermann.yaml"))
rng = np.random.default_rng(5)
out = []
for _ in range(20):
    q, eta = rng.normal(0, 0.5, mm.n_seed), rng.normal(0, 0.5, mm.n_eta)
    u, W, ed = rng.normal(0, 5, len(actuator_names(mm))), rng.normal(0, 20, 6), rng.normal(0, 1, mm.n_eta)
    d = evaluated(mm, q, eta)
    osp = operational_space(mm, d)
    gr = wheel_ground_reactions(mm, d, ed, u, W)
    out += [d.S, d.sdot_eta, d.q_pin, forward_dynamics(mm, d, u, W)[1], osp.Lambda, osp.mu, gr.normal, gr.lateral]
print(np.concatenate([np.ravel(x) for x in out]).tobytes().hex())
"""


def test_kernels_give_identical_bits_in_two_processes():
    runs = [subprocess.run([sys.executable, "-c", STATE], cwd=ROOT, capture_output=True, text=True, timeout=300,
                           check=True).stdout.strip() for _ in range(2)]
    assert runs[0] and runs[0] == runs[1]


def test_jacobi_pseudo_inverse_and_chordal_mean_match_lapack():
    """The compiled one-sided Jacobi pseudo-inverse (ground reactions' least-norm solves, B⁺) against numpy's
    LAPACK pinv on tall, wide, square and rank-deficient matrices (redundant rows as two wheels on one axle);
    the compiled chordal-mean rotation against the SVD formula."""
    import numpy as np
    import pinocchio as pin

    from mm_controller.augmented import object_rotation
    from mm_dynamics.kernels import pinv_kernel

    rng = np.random.default_rng(7)
    for m, n in [(6, 6), (3, 3), (8, 9), (9, 8), (7, 8), (12, 6), (3, 4), (6, 12)]:
        for k in range(30):
            X = rng.normal(size=(m, n))
            if k % 3 == 0:
                X[1] = 2.0 * X[0]                   # rank deficient
            if k % 5 == 0:
                X[:, 0] = 0.0
            ref = np.linalg.pinv(X)
            assert np.allclose(pinv_kernel(X), ref, rtol=0.0, atol=1e-11 * np.abs(ref).max()), (m, n, k)
    for k in range(300):
        m = 1 + k % 4
        base = pin.exp3(rng.normal(size=3))
        R0 = np.array([pin.exp3(0.3 * rng.normal(size=3)) for _ in range(m)])
        R = np.array([pin.exp3(0.05 * rng.normal(size=3)) @ base @ R0[i] for i in range(m)])
        S = sum(a @ b.T for a, b in zip(R, R0))
        U, _, Vt = np.linalg.svd(S)
        ref = U @ np.diag([1.0, 1.0, np.sign(np.linalg.det(U @ Vt))]) @ Vt
        got = object_rotation(R, R0)
        assert np.abs(got - ref).max() < 1e-12 and abs(np.linalg.det(got) - 1.0) < 1e-12
