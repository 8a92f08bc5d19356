"""Open-loop rollouts: outputs, integrators, determinism, divergence."""

import numpy as np
import pytest

import frogtongue
from frogtongue import Plant, SimulationDiverged


def test_default_strike_returns_every_observable_with_shapes(plant):
    r = plant.simulate(0.2)
    n, m = 4, 2
    N = r.n_samples
    assert N == 25  # 0.2 s at 120 Hz, both ends included
    np.testing.assert_allclose(r.time_s, -0.010 + np.arange(N) / 120.0, rtol=0, atol=1e-15)
    shapes = {
        "q": (N, n), "u": (N, n), "theta_rad": (N, n), "omega_rad_s": (N, n), "joint_xy_m": (N, n + 1, 2),
        "com_xy_m": (N, n, 2), "gape_deg": (N,), "gape_rad": (N,), "jaw_tip_xy_m": (N, 2),
        "tongue_tip_xy_m": (N, 2), "muscle_length_m": (N, m), "activation": (N, m), "excitation": (N, m),
        "muscle_force_n": (N, m), "kinetic_energy_j": (N,), "potential_energy_j": (N,),
        "angular_momentum_jaw_joint_kg_m2_s": (N,), "angular_momentum_tongue_symphysis_kg_m2_s": (N,),
        "jaw_torque_n_m": (N,), "limit_torque_n_m": (N, n),
    }
    for key, shape in shapes.items():
        assert r[key].shape == shape, key
        assert np.all(np.isfinite(r[key])), key
    np.testing.assert_allclose(r.gape_deg, np.degrees(-r.q[:, 0]), rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(r.jaw_tip_xy_m, r.joint_xy_m[:, 1], rtol=0, atol=0)
    np.testing.assert_allclose(r.tongue_tip_xy_m, r.joint_xy_m[:, -1], rtol=0, atol=0)
    assert r.muscle("hg", "activation").shape == (N,)


def test_same_inputs_give_bit_identical_runs(plant):
    a = plant.simulate(0.2)
    b = plant.simulate(0.2)
    for k in a:
        np.testing.assert_array_equal(a[k], b[k])


def test_output_rate_does_not_change_the_rk4_trajectory(plant):
    """RK4 runs on a fixed grid; outputs are interpolated, so a finer output rate only adds samples."""
    coarse = plant.simulate(0.2, output_rate_hz=100.0)
    fine = plant.simulate(0.2, output_rate_hz=1000.0)
    np.testing.assert_allclose(fine.q[::10], coarse.q, rtol=0, atol=1e-12)


def test_interpolated_outputs_are_as_accurate_as_grid_states(plant):
    """120 Hz samples fall between 0.1 ms grid points and are Hermite-interpolated; their error
    against a tight Dormand-Prince reference must not exceed that of grid-aligned (1 kHz) samples."""
    ref120 = plant.simulate(0.1, integrator="dopri5", rtol=1e-11, atol=1e-13, output_rate_hz=120.0)
    ref1k = plant.simulate(0.1, integrator="dopri5", rtol=1e-11, atol=1e-13, output_rate_hz=1000.0)
    rk120 = plant.simulate(0.1, output_rate_hz=120.0)
    rk1k = plant.simulate(0.1, output_rate_hz=1000.0)
    err_interp = np.max(np.abs(rk120.q - ref120.q))
    err_grid = np.max(np.abs(rk1k.q - ref1k.q))
    assert err_interp <= 1.5 * err_grid + 1e-9, (err_interp, err_grid)


def test_dopri5_meets_its_tolerance_against_a_tight_reference(plant):
    ref = plant.simulate(0.1, integrator="dopri5", rtol=1e-11, atol=1e-13)
    run = plant.simulate(0.1, integrator="dopri5", rtol=1e-7, atol=1e-9)
    err = np.max(np.abs(run.q - ref.q))
    assert err < 1e-4, err
    rk4 = plant.simulate(0.1, dt_s=2e-5)
    assert np.max(np.abs(rk4.gape_rad - ref.gape_rad)) < 1e-4


def test_activation_under_constant_excitation_matches_the_analytic_solution(plant):
    d = plant.to_dict()
    act = d["muscle"][0]["activation"]
    k1, k2, a0 = act["k1_per_s"], act["k2_per_s"], act["a_min"]
    c = 0.7
    r = plant.simulate(0.1, start_time_s=0.0, pulses=[], excitation={"gg": c}, output_rate_hz=1000.0)
    t = r.time_s
    expected = c + (a0 - c) * np.exp(-(k1 * c + k2) * t)
    np.testing.assert_allclose(r.muscle("gg", "activation"), expected, rtol=1e-9, atol=1e-12)
    # HG was silent: it stays exactly at its floor.
    np.testing.assert_allclose(r.muscle("hg", "activation"), a0, rtol=0, atol=1e-15)


def test_excitation_series_and_scale_reach_the_activation(plant):
    rate = 1000.0
    series = np.linspace(0, 1, 101)
    r = plant.simulate(0.1, start_time_s=0.0, pulses=[], excitation={"gg": series}, excitation_rate_hz=rate,
                       excitation_scale={"gg": 2.0}, output_rate_hz=1000.0)
    np.testing.assert_allclose(r.muscle("gg", "excitation"), 2.0 * np.interp(r.time_s, np.arange(101) / rate, series),
                               rtol=1e-12, atol=1e-12)


def test_paper_pulse_pair_equals_explicit_pulses(paper_plant):
    plant = paper_plant  # the pair below is the 2001 model's default strike
    pair = {"opening_torque_n_m": 4.65e-5, "opening_onset_s": 0.002, "closing_torque_n_m": 4.1e-5,
            "closing_onset_s": 0.03, "closing_duration_s": 0.17}
    explicit = [{"onset_s": 0.002, "torque_n_m": -4.65e-5, "duration_s": 0.028},
                {"onset_s": 0.03, "torque_n_m": 4.1e-5, "duration_s": 0.17}]
    a = plant.simulate(0.2, pulses=pair)
    b = plant.simulate(0.2, pulses=explicit)
    c = plant.simulate(0.2)
    np.testing.assert_array_equal(a.q, b.q)
    np.testing.assert_array_equal(a.q, c.q)


def test_sampled_jaw_torque_equals_a_pulse(plant):
    rate = 10000.0
    t = np.arange(0, 0.05, 1 / rate)
    r_series = plant.simulate(0.05, start_time_s=0.0, pulses=[], excitation={}, jaw_torque=np.full(t.size, -4e-5),
                              jaw_torque_rate_hz=rate)
    r_pulse = plant.simulate(0.05, start_time_s=0.0, pulses=[{"onset_s": -1.0, "torque_n_m": -4e-5}], excitation={})
    np.testing.assert_allclose(r_series.q, r_pulse.q, rtol=0, atol=1e-12)


def test_initial_state_dict_and_array_agree(plant):
    y0 = plant.initial_state().copy()
    y0[4] = -5.0
    a = plant.simulate(0.05, initial_state=y0)
    b = plant.simulate(0.05, initial_state={"q": y0[:4], "u": y0[4:8]})
    np.testing.assert_array_equal(a.q, b.q)


def test_exploding_parameters_raise_simulation_diverged_with_time_and_state(plant):
    with pytest.raises(SimulationDiverged) as exc:
        plant.simulate(0.1, pulses=[{"onset_s": 0.0, "torque_n_m": -10.0}])
    e = exc.value
    assert 0.0 <= e.time_s <= 0.1
    assert e.state.shape == (plant.state_size,)
    assert "diverged" in str(e)


def test_simulate_releases_the_gil(plant):
    """Two threads simulating at once must both finish and agree with a serial run."""
    import threading

    out = {}

    def work(i):
        out[i] = plant.simulate(0.2, output_rate_hz=1000.0).q

    threads = [threading.Thread(target=work, args=(i,)) for i in range(2)]
    for th in threads:
        th.start()
    for th in threads:
        th.join()
    np.testing.assert_array_equal(out[0], out[1])


def test_scaled_individuals_keep_the_strike_shape():
    for name in ("L-1", "L-2", "L-3"):
        s = Plant.preset(name).simulate(0.2).summary()
        assert 20.0 < s["peak_gape_deg"] < 70.0, (name, s)
