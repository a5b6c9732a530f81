"""Independent symbolic reference: car-like tricycle mobile robot (Tanner et al. 2001, Example 1).

Derived from first principles with ``sympy.physics.mechanics.KanesMethod``
(nonholonomic rolling constraints, dependent generalized speeds).  This module
deliberately imports nothing from the project under test.

Model
-----
* Planar motion, z up.  World frame N, chassis frame B (yaw ``theta`` about N.z),
  chassis mass centre C at world (x, y).  m_v = 41.3 kg, I_z = 4.37 kg m^2
  (I_x, I_y arbitrary, irrelevant in planar motion).
* Three identical uniform thin-disk wheels, r = 0.15 m, m_w = 2 kg, spin inertia
  m r^2/2, diametral inertia m r^2/4, mass centre at the wheel centre, directly
  above the contact point.  Contacts in B (x fwd, y left) relative to C:
  l1 = (0.16, 0) front (steered), l2 = (-0.08, -0.139) rear right,
  l3 = (-0.08, 0.139) rear left.
* Front wheel steered by ``phi`` about the vertical through its centre, on a
  massless fork F: heading F.x = cos(phi) B.x + sin(phi) B.y, axle F.y.
  Rear wheels: heading B.x, axle B.y.
* Spin ``s_j`` about the wheel axle; s_j_dot > 0 is rolling forward.
* Constraints: the material contact point of every wheel has zero velocity
  (longitudinal + lateral, 6 scalar equations, the two rear lateral ones are
  identical; the 5 independent ones are used in KanesMethod).
* Inputs: ``tau_d`` on wheel 1 about its axle F.y (reaction on the fork, i.e.
  on the chassis); ``tau_s`` about the vertical on the fork (+ wheel 1) with
  reaction -tau_s on the chassis.  No gravity work, no friction.

Coordinates ``q = [x, y, theta, phi, s1, s2, s3]``.  Independent generalized
speeds ``u_ind = [w1, phidot]`` (w1 = s1_dot, phidot = phi_dot).  Dependent
generalized speeds ``[vx, vy, thetadot, s2dot, s3dot]`` where (vx, vy) is the
velocity of C expressed in the chassis frame B (xdot = vx cos(theta) - vy sin(theta),
ydot = vx sin(theta) + vy cos(theta)); this choice keeps theta out of the
constraint/mass matrices and gives a constant constraint determinant.  All
public functions speak in q / qdot / qddot (world-frame xdot, ydot, ...).

Public API (numpy in / numpy out)
---------------------------------
``rhs(q, u_ind, tau_d, tau_s) -> (qdot[7], u_ind_dot[2], qddot[7])``
``dependent_qdot(q, u_ind) -> qdot[7]``
``state_derivative(state[9], tau_d, tau_s) -> [qdot, u_ind_dot]`` and
``make_ode(tau_d, tau_s)`` (floats or callables ``f(t, state)``) for solve_ivp.
``constraint_residuals(q, qdot) -> [long1, lat1, long2, lat2, long3, lat3]``
``kinetic_energy(q, qdot) -> float``
``reduced_mass_matrix(q) -> 2x2`` (KE = 1/2 u_ind^T M_r u_ind)
``rhs_linsolve(...)``: same as ``rhs`` but via a numeric solve of Kane's full
7x7 ``mass_matrix``/``forcing`` (cross-check of the closed-form reduction).
``PARAMS``, ``Q_NAMES``, ``U_IND_NAMES``, ``BUILD_INFO``.

Caching: the numeric code is generated (cse'd scalar Python) into
``tests/.cache/kane_example1_<hash>.py``, keyed by the sha256 of this file's
source and the sympy version, and imported on later runs.
"""
from __future__ import annotations

import hashlib
import importlib.util
import os
import time
from pathlib import Path

import numpy as np

PARAMS = {
    "m_v": 41.3,      # chassis mass [kg]
    "I_z": 4.37,      # chassis yaw inertia about its mass centre [kg m^2]
    "I_x": 1.0,       # irrelevant (planar)
    "I_y": 1.0,       # irrelevant (planar)
    "r": 0.15,        # wheel radius [m]
    "m_w": 2.0,       # mass of each wheel [kg]
    "l1": (0.16, 0.0),       # front (steered) wheel contact in B, rel. to C [m]
    "l2": (-0.08, -0.139),   # rear right
    "l3": (-0.08, 0.139),    # rear left
}

Q_NAMES = ("x", "y", "theta", "phi", "s1", "s2", "s3")
U_IND_NAMES = ("w1", "phidot")
U_NAMES = ("vx", "vy", "thetadot", "phidot", "w1", "s2dot", "s3dot")  # Kane's speeds

_CACHE_DIR = Path(__file__).resolve().parent.parent / ".cache"
BUILD_INFO: dict = {}


# --------------------------------------------------------------------------
# symbolic derivation
# --------------------------------------------------------------------------
def _derive():
    import sympy as sp
    from sympy.core.function import AppliedUndef
    from sympy.physics.mechanics import (KanesMethod, Point, ReferenceFrame,
                                         RigidBody, dynamicsymbols, inertia,
                                         kinetic_energy)

    qs = dynamicsymbols("x y theta phi s1 s2 s3")
    x, y, th, ph, s1, s2, s3 = qs
    # generalized speeds (see _U_NAMES): chassis-frame velocity of C, then rates
    us = dynamicsymbols("v_x v_y u_theta u_phi u_s1 u_s2 u_s3")
    vx, vy, uth, uph, us1, us2, us3 = us
    tau_d, tau_s = sp.symbols("tau_d tau_s")
    m_v, I_x, I_y, I_z, r, m_w = sp.symbols("m_v I_x I_y I_z r m_w", positive=True)
    l1x, l1y, l2x, l2y, l3x, l3y = sp.symbols("l1x l1y l2x l2y l3x l3y", real=True)
    params = {m_v, I_x, I_y, I_z, r, m_w, l1x, l1y, l2x, l2y, l3x, l3y}

    N = ReferenceFrame("N")
    B = N.orientnew("B", "Axis", (th, N.z))
    F = B.orientnew("F", "Axis", (ph, B.z))          # massless steering fork
    W1 = F.orientnew("W1", "Axis", (s1, F.y))
    W2 = B.orientnew("W2", "Axis", (s2, B.y))
    W3 = B.orientnew("W3", "Axis", (s3, B.y))
    B.set_ang_vel(N, uth * N.z)
    F.set_ang_vel(B, uph * B.z)
    W1.set_ang_vel(F, us1 * F.y)
    W2.set_ang_vel(B, us2 * B.y)
    W3.set_ang_vel(B, us3 * B.y)

    O = Point("O")
    O.set_vel(N, 0)
    C = O.locatenew("C", x * N.x + y * N.y)
    C.set_vel(N, vx * B.x + vy * B.y)
    # wheel centres (height irrelevant: the chassis only rotates about z)
    P1 = C.locatenew("P1", l1x * B.x + l1y * B.y)
    P2 = C.locatenew("P2", l2x * B.x + l2y * B.y)
    P3 = C.locatenew("P3", l3x * B.x + l3y * B.y)
    for P in (P1, P2, P3):
        P.v2pt_theory(C, N, B)

    def contact(P, W):   # velocity of the material point of wheel W touching the ground
        K = P.locatenew(P.name + "_contact", -r * N.z)
        K.v2pt_theory(P, N, W)
        return K.vel(N)

    vK1, vK2, vK3 = contact(P1, W1), contact(P2, W2), contact(P3, W3)
    cons6 = [vK1.dot(F.x), vK1.dot(F.y),
             vK2.dot(B.x), vK2.dot(B.y),
             vK3.dot(B.x), vK3.dot(B.y)]
    cons6 = [sp.trigsimp(sp.expand(e)) for e in cons6]
    vel_cons = cons6[:5]   # drop lat3 (identical to lat2 since l2x == l3x)

    def solver(A, b):
        """Cramer/adjugate solve; det(B_dep) is a configuration-independent constant
        here, so no spurious (removable) singularities as with unpivoted LU."""
        det = sp.trigsimp(sp.expand(A.det(method="berkowitz")))
        assert det.free_symbols <= params, det
        sol = (A.adjugate() * b) / det
        return sol.applyfunc(lambda e: sp.trigsimp(sp.expand(e)))

    u_ind = [us1, uph]
    u_dep = [vx, vy, uth, us2, us3]
    kd = [x.diff() - (vx * sp.cos(th) - vy * sp.sin(th)),
          y.diff() - (vx * sp.sin(th) + vy * sp.cos(th)),
          th.diff() - uth, ph.diff() - uph,
          s1.diff() - us1, s2.diff() - us2, s3.diff() - us3]
    kane = KanesMethod(N, q_ind=list(qs), u_ind=u_ind, u_dependent=u_dep,
                       kd_eqs=kd, velocity_constraints=vel_cons,
                       constraint_solver=solver)

    Id = m_w * r**2 / 4      # thin disk, diametral
    Is = m_w * r**2 / 2      # thin disk, spin
    chassis = RigidBody("chassis", C, B, m_v, (inertia(B, I_x, I_y, I_z), C))
    wheel1 = RigidBody("wheel1", P1, W1, m_w, (inertia(F, Id, Is, Id), P1))
    wheel2 = RigidBody("wheel2", P2, W2, m_w, (inertia(B, Id, Is, Id), P2))
    wheel3 = RigidBody("wheel3", P3, W3, m_w, (inertia(B, Id, Is, Id), P3))
    bodies = [chassis, wheel1, wheel2, wheel3]
    loads = [
        (W1, tau_d * F.y), (F, -tau_d * F.y),    # drive torque, reaction on the fork
        (F, tau_s * N.z), (B, -tau_s * N.z),     # steering torque on the fork, reaction
    ]
    kane.kanes_equations(bodies, loads)

    u_order = list(kane.u)            # u_ind + u_dep
    assert u_order == u_ind + u_dep
    MM = kane.mass_matrix             # 7x7: 2 dynamic rows, 5 acceleration-constraint rows
    FF = kane.forcing                 # MM * d/dt(u) = FF
    Ars = kane._Ars                   # u_dep = Ars * u_ind (5x2)
    assert not (MM.free_symbols | FF.free_symbols) & {th.diff(), ph.diff()}

    # closed-form reduction to the 2 independent accelerations
    bvec = solver(MM[2:, 2:], FF[2:, 0])          # u_dep_dot = Ars u_ind_dot + bvec
    Mr = MM[:2, :2] + MM[:2, 2:] * Ars
    Fr = FF[:2, 0] - MM[:2, 2:] * bvec
    udep_sub = dict(zip(u_dep, list(Ars * sp.Matrix(u_ind))))

    # numeric parameter values as exact rationals (constant folding stays exact)
    R = lambda v: sp.Rational(repr(float(v)))  # noqa: E731
    num = {m_v: R(PARAMS["m_v"]), I_x: R(PARAMS["I_x"]), I_y: R(PARAMS["I_y"]),
           I_z: R(PARAMS["I_z"]), r: R(PARAMS["r"]), m_w: R(PARAMS["m_w"]),
           l1x: R(PARAMS["l1"][0]), l1y: R(PARAMS["l1"][1]),
           l2x: R(PARAMS["l2"][0]), l2y: R(PARAMS["l2"][1]),
           l3x: R(PARAMS["l3"][0]), l3y: R(PARAMS["l3"][1])}
    assert num[l2x] == num[l3x], "lat3 is only redundant if l2x == l3x"

    # plain symbols for code generation
    qn = sp.symbols("x y th ph s1 s2 s3")
    w1, phid = sp.symbols("w1 phid")
    un = sp.symbols("vx vy thd phd s1d s2d s3d")        # generalized speeds, _U_NAMES order
    qdn = sp.symbols("xd yd thd phd s1d s2d s3d")       # time derivatives of q
    q_plain = dict(zip(qs, qn))
    ind_map = {us1: w1, uph: phid}

    def plain(e, umap):
        e = sp.sympify(e).xreplace(umap).xreplace(q_plain).xreplace(num)
        assert not e.atoms(sp.Derivative) and not e.atoms(AppliedUndef), e
        return e

    def red(e):  # substitute u_dep(u_ind), then plain symbols / numbers
        return sp.trigsimp(sp.expand(plain(sp.sympify(e).xreplace(udep_sub), ind_map)))

    Ars_pl = Ars.applyfunc(lambda e: plain(e, ind_map))
    udep_v = [red(e) for e in (Ars * sp.Matrix(u_ind))]     # [vx, vy, thd, s2d, s3d]
    Mr_n = Mr.applyfunc(red)
    Fr_n = Fr.applyfunc(red)
    bvec_n = bvec.applyfunc(red)
    detM = sp.factor(sp.trigsimp(sp.expand(Mr_n.det())))
    uind_dot = [sp.factor(sp.trigsimp(sp.expand(Mr_n[1, 1] * Fr_n[0] - Mr_n[0, 1] * Fr_n[1]))) / detM,
                sp.factor(sp.trigsimp(sp.expand(Mr_n[0, 0] * Fr_n[1] - Mr_n[1, 0] * Fr_n[0]))) / detM]
    udep_dot = list(Ars_pl * sp.Matrix(uind_dot) + bvec_n)   # [vxd, vyd, thdd, s2dd, s3dd]

    c, s = sp.cos(qn[2]), sp.sin(qn[2])
    vxv, vyv, thdv, s2dv, s3dv = udep_v
    vxd, vyd, thdd, s2dd, s3dd = udep_dot
    qdot = [c * vxv - s * vyv, s * vxv + c * vyv, thdv, phid, w1, s2dv, s3dv]
    qddot = [c * vxd - s * vyd - thdv * (s * vxv + c * vyv),
             s * vxd + c * vyd + thdv * (c * vxv - s * vyv),
             thdd, uind_dot[1], uind_dot[0], s2dd, s3dd]

    # full Kane system, columns reordered to the _U_NAMES order, as functions of (q, u)
    perm = [u_order.index(u) for u in us]
    u_plain = dict(zip(us, un))
    MM_pl = [plain(MM[i, perm[j]], u_plain) for i in range(7) for j in range(7)]
    FF_pl = [plain(e, u_plain) for e in FF]

    # constraints and kinetic energy as functions of (q, qdot)
    u_of_qd = {vx: qdn[0] * sp.cos(th) + qdn[1] * sp.sin(th),
               vy: -qdn[0] * sp.sin(th) + qdn[1] * sp.cos(th)}
    u_of_qd.update({u: qd for u, qd in zip(us[2:], qdn[2:])})
    cons_pl = [sp.trigsimp(sp.expand(plain(sp.sympify(e).xreplace(u_of_qd), {}))) for e in cons6]
    ke = sp.trigsimp(sp.expand(plain(kinetic_energy(N, *bodies).xreplace(u_of_qd), {})))

    return dict(sp=sp, qn=qn, qdn=qdn, un=un, w1=w1, phid=phid,
                tau=(sp.Symbol("tau_d"), sp.Symbol("tau_s")),
                qdot=qdot, uind_dot=uind_dot, qddot=qddot,
                MM=MM_pl, FF=FF_pl, cons=cons_pl, ke=[ke], Mr=list(Mr_n))


def _gen_function(sp, name, args, exprs, doc):
    from sympy.printing.pycode import PythonCodePrinter
    pr = PythonCodePrinter({"fully_qualified_modules": False})
    repl, red = sp.cse(list(exprs), symbols=sp.numbered_symbols("_c"), optimizations="basic")
    lines = [f"def {name}({', '.join(str(a) for a in args)}):", f'    """{doc}"""']
    for s, e in repl:
        lines.append(f"    {s} = {pr.doprint(e)}")
    lines.append("    return (" + ", ".join(pr.doprint(e) for e in red) + ",)")
    return "\n".join(lines) + "\n"


def _generate_source():
    t0 = time.perf_counter()
    d = _derive()
    t1 = time.perf_counter()
    sp = d["sp"]
    qn, qdn, w1, phid = d["qn"], d["qdn"], d["w1"], d["phid"]
    tau_d, tau_s = d["tau"]
    parts = [
        "# Auto-generated by tests/reference/kane_example1.py -- do not edit.\n",
        "from math import sin, cos, tan, sqrt\n\n",
        _gen_function(sp, "_rhs", [*qn, w1, phid, tau_d, tau_s],
                      list(d["qdot"]) + list(d["uind_dot"]) + list(d["qddot"]),
                      "-> qdot[7] + u_ind_dot[2] + qddot[7] (flat tuple)"),
        "\n",
        _gen_function(sp, "_qdot", [*qn, w1, phid], d["qdot"], "-> qdot[7]"),
        "\n",
        _gen_function(sp, "_full", [*qn, *d["un"], tau_d, tau_s], list(d["MM"]) + list(d["FF"]),
                      "-> Kane mass_matrix (7x7 row-major, columns in _U_NAMES order) + forcing[7]"),
        "\n",
        _gen_function(sp, "_cons", [*qn, *qdn], d["cons"],
                      "-> contact velocities [long1, lat1, long2, lat2, long3, lat3]"),
        "\n",
        _gen_function(sp, "_ke", [*qn, *qdn], d["ke"], "-> (kinetic energy,)"),
        "\n",
        _gen_function(sp, "_mr", list(qn), d["Mr"], "-> reduced mass matrix 2x2 row-major"),
    ]
    t2 = time.perf_counter()
    return "".join(parts), {"derive_s": t1 - t0, "codegen_s": t2 - t1}


def _source_key():
    try:        # avoid importing sympy on warm loads
        from importlib.metadata import version
        sympy_version = version("sympy")
    except Exception:  # pragma: no cover
        import sympy
        sympy_version = sympy.__version__
    h = hashlib.sha256(Path(__file__).read_bytes())
    h.update(sympy_version.encode())
    return h.hexdigest()[:16]


def _load_generated():
    path = _CACHE_DIR / f"kane_example1_{_source_key()}.py"
    info = {"cache_file": str(path), "cold_build": False}
    if not path.exists():
        _CACHE_DIR.mkdir(parents=True, exist_ok=True)
        with open(_CACHE_DIR / "kane_example1.lock", "w") as lock:
            try:    # serialize concurrent cold builds (e.g. pytest-xdist workers)
                import fcntl
                fcntl.flock(lock, fcntl.LOCK_EX)
            except (ImportError, OSError):
                pass
            if not path.exists():
                t0 = time.perf_counter()
                src, timing = _generate_source()
                tmp = path.with_suffix(f".tmp{os.getpid()}")
                tmp.write_text(src)
                os.replace(tmp, path)
                info.update(timing, cold_build=True, build_s=time.perf_counter() - t0)
    spec = importlib.util.spec_from_file_location(f"_kane_example1_gen_{path.stem}", path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod, info


_gen, _info = _load_generated()
BUILD_INFO.update(_info)
_rhs, _qdot, _full, _cons, _ke, _mr = (_gen._rhs, _gen._qdot, _gen._full, _gen._cons,
                                       _gen._ke, _gen._mr)


# --------------------------------------------------------------------------
# numeric API
# --------------------------------------------------------------------------
def _fl(a):
    return a.tolist() if isinstance(a, np.ndarray) else [float(v) for v in a]


def rhs(q, u_ind, tau_d, tau_s):
    """(q[7], u_ind=[w1, phidot], tau_d, tau_s) -> (qdot[7], u_ind_dot[2], qddot[7])."""
    out = np.array(_rhs(*_fl(q), *_fl(u_ind), float(tau_d), float(tau_s)))
    return out[:7], out[7:9], out[9:]


def dependent_qdot(q, u_ind):
    """Full qdot[7] from the rolling constraints, given u_ind = [w1, phidot]."""
    return np.array(_qdot(*_fl(q), *_fl(u_ind)))


def state_derivative(state, tau_d, tau_s):
    """state = [q(7), w1, phidot] -> d/dt state = [qdot(7), w1dot, phiddot]."""
    s = _fl(state)
    return np.array(_rhs(*s, float(tau_d), float(tau_s))[:9])


def make_ode(tau_d=0.0, tau_s=0.0):
    """solve_ivp-ready f(t, state); tau_d / tau_s are floats or callables f(t, state)."""
    cd, cs = callable(tau_d), callable(tau_s)
    if not cd and not cs:
        td, ts = float(tau_d), float(tau_s)

        def f(t, state):
            return np.array(_rhs(*state.tolist(), td, ts)[:9])
    else:
        def f(t, state):
            a = tau_d(t, state) if cd else tau_d
            b = tau_s(t, state) if cs else tau_s
            return np.array(_rhs(*state.tolist(), float(a), float(b))[:9])
    return f


def mass_matrix_and_forcing(q, u, tau_d, tau_s):
    """Kane's full system  M(q) du/dt = F(q, u, tau)  (sympy ``mass_matrix``/``forcing``).

    ``u`` are the 7 generalized speeds in ``U_NAMES`` order
    [vx, vy, thetadot, phidot, w1, s2dot, s3dot] (vx, vy: velocity of C in the
    chassis frame B); columns of M follow the same order.  Rows 0..1 are Kane's
    dynamic equations (for w1, phidot), rows 2..6 the time derivatives of the 5
    independent velocity constraints.  ``u`` must satisfy the constraints.
    """
    v = _full(*_fl(q), *_fl(u), float(tau_d), float(tau_s))
    return np.array(v[:49]).reshape(7, 7), np.array(v[49:])


def rhs_linsolve(q, u_ind, tau_d, tau_s):
    """Same contract as rhs(), via np.linalg.solve of Kane's full 7x7 system."""
    q = np.asarray(q, float)
    qd = dependent_qdot(q, u_ind)
    c, s = np.cos(q[2]), np.sin(q[2])
    vx, vy = c * qd[0] + s * qd[1], -s * qd[0] + c * qd[1]
    u = np.array([vx, vy, qd[2], qd[3], qd[4], qd[5], qd[6]])
    M, F = mass_matrix_and_forcing(q, u, tau_d, tau_s)
    ud = np.linalg.solve(M, F)
    thd = qd[2]
    qdd = np.array([c * ud[0] - s * ud[1] - thd * (s * vx + c * vy),
                    s * ud[0] + c * ud[1] + thd * (c * vx - s * vy),
                    ud[2], ud[3], ud[4], ud[5], ud[6]])
    return qd, qdd[[4, 3]], qdd


def constraint_residuals(q, qdot):
    """Velocities of the material contact points:
    [front long, front lat, rear-right long, rear-right lat, rear-left long, rear-left lat]."""
    return np.array(_cons(*_fl(q), *_fl(qdot)))


def kinetic_energy(q, qdot):
    return _ke(*_fl(q), *_fl(qdot))[0]


def reduced_mass_matrix(q):
    return np.array(_mr(*_fl(q))).reshape(2, 2)


__all__ = ["PARAMS", "Q_NAMES", "U_IND_NAMES", "U_NAMES", "BUILD_INFO", "rhs", "dependent_qdot",
           "state_derivative", "make_ode", "mass_matrix_and_forcing", "rhs_linsolve",
           "constraint_residuals", "kinetic_energy", "reduced_mass_matrix"]
