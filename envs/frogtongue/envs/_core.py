"""What the single env, the vector env and the SB3 adapter share: argument checking, the native
batch, per-episode sampling and the info dicts.

The native batch (``frogtongue._native.env_batch_new``) computes observations, rewards and
terminations in Rust for N plants at once, writing into numpy buffers it owns. Everything random
is drawn here, in Python, from each environment's own ``numpy.random.Generator`` at reset, and
handed to Rust as an episode spec: the Rust side is deterministic. A single environment is a
batch of one, driven by the same code as the vector env.
"""

from __future__ import annotations

import dataclasses
import functools
import json
import math
import os
import threading
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping, Optional

import numpy as np

from .. import _checks, _native
from ..errors import InputError, ParameterError
from ..plant import FAMILIES, PRESETS, Plant, family_preset
from ..trial import Trial, load_trial, load_trials

#: Bound of observation entries the physics does not bound (the largest float32).
UNBOUNDED = float(np.finfo(np.float32).max)
#: The plant family of an env built directly (the registered ``-v0`` ids pass ``"mallett-2001"``).
DEFAULT_PRESET = "litoria-caerulea"
#: Info keys that hold flags (stored as 0/1 in the native info buffer).
BOOL_INFO = ("diverged", "is_success", "adhered")
#: The five reference series, in the native column order.
REFERENCE_SERIES = ("gape_rad", "jaw_tip_x_m", "jaw_tip_y_m", "tongue_tip_x_m", "tongue_tip_y_m")


number = _checks.number
value_range = _checks.value_range


def excitation_bounds(value: Any) -> tuple:
    """``max_excitation``: a (GG, HG) pair, each in (0, 1]."""
    gg, hg = _checks.pair("max_excitation", value, "a (GG, HG) pair")
    out = (number("max_excitation[0]", gg), number("max_excitation[1]", hg))
    for j, v in enumerate(out):
        if not 0.0 < v <= 1.0:
            raise InputError(f"max_excitation[{j}]: must be in (0, 1], got {_checks.plain(v)}")
    return out


def resolve_plant(plant: Any) -> Plant:
    """A preset name, a TOML path, a :class:`~frogtongue.Plant` or a parameter dict."""
    if isinstance(plant, Plant):
        return plant
    if isinstance(plant, Mapping):
        return Plant.from_dict(plant)
    if isinstance(plant, (str, os.PathLike)):
        s = os.fspath(plant)
        if s in PRESETS:
            return Plant.preset(s)
        if os.path.isfile(s):
            return Plant.from_toml(s)
        raise InputError(f"plant: {s!r} is neither a preset ({', '.join(PRESETS)}) nor a TOML file")
    raise InputError(f"plant: expected a preset name, a TOML path, a Plant or a dict, got {type(plant).__name__}")


def resolve_trials(trials: Any, family: Optional[str] = None) -> list:
    """None (the shipped reference set of plant ``family``: the mouth plant's by default, the
    2001 model's for ``"mallett-2001"``), a folder, a trial folder, a Trial, or a list of those."""
    if trials is None:
        return load_trials() if family is None else load_trials(family=family)
    if isinstance(trials, Trial):
        return [trials]
    if isinstance(trials, (str, os.PathLike)):
        p = Path(trials)
        return [load_trial(p)] if (p / "trial.toml").is_file() else load_trials(p)
    try:
        items = list(trials)
    except TypeError:
        raise InputError(f"trials: expected a folder, a Trial or a list of them, got {type(trials).__name__}") from None
    out = []
    for item in items:
        out.extend(resolve_trials(item) if not isinstance(item, Trial) else [item])
    if not out:
        raise InputError("trials: the list is empty")
    ids = [t.id for t in out]
    dup = sorted({i for i in ids if ids.count(i) > 1})
    if dup:
        raise InputError(f"trials: trial id {dup[0]!r} given twice")
    return out


def resample_reference(trial: Trial, control_dt_s: float) -> tuple:
    """(start time, (K+1, 5) targets) of a trial on the control grid ``t0 + k·dt``.

    Each series is linearly interpolated between its digitized frames; a digitizing gap (NaN) is
    bridged by the frames on either side, and the ends are held.
    """
    t = trial.time_s
    series = [trial.gape_rad, trial.jaw_tip_xy_m[:, 0], trial.jaw_tip_xy_m[:, 1],
              trial.tongue_tip_xy_m[:, 0], trial.tongue_tip_xy_m[:, 1]]
    n_steps = int(math.floor((t[-1] - t[0]) / control_dt_s + 1e-9))
    if n_steps < 1:
        raise InputError(f"trials: trial {trial.id!r} lasts {t[-1] - t[0]} s, shorter than one control step")
    grid = t[0] + control_dt_s * np.arange(n_steps + 1)
    cols = []
    for name, x in zip(REFERENCE_SERIES, series):
        ok = np.isfinite(x)
        if ok.sum() < 2:
            raise InputError(f"trials: trial {trial.id!r} has fewer than two frames of {name}")
        cols.append(np.interp(grid, t[ok], x[ok]))
    return float(t[0]), np.ascontiguousarray(np.stack(cols, axis=1))


def sector_box(r_range: tuple, phi_range: tuple) -> tuple:
    """Bounding box (x_min, x_max, y_min, y_max) of an annular sector about the jaw joint."""
    angles = [phi_range[0], phi_range[1]]
    k0, k1 = math.ceil(phi_range[0] / (math.pi / 2)), math.floor(phi_range[1] / (math.pi / 2))
    angles += [k * math.pi / 2 for k in range(k0, k1 + 1)]
    xs = [r * math.cos(a) for r in r_range for a in angles]
    ys = [r * math.sin(a) for r in r_range for a in angles]
    pad = 1e-9  # the sampled points are computed with the same cos/sin; stay clear of rounding
    return (min(xs) - pad, max(xs) + pad, min(ys) - pad, max(ys) + pad)


@dataclass
class EnvSetup:
    """A validated environment configuration (everything but the batch size)."""

    task: str  # "track", "prey" or "capture"
    plants: list  # Plant per base model
    control_dt_s: float
    physics_substeps: int
    action_mode: str
    max_jaw_torque_n_m: float
    max_excitation: tuple
    max_speed_rad_s: float
    weights: dict
    muscle_strength_range: tuple
    segment_mass_range: tuple
    initial_angle_noise_rad: float
    initial_rate_noise_rad_s: float
    # track
    trials: list = field(default_factory=list)
    reference_start_s: list = field(default_factory=list)
    reference_targets: list = field(default_factory=list)
    reference_model: list = field(default_factory=list)
    lookahead_steps: list = field(default_factory=list)
    terminate_at_reference_end: bool = False
    # prey
    episode_steps: int = 0
    start_time_s: float = 0.0
    contact_radius_m: float = 0.0
    prey_distance_range_m: tuple = (0.0, 0.0)
    prey_angle_range_rad: tuple = (0.0, 0.0)
    # capture
    prey_mass_range_kg: tuple = (0.0, 0.0)

    @property
    def physics_dt_s(self) -> float:
        return self.control_dt_s / self.physics_substeps

    @property
    def prey_box_m(self) -> tuple:
        if self.task not in ("prey", "capture"):
            return (0.0, 0.0, 0.0, 0.0)
        return sector_box(self.prey_distance_range_m, self.prey_angle_range_rad)

    @property
    def trial_ids(self) -> list:
        return [t.id for t in self.trials]

    def native_batch(self, num_envs: int, num_threads: Optional[int] = None):
        refs = [(t0, tg, m) for t0, tg, m in zip(self.reference_start_s, self.reference_targets, self.reference_model)]
        return _native.env_batch_new(
            [p._native for p in self.plants], self.task, int(num_envs), self.physics_dt_s, self.physics_substeps,
            self.action_mode, self.max_jaw_torque_n_m, tuple(self.max_excitation), self.max_speed_rad_s, dict(self.weights),
            list(self.lookahead_steps), bool(self.terminate_at_reference_end), float(self.contact_radius_m),
            int(self.episode_steps), float(self.start_time_s), self.prey_box_m, refs, num_threads,
        )


def _common(kw: dict) -> dict:
    dt = number("control_dt_s", kw["control_dt_s"], positive=True)
    sub = _checks.integer("physics_substeps", kw["physics_substeps"], minimum=1)
    mode = kw["action_mode"]
    if mode not in ("normalized", "raw"):
        raise InputError(f"action_mode: must be 'normalized' or 'raw', got {_checks.plain(mode)}")
    return dict(
        control_dt_s=dt, physics_substeps=sub, action_mode=mode,
        max_jaw_torque_n_m=number("max_jaw_torque_n_m", kw["max_jaw_torque_n_m"], positive=True),
        max_excitation=excitation_bounds(kw["max_excitation"]),
        max_speed_rad_s=number("max_speed_rad_s", kw["max_speed_rad_s"], positive=True),
        muscle_strength_range=value_range("muscle_strength_range", kw["muscle_strength_range"], positive=True),
        segment_mass_range=value_range("segment_mass_range", kw["segment_mass_range"], positive=True),
        initial_angle_noise_rad=number("initial_angle_noise_rad", kw["initial_angle_noise_rad"], nonneg=True),
        initial_rate_noise_rad_s=number("initial_rate_noise_rad_s", kw["initial_rate_noise_rad_s"], nonneg=True),
    )


def plant_family(kw: dict) -> str:
    """The ``plant_family`` kwarg, checked: the family whose presets a ``plant=None`` env uses."""
    fam = kw.get("plant_family", DEFAULT_PRESET)
    if not isinstance(fam, str) or fam not in FAMILIES:
        raise InputError(f"plant_family: expected one of {', '.join(FAMILIES)}, got {fam!r}")
    return fam


def track_setup(kw: dict) -> EnvSetup:
    """The TongueTrack configuration from its constructor arguments."""
    c = _common(kw)
    family = plant_family(kw)
    trials = resolve_trials(kw["trials"], family)
    if kw["plant"] is None:
        cache: dict = {}
        plants_of = []
        for t in trials:
            name = family_preset(t.individual, family)
            if name not in cache:
                cache[name] = Plant.preset(name)
            plants_of.append(cache[name])
        plants = list(cache.values())
        model_index = [plants.index(p) for p in plants_of]
    else:
        plants = [resolve_plant(kw["plant"])]
        model_index = [0] * len(trials)
    starts, targets = [], []
    for t in trials:
        t0, tg = resample_reference(t, c["control_dt_s"])
        starts.append(t0)
        targets.append(tg)
    look = []
    for j, s in enumerate(kw["lookahead_s"]):
        steps = number(f"lookahead_s[{j}]", s, positive=True) / c["control_dt_s"]
        k = int(round(steps))
        if k < 1 or abs(steps - k) > 1e-6 * max(1.0, steps):
            raise InputError(f"lookahead_s[{j}]: {s} s is not a positive multiple of control_dt_s = {c['control_dt_s']} s")
        look.append(k)
    weights = {k: number(k, kw[k], nonneg=True) for k in
               ("tongue_weight", "jaw_weight", "gape_weight", "effort_weight", "torque_weight")}
    return EnvSetup(task="track", plants=plants, weights=weights, trials=trials, reference_start_s=starts,
                    reference_targets=targets, reference_model=model_index, lookahead_steps=look,
                    terminate_at_reference_end=bool(kw["terminate_at_reference_end"]), **c)


def prey_setup(kw: dict) -> EnvSetup:
    """The PreyStrike configuration from its constructor arguments."""
    c = _common(kw)
    plant = resolve_plant(plant_family(kw) if kw["plant"] is None else kw["plant"])
    dur = number("episode_duration_s", kw["episode_duration_s"], positive=True)
    steps = int(math.floor(dur / c["control_dt_s"] + 1e-9))
    if steps < 1:
        raise InputError(f"episode_duration_s: {dur} s is shorter than one control step")
    r = value_range("prey_distance_range_m", kw["prey_distance_range_m"], positive=True)
    phi = value_range("prey_angle_range_rad", kw["prey_angle_range_rad"])
    if phi[1] - phi[0] > 2 * math.pi:
        raise InputError(f"prey_angle_range_rad: spans more than a full turn: {phi}")
    weights = {k: number(k, kw[k], nonneg=True) for k in
               ("distance_weight", "success_bonus", "effort_weight", "torque_weight")}
    return EnvSetup(task="prey", plants=[plant], weights=weights, episode_steps=steps, start_time_s=0.0,
                    contact_radius_m=number("contact_radius_m", kw["contact_radius_m"], positive=True),
                    prey_distance_range_m=r, prey_angle_range_rad=phi, **c)


#: Kleinteich & Gorb (2014, Sci. Rep. 4:5225): horned-frog tongues pull off at up to 1.4x the
#: frog's body weight (notes/anatomy.md).
PULL_OFF_BODY_WEIGHTS = 1.4
STANDARD_GRAVITY_M_S2 = 9.80665


def capture_setup(kw: dict) -> EnvSetup:
    """The PreyCapture configuration from its constructor arguments."""
    base = prey_setup(kw)
    plant = base.plants[0]
    if not plant.to_dict().get("bone"):
        raise InputError(f"plant: PreyCapture needs a plant with a mouth; {plant.name!r} has no [[bone]] outlines")
    frog_kg = plant.to_dict().get("body_mass_kg")
    masses = value_range("prey_mass_range_kg", kw["prey_mass_range_kg"], positive=True)
    if frog_kg is not None and masses[1] >= frog_kg:
        raise ParameterError(f"prey_mass_range_kg = {masses[1]}: must be below the frog's body mass ({frog_kg} kg)")
    if kw["pull_off_force_n"] is None:
        if frog_kg is None:
            raise InputError("pull_off_force_n: the plant has no body_mass_kg to derive it from; give it")
        pull = PULL_OFF_BODY_WEIGHTS * frog_kg * STANDARD_GRAVITY_M_S2
    else:
        pull = number("pull_off_force_n", kw["pull_off_force_n"], positive=True)
    weights = dict(base.weights)
    weights["adhesion_bonus"] = number("adhesion_bonus", kw["adhesion_bonus"], nonneg=True)
    weights["pull_off_force_n"] = pull
    weights["closed_gape_rad"] = math.radians(number("closed_gape_deg", kw["closed_gape_deg"], positive=True))
    return dataclasses.replace(base, task="capture", weights=weights, prey_mass_range_kg=masses)


def serialized(method):
    """Run an env method under its driver's lock: one env used from several Python threads at
    once then acts as if the calls came one after another (the native step releases the GIL, and
    the shared buffers and episode bookkeeping must not interleave)."""

    @functools.wraps(method)
    def locked(self, *args, **kwargs):
        with self._driver.lock:
            return method(self, *args, **kwargs)

    return locked


class BatchDriver:
    """The native batch plus what Python adds: spaces, sampling at reset and the info dicts."""

    def __init__(self, setup: EnvSetup, num_envs: int, num_threads: Optional[int] = None) -> None:
        from gymnasium import spaces

        #: Held by every public env call that touches the batch (:func:`serialized`).
        self.lock = threading.RLock()
        self.setup = setup
        self.native = setup.native_batch(num_envs, num_threads)
        self.num_envs = int(num_envs)
        # The native buffers, written in place by every step.
        self.actions = self.native.actions
        self.active = self.native.active
        self.obs = self.native.obs
        self.reward = self.native.reward
        self.terminated = self.native.terminated
        self.truncated = self.native.truncated
        self.info = self.native.info
        self.info_names = tuple(self.native.info_names)
        self.reward_terms = self.info_names[: self.native.n_reward_terms]
        self._bool_cols = tuple(j for j, k in enumerate(self.info_names) if k in BOOL_INFO)
        self._bool_keys = tuple(self.info_names[j] for j in self._bool_cols)
        self.obs_layout = [tuple(e) for e in self.native.obs_layout()]
        low = np.array([e[2] for e in self.obs_layout], dtype=np.float32)
        high = np.array([e[3] for e in self.obs_layout], dtype=np.float32)
        self.observation_space = spaces.Box(low, high, dtype=np.float32)
        t_max = setup.max_jaw_torque_n_m
        if setup.action_mode == "normalized":
            self.action_space = spaces.Box(-1.0, 1.0, (3,), dtype=np.float32)
        else:
            e_gg, e_hg = setup.max_excitation
            self.action_space = spaces.Box(np.array([-t_max, 0.0, 0.0], dtype=np.float32),
                                           np.array([t_max, e_gg, e_hg], dtype=np.float32), dtype=np.float32)
        self.trial_of_env = [None] * self.num_envs
        self.was_reset = np.zeros(self.num_envs, dtype=bool)
        self.step_of_env = np.zeros(self.num_envs, dtype=np.int64)
        structure = self.observation_structure
        self._tip_cols = [structure["tongue_tip_x"], structure["tongue_tip_y"]]
        #: Per env, the tongue-tip positions of the episode so far (kept only when rendering).
        self.record_trails = False
        self.trails: list = [[] for _ in range(self.num_envs)]
        #: Per base plant (index into ``setup.plants``), its bone outlines (made when first drawn).
        self._bones: dict = {}

    @property
    def observation_structure(self) -> dict:
        """Name -> index of every observation entry."""
        return {name: j for j, (name, *_rest) in enumerate(self.obs_layout)}

    # -- episodes ----------------------------------------------------------------------------
    def reset_env(self, i: int, rng: np.random.Generator, options: Optional[Mapping]) -> dict:
        """Draw env ``i``'s next episode from ``rng`` (and ``options``), reset it, return its info."""
        s = self.setup
        options = dict(options or {})
        plant0 = s.plants[0]
        n, m = plant0.n_segments, plant0.n_muscles
        info: dict = {}
        prey = (0.0, 0.0)
        prey_mass = 0.0
        if s.task == "track":
            choice = options.pop("trial", None)
            if choice is None:
                ref = int(rng.integers(len(s.trials)))
            elif isinstance(choice, (int, np.integer)) and not isinstance(choice, bool):
                if not 0 <= choice < len(s.trials):
                    raise InputError(f"options['trial']: index {choice} out of range ({len(s.trials)} trials)")
                ref = int(choice)
            else:
                ids = s.trial_ids
                if choice not in ids:
                    raise InputError(f"options['trial']: unknown trial {_checks.plain(choice)}; trials: {ids}")
                ref = ids.index(choice)
            info["trial_id"] = s.trials[ref].id
        else:
            ref = 0
            given = options.pop("prey_xy_m", None)
            if given is None:
                r0, r1 = s.prey_distance_range_m
                r = math.sqrt(rng.uniform(r0 * r0, r1 * r1))  # uniform over the sector's area
                phi = rng.uniform(*s.prey_angle_range_rad)
                prey = (r * math.cos(phi), r * math.sin(phi))
            else:
                x, y = given
                prey = (number("options['prey_xy_m'][0]", x), number("options['prey_xy_m'][1]", y))
            info["prey_x_m"], info["prey_y_m"] = prey
            if s.task == "capture":
                lo, hi = s.prey_mass_range_kg
                given = options.pop("prey_mass_kg", None)
                prey_mass = float(rng.uniform(lo, hi)) if given is None else number("options['prey_mass_kg']", given,
                                                                                    positive=True)
                info["prey_mass_kg"] = prey_mass
        if options:
            raise InputError(f"options: unknown keys {sorted(options)}")
        lo, hi = s.muscle_strength_range
        strength = rng.uniform(lo, hi, m).tolist() if hi > lo else ([lo] * m if lo != 1.0 else None)
        lo, hi = s.segment_mass_range
        mass = rng.uniform(lo, hi, n).tolist() if hi > lo else ([lo] * n if lo != 1.0 else None)
        a = s.initial_angle_noise_rad
        dq = rng.uniform(-a, a, n).tolist() if a > 0 else None
        w = s.initial_rate_noise_rad_s
        du = rng.uniform(-w, w, n).tolist() if w > 0 else None
        self.native.reset(i, ref, prey, strength, mass, dq, du, prey_mass)
        self.trial_of_env[i] = ref
        self.was_reset[i] = True
        self.step_of_env[i] = 0
        self.trails[i] = [self.tip(i)] if self.record_trails else []
        info["sim_time_s"] = float(s.reference_start_s[ref] if s.task == "track" else s.start_time_s)
        return info

    def after_step(self, mask: Optional[np.ndarray] = None) -> None:
        """Bookkeeping after a native step of the envs in ``mask`` (all if None)."""
        if mask is None:
            self.step_of_env += 1
        else:
            self.step_of_env[mask] += 1
        if self.record_trails:
            idx = range(self.num_envs) if mask is None else np.flatnonzero(mask)
            for i in idx:
                self.trails[i].append(self.tip(i))

    def tip(self, i: int) -> tuple:
        o = self.obs[i]
        return (float(o[self._tip_cols[0]]), float(o[self._tip_cols[1]]))

    def scene(self, i: int) -> dict:
        """What :func:`frogtongue.render.draw_frame` draws for env ``i``.

        A soft plant's geometry has ``segment_thinning`` (per segment, 1/√stretch): the capsules
        are drawn thinned, and the view is scaled to :meth:`drawing_reach_m` (its observation
        bound, twice each ``max_length_m``, would draw the frog at about half the size)."""
        s = self.setup
        reach = self.drawing_reach_m() if "segment_thinning" in (geo := self.native.geometry(i)) else \
            float(self.observation_space.high[self._tip_cols[0]])
        scene = dict(geo, tip_trail=list(self.trails[i]), reach_m=reach)
        if s.task == "track":
            tg = s.reference_targets[self.trial_of_env[i]]
            k = min(int(self.step_of_env[i]), len(tg) - 1)
            scene["target_trail"] = [tuple(r) for r in tg[:, 3:5].tolist()]
            scene["target_now"] = tuple(tg[k, 3:5].tolist())
            scene["target_jaw_now"] = tuple(tg[k, 1:3].tolist())
        else:
            st = self.get_state(i)
            where = st["prey"]["xy_m"] if s.task == "capture" else st["spec"]["prey_xy_m"]
            scene["prey_xy_m"] = tuple(where)
            scene["contact_radius_m"] = s.contact_radius_m
        scene.update(self.bones(i).scene(scene["joint_xy_m"], thinning=scene.get("segment_thinning")))
        return scene

    def drawing_reach_m(self) -> float:
        """The view's scale for a soft plant: the chain with each soft segment at its
        ``max_length_m`` (the largest over the plants in use, +1 ppm)."""
        def reach(p: Plant) -> float:
            segs = p.to_dict()["segment"]
            return sum(float((seg.get("axial") or {}).get("max_length_m", seg["length_m"])) for seg in segs)
        return max(reach(p) for p in self.setup.plants) * (1 + 1e-6)

    def bones(self, i: int):
        """The bone outlines of env ``i``'s plant (:class:`frogtongue._bones.Bones`; empty for a
        plant without a mouth). Domain randomization scales masses and strengths, never the bones,
        so the base plant's outlines are the episode's."""
        from .._bones import Bones

        s = self.setup
        k = s.reference_model[self.trial_of_env[i]] if s.task == "track" else 0
        if k not in self._bones:
            self._bones[k] = Bones.of(s.plants[k])
        return self._bones[k]

    def render(self, i: int, width: int, height: int) -> np.ndarray:
        from ..render import draw_frame

        return draw_frame(self.scene(i), width, height)

    # -- infos -------------------------------------------------------------------------------
    def step_info(self, i: int) -> dict:
        """Env ``i``'s step info as a dict of Python floats and bools."""
        info = dict(zip(self.info_names, self.info[i].tolist()))
        for k in self._bool_keys:
            info[k] = info[k] != 0.0
        return info

    def vector_step_info(self, mask: Optional[np.ndarray] = None) -> dict:
        """Gymnasium vector infos: one array per key plus its ``_key`` mask (fresh arrays)."""
        block = self.info.T.copy()  # one copy; the per-key arrays are its rows
        flags = block[list(self._bool_cols)] != 0.0
        present = np.ones(self.num_envs, dtype=bool) if mask is None else np.asarray(mask, dtype=bool)
        masks = np.repeat(present[None, :], len(self.info_names), axis=0)
        out: dict = {}
        b = 0
        for j, k in enumerate(self.info_names):
            if j in self._bool_cols:
                out[k] = flags[b]
                b += 1
            else:
                out[k] = block[j]
            out[f"_{k}"] = masks[j]
        return out

    # -- state -------------------------------------------------------------------------------
    def get_state(self, i: int) -> dict:
        return json.loads(self.native.get_state(i))

    def set_state(self, i: int, state: Mapping) -> None:
        if not isinstance(state, Mapping):
            raise InputError(f"state: expected the dict returned by get_state(), got {type(state).__name__}")
        self.native.set_state(i, json.dumps(dict(state)))
        self.trial_of_env[i] = int(state["spec"]["reference"])
        self.was_reset[i] = True
        self.step_of_env[i] = int(state["step"])
        self.trails[i] = [self.tip(i)] if self.record_trails else []


def add_info(infos: dict, info: Mapping, i: int, num_envs: int) -> dict:
    """Merge one env's info into Gymnasium vector infos (as ``VectorEnv._add_info`` does)."""
    for key, value in info.items():
        if key not in infos:
            if type(value) in (int, float, bool) or isinstance(value, np.number):
                infos[key] = np.zeros(num_envs, dtype=type(value))
            else:
                infos[key] = np.full(num_envs, None, dtype=object)
            infos[f"_{key}"] = np.zeros(num_envs, dtype=bool)
        infos[key][i] = value
        infos[f"_{key}"][i] = True
    return infos


def check_action(action: Any, shape: tuple, name: str = "action") -> np.ndarray:
    """An action (batch) as float32 of ``shape``; values are left to the native step (it clips
    them to the box and refuses NaN, naming the entry)."""
    try:
        with np.errstate(over="ignore"):  # a float64 beyond float32 becomes ±inf, which clips
            a = np.asarray(action, dtype=np.float32)
    except (TypeError, ValueError, OverflowError) as exc:
        raise InputError(f"{name}: cannot be read as float32 numbers ({exc})") from None
    if a.shape != shape:
        raise InputError(f"{name}: expected shape {shape}, got {a.shape}")
    return a
