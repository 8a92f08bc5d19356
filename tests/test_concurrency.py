"""One ``Plant`` and one vector env used from 8 Python threads at once give the serial results,
bit for bit.

A ``Plant`` is immutable and releases the GIL in ``simulate``, so 8 threads run rollouts on it
truly in parallel; each must get exactly what the same call gives alone. A vector env is stateful:
its public calls hold its lock (``frogtongue.envs._core.serialized``), so concurrent calls act as
some serial order. With every thread sending the same action, every order is the same serial
run: the observations, rewards and flags returned across the threads must be, as a multiset, those
of that run step by step, and the final state must be its final state.
"""

from __future__ import annotations

import threading
from collections import Counter
from concurrent.futures import ThreadPoolExecutor

import gymnasium as gym
import numpy as np

import frogtongue

N_THREADS = 8


def run_together(fn, args):
    """``fn(arg)`` for every arg, each in its own thread, all released at the same moment."""
    barrier = threading.Barrier(len(args))

    def call(a):
        barrier.wait()
        return fn(a)

    with ThreadPoolExecutor(len(args)) as pool:
        return list(pool.map(call, args))


def strike(plant: frogtongue.Plant, k: int) -> dict:
    """A rollout that differs per k (GG drive and closing torque), and the chain at a k-posture."""
    r = plant.simulate(0.12, excitation={"gg": 0.2 + 0.05 * k, "hg": 0.01 * (k % 3)},
                       pulses=[{"onset_s": 0.002, "torque_n_m": -4.6e-5, "duration_s": 0.028},
                               {"onset_s": 0.03, "torque_n_m": 3e-5 + 1e-6 * k, "until_closed": True}],
                       output_rate_hz=1000.0)
    q = np.array([-0.3, 1.0, 0.2, -0.1]) * (1 + 0.1 * k)
    return {"time_s": r.time_s, "gape": r.gape_rad, "tip": r.tongue_tip_xy_m,
            "mass": plant.mass_matrix(q), "acc": plant.rigid_body_accelerations(q, -q, 1e-5 * q)}


def same_bits(a: dict, b: dict) -> bool:
    return a.keys() == b.keys() and all(np.asarray(a[k]).tobytes() == np.asarray(b[k]).tobytes() for k in a)


def test_one_plant_from_eight_threads_gives_the_serial_results_bit_for_bit():
    plant = frogtongue.Plant.preset()
    ks = list(range(N_THREADS)) * 2
    serial = [strike(plant, k) for k in ks]
    for _ in range(3):
        together = run_together(lambda k: strike(plant, k), ks)
        assert all(same_bits(s, t) for s, t in zip(serial, together))


def step_record(out) -> tuple:
    obs, reward, terminated, truncated, _info = out
    return (obs.tobytes(), reward.tobytes(), terminated.tobytes(), truncated.tobytes())


def test_one_vector_env_from_eight_threads_gives_the_serial_results_bit_for_bit():
    steps_per_thread = 12
    action = np.tile(np.array([0.4, 0.1, -0.9], dtype=np.float32), (4, 1))
    for env_id in sorted(i for i in gym.registry if i.startswith("frogtongue/")):
        serial_env = gym.make_vec(env_id, num_envs=4)
        serial_env.reset(seed=7)
        serial = Counter(step_record(serial_env.step(action)) for _ in range(N_THREADS * steps_per_thread))
        final = [serial_env.get_state(i) for i in range(4)]

        shared = gym.make_vec(env_id, num_envs=4)
        shared.reset(seed=7)

        def worker(_):
            return [step_record(shared.step(action)) for _ in range(steps_per_thread)]

        together = Counter(r for rs in run_together(worker, list(range(N_THREADS))) for r in rs)
        assert together == serial, env_id
        assert [shared.get_state(i) for i in range(4)] == final, env_id
