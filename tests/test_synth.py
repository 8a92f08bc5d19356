"""The synthetic reference set of the 2001 model (frogtongue.synth v1, data/trials-mallett-2001,
docs/data.md): determinism, the shipped files, their format, the calibration windows, the noise
levels and the CLI. The mouth plant's set (v2, data/trials, the default) is tests/test_synth_v2.py."""

import dataclasses
import re
from pathlib import Path

import numpy as np
import pytest

import frogtongue
from frogtongue import synth
from frogtongue.cli import main
from frogtongue.trial import reference_folder

FILES = ("trial.toml", "kinematics.csv", "emg.csv")
KIN_HEADER = ("time_s,gape_deg,jaw_tip_x_mm,jaw_tip_y_mm,tongue_tip_x_mm,tongue_tip_y_mm,"
              "upper_jaw_tip_x_mm,upper_jaw_tip_y_mm,prey_x_mm,prey_y_mm")
EMG_HEADER = "time_s,gg_v,hg_v,dm_v,ampl_v"
OTHER_SEED = 7
REGENERATE = ("if the change is intended, regenerate the set with `frogtongue synth --version v1 --force` and update "
              "docs/data.md")
V1 = "mallett-2001"


def _files(root: Path) -> dict:
    return {f"{tid}/{name}": (root / tid / name).read_bytes() for tid in synth.TRIAL_IDS for name in FILES}


@pytest.fixture(scope="module")
def regenerated(tmp_path_factory):
    """The shipped seed regenerated into a temporary folder (with the trials it returns)."""
    root = tmp_path_factory.mktemp("shipped-seed")
    made = synth.generate_set(root, seed=synth.DEFAULT_SEED, version="v1")
    return root, made


@pytest.fixture(scope="module")
def other_seed_twice(tmp_path_factory):
    """Another seed, generated twice: once through the CLI, once through the API."""
    a, b = tmp_path_factory.mktemp("seed-a"), tmp_path_factory.mktemp("seed-b")
    assert main(["synth", "--version", "v1", "--out", str(a), "--seed", str(OTHER_SEED)]) == 0
    synth.generate_set(b, seed=OTHER_SEED, params=synth.SynthParams())
    return a, b


@pytest.fixture(scope="module")
def shipped():
    return frogtongue.load_trials(family=V1)


# --------------------------------------------------------------------------------------------
# determinism and the committed files
# --------------------------------------------------------------------------------------------

def test_same_seed_gives_byte_identical_files(other_seed_twice):
    a, b = other_seed_twice
    fa, fb = _files(a), _files(b)
    assert list(fa) == list(fb) and all(fa[k] == fb[k] for k in fa)


def test_a_different_seed_gives_different_data(other_seed_twice, regenerated):
    a, _ = other_seed_twice
    fa, fs = _files(a), _files(regenerated[0])
    for tid in synth.TRIAL_IDS:
        for name in FILES:
            assert fa[f"{tid}/{name}"] != fs[f"{tid}/{name}"], f"{tid}/{name} does not depend on the seed"
    assert f"seed = {OTHER_SEED}\n".encode() in fa["L-1_t1/trial.toml"]


def test_regenerating_reproduces_the_committed_set_byte_for_byte(regenerated):
    root, _ = regenerated
    committed = reference_folder(V1)
    assert committed.name == "trials-mallett-2001"
    assert sorted(p.name for p in committed.iterdir() if p.is_dir()) == sorted(synth.TRIAL_IDS)
    for tid in synth.TRIAL_IDS:
        assert sorted(p.name for p in (committed / tid).iterdir()) == sorted(FILES), tid
        for name in FILES:
            assert (root / tid / name).read_bytes() == (committed / tid / name).read_bytes(), \
                f"{tid}/{name} differs from a regeneration with seed {synth.DEFAULT_SEED}; {REGENERATE}"


def test_the_writer_refuses_to_overwrite_without_force(other_seed_twice, capsys):
    a, _ = other_seed_twice
    before = _files(a)
    assert main(["synth", "--version", "v1", "--out", str(a), "--seed", "1"]) == 2
    assert "already holds a trial" in capsys.readouterr().err
    assert _files(a) == before
    with pytest.raises(FileExistsError):
        synth.generate_set(a, seed=1, version="v1")


def test_cli_prints_the_calibration_table(tmp_path, capsys, regenerated):
    # --force over an existing copy of the shipped seed: same bytes, and the table is printed.
    root, _ = regenerated
    before = _files(root)
    assert main(["synth", "--version", "v1", "--out", str(root), "--force"]) == 0
    out = capsys.readouterr().out
    assert f"wrote 9 synthetic trials ({synth.GENERATOR}, plant family {V1}, seed {synth.DEFAULT_SEED})" in out
    assert synth.calibration_table(frogtongue.load_trials(root)) in out
    assert _files(root) == before


def test_the_set_is_small():
    total = sum(p.stat().st_size for p in reference_folder(V1).rglob("*") if p.is_file())
    assert total < 15e6, f"the shipped set is {total / 1e6:.1f} MB"


# --------------------------------------------------------------------------------------------
# the shipped set: format and provenance
# --------------------------------------------------------------------------------------------

def test_shipped_set_loads_and_validates(shipped):
    assert [t.id for t in shipped] == sorted(synth.TRIAL_IDS) and len(shipped) == 9
    by_ind: dict = {}
    for t in shipped:
        by_ind.setdefault(t.individual, []).append(t.id)
    assert by_ind == {ind: [f"{ind}_t{k}" for k in (1, 2, 3)] for ind in ("L-1", "L-2", "L-3")}
    masses = {"L-1": 20.3, "L-2": 29.0, "L-3": 37.9}
    for t in shipped:
        assert t.species == "Litoria caerulea" and t.body_mass_g == masses[t.individual]
        assert t.is_synthetic and t.provenance["generator"] == synth.GENERATOR == "frogtongue.synth v1"
        assert t.provenance["seed"] == synth.DEFAULT_SEED
        assert "synthetic" in t.provenance["notes"].lower() and "not measured" in t.provenance["notes"]
        assert t.provenance["parameters"] == synth.SynthParams().to_dict() == synth.default_params("v1").to_dict()
        assert synth.trial_windows(t) is synth.WINDOWS
        # 120 Hz kinematics from -25 ms to 225 ms, with a frame at t = 0
        assert t.frame_rate_hz == 120.0 and t.n_frames == 31
        assert np.allclose(np.diff(t.time_s), 1 / 120, rtol=1e-3)
        assert t.time_s[0] == pytest.approx(-0.025) and t.duration_s == pytest.approx(0.25)
        assert np.any(t.time_s == 0.0)
        assert t.upper_jaw_tip_xy_m is not None and t.prey_xy_m is not None
        # raw EMG, 4 channels at 10 kHz
        assert t.emg_kind == "raw" and t.emg_channels == ["gg", "hg", "dm", "ampl"]
        assert t.emg_rate_hz == 10_000.0 and t.emg_time_s.size == 3500
        assert np.allclose(np.diff(t.emg_time_s), 1e-4, rtol=1e-6)
        assert t.emg_time_s[0] == pytest.approx(-0.1)


def test_files_use_the_exact_design_column_names(shipped):
    for t in shipped:
        kin = (t.path / "kinematics.csv").read_text().splitlines()
        emg = (t.path / "emg.csv").read_text().splitlines()
        assert kin[0] == KIN_HEADER and emg[0] == EMG_HEADER
        toml = (t.path / "trial.toml").read_text()
        assert toml.startswith("# SYNTHETIC") and 'kind = "synthetic"' in toml


def test_gaps_dropped_frames_and_the_prey(shipped):
    p = synth.SynthParams()
    for t in shipped:
        dropped = p.dropped_frames.get(t.id, [])
        for name in ("gape_rad", "jaw_tip_xy_m", "tongue_tip_xy_m", "upper_jaw_tip_xy_m"):
            v = getattr(t, name)
            missing = np.flatnonzero(np.isnan(v) if v.ndim == 1 else np.isnan(v).any(axis=1))
            assert missing.tolist() == list(dropped), (t.id, name)
        # the prey sits still until the tongue reaches it, then is not digitized any more
        contact = t.provenance["truth"]["prey_contact_frame"]
        prey = t.prey_xy_m
        seen = np.flatnonzero(np.isfinite(prey).all(axis=1))
        assert seen.max() == contact and set(range(contact + 1)) - set(seen) == set(dropped) & set(range(contact + 1))
        assert np.nanstd(prey[: contact + 1], axis=0).max() < 0.4e-3
        reach = np.nanmax(t.tongue_tip_xy_m[: contact + 1, 0])
        assert abs(np.nanmean(prey[:, 0]) - reach) < 1e-3
    assert {tid for tid in synth.TRIAL_IDS if p.dropped_frames.get(tid)} == {"L-1_t2", "L-3_t3"}


# --------------------------------------------------------------------------------------------
# calibration: every trial is a frog-like strike
# --------------------------------------------------------------------------------------------

def test_every_shipped_trial_meets_the_calibration_windows(shipped):
    # The windows of docs/data.md, written out: they must match synth.WINDOWS.
    assert synth.WINDOWS == {
        "peak_gape_deg": (35.0, 60.0),
        "peak_gape_time_s": (0.040, 0.070),
        "closed_time_s": (0.100, 0.200),
        "max_gape_after_closed_deg": (-10.0, 4.0),
        "max_gape_before_opening_deg": (-10.0, 2.0),
        "tongue_reach_mm": (5.0, 16.0),
    }
    assert synth.CLOSED_GAPE_DEG == 2.0
    for t in shipped:
        c = synth.trial_calibration(t)
        assert synth.meets_windows(c) == [], (t.id, c)
        assert 35.0 <= c["peak_gape_deg"] <= 60.0, t.id
        assert 0.040 <= c["peak_gape_time_s"] <= 0.070, t.id
        assert 0.100 <= c["closed_time_s"] <= 0.200, t.id          # mouth shut again ...
        assert c["max_gape_after_closed_deg"] <= 4.0, t.id          # ... and it stays shut
        assert c["max_gape_before_opening_deg"] <= 2.0, t.id        # time 0 = start of opening
        assert 5.0 <= c["tongue_reach_mm"] <= 16.0, t.id            # the tongue flipped out
        assert c["max_tongue_y_behind_snout_mm"] < 2.5, t.id        # never through the skull
        assert c["min_tongue_y_under_jaw_mm"] > -2.5, t.id          # nor through the mandible
        assert c["max_tongue_y_mm"] < 3.5, t.id                     # nor up in front of the face
        # the recorded numbers in the provenance are these
        assert t.provenance["truth"]["calibration_recorded"] == pytest.approx(c, rel=1e-9, abs=1e-12), t.id


def test_docs_table_is_the_calibration_table_of_the_shipped_set(shipped):
    doc = (Path(__file__).resolve().parents[1] / "docs" / "data.md").read_text(encoding="utf-8")
    assert synth.calibration_table(shipped) in doc, f"docs/data.md's trial table is stale; {REGENERATE}"
    assert "frogtongue synth --force" in doc


def test_drives_are_smooth_jittered_and_tongue_muscles_as_designed(shipped):
    p = synth.SynthParams()
    drives = [t.provenance["truth"]["drive"] for t in shipped]
    for d in drives:
        assert d["dm"]["onset_s"] == 0.0 and d["dm"]["rise_s"] > 0.005 and d["dm"]["fall_s"] > 0.005
        assert d["ampl"]["rise_s"] > 0.01 and d["ampl"]["sag"] == p.ampl_sag
        assert d["ampl"]["onset_s"] + d["ampl"]["rise_s"] + d["ampl"]["plateau_s"] > 0.25  # held to the end
        assert d["gg"]["onset_s"] < 0 and d["gg"]["level"] <= 0.7           # GG early, low
        assert d["hg"]["onset_s"] > 0.05 and d["hg"]["level"] <= 0.05       # HG late, weak
    # recruitment varies from trial to trial, individuals differ, and an individual's trials share it
    for key in ("dm", "ampl", "gg", "hg"):
        first = [d[key]["level" if key in ("gg", "hg") else "torque_n_m"] for d in drives]
        assert len(set(first)) == 9, key
    for ind in ("L-1", "L-2", "L-3"):
        shared = [t.provenance["truth"]["individual"] for t in shipped if t.individual == ind]
        assert shared[0] == shared[1] == shared[2]
        factors = shared[0]["segment_mass_factor"].values()
        assert all(abs(f - 1) <= 2 * p.segment_mass_cv + 1e-12 for f in factors) and any(f != 1 for f in factors)


def test_burst_is_a_smooth_compact_pulse():
    t = np.arange(-0.01, 0.1, 1e-5)
    y = synth.burst(t, 0.01, 0.008, 0.02, 0.015, sag=0.2)
    assert y.max() == pytest.approx(1.0, abs=1e-6) and y.min() == 0.0
    assert np.all(y[t < 0.01] == 0) and np.all(y[t >= 0.053] == 0)
    assert np.max(np.abs(np.diff(y))) < 1e-5 * np.pi / (2 * 0.008) * 1.01   # continuous, bounded slope
    assert y[np.searchsorted(t, 0.038 - 1e-7)] == pytest.approx(0.8, abs=1e-3)  # plateau sagged to 0.8
    # not rectangular: a third of the burst's span is ramps
    assert np.mean((y > 0.05) & (y < 0.75)) > 0.05


# --------------------------------------------------------------------------------------------
# noise levels
# --------------------------------------------------------------------------------------------

def test_digitizing_noise_is_as_documented(shipped):
    p = synth.SynthParams()
    quiet = dataclasses.replace(p, digitizing_noise_mm=0.0)
    res: dict = {"jaw_tip_xy_m": [], "tongue_tip_xy_m": [], "upper_jaw_tip_xy_m": [], "gape_rad": []}
    for t in shipped:
        clean = synth.synthesize_trial(t.id, synth.DEFAULT_SEED, quiet)
        assert clean.truth["drive"] == t.provenance["truth"]["drive"]   # the same strike, noise-free
        assert clean.trial.provenance["parameters"]["digitizing_noise_mm"] == 0.0
        for name in res:
            res[name].append(getattr(t, name) - getattr(clean.trial, name))
    for name in ("jaw_tip_xy_m", "tongue_tip_xy_m", "upper_jaw_tip_xy_m"):
        r = np.concatenate(res[name]) * 1e3                          # mm
        r = r[np.isfinite(r).all(axis=1)]
        assert r.shape[0] >= 9 * 31 - 3
        rms = np.sqrt(np.mean(r ** 2, axis=0))
        assert np.all((0.135 < rms) & (rms < 0.165)), (name, rms)     # 0.15 mm per coordinate
        assert np.all(np.abs(r.mean(axis=0)) < 0.03), name
    g = np.degrees(np.concatenate(res["gape_rad"]))
    g = g[np.isfinite(g)]
    # gape from the noisy points: sd ≈ sqrt(2) · 0.15 mm / jaw length = 0.66° (L-1, 18.4 mm) to
    # 0.54° (L-3, 22.7 mm), plus the 0.01° rounding
    assert 0.5 < np.sqrt(np.mean(g ** 2)) < 0.7


def test_emg_noise_quantization_and_bursts(shipped):
    p = synth.SynthParams()
    lsb = 2 * p.adc_range_v / 2 ** p.adc_bits
    assert lsb == 0.0025
    for t in shipped:
        base = t.emg_time_s < -0.05                                   # the quiet first 50 ms
        for m, v in t.emg.items():
            counts = v / lsb
            assert np.all(np.abs(counts - np.rint(counts)) < 1e-6), m   # 12-bit A/D, 2.5 mV steps
            assert np.abs(counts).max() < 2048, m                       # no clipping
            rms0 = np.sqrt(np.mean(v[base] ** 2))
            # amplifier noise 10 mV, hum 4 mV amplitude, quantization: ≈ 10.4 mV RMS
            assert 0.008 < rms0 < 0.013, (t.id, m, rms0)
        dm_burst = (t.emg_time_s > -0.005) & (t.emg_time_s < 0.02)
        hg_burst = (t.emg_time_s > 0.09) & (t.emg_time_s < 0.13)
        ampl_hold = (t.emg_time_s > 0.1) & (t.emg_time_s < 0.25)
        for m, w in (("dm", dm_burst), ("hg", hg_burst), ("ampl", ampl_hold)):
            assert np.sqrt(np.mean(t.emg[m][w] ** 2)) > 8 * np.sqrt(np.mean(t.emg[m][base] ** 2)), (t.id, m)
        # dm is silent while the mouth is held shut, gg after the opening
        late = t.emg_time_s > 0.1
        for m in ("dm", "gg"):
            assert np.sqrt(np.mean(t.emg[m][late] ** 2)) < 0.015, (t.id, m)


def test_docs_state_the_generator_parameters():
    doc = (Path(__file__).resolve().parents[1] / "docs" / "data.md").read_text(encoding="utf-8")
    missing = [f.name for f in dataclasses.fields(synth.SynthParamsV2) if not re.search(rf"`{f.name}`", doc)]
    assert not missing, f"docs/data.md does not describe: {missing}"
