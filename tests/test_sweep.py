"""agents.sweep on a local Ray (2 CPUs): the quick sweep end to end and equal to agents.compare,
resume after an interruption, a failing trial retried and reported, sweep-file errors."""

import csv
import json
import os
import pathlib
import signal
import sys

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

from _raycheck import no_ray_left  # noqa: E402,F401  (fixture)

from agents.sweep import SweepError, load_sweep, main, run_sweep  # noqa: E402
from agents.train import TRACK  # noqa: E402  (the env id every test here uses)

QUICK = ROOT / "agents" / "configs" / "sweeps" / "quick.yml"


def read_rows(path) -> list:
    with open(path, newline="", encoding="utf-8") as fh:
        return list(csv.DictReader(fh))


def by_key(rows) -> dict:
    return {(r["controller"], r["trial"], r["seed"]): r for r in rows}


@pytest.fixture(scope="module")
def compare_quick(tmp_path_factory):
    """``agents.compare --quick --seeds 2 --controllers ppo`` at the ppo row's former protocol (the
    split's six training trials, the final policy: ``--ppo-eval-freq 0``, agents.train.TRAIN_TRIALS),
    which is a sweep's: what quick.yml must reproduce."""
    from agents.compare import main as compare_main
    from agents.train import TRAIN_TRIALS

    out = tmp_path_factory.mktemp("compare")
    assert compare_main(["--quick", "--seeds", "2", "--controllers", "ppo", "--ppo-eval-freq", "0",
                         "--train-trials", ",".join(TRAIN_TRIALS), "--out", str(out)]) == 0
    return read_rows(out / "results.csv")


def test_quick_sweep_writes_the_comparison_files_and_equals_compare(tmp_path, compare_quick, no_ray_left):
    out = tmp_path / "sweep"
    assert main([str(QUICK), "--out", str(out), "--num-cpus", "2"]) == 0
    for name in ("results.csv", "results.json", "table.md", "paths.png", "excitations.png", "command.txt",
                 "sweep.json"):
        assert (out / name).stat().st_size > 0, name
    rows = read_rows(out / "results.csv")
    assert len(rows) == 2 * 3  # 2 trials (seeds 0, 1) x 3 held-out trials
    assert {r["env"] for r in rows} == {TRACK} and {r["variant"] for r in rows} == {"ppo"}
    # the same training and evaluation as agents.compare: every number of every row is equal
    want = by_key(compare_quick)
    got = by_key(rows)
    assert set(got) == set(want)
    for k, r in got.items():
        assert {c: r[c] for c in want[k]} == want[k], k
    data = json.loads((out / "results.json").read_text())
    assert data["failed"] == [] and data["summary"]["ppo"]["return"]["n_seeds"] == 2
    table = (out / "table.md").read_text()
    assert table.splitlines()[2].startswith("| controller | return | r² gape")
    assert "| ppo | " in table and "failed" not in table.split("\n\n")[1]
    assert "python -m agents.sweep" in (out / "command.txt").read_text()
    # each trial's policy is kept and reloads (agents.compare --load / agents.evaluate read it)
    from agents.compare import evaluate_one
    from agents.train import LoadedPolicy, trials_by_id

    pol = LoadedPolicy(out / "policies" / "ppo_s1")
    row, _ = evaluate_one("ppo", pol, trials_by_id(["L-2_t3"])[0], 1)
    assert repr(row["return"]) == got[("ppo", "L-2_t3", "1")]["return"]
    assert json.loads((out / "policies" / "ppo_s1" / "train.json").read_text())["model"] == \
        str((out / "policies" / "ppo_s1" / "model.zip").resolve())


def test_interrupted_sweep_resumes_where_it_stopped(tmp_path, compare_quick, no_ray_left):
    from ray import tune

    class InterruptAfterFirst(tune.Callback):
        """Ctrl+C (SIGINT to this process) as soon as one trial has finished."""

        def on_trial_complete(self, iteration, trials, trial, **info):
            os.kill(os.getpid(), signal.SIGINT)

    out = tmp_path / "sweep"
    # one CPU: the trials run one after the other, so the second is cut off (or never started)
    first = run_sweep(QUICK, out, num_cpus=1, callbacks=[InterruptAfterFirst()], verbose=False)
    assert first["status"] == "interrupted"
    assert len(first["trials"]) == 1 and not first["failed"]
    assert not (out / "results.csv").exists()  # nothing final until every trial has an outcome
    (done_folder, done_meta), = first["trials"].items()
    second = run_sweep(QUICK, out, num_cpus=2, verbose=False)
    assert second["status"] == "complete" and second["settings"]["resumed"] is True
    assert set(second["trials"]) == {"ppo_s0", "ppo_s1"}
    # the finished trial was kept from the first run, not trained again
    assert second["trials"][done_folder] == done_meta
    other = ({"ppo_s0", "ppo_s1"} - {done_folder}).pop()
    assert second["trials"][other]["started_utc"] > done_meta["started_utc"]
    # and the results are those of an uninterrupted run (= agents.compare)
    rows = read_rows(out / "results.csv")
    want = by_key(compare_quick)
    assert {k: r["return"] for k, r in by_key(rows).items()} == {k: r["return"] for k, r in want.items()}
    # a different sweep in the same folder is refused, not mixed in
    with pytest.raises(SweepError, match="different sweep"):
        run_sweep({"name": "quick", "seeds": [5], "variants": {"ppo": {"algo": "ppo"}}}, out, num_cpus=1)


def test_failed_trial_is_retried_then_reported_not_dropped(tmp_path, no_ray_left, capsys):
    sweep = {"name": "failing", "seeds": [0], "max_failures": 1, "eval_trials": ["L-1_t3"],
             "variants": {
                 "ok": {"algo": "ppo", "timesteps": 256, "eval_freq": 0,
                        "overrides": {"n_steps": 32, "batch_size": 64, "n_epochs": 1}},
                 # a two-entry initial action for a three-entry action space: fails in every attempt
                 "broken": {"algo": "ppo", "timesteps": 256, "eval_freq": 0,
                            "overrides": {"n_steps": 32, "batch_size": 64, "action_init": [0.0, -1.0]}}}}
    path = tmp_path / "failing.yml"
    import yaml

    path.write_text(yaml.safe_dump(sweep))
    out = tmp_path / "sweep"
    assert main([str(path), "--out", str(out), "--num-cpus", "2"]) == 1  # failures -> exit status 1
    data = json.loads((out / "results.json").read_text())
    (f,) = data["failed"]
    assert f["controller"] == "broken" and f["seed"] == 0
    assert f["attempts"] == 2  # the first try and max_failures = 1 retry
    assert "action_init" in f["error"] and "expected 3 entries" in f["error"]
    table = (out / "table.md").read_text()
    assert "failed trials" in table and "| broken | 0 | 2 |" in table
    assert "| broken | n/a |" in table  # the variant keeps its row in the table itself
    assert {r["controller"] for r in read_rows(out / "results.csv")} == {"ok"}
    assert data["summary"]["ok"]["return"]["n_seeds"] == 1
    assert "failed trials" in capsys.readouterr().out


def test_sweep_file_errors_name_the_field(tmp_path):
    ok = {"variants": {"ppo": {"algo": "ppo"}}}
    assert len(load_sweep(ok)["trials"]) == 1
    cases = [
        ({"variant": {}}, r"unknown key\(s\) \['variant'\]"),
        ({**ok, "env": "frogtongue/NoSuchTask-v0"}, r"env: unknown env id 'frogtongue/NoSuchTask-v0'"),
        ({**ok, "env": [TRACK, "nope-v0"]}, r"env\[1\]: unknown env id"),
        ({**ok, "plant": "L-9"}, r"plant: 'L-9' is neither a preset"),
        ({**ok, "seeds": [0, 0]}, r"seeds: repeated"),
        ({**ok, "max_failures": -1}, r"max_failures: an integer >= 0"),
        ({**ok, "eval_trials": ["L-9_t1"]}, r"eval_trials: unknown trial"),
        ({"variants": {"x": {"algo": "a2c"}}}, r"variants.x.algo: one of \['ppo', 'sac', 'tqc', 'crossq'\]"),
        ({"variants": {"x": {"algo": "ppo", "lr": 1}}}, r"variants.x: unknown key\(s\) \['lr'\]"),
        ({"variants": {"x": {"algo": "ppo", "overrides": {"learning_rat": 1e-3}}}},
         r"variants.x.overrides: unknown key\(s\) \['learning_rat'\]"),
        ({"variants": {"x": {"algo": "ppo", "timesteps": 0}}}, r"variants.x.timesteps"),
        ({"variants": {"x": {"algo": "ppo", "config": str(tmp_path / "none.yml")}}}, r"variants.x.config"),
        ({"variants": {}}, r"variants: a non-empty mapping"),
    ]
    for spec, msg in cases:
        with pytest.raises(SweepError, match=msg):
            load_sweep(spec)
    bad = tmp_path / "bad.yml"
    bad.write_text("variants: {ppo: {algo: ppo}}\nseed: [0]\n")
    with pytest.raises(SystemExit) as exc:
        main([str(bad), "--out", str(tmp_path / "o")])
    assert exc.value.code == 2
    assert not (tmp_path / "o").exists()  # refused before anything ran


def test_shipped_sweeps_resolve():
    quick = load_sweep(QUICK)
    assert [(t["variant"], t["seed"]) for t in quick["trials"]] == [("ppo", 0), ("ppo", 1)]
    bench = load_sweep(ROOT / "agents" / "configs" / "sweeps" / "benchmark.yml")
    assert len(bench["trials"]) == 4 * 2 * 5
    assert {t["plant"] for t in bench["trials"]} == {None, "L-2"}
    ablation = [t for t in bench["trials"] if t["variant"] == "ppo_no_action_init"][0]
    assert "callback" not in ablation["config_entry"]  # the ablation file, not ppo.yml, was read
    scaling = load_sweep(ROOT / "agents" / "configs" / "sweeps" / "scaling.yml")
    assert len(scaling["trials"]) == 4


def test_trial_on_a_prey_env_and_a_plant_axis_without_ray(tmp_path):
    """run_trial (what each Tune trial runs) on PreyStrike (fresh episodes) and on a preset plant."""
    import math

    from agents.sweep import run_trial
    from agents.train import PREY

    tiny = {"algo": "ppo", "timesteps": 128, "eval_freq": 0, "overrides": {"n_steps": 16, "batch_size": 64,
                                                                         "n_epochs": 1, "n_envs": 8}}
    sweep = load_sweep({"env": [PREY, TRACK], "plant": [None, "L-3"], "seeds": [3], "eval_episodes": 2,
                        "eval_trials": ["L-1_t3"], "variants": {"ppo": tiny}})
    assert [t["controller"] for t in sweep["trials"]] == [
        f"ppo {PREY} [default]", f"ppo {PREY} [L-3]", f"ppo {TRACK} [default]", f"ppo {TRACK} [L-3]"]
    prey = sweep["trials"][1]
    res = run_trial(prey, str(tmp_path / "prey"))
    assert [r["trial"] for r in res["rows"]] == ["episode_0", "episode_1"] and res["rollouts"] == {}
    for r in res["rows"]:
        assert r["env"] == PREY and r["plant"] == "L-3" and r["seed"] == 3
        assert r["success"] in (0.0, 1.0) and r["effort"] >= 0.0 and math.isnan(r["r2_gape"])
    saved = json.loads((tmp_path / "prey" / "train.json").read_text())
    assert saved["env_kwargs"] == {"max_excitation": [0.4, 0.1], "plant": "L-3"}  # the config's, plus the plant
    # the evaluation used that plant: the same policy on the default plant scores differently
    from agents.sweep import episode_rows
    from agents.train import LoadedPolicy

    pol = LoadedPolicy(tmp_path / "prey")
    assert episode_rows("x", pol, PREY, 3, 2)[0]["return"] == res["rows"][0]["return"]
    pol.env_kwargs.pop("plant")
    assert episode_rows("x", pol, PREY, 3, 2)[0]["return"] != res["rows"][0]["return"]
    track = sweep["trials"][3]
    res = run_trial(track, str(tmp_path / "track"))
    assert [r["trial"] for r in res["rows"]] == ["L-1_t3"] and set(res["rollouts"]) == {"L-1_t3"}
    assert res["rows"][0]["plant"] == "L-3" and math.isfinite(res["rows"][0]["r2_gape"])


def test_sweep_on_a_two_node_cluster_via_address(tmp_path, compare_quick, no_ray_left):
    """``--address``: a head and a worker node (one CPU each, on this host), as docs/scaling.md
    starts them with ``ray start``; the two trials run one per node and give the same rows."""
    from ray.cluster_utils import Cluster

    cluster = Cluster(initialize_head=True, head_node_args={"num_cpus": 1, "include_dashboard": False})
    try:
        cluster.add_node(num_cpus=1)
        cluster.wait_for_nodes()
        out = tmp_path / "sweep"
        assert main([str(QUICK), "--out", str(out), "--address", cluster.address]) == 0
    finally:
        cluster.shutdown()
    data = json.loads((out / "results.json").read_text())
    nodes = {m["node_id"] for m in data["settings"]["trials"].values()}
    assert len(nodes) == 2, data["settings"]["trials"]  # one trial per node
    want = by_key(compare_quick)
    assert {k: r["return"] for k, r in by_key(read_rows(out / "results.csv")).items()} == \
        {k: r["return"] for k, r in want.items()}
