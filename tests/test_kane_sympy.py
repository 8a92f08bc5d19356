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


# -- mixed revolute/prismatic chains ----------------------------------------------------------
#
# A soft segment has a length coordinate l as well as its angle. Its mass is modelled here as
# four particles of m/4 at G ± d·x and G ± w·y of its frame, with d = d0·l/L (axial stretch) and
# w = w0·sqrt(L/l) (constant volume: it thins), G at (a/L)·l along the axis. Their second
# moments about G are J_a (l/L)² and J_r L/l with J_a = m d0²/2, J_r = m w0²/2, the model the
# core documents (docs/model.md §8). One all-soft model per n covers every mix: a rigid segment
# is a soft one held at l = L, w = 0, i.e. the rows and columns of its length dropped (with
# J_a = J_r = I/2, its inertia about G is I).


@functools.lru_cache(maxsize=None)
def kane_soft_model(n):
    """Lambdified (M(q, l, p), forcing(q, l, u, w, tau, force, p)) of the all-soft n-chain.

    Coordinates [q_1..q_n, l_1..l_n], speeds [u_1..u_n, w_1..w_n];
    ``p`` = [L.., m.., a.., b.., Ja.., Jr.., gx, gy].
    """
    from sympy.physics.mechanics import Particle

    q = dynamicsymbols(f"q1:{n + 1}")
    ln = dynamicsymbols(f"l1:{n + 1}")
    u = dynamicsymbols(f"u1:{n + 1}")
    w = dynamicsymbols(f"w1:{n + 1}")
    L = sp.symbols(f"L1:{n + 1}", positive=True)
    m = sp.symbols(f"m1:{n + 1}", positive=True)
    a = sp.symbols(f"a1:{n + 1}")
    b = sp.symbols(f"b1:{n + 1}")
    ja = sp.symbols(f"Ja1:{n + 1}", positive=True)
    jr = sp.symbols(f"Jr1:{n + 1}", positive=True)
    tau = sp.symbols(f"tau1:{n + 1}")
    force = sp.symbols(f"F1:{n + 1}")
    gx, gy = sp.symbols("gx gy")

    N = ReferenceFrame("N")
    O = Point("O")
    O.set_vel(N, 0)
    grav = gx * N.x + gy * N.y
    def attach(base, name, offset, frame, rate):
        """Point base + offset with offset's rate of change in ``frame`` given (no chain-wide
        differentiation: v = v_base + rate + ω × offset)."""
        point = base.locatenew(name, offset)
        point.set_vel(N, base.vel(N) + rate + (frame.ang_vel_in(N) ^ offset))
        return point

    particles, loads, frames = [], [], []
    parent, joint = N, O
    for i in range(n):
        A = parent.orientnew(f"A{i + 1}", "Axis", (q[i], parent.z))
        A.set_ang_vel(parent, u[i] * parent.z)
        frames.append(A)
        G = attach(joint, f"G{i + 1}", (a[i] / L[i]) * ln[i] * A.x + b[i] * A.y, A, (a[i] / L[i]) * w[i] * A.x)
        d0, r0 = sp.sqrt(2 * ja[i] / m[i]), sp.sqrt(2 * jr[i] / m[i])
        d, dd = d0 * ln[i] / L[i], d0 * w[i] / L[i]
        r, dr = r0 * sp.sqrt(L[i] / ln[i]), -r0 * sp.sqrt(L[i]) * w[i] / (2 * ln[i] ** sp.Rational(3, 2))
        for k, (off, rate) in enumerate([(d * A.x, dd * A.x), (-d * A.x, -dd * A.x),
                                         (r * A.y, dr * A.y), (-r * A.y, -dr * A.y)]):
            P = attach(G, f"M{i + 1}_{k}", off, A, rate)
            particles.append(Particle(f"m{i + 1}_{k}", P, m[i] / 4))
            loads.append((P, m[i] / 4 * grav))
        loads.append((A, tau[i] * N.z))
        if i > 0:
            loads.append((frames[i - 1], -tau[i] * N.z))
        distal = attach(joint, f"P{i + 2}", ln[i] * A.x, A, w[i] * A.x)
        loads.append((distal, force[i] * A.x))
        if i > 0:
            loads.append((joint, -force[i] * A.x))
        joint, parent = distal, A

    kd = [q[i].diff() - u[i] for i in range(n)] + [ln[i].diff() - w[i] for i in range(n)]
    km = KanesMethod(N, q_ind=[*q, *ln], u_ind=[*u, *w], kd_eqs=kd)
    km.kanes_equations(particles, loads)

    params = [*L, *m, *a, *b, *ja, *jr, gx, gy]
    # lambdify takes the dynamic symbols as arguments directly (a .subs of the large
    # expressions first costs far more than the derivation).
    M_fn = sp.lambdify([[*q, *ln], params], km.mass_matrix, modules="numpy", cse=True)
    F_fn = sp.lambdify([[*q, *ln], [*u, *w], [*tau, *force], params], km.forcing, modules="numpy", cse=True)
    return M_fn, F_fn


def random_mixed_case(rng, mix):
    """Segments for the soft pattern ``mix`` (True = soft), their sympy parameters."""
    segs, kane = [], {"L": [], "m": [], "a": [], "b": [], "Ja": [], "Jr": []}
    for i, soft in enumerate(mix):
        length = rng.uniform(1e-3, 30e-3)
        mass = rng.uniform(1e-5, 1e-3)
        seg = {"name": f"seg{i}", "length_m": length, "mass_kg": mass,
               "com_along_m": rng.uniform(-0.2, 1.2) * length}
        if soft:
            radius = rng.uniform(0.05, 0.5) * length
            seg.update(com_perp_m=0.0, shape={"kind": "cylinder", "radius_m": radius},
                       axial={"youngs_modulus_pa": 4200.0, "min_length_m": 0.1 * length,
                              "max_length_m": 3.0 * length})
            ja, jr = mass * length**2 / 12.0, mass * radius**2 / 4.0
        else:
            seg.update(com_perp_m=rng.uniform(-0.3, 0.3) * length,
                       inertia_kg_m2=10.0 ** rng.uniform(-11, -8))
            ja = jr = seg["inertia_kg_m2"] / 2.0
        segs.append(seg)
        for key, v in zip(["L", "m", "a", "b", "Ja", "Jr"],
                          [length, mass, seg["com_along_m"], seg["com_perp_m"], ja, jr]):
            kane[key].append(v)
    return segs, kane


def mixes(n):
    return [tuple(bool(k >> i & 1) for i in range(n)) for k in range(1, 2**n)]


@pytest.mark.parametrize("n", [2, 3, 4])
def test_mixed_chain_mass_matrix_and_accelerations_match_kanes_method(n):
    """Every mix of rigid and soft segments (n = 2..4), with gravity, torques and axial forces."""
    M_fn, F_fn = kane_soft_model(n)
    rng = np.random.default_rng(4000 + n)
    for mix in mixes(n):
        soft = [i for i in range(n) if mix[i]]
        keep = list(range(n)) + [n + i for i in soft]  # rows of the plant's coordinates
        for _ in range(2):
            segs, kane = random_mixed_case(rng, mix)
            g = rng.uniform(-10.0, 10.0, size=2)
            plant = build_plant(segs, g, gravity_on=True)
            assert plant.n_coordinates == n + len(soft)
            p = [v for key in ["L", "m", "a", "b", "Ja", "Jr"] for v in kane[key]] + [float(g[0]), float(g[1])]
            for _ in range(3):
                q = rng.uniform(-np.pi, np.pi, size=n)
                lengths = np.array(kane["L"]) * np.where(mix, rng.uniform(0.5, 1.8, size=n), 1.0)
                u = rng.uniform(-50.0, 50.0, size=n)
                w = np.where(mix, rng.uniform(-0.5, 0.5, size=n), 0.0)
                tau = rng.uniform(-1e-5, 1e-5, size=n)
                force = np.where(mix, rng.uniform(-1e-2, 1e-2, size=n), 0.0)
                qq, uu = np.concatenate([q, lengths]), np.concatenate([u, w])
                M = np.asarray(M_fn(qq, p), dtype=float)[np.ix_(keep, keep)]
                F = np.asarray(F_fn(qq, uu, np.concatenate([tau, force]), p), dtype=float).reshape(2 * n)[keep]
                got_m = np.asarray(plant.mass_matrix(qq[keep]), dtype=float)
                np.testing.assert_allclose(got_m, M, rtol=RTOL, atol=1e-12 * np.linalg.norm(M), err_msg=str(mix))
                expected = np.linalg.solve(M, F)
                got = np.asarray(plant.rigid_body_accelerations(qq[keep], uu[keep],
                                                                np.concatenate([tau, force[soft]])), dtype=float)
                np.testing.assert_allclose(got, expected, rtol=RTOL, atol=1e-12 * np.linalg.norm(expected),
                                           err_msg=str(mix))
