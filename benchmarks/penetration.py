"""Penetration fuzzing: random-action episodes of the envs on the plant with a mouth, measuring how
deep any tongue point gets into bone (issue 10 item 7: at most 0.2 mm).

    python benchmarks/penetration.py                          # 1000 episodes per mouth env
    python benchmarks/penetration.py --env frogtongue/TongueTrack-v1 --episodes 50
    python benchmarks/penetration.py --json out/penetration.json

Envs. By default every Gymnasium id starting with ``frogtongue/`` whose plant has a mouth (its
parameter set has bones), so ``frogtongue/PreyCapture-v0`` joins once it is registered; or the
ids given with ``--env``.

Actions. Per step from a seeded generator (episode ``e`` of an env uses ``seed + e`` for both the
reset and the actions): uniform in the action box or, one episode in four, bang-bang at its
corners (full excitation, full jaw torque), held for a random 1-20 control steps so the tongue
gets time to build up speed.

What is measured, at every 0.1 ms RK4 substep. Each control step is replayed from the env's state
before it (``get_state()["y"]``) with the applied inputs the env reports in ``info``
(``jaw_torque_n_m``, ``excitation_gg``, ``excitation_hg``, held for the step) by
``Plant.simulate`` on the episode's plant (``env.unwrapped.plant``, randomization included),
same start time and 0.1 ms substeps, every substep recorded. Two depths per sample:

* ``model depth``: the contact model's own deepest penetration, ``contact_depth_m`` (its
  endpoint-edge and corner-axis features);
* ``geometric depth``: an independent check in numpy, ``r - signed distance`` of points every
  ``--step-mm`` along each capsule axis to the bone outlines (even-odd inside test; the same
  rule as ``deepest_penetration_m`` in tests/test_mouth.py), so a gap in the contact features
  would show here even where the model sees no contact.

The replay is checked against the env: ``replay error`` is the largest difference between the
replayed state at the end of a step and the env's state there (rad, rad/s). For the plant-only
envs it is below 1e-6 (the env's substep times are ``t0 + k·dt`` on the episode grid, the
replay's ``t_step + j·dt``: the time-dependent inputs differ in the last bits, and fast states
amplify that); an env that adds loads the plant lacks (adhered prey) shows it here.

It prints one row per env: episodes, steps, max and 99th-percentile (over episodes) of each
episode's deepest penetration, divergences, the worst episode's seed, and the replay error.
Exit status 1 if any depth is above ``--limit-mm`` (default 0.2) or anything diverged.
"""

from __future__ import annotations

import argparse
import json
import math
import platform
import sys
import time
import warnings
from pathlib import Path

import gymnasium as gym
import numpy as np

import frogtongue  # noqa: F401  (registers the envs)


def mouth_env_ids() -> list:
    """Registered frogtongue ids whose plant has a mouth (bones in its parameter set)."""
    ids = []
    for env_id in sorted(k for k in gym.registry if k.startswith("frogtongue/")):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            env = gym.make(env_id)
        try:
            if has_mouth(env):
                ids.append(env_id)
        finally:
            env.close()
    return ids


def has_mouth(env) -> bool:
    return bool(env.unwrapped._setup.plants[0].to_dict().get("bone"))


class Geometry:
    """The bone outlines and tongue capsules of a plant, for the independent depth check."""

    def __init__(self, plant, step_m: float) -> None:
        d = plant.to_dict()
        names = [s["name"] for s in d["segment"]]
        self.radii = [s.get("capsule_radius_m", (s.get("shape") or {}).get("radius_m")) for s in d["segment"]]
        self.bones = []
        for b in d["bone"]:
            body = 0 if b["body"] == "ground" else names.index(b["body"]) + 1
            poly = np.asarray(b["outline_m"], dtype=float)
            # A capsule meets the bones of bodies proximal to its parent (not the one it is hinged to).
            # Segment k meets the bones of bodies proximal to its parent (body index 0 = ground,
            # k + 1 = segment k), not the one it is hinged to: the same pairs as the core.
            caps = [k for k, r in enumerate(self.radii) if r is not None and k > body]
            self.bones.append((body, poly, caps))
        self.step_m = step_m

    def deepest(self, joint_xy: np.ndarray, theta: np.ndarray) -> np.ndarray:
        """Deepest penetration (m, ≥ 0) per sample; joint_xy [S, n+1, 2], theta [S, n]."""
        worst = np.zeros(joint_xy.shape[0])
        for body, poly, caps in self.bones:
            if body == 0:
                o = np.zeros((joint_xy.shape[0], 2))
                c = np.ones(joint_xy.shape[0])
                s = np.zeros(joint_xy.shape[0])
            else:
                o = joint_xy[:, body - 1]
                c, s = np.cos(theta[:, body - 1]), np.sin(theta[:, body - 1])
            for k in caps:
                a, b = joint_xy[:, k], joint_xy[:, k + 1]
                n_pts = int(math.ceil(np.max(np.hypot(*(b - a).T)) / self.step_m)) + 1
                f = np.linspace(0.0, 1.0, n_pts)
                p = a[:, None, :] + (b - a)[:, None, :] * f[None, :, None] - o[:, None, :]  # [S, P, 2]
                # World -> bone frame: Rᵀ(p − o).
                px = c[:, None] * p[..., 0] + s[:, None] * p[..., 1]
                py = -s[:, None] * p[..., 0] + c[:, None] * p[..., 1]
                sd = signed_distance(poly, px, py)  # [S, P]
                worst = np.maximum(worst, np.max(self.radii[k] - sd, axis=1))
        return np.maximum(worst, 0.0)


def signed_distance(poly: np.ndarray, px: np.ndarray, py: np.ndarray) -> np.ndarray:
    """Distance of points (px, py) to the polygon's boundary, negative inside (even-odd rule)."""
    a = poly
    b = np.roll(poly, -1, axis=0)
    e = b - a
    ee = np.einsum("ij,ij->i", e, e)
    wx = px[..., None] - a[:, 0]
    wy = py[..., None] - a[:, 1]
    t = np.clip((wx * e[:, 0] + wy * e[:, 1]) / ee, 0.0, 1.0)
    dist = np.min(np.hypot(wx - t * e[:, 0], wy - t * e[:, 1]), axis=-1)
    ey = np.where(e[:, 1] == 0.0, np.inf, e[:, 1])
    crosses = ((a[:, 1] > py[..., None]) != (b[:, 1] > py[..., None])) & (
        px[..., None] < a[:, 0] + (py[..., None] - a[:, 1]) * e[:, 0] / ey)
    inside = np.count_nonzero(crosses, axis=-1) % 2 == 1
    return np.where(inside, -dist, dist)


def actions_for(rng: np.random.Generator, space, bang_bang: bool):
    """An endless stream of actions, each held for 1-20 control steps."""
    low, high = space.low.astype(np.float64), space.high.astype(np.float64)
    while True:
        if bang_bang:
            a = np.where(rng.random(low.shape) < 0.5, low, high)
        else:
            a = rng.uniform(low, high)
        for _ in range(int(rng.integers(1, 21))):
            yield a.astype(np.float32)


def run_episode(env, seed: int, geometry_step_m: float) -> dict:
    u = env.unwrapped
    obs, info = env.reset(seed=seed)
    plant = u.plant
    geom = Geometry(plant, geometry_step_m)
    muscles = plant.muscle_names
    n = plant.n_segments
    dt = u._setup.physics_dt_s if hasattr(u._setup, "physics_dt_s") else 1e-4
    control_dt = u.control_dt_s
    n_sub = int(round(control_dt / dt))
    rng = np.random.default_rng(seed)
    stream = actions_for(rng, env.action_space, bang_bang=seed % 4 == 3)
    model_depth = 0.0
    geo_depth = 0.0
    replay_err = 0.0
    steps = 0
    diverged = False
    t = info["sim_time_s"]
    y = np.asarray(u.get_state()["y"], dtype=float)
    while True:
        obs, rew, term, trunc, info = env.step(next(stream))
        steps += 1
        if info.get("diverged"):
            diverged = True
            break
        r = plant.simulate(
            n_sub * dt, pulses=[], jaw_torque=[info["jaw_torque_n_m"]], jaw_torque_rate_hz=1.0,
            excitation={muscles[0]: info["excitation_gg"], muscles[1]: info["excitation_hg"]},
            initial_state=y, start_time_s=t, dt_s=dt, output_rate_hz=1.0 / dt)
        model_depth = max(model_depth, float(r.contact_depth_m.max()))
        geo_depth = max(geo_depth, float(geom.deepest(r.joint_xy_m, r.theta_rad).max()))
        y = np.asarray(u.get_state()["y"], dtype=float)
        y_replay = np.concatenate([r.q[-1], r.u[-1], r.activation[-1]])
        replay_err = max(replay_err, float(np.max(np.abs(y_replay[:2 * n] - y[:2 * n]))))
        t = info["sim_time_s"]
        if term or trunc:
            break
    return {"seed": seed, "steps": steps, "model_depth_m": model_depth, "geometric_depth_m": geo_depth,
            "diverged": diverged, "replay_error": replay_err}


def run_env(env_id: str, episodes: int, seed: int, geometry_step_m: float, progress: bool) -> dict:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        env = gym.make(env_id, disable_env_checker=True)
    if not has_mouth(env):
        raise SystemExit(f"{env_id}: its plant has no mouth")
    rows = []
    t0 = time.perf_counter()
    for e in range(episodes):
        rows.append(run_episode(env, seed + e, geometry_step_m))
        if progress and (e + 1) % 100 == 0:
            print(f"  {env_id}: {e + 1}/{episodes} episodes, {time.perf_counter() - t0:.0f} s", file=sys.stderr)
    env.close()
    model = np.array([r["model_depth_m"] for r in rows])
    geo = np.array([r["geometric_depth_m"] for r in rows])
    worst = int(np.argmax(np.maximum(model, geo)))
    return {
        "env": env_id, "episodes": len(rows), "steps": int(sum(r["steps"] for r in rows)),
        "max_model_depth_m": float(model.max()), "p99_model_depth_m": float(np.percentile(model, 99)),
        "max_geometric_depth_m": float(geo.max()), "p99_geometric_depth_m": float(np.percentile(geo, 99)),
        "divergences": int(sum(r["diverged"] for r in rows)), "worst_seed": rows[worst]["seed"],
        "max_replay_error": float(max(r["replay_error"] for r in rows)),
        "wall_s": time.perf_counter() - t0,
    }


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--env", action="append", help="env id (repeatable; default: every registered mouth env)")
    ap.add_argument("--episodes", type=int, default=1000, help="episodes per env (default 1000)")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--step-mm", type=float, default=0.1, help="sampling along each capsule for the geometric check")
    ap.add_argument("--limit-mm", type=float, default=0.2)
    ap.add_argument("--json", type=Path, help="also write the report as JSON")
    ap.add_argument("--quiet", action="store_true")
    args = ap.parse_args(argv)
    ids = args.env or mouth_env_ids()
    results = [run_env(i, args.episodes, args.seed, args.step_mm * 1e-3, not args.quiet) for i in ids]
    head = ("| env | episodes | steps | max depth, model | p99, model | max depth, geometric | p99, geometric "
            "| divergences | worst seed | replay error | wall |")
    print(head)
    print("|" + "---|" * (head.count("|") - 1))
    for r in results:
        print(f"| {r['env']} | {r['episodes']} | {r['steps']} | {r['max_model_depth_m'] * 1e3:.4f} mm "
              f"| {r['p99_model_depth_m'] * 1e3:.4f} mm | {r['max_geometric_depth_m'] * 1e3:.4f} mm "
              f"| {r['p99_geometric_depth_m'] * 1e3:.4f} mm | {r['divergences']} | {r['worst_seed']} "
              f"| {r['max_replay_error']:.1e} | {r['wall_s']:.0f} s |")
    limit = args.limit_mm * 1e-3
    bad = [r for r in results if max(r["max_model_depth_m"], r["max_geometric_depth_m"]) > limit or r["divergences"]]
    if args.json:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(json.dumps({"args": {k: str(v) for k, v in vars(args).items()},
                                         "python": platform.python_version(), "results": results}, indent=2))
    if bad:
        print(f"FAIL: deeper than {args.limit_mm} mm or diverged: {[r['env'] for r in bad]}")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
