"""Physics checks: conservation laws, analytic limits, and the paper's qualitative findings."""

import numpy as np
import pytest

from frogtongue import Plant

from conftest import bare_chain_dict


def test_energy_is_conserved_with_gravity_and_no_dissipation():
    """Muscles off, limits off, no damping, gravity on: KE + PE drifts <= 1e-6 relative over 1 s."""
    plant = Plant.from_dict(bare_chain_dict(gravity=True))
    r = plant.simulate(1.0, pulses=[], dt_s=1e-5, output_rate_hz=200.0)
    e = r.kinetic_energy_j + r.potential_energy_j
    scale = np.max(r.kinetic_energy_j)
    drift = np.max(np.abs(e - e[0])) / scale
    assert drift <= 1e-6, drift
    # The check is not vacuous: energy moves between kinetic and potential.
    assert np.ptp(r.potential_energy_j) > 1e-3 * scale


def test_angular_momentum_about_the_jaw_joint_is_conserved_without_gravity_or_torques():
    plant = Plant.from_dict(bare_chain_dict(gravity=False))
    r = plant.simulate(0.5, pulses=[], dt_s=1e-5, output_rate_hz=200.0)
    h = r.angular_momentum_jaw_joint_kg_m2_s
    assert np.max(np.abs(h - h[0])) <= 1e-9 * np.abs(h[0])
    # ... while the tongue's own momentum about the moving symphysis is exchanged with the jaw.
    ht = r.angular_momentum_tongue_symphysis_kg_m2_s
    assert np.ptp(ht) > 1e-3 * np.abs(h[0])


def test_angular_momentum_changes_at_the_rate_of_the_applied_jaw_torque():
    plant = Plant.from_dict(bare_chain_dict(gravity=False))
    tau = -3e-5
    r = plant.simulate(0.05, pulses=[{"onset_s": -1.0, "torque_n_m": tau}], dt_s=1e-5, output_rate_hz=1000.0)
    h = r.angular_momentum_jaw_joint_kg_m2_s
    np.testing.assert_allclose(h - h[0], tau * (r.time_s - r.time_s[0]), rtol=1e-7, atol=1e-15)


def test_default_strike_meets_the_calibration_targets(plant):
    """DESIGN §2.6: peak gape 35-60 deg at 40-70 ms, mouth shut again by 100-200 ms, tongue tip
    reaching 0.5-1.5 cm anterior to the resting jaw tip; and it stays shut to the end of the run."""
    r = plant.simulate(0.2, output_rate_hz=1000.0)
    s = r.summary()
    assert 35.0 <= s["peak_gape_deg"] <= 60.0, s
    assert 0.040 <= s["peak_gape_time_s"] <= 0.070, s
    assert 0.100 <= s["closed_time_s"] <= 0.200, s
    assert 0.005 <= s["tongue_reach_m"] <= 0.015, s
    end = r.time_s >= 0.17
    assert np.max(r.gape_deg[end]) < 10.0, "the mouth reopened at the end of the cycle"


def test_jaw_momentum_alone_flips_the_tongue_out(plant):
    """The paper's central finding: with both muscles silent, the tongue still flips over the
    symphysis (its relative angle goes from pi, folded back on the mouth floor, below pi/2, pointing
    forward out of the mouth) and its tip
    passes anterior to the jaw tip."""
    r = plant.simulate(0.2, excitation={}, output_rate_hz=1000.0)
    assert np.all(r.activation <= 0.001 + 1e-15)
    assert r.q[0, 1] == pytest.approx(np.pi)
    assert np.min(r.q[:, 1]) < np.pi / 2
    reach = r.tongue_tip_xy_m[:, 0] - np.hypot(*r.jaw_tip_xy_m[0])
    assert np.max(reach) > 0.003


def test_genioglossus_at_zero_leaves_the_tongue_path_nearly_unchanged(plant):
    """The paper: GG scaled to 0 leaves the tongue tip path unchanged. Tolerance: the RMS change
    of the tip path over the protraction (0-100 ms) stays under 15 % of the path's own RMS
    excursion from its start — the tip moves ~15 mm, so a ~2 mm change is 'nearly unchanged'
    for a rigid-segment tongue whose path moves by millimetres with the time step (DESIGN §2.7)."""
    kw = dict(output_rate_hz=1000.0)
    base = plant.simulate(0.2, **kw)
    no_gg = plant.simulate(0.2, excitation_scale={"gg": 0.0}, **kw)
    w = (base.time_s >= 0.0) & (base.time_s <= 0.1)
    tip, tip0 = base.tongue_tip_xy_m[w], no_gg.tongue_tip_xy_m[w]
    change = np.sqrt(np.mean(np.sum((tip - tip0) ** 2, axis=1)))
    excursion = np.sqrt(np.mean(np.sum((tip - tip[0]) ** 2, axis=1)))
    assert change < 0.15 * excursion, (change, excursion)
    # GG really was active in the baseline (the comparison is not of two silent runs).
    assert np.max(base.muscle("gg", "activation")) > 0.05


def test_tongue_momentum_balance_about_the_symphysis(paper_plant):
    """dH_T/dt about the moving symphysis = symphysis limit torque + muscle moments about it
    + the inertial drive from the jaw (-m_T (c_T - S) x a_S): checks the muscle
    generalized-force output and the tongue's angular momentum against each other."""
    d = paper_plant.to_dict()
    d["initial"] = {"q_rad": [-0.4, 1.5, 0.2, -0.1]}
    p = Plant.from_dict(d)
    r = p.simulate(0.03, start_time_s=0.0, pulses=[], excitation={"gg": 1.0, "hg": 0.02}, dt_s=1e-5,
                   output_rate_hz=20000.0)
    t = r.time_s
    h = r.angular_momentum_tongue_symphysis_kg_m2_s
    dh = np.gradient(h, t)
    m_tongue = np.array([s["mass_kg"] for s in p.segments[1:]])
    com = r.com_xy_m[:, 1:, :]
    c_t = (com * m_tongue[None, :, None]).sum(axis=1) / m_tongue.sum()
    s_pos = r.jaw_tip_xy_m
    a_s = np.gradient(np.gradient(s_pos, t, axis=0), t, axis=0)
    rel = c_t - s_pos
    inertial = -m_tongue.sum() * (rel[:, 0] * a_s[:, 1] - rel[:, 1] * a_s[:, 0])
    muscles = r.muscle_generalized_force_n_m[:, :, 1].sum(axis=1)
    rhs = r.limit_torque_n_m[:, 1] + muscles + inertial
    # Integrated form (robust to the sharp internal-limit contacts): H(t) - H(0) = ∫ rhs dt.
    core = slice(2, -2)  # the end points of the second differences are one-sided
    integral = np.concatenate([[0.0], np.cumsum(0.5 * (rhs[1:] + rhs[:-1]) * np.diff(t))])
    dh_total = (h[core] - h[2]) - (integral[core] - integral[2])
    scale = np.max(np.abs(h - h[0]))
    assert np.max(np.abs(dh_total)) < 2e-3 * scale, np.max(np.abs(dh_total)) / scale
    # The muscles' share is not negligible here, so the balance really tests their output.
    assert np.max(np.abs(muscles)) > 0.05 * np.max(np.abs(dh))
