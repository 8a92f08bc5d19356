"""The mouth plant's synthetic reference set (frogtongue.synth v2, data/trials, the default):
it regenerates byte for byte, every trial is a capture cycle (the tongue back inside before the
mouth shuts), and every consumer picks the right set (v2 for the mouth plant, v1 for the 2001
model)."""

import dataclasses
import re
import warnings
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

import frogtongue
from frogtongue import fit, synth
from frogtongue.cli import main
from frogtongue.trial import reference_folder

FILES = ("trial.toml", "kinematics.csv", "emg.csv")
DOC = Path(__file__).resolve().parents[1] / "docs" / "data.md"
REGENERATE = "if the change is intended, regenerate the set with `frogtongue synth --force` and update docs/data.md"


@pytest.fixture(scope="module")
def regenerated(tmp_path_factory):
    root = tmp_path_factory.mktemp("v2")
    made = synth.generate_set(root, seed=synth.DEFAULT_SEED)  # the default version: v2
    return root, made


@pytest.fixture(scope="module")
def shipped():
    return frogtongue.load_trials()


# --------------------------------------------------------------------------------------------
# the generator version and the files
# --------------------------------------------------------------------------------------------

def test_versions_name_their_plants_and_folders():
    assert synth.DEFAULT_VERSION == "v2" and synth.GENERATOR_V2 == "frogtongue.synth v2"
    assert synth.VERSIONS["v1"]["family"] == "mallett-2001" and synth.VERSIONS["v2"]["family"] == "litoria-caerulea"
    assert synth.INDIVIDUALS_V2 == {"L-1": ("L-1", 20.3), "L-2": ("L-2", 29.0), "L-3": ("L-3", 37.9)}
    assert all(preset.startswith("mallett-2001-") for preset, _ in synth.INDIVIDUALS.values())
    assert reference_folder().name == "trials" and reference_folder("litoria-caerulea") == reference_folder()
    assert reference_folder("mallett-2001").name == "trials-mallett-2001"
    with pytest.raises(frogtongue.InputError):
        reference_folder("no-such-family")
    # v2's parameters are v1's fields plus its own; v1's field set is untouched (its files depend on it)
    v1 = [f.name for f in dataclasses.fields(synth.SynthParams)]
    v2 = [f.name for f in dataclasses.fields(synth.SynthParamsV2)]
    assert v2[: len(v1)] == v1 and "time_mass_exponent" in v2 and "time_mass_exponent" not in v1
    assert synth.SynthParamsV2().VERSION == "v2" and synth.SynthParams().VERSION == "v1"
    with pytest.raises(frogtongue.InputError, match="version"):
        synth.synthesize_trial("L-1_t1", params=synth.SynthParams(), version="v2")


def test_regenerating_reproduces_the_committed_v2_set_byte_for_byte(regenerated):
    root, made = regenerated
    committed = reference_folder()
    assert sorted(p.name for p in committed.iterdir() if p.is_dir()) == sorted(synth.TRIAL_IDS)
    for tid in synth.TRIAL_IDS:
        assert sorted(p.name for p in (committed / tid).iterdir()) == sorted(FILES), tid
        for name in FILES:
            assert (root / tid / name).read_bytes() == (committed / tid / name).read_bytes(), \
                f"{tid}/{name} differs from a regeneration with seed {synth.DEFAULT_SEED}; {REGENERATE}"
    assert all(m.params == synth.SynthParamsV2() for m in made)


def test_v1_and_v2_differ_and_a_seed_changes_v2(regenerated, tmp_path):
    root, _ = regenerated
    v1 = reference_folder("mallett-2001")
    for tid in synth.TRIAL_IDS:
        assert (root / tid / "kinematics.csv").read_bytes() != (v1 / tid / "kinematics.csv").read_bytes()
    other = synth.synthesize_trial("L-2_t1", seed=7)
    assert other.trial.provenance["generator"] == synth.GENERATOR_V2
    assert not np.array_equal(other.clean["tongue_tip_mm"], next(
        m for m in regenerated[1] if m.trial.id == "L-2_t1").clean["tongue_tip_mm"])


def test_cli_synth_version_flag(tmp_path, capsys):
    assert main(["synth", "--out", str(tmp_path), "--force"]) == 0
    out = capsys.readouterr().out
    assert f"({synth.GENERATOR_V2}, plant family litoria-caerulea, seed {synth.DEFAULT_SEED})" in out
    assert "tip back inside at (ms)" in out
    for tid in synth.TRIAL_IDS:
        assert (tmp_path / tid / "kinematics.csv").read_bytes() == (reference_folder() / tid / "kinematics.csv").read_bytes()
    with pytest.raises(SystemExit):
        main(["synth", "--version", "v3", "--out", str(tmp_path)])


def test_v2_files_are_synthetic_and_documented(shipped):
    assert [t.id for t in shipped] == sorted(synth.TRIAL_IDS)
    masses = {"L-1": 20.3, "L-2": 29.0, "L-3": 37.9}
    for t in shipped:
        assert t.is_synthetic and t.provenance["generator"] == synth.GENERATOR_V2
        assert t.body_mass_g == masses[t.individual] and t.species == "Litoria caerulea"
        assert t.provenance["parameters"] == synth.SynthParamsV2().to_dict()
        notes = t.provenance["notes"]
        assert "SYNTHETIC" in notes and "not measured" in notes and "mouth plant" in notes
        assert "frogtongue synth --version v2 --force" in notes
        toml = (t.path / "trial.toml").read_text()
        assert toml.startswith("# SYNTHETIC trial made by frogtongue.synth v2")
        assert t.n_frames == 31 and t.emg_channels == ["gg", "hg", "dm", "ampl"]
        # the individual's time scale follows the presets' dynamic similarity, length ~ m^(1/3)
        ts = t.provenance["truth"]["individual"]["time_scale"]
        assert ts == pytest.approx((t.body_mass_g / 30.0) ** (1 / 3), rel=1e-12)


# --------------------------------------------------------------------------------------------
# calibration: a capture cycle, the tongue back in the mouth
# --------------------------------------------------------------------------------------------

def test_every_v2_trial_meets_the_mouth_windows(shipped):
    # The mouth targets of issue 10 / docs/data.md, written out: they must match synth.WINDOWS_V2.
    assert synth.WINDOWS_V2 == {
        "peak_gape_deg": (35.0, 60.0),
        "peak_gape_time_s": (0.040, 0.070),
        "max_gape_before_opening_deg": (-10.0, 2.0),
        "tongue_reach_mm": (5.0, 15.0),
        "shut_time_s": (0.100, 0.250),
        "max_gape_after_shut_deg": (-10.0, 4.0),
        "retraction_lead_s": (0.0, 0.250),
        "tip_outside_frames_after_shut": (0.0, 0.0),
        "max_tip_x_after_shut_mm": (-30.0, 0.0),
    }
    assert synth.SHUT_GAPE_DEG == 1.0
    for t in shipped:
        assert synth.trial_windows(t) is synth.WINDOWS_V2
        c = synth.trial_calibration(t)
        assert synth.meets_windows(c, synth.WINDOWS_V2) == [], (t.id, c)
        assert 35.0 <= c["peak_gape_deg"] <= 60.0 and 0.040 <= c["peak_gape_time_s"] <= 0.070, t.id
        assert 5.0 <= c["tongue_reach_mm"] <= 15.0, t.id                      # flipped out
        assert c["retracted_time_s"] < c["shut_time_s"], t.id                 # back before it shuts
        assert 0.100 <= c["shut_time_s"] <= 0.250, t.id                       # shut <= 1 deg ...
        assert c["tip_outside_frames_after_shut"] == 0, t.id                  # ... with the tongue inside
        assert t.provenance["truth"]["calibration_recorded"] == pytest.approx(c, rel=1e-9, abs=1e-12), t.id
        truth = t.provenance["truth"]["calibration_noise_free"]
        assert truth["max_penetration_mm"] <= 0.2, t.id                       # never deeper into bone
        # the last frame: the tip behind the jaw tip, between buccal floor and palate
        tip = t.tongue_tip_xy_m[-1] * 1e3
        jaw = np.nanmean(t.upper_jaw_tip_xy_m[:, 0]) * 1e3
        assert tip[0] < jaw - 5.0 and -2.0 < tip[1] < 3.0, (t.id, tip)


def test_the_v1_set_does_not_meet_the_mouth_windows():
    """The windows can fail: the 2001 model's trials end with the tongue out of the mouth."""
    for t in frogtongue.load_trials(family="mallett-2001"):
        c = synth.trial_calibration(t, mouth=True)
        missed = synth.meets_windows(c, synth.WINDOWS_V2)
        assert "tip_outside_frames_after_shut" in missed or "retraction_lead_s" in missed, (t.id, c)


def test_mouth_calibration_on_hand_made_frames():
    t = np.arange(0, 12) / 100.0
    gape = np.array([0, 10, 30, 40, 30, 20, 10, 5, 0.5, 0.2, 0.1, 0.0])
    # tip out to x = 30 mm (jaw 20 mm), back inside at frame 6, shut at frame 8
    x = np.array([10, 12, 20, 30, 28, 22, 15, 12, 11, 10, 10, 10], dtype=float)
    tip = np.stack([x, np.zeros_like(x)], axis=1)
    c = synth.mouth_calibration(t, gape, tip, 20.0, reach_time_s=0.03)
    assert c["shut_time_s"] == pytest.approx(0.08) and c["retracted_time_s"] == pytest.approx(0.06)
    assert c["retraction_lead_s"] == pytest.approx(0.02) and c["tip_outside_frames_after_shut"] == 0
    assert c["max_tip_x_after_shut_mm"] == pytest.approx(-9.0) and c["max_gape_after_shut_deg"] == pytest.approx(0.5)
    # the same strike with the tongue hanging under the closed jaw: behind the jaw tip, not inside
    under = tip.copy()
    under[6:, 1] = -8.0
    c = synth.mouth_calibration(t, gape, under, 20.0, reach_time_s=0.03)
    assert np.isnan(c["retracted_time_s"]) and c["tip_outside_frames_after_shut"] == 4
    assert "tip_outside_frames_after_shut" in synth.meets_windows({**c, **synth.calibration(t, gape, under, 20.0)},
                                                                 synth.WINDOWS_V2)


def test_the_prey_rides_the_tongue_into_the_mouth(shipped):
    for t in shipped:
        contact = t.provenance["truth"]["prey_contact_frame"]
        prey, tip = t.prey_xy_m, t.tongue_tip_xy_m
        seen = np.flatnonzero(np.isfinite(prey).all(axis=1))
        assert seen.min() == 0 and seen.max() > contact, t.id                # digitized after contact
        after = seen[seen > contact]
        assert np.all(np.diff(after) == 1), t.id                             # until it vanishes inside
        assert np.max(np.abs(prey[after] - tip[after])) < 1.2e-3, t.id       # on the tip (2 noisy points)
        hidden = np.arange(after.max() + 1, t.n_frames)
        assert hidden.size and np.all(np.isnan(prey[hidden])), t.id


def test_docs_show_the_v2_table_and_every_parameter(shipped):
    doc = DOC.read_text(encoding="utf-8")
    assert synth.calibration_table(shipped) in doc, f"docs/data.md's v2 trial table is stale; {REGENERATE}"
    assert synth.calibration_table(frogtongue.load_trials(family="mallett-2001")) in doc
    assert "frogtongue synth --version v1 --force" in doc and "frogtongue.synth v2" in doc
    missing = [f.name for f in dataclasses.fields(synth.SynthParamsV2) if not re.search(rf"`{f.name}`", doc)]
    assert not missing, f"docs/data.md does not describe: {missing}"


# --------------------------------------------------------------------------------------------
# every consumer picks the right set
# --------------------------------------------------------------------------------------------

def test_loaders_pick_the_set_of_the_family():
    assert {t.provenance["generator"] for t in frogtongue.load_trials()} == {synth.GENERATOR_V2}
    assert {t.provenance["generator"] for t in frogtongue.load_trials(family="litoria-caerulea")} == {synth.GENERATOR_V2}
    assert {t.provenance["generator"] for t in frogtongue.load_trials(family="mallett-2001")} == {synth.GENERATOR}
    with pytest.raises(frogtongue.InputError):
        frogtongue.load_trials(reference_folder(), family="mallett-2001")


def test_fit_fits_each_set_with_the_plant_that_made_it():
    v2 = frogtongue.load_trials()[0]
    v1 = frogtongue.load_trials(family="mallett-2001")[0]
    assert fit.trial_family(v2) == "litoria-caerulea" and fit.plant_for_trial(v2).name == v2.individual
    assert fit.trial_family(v1) == "mallett-2001" and fit.plant_for_trial(v1).name == f"mallett-2001-{v1.individual}"
    assert fit.plant_for_trial(v2, "mallett-2001").name == f"mallett-2001-{v2.individual}"


def test_envs_default_to_their_family_set():
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DeprecationWarning)
        v0 = gym.make("frogtongue/TongueTrack-v0").unwrapped
    v1 = gym.make("frogtongue/TongueTrack-v1").unwrapped
    assert {t.provenance["generator"] for t in v0._setup.trials} == {synth.GENERATOR}
    assert {t.provenance["generator"] for t in v1._setup.trials} == {synth.GENERATOR_V2}
    v1.reset(seed=0, options={"trial": "L-2_t1"})
    assert v1.plant.name == "L-2"


def test_agents_use_the_set_of_the_plant_they_track():
    from agents.train import TRACK, TRACK_V0, trials_by_id

    assert TRACK == "frogtongue/TongueTrack-v1"
    assert {t.provenance["generator"] for t in trials_by_id(["L-1_t1", "L-3_t3"])} == {synth.GENERATOR_V2}
    assert {t.provenance["generator"] for t in trials_by_id(["L-1_t1", "L-3_t3"], TRACK_V0)} == {synth.GENERATOR}


def test_cli_trials_list_and_show_pick_the_family(tmp_path, capsys):
    assert main(["trials", "list"]) == 0
    out = capsys.readouterr().out
    assert "frogtongue.synth v2" in out and "frogtongue.synth v1" not in out
    assert main(["trials", "list", "--family", "mallett-2001"]) == 0
    out = capsys.readouterr().out
    assert "frogtongue.synth v1" in out and "frogtongue.synth v2" not in out
    assert main(["trials", "show", "L-1_t1", "--family", "mallett-2001", "--out", str(tmp_path)]) == 0
    assert "frogtongue.synth v1" in capsys.readouterr().out
    assert main(["trials", "list", "--family", "mallett-2001", "--folder", str(reference_folder())]) == 2


def test_cli_fit_and_animate_pick_the_family(tmp_path, capsys, monkeypatch):
    for args, plant in ((["--family", "mallett-2001"], "mallett-2001-L-2"), ([], "L-2")):
        out = tmp_path / plant
        assert main(["fit", "L-2_t1", *args, "--population", "4", "--generations", "1", "--quiet",
                     "--out", str(out)]) == 0
        assert f"(plant {plant}, seed 0)" in capsys.readouterr().out
    # animating a fit finds its trial in the set of the family that made it
    import frogtongue.animate as anim

    seen = []
    monkeypatch.setattr(anim, "animate", lambda result, path, trial=None, **kw: seen.append(trial) or {})
    monkeypatch.setattr(anim, "describe", lambda info: "ok")
    for plant, gen in (("mallett-2001-L-2", synth.GENERATOR), ("L-2", synth.GENERATOR_V2)):
        assert main(["animate", "--fit", str(tmp_path / plant / "fit.json"), "--out", str(tmp_path / "a.gif")]) == 0
        assert seen[-1].id == "L-2_t1" and seen[-1].provenance["generator"] == gen
