"""Independent check of the chain dynamics against sympy's KanesMethod.

The reference model here is derived from scratch with
``sympy.physics.mechanics`` (reference frames, points, rigid bodies and
Kane's method); it shares no code, formulas or derivation with the
frogtongue core.  Only the modelling conventions (relative joint angles,
COM offsets along/perpendicular to the segment axis, inertia about the COM,
uniform gravity on each COM, joint torques with equal and opposite reaction
on the parent) are common.  Random parameters and states are compared
against ``Plant.mass_matrix`` and ``Plant.rigid_body_accelerations``.
"""

import functools

import numpy as np
import pytest
import sympy as sp
from sympy.physics.mechanics import (
    KanesMethod,
    Point,
    ReferenceFrame,
    RigidBody,
    dynamicsymbols,
    inertia,
)

import frogtongue

RTOL = 1e-9


@functools.lru_cache(maxsize=None)
def kane_model(n):
    """Return lambdified (mass_matrix(q, p), forcing(q, u, tau, p)) for an n-chain.

    ``p`` is the flat parameter vector
    [L_1..L_n, m_1..m_n, a_1..a_n, b_1..b_n, I_1..I_n, gx, gy].
    """
    q = dynamicsymbols(f"q1:{n + 1}")
    u = dynamicsymbols(f"u1:{n + 1}")
    L = sp.symbols(f"L1:{n + 1}")
    m = sp.symbols(f"m1:{n + 1}")
    a = sp.symbols(f"a1:{n + 1}")
    b = sp.symbols(f"b1:{n + 1}")
    izz = sp.symbols(f"I1:{n + 1}")
    tau = sp.symbols(f"tau1:{n + 1}")
    gx, gy = sp.symbols("gx gy")

    N = ReferenceFrame("N")
    O = Point("O")
    O.set_vel(N, 0)

    bodies = []
    loads = []
    parent_frame = N
    joint = O
    frames = []
    for i in range(n):
        A = parent_frame.orientnew(f"A{i + 1}", "Axis", (q[i], parent_frame.z))
        A.set_ang_vel(parent_frame, u[i] * parent_frame.z)
        frames.append(A)

        G = joint.locatenew(f"G{i + 1}", a[i] * A.x + b[i] * A.y)
        G.v2pt_theory(joint, N, A)
        body = RigidBody(
            f"B{i + 1}", G, A, m[i], (inertia(A, 0, 0, izz[i]), G)
        )
        bodies.append(body)
        loads.append((G, m[i] * (gx * N.x + gy * N.y)))
        loads.append((A, tau[i] * N.z))
        if i > 0:
            loads.append((frames[i - 1], -tau[i] * N.z))
        # reaction on ground (i == 0) does no work and is omitted

        distal = joint.locatenew(f"P{i + 2}", L[i] * A.x)
        distal.v2pt_theory(joint, N, A)
        joint = distal
        parent_frame = A

    kd = [q[i].diff() - u[i] for i in range(n)]
    km = KanesMethod(N, q_ind=q, u_ind=u, kd_eqs=kd)
    km.kanes_equations(bodies, loads)

    qs = sp.symbols(f"qs1:{n + 1}")
    us = sp.symbols(f"us1:{n + 1}")
    subs = dict(zip(u, us))
    subs.update(dict(zip(q, qs)))
    params = [*L, *m, *a, *b, *izz, gx, gy]

    M = km.mass_matrix.subs(subs)
    F = km.forcing.subs(subs)
    M_fn = sp.lambdify([qs, params], M, modules="numpy", cse=True)
    F_fn = sp.lambdify([qs, us, tau, params], F, modules="numpy", cse=True)
    return M_fn, F_fn


def random_case(rng, n, gravity_on):
    segs = []
    for i in range(n):
        length = rng.uniform(1e-3, 30e-3)
        segs.append(
            {
                "name": f"seg{i}",
                "length_m": length,
                "mass_kg": rng.uniform(1e-5, 1e-3),
                "com_along_m": rng.uniform(-0.2, 1.2) * length,
                "com_perp_m": rng.uniform(-0.3, 0.3) * length,
                "inertia_kg_m2": 10.0 ** rng.uniform(-11, -8),
            }
        )
    g = rng.uniform(-10.0, 10.0, size=2) if gravity_on else np.zeros(2)
    return segs, g


def build_plant(segs, g, gravity_on):
    n = len(segs)
    d = frogtongue.Plant.preset("mallett-2001").to_dict()  # the bare chain: no mouth to edit
    d["segment"] = segs
    d["muscle"] = []
    d["limit"] = []
    d["initial"] = {"q_rad": [0.0] * n}
    d["strike"] = {"start_time_s": 0.0}
    d["gravity"] = {"enabled": gravity_on, "vector_m_s2": [float(g[0]), float(g[1])]}
    return frogtongue.Plant.from_dict(d)


def param_vector(segs, g):
    keys = ["length_m", "mass_kg", "com_along_m", "com_perp_m", "inertia_kg_m2"]
    return [s[k] for k in keys for s in segs] + [float(g[0]), float(g[1])]


N_PARAM_SETS = 4
N_STATES = 5


@pytest.mark.parametrize("n", [2, 3, 4])
def test_mass_matrix_matches_kanes_method(n):
    M_fn, _ = kane_model(n)
    rng = np.random.default_rng(1000 + n)
    for _ in range(N_PARAM_SETS):
        segs, g = random_case(rng, n, gravity_on=False)
        plant = build_plant(segs, g, gravity_on=False)
        p = param_vector(segs, g)
        for _ in range(N_STATES):
            q = rng.uniform(-np.pi, np.pi, size=n)
            expected = np.asarray(M_fn(q, p), dtype=float)
            got = np.asarray(plant.mass_matrix(q), dtype=float)
            assert got.shape == (n, n)
            np.testing.assert_allclose(
                got, expected, rtol=RTOL, atol=1e-12 * np.linalg.norm(expected)
            )


@pytest.mark.parametrize("gravity_on", [False, True], ids=["no_gravity", "gravity"])
@pytest.mark.parametrize("n", [2, 3, 4])
def test_accelerations_match_kanes_method_with_gravity_and_torques(n, gravity_on):
    M_fn, F_fn = kane_model(n)
    rng = np.random.default_rng(2000 + 10 * n + int(gravity_on))
    for _ in range(N_PARAM_SETS):
        segs, g = random_case(rng, n, gravity_on=gravity_on)
        plant = build_plant(segs, g, gravity_on=gravity_on)
        p = param_vector(segs, g)
        for _ in range(N_STATES):
            q = rng.uniform(-np.pi, np.pi, size=n)
            u = rng.uniform(-50.0, 50.0, size=n)
            tau = rng.uniform(-1e-5, 1e-5, size=n)
            M = np.asarray(M_fn(q, p), dtype=float)
            F = np.asarray(F_fn(q, u, tau, p), dtype=float).reshape(n)
            expected = np.linalg.solve(M, F)
            got = np.asarray(plant.rigid_body_accelerations(q, u, tau), dtype=float)
            assert got.shape == (n,)
            np.testing.assert_allclose(
                got, expected, rtol=RTOL, atol=1e-12 * np.linalg.norm(expected)
            )


@pytest.mark.parametrize("n", [2, 3])
def test_gravity_disabled_ignores_gravity_vector(n):
    """With gravity disabled, a nonzero configured vector must have no effect."""
    M_fn, F_fn = kane_model(n)
    rng = np.random.default_rng(3000 + n)
    segs, g = random_case(rng, n, gravity_on=True)
    plant = build_plant(segs, g, gravity_on=False)
    p = param_vector(segs, np.zeros(2))
    q = rng.uniform(-np.pi, np.pi, size=n)
    u = rng.uniform(-50.0, 50.0, size=n)
    tau = rng.uniform(-1e-5, 1e-5, size=n)
    M = np.asarray(M_fn(q, p), dtype=float)
    F = np.asarray(F_fn(q, u, tau, p), dtype=float).reshape(n)
    expected = np.linalg.solve(M, F)
    got = np.asarray(plant.rigid_body_accelerations(q, u, tau), dtype=float)
    np.testing.assert_allclose(
        got, expected, rtol=RTOL, atol=1e-12 * np.linalg.norm(expected)
    )
