"""A Ray Tune sweep of the controller benchmark: algorithms × configs × env ids × plants × seeds.

    python -m agents.sweep SWEEP.yml --out DIR [--address ADDRESS] [--num-cpus N]

Each Tune trial is one (variant, env id, plant preset, seed) combination and runs the same
training as :func:`agents.train.train` and the same evaluation as :mod:`agents.compare`
(:func:`agents.compare.evaluate_one` on the held-out trials of a tracking env; fresh episodes
of any other env). The sweep writes the comparison's files through
:func:`agents.compare.write_outputs` — ``results.csv``, ``results.json``, ``table.md`` (mean ±
95 % CI over seeds), ``paths.png``, ``excitations.png``, ``command.txt`` — plus
``policies/{label}_s{seed}/`` (each trial's final policy, reloadable by ``agents.compare
--load`` and ``agents.evaluate``), ``sweep.json`` (the resolved trials) and ``ray/`` (Tune's
experiment state).

Ray: with no ``--address`` a local Ray is started (``--num-cpus``: the CPUs it may use, default
all; one trial per ``cpus_per_trial`` of them at a time) and shut down at the end; with
``--address`` (e.g. ``auto`` on a node of a cluster started with ``ray start``, docs/scaling.md)
the trials run on that cluster. The ``agents`` package travels to the workers with the job
(``runtime_env`` ``py_modules``); ``frogtongue`` must be installed on every node.

Resume and failures: running the same command again with the same ``--out`` restores the Tune
experiment in ``DIR/ray/`` (``Tuner.restore``): finished trials are kept, interrupted ones run
again. A trial that raises is retried ``max_failures`` times (Tune's ``FailureConfig``), then
reported in ``table.md`` ("failed trials") and ``results.json`` (``failed``), never dropped.

The sweep file (YAML; unknown keys are errors naming the key)::

    name: quick                   # experiment name (DIR/ray/NAME); default: the file's stem
    env: frogtongue/TongueTrack-v0 # an env id or a list of them (a grid axis); default agents.train.TRACK
    plant: null                   # a preset name (frogtongue.PRESETS), a list (an axis), or null: the env's own
    seeds: [0, 1]                 # a list, or an int n for 0..n-1
    max_failures: 1               # retries of a failed trial
    cpus_per_trial: 1
    train_trials: [L-1_t1, ...]   # tracking envs; default agents.train.TRAIN_TRIALS / EVAL_TRIALS
    eval_trials: [L-1_t3, ...]
    eval_episodes: 5              # other envs: fresh episodes per seed (reset seeds seed*1000 + k)
    variants:                     # label -> one algorithm setting
      ppo:
        algo: ppo                 # agents.train.ALGOS
        config: null              # an RL-Zoo YAML file; default agents/configs/{algo}.yml
        timesteps: 4000           # default: the config's n_timesteps
        overrides: {n_steps: 250} # RL-Zoo keys replacing the config's (SB3 arguments, env_kwargs, action_init)
        eval_freq: null           # as agents.train (null: 4 evaluations; 0: none)

Trials = variants × env ids × plants × seeds; a row's ``controller`` is the variant label, with
the env id and ``[plant]`` (``[default]`` for null) appended when those axes have more than one value.
"""

from __future__ import annotations

import argparse
import datetime
import inspect
import itertools
import json
import os
import pathlib
import re
import shutil
import sys
import tempfile
import time
from typing import Any, Optional, Sequence

import numpy as np

from .compare import FIELDS, SERIES, _versions, evaluate_one, write_outputs
from .train import ALGOS, CONFIG_DIR, EVAL_TRIALS, TRACK, TRAIN_TRIALS, LoadedPolicy, is_tracking, load_config, train, \
    trials_by_id

TOP_KEYS = {"name", "env", "plant", "seeds", "max_failures", "cpus_per_trial", "train_trials", "eval_trials",
            "eval_episodes", "variants"}
VARIANT_KEYS = {"algo", "config", "timesteps", "overrides", "eval_freq"}
#: RL-Zoo keys that agents.train reads itself (the rest must be arguments of the SB3 algorithm).
ZOO_KEYS = {"n_envs", "n_timesteps", "policy", "normalize", "env_kwargs", "action_init", "callback"}
#: Extra columns of a sweep's ``results.csv`` after the comparison's.
SWEEP_FIELDS = FIELDS + ["variant", "algo", "env", "plant"]
AGENTS_DIR = pathlib.Path(__file__).resolve().parent


class SweepError(ValueError):
    """A sweep file that cannot run; the message names the field."""


def _as_list(value, field: str, kind) -> list:
    vals = value if isinstance(value, list) else [value]
    for v in vals:
        if not (v is None and kind is str) and not isinstance(v, kind):
            raise SweepError(f"{field}: expected {kind.__name__} or a list of them, got {v!r}")
    if not vals:
        raise SweepError(f"{field}: empty list")
    return vals


def _check_env(env_id: str, field: str) -> None:
    import gymnasium as gym

    import frogtongue  # noqa: F401  (registers the env ids)

    try:
        gym.spec(env_id)
    except gym.error.Error as exc:
        known = sorted(k for k in gym.registry if k.startswith("frogtongue/"))
        raise SweepError(f"{field}: unknown env id {env_id!r}; registered: {known}") from exc


def _check_overrides(algo: str, overrides: dict, field: str) -> None:
    from .train import algo_class

    allowed = set(inspect.signature(algo_class(algo).__init__).parameters) - {"self", "env"}
    bad = sorted(set(overrides) - allowed - ZOO_KEYS)
    if bad:
        raise SweepError(f"{field}: unknown key(s) {bad} for {algo} "
                         f"(SB3 {algo.upper()} arguments or {sorted(ZOO_KEYS)})")


def _label(name: str) -> str:
    return re.sub(r"[^A-Za-z0-9_.-]+", "_", name)


def load_sweep(source) -> dict:
    """Read and validate a sweep file (path) or dict; returns it resolved, with its ``trials``.

    Every problem raises :class:`SweepError` naming the field: unknown keys, an unknown env id,
    algorithm, plant preset or trial id, an override that is no SB3/RL-Zoo key, a missing config
    entry for an env id.
    """
    import yaml

    import frogtongue

    if isinstance(source, dict):
        raw, stem = dict(source), "sweep"
    else:
        path = pathlib.Path(source)
        if not path.exists():
            raise SweepError(f"sweep file {str(path)!r} does not exist")
        raw, stem = yaml.safe_load(path.read_text(encoding="utf-8")), path.stem
        if not isinstance(raw, dict):
            raise SweepError(f"{path}: expected a mapping of sweep keys, got {type(raw).__name__}")
    bad = sorted(set(raw) - TOP_KEYS)
    if bad:
        raise SweepError(f"unknown key(s) {bad}; a sweep file has {sorted(TOP_KEYS)}")
    name = str(raw.get("name") or stem)
    if not re.fullmatch(r"[A-Za-z0-9_.-]+", name):
        raise SweepError(f"name: letters, digits, '_', '.', '-' only, got {name!r}")
    envs = _as_list(raw.get("env", TRACK), "env", str)
    for i, e in enumerate(envs):
        if e is None:
            raise SweepError("env: null is not an env id")
        _check_env(e, "env" if len(envs) == 1 else f"env[{i}]")
    plants = _as_list(raw.get("plant"), "plant", str)
    for p in plants:
        if p is not None and p not in frogtongue.PRESETS and not pathlib.Path(p).is_file():
            raise SweepError(f"plant: {p!r} is neither a preset {list(frogtongue.PRESETS)} nor a parameter file")
    seeds = raw.get("seeds", [0])
    if isinstance(seeds, int) and not isinstance(seeds, bool):
        seeds = list(range(seeds))
    if not (isinstance(seeds, list) and seeds and all(isinstance(s, int) and s >= 0 for s in seeds)):
        raise SweepError(f"seeds: a positive count or a non-empty list of integers >= 0, got {seeds!r}")
    if len(set(seeds)) != len(seeds):
        raise SweepError(f"seeds: repeated seed in {seeds}")
    ints = {}
    for key, default, low in (("max_failures", 1, 0), ("cpus_per_trial", 1, 1), ("eval_episodes", 5, 1)):
        v = raw.get(key, default)
        if not isinstance(v, int) or isinstance(v, bool) or v < low:
            raise SweepError(f"{key}: an integer >= {low}, got {v!r}")
        ints[key] = v
    split = {}
    for key, default in (("train_trials", TRAIN_TRIALS), ("eval_trials", EVAL_TRIALS)):
        ids = raw.get(key, list(default))
        if not (isinstance(ids, list) and ids and all(isinstance(t, str) for t in ids)):
            raise SweepError(f"{key}: a non-empty list of trial ids, got {ids!r}")
        try:
            trials_by_id(ids)
        except KeyError as exc:
            raise SweepError(f"{key}: {exc.args[0]}") from exc
        split[key] = list(ids)
    variants = raw.get("variants")
    if not isinstance(variants, dict) or not variants:
        raise SweepError("variants: a non-empty mapping of label -> {algo, config, timesteps, overrides, eval_freq}")
    resolved_variants = {}
    for label, v in variants.items():
        field = f"variants.{label}"
        if not isinstance(v, dict):
            raise SweepError(f"{field}: expected a mapping, got {v!r}")
        bad = sorted(set(v) - VARIANT_KEYS)
        if bad:
            raise SweepError(f"{field}: unknown key(s) {bad}; a variant has {sorted(VARIANT_KEYS)}")
        algo = v.get("algo")
        if algo not in ALGOS:
            raise SweepError(f"{field}.algo: one of {list(ALGOS)}, got {algo!r}")
        overrides = v.get("overrides") or {}
        if not isinstance(overrides, dict):
            raise SweepError(f"{field}.overrides: expected a mapping, got {overrides!r}")
        _check_overrides(algo, overrides, f"{field}.overrides")
        ts = v.get("timesteps")
        if ts is not None and (not isinstance(ts, int) or isinstance(ts, bool) or ts < 1):
            raise SweepError(f"{field}.timesteps: a positive integer, got {ts!r}")
        ef = v.get("eval_freq")
        if ef is not None and (not isinstance(ef, int) or isinstance(ef, bool) or ef < 0):
            raise SweepError(f"{field}.eval_freq: an integer >= 0 or null, got {ef!r}")
        config = v.get("config")
        if config is not None:  # relative to the working directory, else to the repository
            if not isinstance(config, str):
                raise SweepError(f"{field}.config: a path or null, got {config!r}")
            if not pathlib.Path(config).is_file() and (AGENTS_DIR.parent / config).is_file():
                config = str(AGENTS_DIR.parent / config)
        entries = {}
        for e in envs:  # the RL-Zoo entry is read here and shipped to the workers
            try:
                entries[e] = load_config(algo, e, config)
            except (KeyError, FileNotFoundError) as exc:
                raise SweepError(f"{field}.config: {exc}") from exc
        resolved_variants[str(label)] = {"algo": algo, "config": str(config or CONFIG_DIR / f"{algo}.yml"),
                                         "timesteps": ts, "overrides": overrides, "eval_freq": ef, "entries": entries}
    trials = []
    for (label, v), env_id, plant, seed in itertools.product(resolved_variants.items(), envs, plants, seeds):
        ctrl = label + (f" {env_id}" if len(envs) > 1 else "") + (f" [{plant or 'default'}]" if len(plants) > 1 else "")
        trials.append({"controller": ctrl, "variant": label, "algo": v["algo"], "env": env_id, "plant": plant,
                       "seed": seed, "timesteps": v["timesteps"], "overrides": v["overrides"],
                       "eval_freq": v["eval_freq"], "config": v["config"], "config_entry": v["entries"][env_id],
                       "train_trials": split["train_trials"], "eval_trials": split["eval_trials"],
                       "eval_episodes": ints["eval_episodes"], "folder": f"{_label(ctrl)}_s{seed}"})
    folders = [t["folder"] for t in trials]
    if len(set(folders)) != len(folders):
        raise SweepError("variants: two labels give the same folder name after sanitizing; rename one")
    return {"name": name, "env": envs, "plant": plants, "seeds": seeds, **ints, **split,
            "variants": {k: {kk: vv for kk, vv in v.items() if kk != "entries"} for k, v in resolved_variants.items()},
            "trials": trials}


def episode_rows(controller: str, policy, env_id: str, seed: int, episodes: int) -> list:
    """Rows in the comparison's columns for an env that draws its own episodes (PreyStrike).

    Episode k resets with seed ``seed * 1000 + k``; return, success (``info["is_success"]`` at
    the end), effort (mean of e_GG² + e_HG² over the steps); the tracking metrics are NaN.
    The env keeps the policy's action mapping and plant (:func:`agents.compare.eval_env_kwargs`).
    """
    import gymnasium as gym

    from .compare import eval_env_kwargs

    env = gym.make(env_id, **eval_env_kwargs(policy))
    rows = []
    for k in range(episodes):
        obs, info = env.reset(seed=seed * 1000 + k)
        ret, exc, done = 0.0, [], False
        while not done:
            action, _ = policy.predict(obs, deterministic=True)
            obs, r, term, trunc, info = env.step(np.asarray(action, np.float32).reshape(env.action_space.shape))
            ret += float(r)
            exc.append((info["excitation_gg"], info["excitation_hg"]))
            done = term or trunc
        e = np.asarray(exc, float)
        row = {"controller": controller, "trial": f"episode_{k}", "seed": seed, "return": ret}
        row.update({f"{m}_{s}": float("nan") for m in ("r2", "rmse") for s in SERIES})
        row.update({"rmse_tongue_mm": float("nan"), "effort": float(np.mean(np.sum(e ** 2, axis=1))),
                    "success": float(bool(info.get("is_success", False)))})
        rows.append(row)
    env.close()
    return rows


def run_trial(spec: dict, out: str) -> dict:
    """Train and evaluate one sweep trial into ``out``; returns its rows and seed-0 rollouts.

    Exactly :func:`agents.train.train` (one env thread; torch on one thread) with the trial's
    config entry, overrides and ``env_kwargs.plant``, then :func:`agents.compare.evaluate_one`
    on every held-out trial (tracking envs) or :func:`episode_rows`. No Ray here: the Tune
    trainable calls it, and so can a test.
    """
    overrides = dict(spec["overrides"] or {})
    if spec["plant"] is not None:
        base = overrides.get("env_kwargs", spec["config_entry"].get("env_kwargs")) or {}
        if isinstance(base, str):
            base = eval(base, {"dict": dict})  # RL-Zoo convention, as agents.train
        overrides["env_kwargs"] = dict(base, plant=spec["plant"])
    tracking = is_tracking(spec["env"])
    train(spec["algo"], spec["env"], timesteps=spec["timesteps"], seed=spec["seed"], out=out,
          train_trials=spec["train_trials"], eval_trials=spec["eval_trials"], config_entry=spec["config_entry"],
          overrides=overrides, eval_freq=spec["eval_freq"], checkpoints=False, progress_bar=False, num_threads=1)
    policy = LoadedPolicy(out, spec["algo"])
    rows, rollouts = [], {}
    if tracking:
        for tr in trials_by_id(spec["eval_trials"], spec["env"]):
            row, ro = evaluate_one(spec["controller"], policy, tr, spec["seed"], env_id=spec["env"])
            rows.append(row)
            rollouts[tr.id] = {k: np.asarray(v).tolist() for k, v in ro.items() if k != "return"}
    else:
        rows = episode_rows(spec["controller"], policy, spec["env"], spec["seed"], spec["eval_episodes"])
    for r in rows:
        r.update(variant=spec["variant"], algo=spec["algo"], env=spec["env"], plant=spec["plant"] or "")
    return {"rows": rows, "rollouts": rollouts}


def _trainable(config: dict) -> None:
    """The Tune function trainable: one trial, reported once with its policy as the checkpoint."""
    import ray
    from ray import tune

    spec = config["trial"]
    started = datetime.datetime.now(datetime.timezone.utc).isoformat()
    with tempfile.TemporaryDirectory(prefix="frogtongue-trial-") as tmp:
        t0 = time.perf_counter()
        res = run_trial(spec, tmp)
        metrics = {"rows_json": json.dumps(res["rows"], default=float),
                   "rollouts_json": json.dumps(res["rollouts"]) if spec["seed"] == min(config["seeds"]) else "{}",
                   "train_eval_s": time.perf_counter() - t0, "started_utc": started, "pid": os.getpid(),
                   "node": os.uname().nodename, "node_id": ray.get_runtime_context().get_node_id(),
                   "mean_return": float(np.mean([r["return"] for r in res["rows"]]))}
        tune.report(metrics, checkpoint=tune.Checkpoint.from_directory(tmp))


def _attempts_callback():
    """A Tune callback that records each trial's failure count (Tune retries up to ``max_failures``)."""
    from ray import tune

    class AttemptsCallback(tune.Callback):
        def __init__(self) -> None:
            self.failures: dict = {}

        def on_trial_recover(self, iteration, trials, trial, **info):
            self.failures[trial.config["trial"]["folder"]] = trial.num_failures

        def on_trial_error(self, iteration, trials, trial, **info):
            self.failures[trial.config["trial"]["folder"]] = trial.num_failures

    return AttemptsCallback()


def _error_line(err) -> str:
    """The last line of a trial's error (the exception's type and message, no traceback)."""
    lines = [ln.strip() for ln in str(err).strip().splitlines() if ln.strip()]
    return lines[-1] if lines else type(err).__name__


def run_sweep(source, out: str, *, address: Optional[str] = None, num_cpus: Optional[int] = None,
              callbacks: Sequence[Any] = (), verbose: bool = True, argv: Optional[Sequence[str]] = None) -> dict:
    """Run (or resume) the sweep ``source`` with results in ``out``; see the module docstring.

    Returns ``{"status": "complete" | "interrupted", "rows", "failed", "summary", "table",
    "trials": {folder: metrics}}``. On ``"interrupted"`` (Ctrl+C, or a callback that stops the
    experiment) nothing but Tune's state is written: the same call resumes it. ``callbacks``
    are extra Tune callbacks (tests use one to interrupt). If Ray is already initialized in this
    process it is used as it is (and left running); its ``runtime_env`` must then make
    ``agents`` importable on the workers, as the one set here does.
    """
    import ray
    from ray import tune

    t_start = time.perf_counter()
    sweep = load_sweep(source)
    outp = pathlib.Path(out).resolve()
    outp.mkdir(parents=True, exist_ok=True)
    log = (lambda *a: print(*a, file=sys.stderr, flush=True)) if verbose else (lambda *a: None)
    plan = {k: v for k, v in sweep.items()}
    plan_file = outp / "sweep.json"
    if plan_file.exists():
        before = json.loads(plan_file.read_text(encoding="utf-8"))
        if before.get("trials") != json.loads(json.dumps(plan["trials"])):
            raise SweepError(f"--out {outp} holds a different sweep ({before.get('name')!r}); use another folder")
    plan_file.write_text(json.dumps(plan, indent=2) + "\n", encoding="utf-8")
    storage = outp / "ray"
    exp_dir = storage / sweep["name"]
    started_ray = not ray.is_initialized()
    if started_ray:
        ray.init(address=address, num_cpus=num_cpus if address is None else None, include_dashboard=False,
                 log_to_driver=verbose, configure_logging=True, logging_level="WARNING",
                 runtime_env={"py_modules": [str(AGENTS_DIR)], "env_vars": {"OMP_NUM_THREADS": "1"}})
    try:
        attempts = _attempts_callback()
        trainable = tune.with_resources(_trainable, {"cpu": sweep["cpus_per_trial"]})
        run_config = tune.RunConfig(name=sweep["name"], storage_path=str(storage), verbose=0,
                                    failure_config=tune.FailureConfig(max_failures=sweep["max_failures"]),
                                    callbacks=[attempts, *callbacks])
        resumed = tune.Tuner.can_restore(str(exp_dir))
        if resumed:
            log(f"resuming the sweep in {exp_dir}")
            tuner = tune.Tuner.restore(str(exp_dir), trainable=trainable, resume_unfinished=True,
                                       resume_errored=False, restart_errored=False)
        else:
            tuner = tune.Tuner(trainable, param_space={"trial": tune.grid_search(sweep["trials"]),
                                                       "seeds": sweep["seeds"]},
                               tune_config=tune.TuneConfig(reuse_actors=False,
                                                           trial_dirname_creator=lambda t: t.config["trial"]["folder"]),
                               run_config=run_config)
        grid = tuner.fit()
    finally:
        if started_ray:
            ray.shutdown()
    rows, failed, done, rollouts, metrics_of = [], [], 0, {}, {}
    for res in grid:
        if not res.config:  # a trial that never reported (interrupted before it started)
            continue
        spec = res.config["trial"]
        m = res.metrics or {}
        if res.error is not None:
            n = attempts.failures.get(spec["folder"], sweep["max_failures"] + 1)
            failed.append({"controller": spec["controller"], "variant": spec["variant"], "env": spec["env"],
                           "plant": spec["plant"], "seed": spec["seed"], "attempts": int(n),
                           "error": _error_line(res.error)})
        elif "rows_json" in m:
            done += 1
            metrics_of[spec["folder"]] = {k: m[k] for k in ("started_utc", "pid", "node", "node_id", "train_eval_s",
                                                          "mean_return")}
            rows += json.loads(m["rows_json"])
            for tid, ro in json.loads(m.get("rollouts_json") or "{}").items():
                rollouts[(spec["controller"], tid)] = {k: np.asarray(v) for k, v in ro.items()}
            if res.checkpoint is not None:
                dest = outp / "policies" / spec["folder"]
                shutil.rmtree(dest, ignore_errors=True)
                res.checkpoint.to_directory(str(dest))
                meta = json.loads((dest / "train.json").read_text(encoding="utf-8"))  # paths of the copy
                meta.update(model=str(dest / "model.zip"),
                            vecnormalize=str(dest / "vecnormalize.pkl") if meta.get("vecnormalize") else None)
                (dest / "train.json").write_text(json.dumps(meta, indent=2) + "\n", encoding="utf-8")
    n_trials = len(sweep["trials"])
    if done + len(failed) < n_trials:
        log(f"interrupted: {done} of {n_trials} trials finished ({len(failed)} failed); "
            f"run the same command again to resume")
        return {"status": "interrupted", "rows": rows, "failed": failed, "trials": metrics_of}
    order = list(dict.fromkeys(t["controller"] for t in sweep["trials"]))
    controllers = [c for c in order if any(r["controller"] == c for r in rows)]
    rows.sort(key=lambda r: (order.index(r["controller"]), r["seed"], r["trial"]))
    notes = ""
    if failed:
        notes = (f"failed trials (each tried {sweep['max_failures'] + 1} times, "
                 f"max_failures = {sweep['max_failures']}):\n\n")
        notes += "| controller | seed | attempts | error |\n|---|---|---|---|\n"
        notes += "\n".join(f"| {f['controller']} | {f['seed']} | {f['attempts']} | {f['error'].replace('|', '/')} |"
                           for f in failed)
        for c in dict.fromkeys(f["controller"] for f in failed):
            if c not in controllers:
                controllers.append(c)  # a row of n/a, so the variant shows in the table itself
    cmd = "python -m agents.sweep " + " ".join(argv if argv is not None else sys.argv[1:])
    settings = {"command": cmd.strip(), "sweep": {k: v for k, v in sweep.items() if k != "trials"},
                "n_trials": n_trials, "n_failed": len(failed), "resumed": resumed, "address": address,
                "num_cpus": num_cpus, "trials": metrics_of, "failed": failed,
                "ci": "95 % Student t over seeds of the per-seed mean over held-out trials (or episodes)",
                "versions": _versions(), "date_utc": datetime.datetime.now(datetime.timezone.utc).isoformat(),
                "elapsed_s": time.perf_counter() - t_start}
    tracked = [e for e in sweep["env"] if is_tracking(e)]
    header = (f"sweep {sweep['name']}: {n_trials} trials ({len(failed)} failed); env {', '.join(sweep['env'])}; "
              f"plant {', '.join(p or 'each trial’s own' for p in sweep['plant'])}; seeds {sweep['seeds']}; "
              + (f"held-out trials {', '.join(sweep['eval_trials'])}; " if tracked else "")
              + "mean ± 95 % CI")
    summary, table = write_outputs(outp, rows, controllers, settings, header,
                                   trials=trials_by_id(sweep["eval_trials"], tracked[0]) if tracked else None,
                                   rollouts=rollouts, fields=SWEEP_FIELDS, notes=notes)
    data = json.loads((outp / "results.json").read_text(encoding="utf-8"))
    data["failed"] = failed
    (outp / "results.json").write_text(json.dumps(data, indent=2) + "\n", encoding="utf-8")
    if verbose:
        print(header)
        print(table)
        if notes:
            print("\n" + notes)
        print(f"written to {outp}/ in {settings['elapsed_s']:.0f} s")
    return {"status": "complete", "rows": rows, "failed": failed, "summary": summary, "table": table,
            "trials": metrics_of, "settings": settings}


def main(argv=None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    p = argparse.ArgumentParser(prog="python -m agents.sweep", description=__doc__.split("\n")[0])
    p.add_argument("sweep", help="a sweep YAML file (agents/configs/sweeps/*.yml)")
    p.add_argument("--out", required=True, help="results folder; the same folder again resumes the sweep")
    p.add_argument("--address", default=None, help="a running Ray cluster (e.g. auto); default: start Ray here")
    p.add_argument("--num-cpus", type=int, default=None, help="local Ray only: CPUs it may use (default: all)")
    a = p.parse_args(argv)
    if a.num_cpus is not None and (a.num_cpus < 1 or a.address):
        p.error("--num-cpus: an integer >= 1, and only without --address")
    try:
        res = run_sweep(a.sweep, a.out, address=a.address, num_cpus=a.num_cpus, argv=argv)
    except SweepError as exc:
        p.error(str(exc))
    if res["status"] == "interrupted":
        return 130
    return 1 if res["failed"] else 0


if __name__ == "__main__":
    raise SystemExit(main())
