"""The plant with a mouth: capture-cycle calibration targets, no tongue point in bone (checked
with an independent geometric test), v1 envs on it, and the 2001 model kept bit for bit."""

import functools
import hashlib
import warnings

import gymnasium as gym
import numpy as np
import pytest

import frogtongue
from frogtongue import Plant

# Digests of the 2001 model's default strikes and of seeded random-action -v0 episodes, taken
# from the build before the mouth existed (commit f7b5175): they must never change.
GOLDEN = {
    "mallett-2001": "585641bff4eeae4afb2ef7768e7dad56",
    "mallett-2001-L-1": "90a16eaf4a49af2a5a886ff98283c664",
    "mallett-2001-L-2": "7274ceb8cd46e248762b7d890de729d8",
    "mallett-2001-L-3": "7a6e9e74883167a1341439e9298e1294",
    "frogtongue/TongueTrack-v0": "86e735e9cca36f64f17a6f2dc51e872a",
    "frogtongue/PreyStrike-v0": "74a3577370f0a0e7c32e3555bdd398ea",
}
#: The presets held to the mouth issue's capture-cycle calibration targets (litoria's timing).
MOUTH_PRESETS = ["litoria-caerulea", "L-1", "L-2", "L-3", "litoria-caerulea-soft"]
#: ... and the presets whose tongue runs out and back without hanging more than 60 degrees below
#: the jaw tip, held to the path and bone tests: rana-pipiens too (its own targets,
#: rust/frogtongue/tests/species.rs and docs/model.md §8).
CYCLE_PRESETS = MOUTH_PRESETS + ["rana-pipiens"]
#: Every preset whose default strike brings the tongue back into the shut mouth, held to the bone
#: test: bufo-marinus too, whose flung tongue hangs down to about 65 degrees below the jaw tip in
#: front of the lower jaw (docs/model.md §8; tests/test_species.py holds its path).
BONE_PRESETS = CYCLE_PRESETS + ["bufo-marinus"]
#: How long a default strike is simulated (s): 300 ms, or 250 ms x r for the 150 g toad (r the
#: time factor of dynamic similarity, docs/model.md §8).
STRIKE_S = {"bufo-marinus": 0.25 * 5 ** (1 / 3)}


def digest(*arrays) -> str:
    h = hashlib.sha256()
    for a in arrays:
        h.update(np.ascontiguousarray(a, dtype=np.float64).tobytes())
    return h.hexdigest()[:32]


@pytest.mark.parametrize("name", [k for k in GOLDEN if not k.startswith("frogtongue/")])
def test_the_2001_model_presets_are_unchanged_bit_for_bit(name):
    r = Plant.preset(name).simulate(0.25)
    assert digest(r.q, r.u, r.activation, r.muscle_force_n) == GOLDEN[name]


@pytest.mark.parametrize("env_id", ["frogtongue/TongueTrack-v0", "frogtongue/PreyStrike-v0"])
def test_v0_envs_are_unchanged_bit_for_bit(env_id):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DeprecationWarning)
        env = gym.make(env_id)
    obs, _ = env.reset(seed=3)
    rng = np.random.default_rng(7)
    o, r = [obs], []
    for _ in range(150):
        obs, rew, term, trunc, _ = env.step(rng.uniform(-1, 1, 3).astype(np.float32))
        o.append(obs)
        r.append(rew)
        if term or trunc:
            break
    assert digest(np.array(o), np.array(r)) == GOLDEN[env_id]


def _polygons(plant, result, i):
    """World-frame bone outlines at sample i (independent of the core's contact code)."""
    d = plant.to_dict()
    seg = {s["name"]: k for k, s in enumerate(d["segment"])}
    out = []
    for b in d["bone"]:
        pts = np.asarray(b["outline_m"], dtype=float)
        if b["body"] != "ground":
            k = seg[b["body"]]
            th = result.theta_rad[i, k]
            c, s = np.cos(th), np.sin(th)
            pts = result.joint_xy_m[i, k] + pts @ np.array([[c, s], [-s, c]])
        out.append(pts)
    return out


def _signed_distance(poly, p):
    """Distance from p to the polygon's boundary, negative inside (even-odd rule)."""
    a, b = poly, np.roll(poly, -1, axis=0)
    e = b - a
    t = np.clip(np.einsum("ij,ij->i", p - a, e) / np.einsum("ij,ij->i", e, e), 0.0, 1.0)
    dist = np.min(np.hypot(*(p - (a + e * t[:, None])).T))
    crosses = ((a[:, 1] > p[1]) != (b[:, 1] > p[1])) & (
        p[0] < a[:, 0] + (p[1] - a[:, 1]) * e[:, 0] / np.where(e[:, 1] == 0, np.inf, e[:, 1]))
    return -dist if np.count_nonzero(crosses) % 2 else dist


def deepest_penetration_m(plant, result, step_m=1e-4):
    d = plant.to_dict()
    names = [s["name"] for s in d["segment"]]
    radii = [s.get("capsule_radius_m", (s.get("shape") or {}).get("radius_m")) for s in d["segment"]]
    body_of = {b["name"]: (0 if b["body"] == "ground" else names.index(b["body"]) + 1) for b in d["bone"]}
    # A soft segment thins as it stretches (constant volume: r = r0 * sqrt(rest / length),
    # docs/model.md §8); its rest length is its length_m, and soft_length_m lists the soft
    # segments in chain order.
    soft = [k for k, s in enumerate(d["segment"]) if s.get("axial")]
    worst = 0.0
    for i in range(result.n_samples):
        polys = _polygons(plant, result, i)
        thin = {k: np.sqrt(d["segment"][k]["length_m"] / result.soft_length_m[i, j]) for j, k in enumerate(soft)}
        for bone, poly in zip(d["bone"], polys):
            for k, r in enumerate(radii):
                # A capsule is tested against bones of bodies proximal to its parent (not the one
                # it is hinged to): the tongue's attachment at the symphysis is not a contact.
                if r is None or k <= body_of[bone["name"]]:
                    continue
                r = r * thin.get(k, 1.0)
                a, b = result.joint_xy_m[i, k], result.joint_xy_m[i, k + 1]
                for s in np.linspace(0.0, 1.0, int(np.ceil(np.hypot(*(b - a)) / step_m)) + 1):
                    worst = max(worst, r - _signed_distance(poly, a + (b - a) * s))
    return worst


@functools.lru_cache(maxsize=None)
def _default_strike(name):
    plant = Plant.preset(name)
    return name, plant, plant.simulate(STRIKE_S.get(name, 0.30), output_rate_hz=500.0)


@pytest.fixture(params=MOUTH_PRESETS)
def mouth_cycle(request):
    return _default_strike(request.param)


@pytest.fixture(params=CYCLE_PRESETS)
def cycle(request):
    return _default_strike(request.param)


@pytest.fixture(params=BONE_PRESETS)
def bone_cycle(request):
    return _default_strike(request.param)


def test_default_strike_is_a_whole_capture_cycle(mouth_cycle):
    name, plant, r = mouth_cycle
    jaw_len = plant.segments[0]["length_m"]
    g = r.gape_deg
    i_peak = int(np.argmax(g))
    assert 35.0 <= g[i_peak] <= 60.0 and 0.040 <= r.time_s[i_peak] <= 0.070, (name, g[i_peak], r.time_s[i_peak])
    reach_mm = (r.tongue_tip_xy_m[:, 0].max() - jaw_len) * 1e3
    assert 5.0 <= reach_mm <= 15.0, (name, reach_mm)
    after = np.arange(r.n_samples) > i_peak
    shut = np.flatnonzero(after & (g <= 1.0))
    assert shut.size, f"{name}: the mouth never shuts"
    i_shut = shut[0]
    assert 0.100 <= r.time_s[i_shut] <= 0.250, (name, r.time_s[i_shut])
    back = np.flatnonzero(after & (r.tongue_tip_xy_m[:, 0] < r.jaw_tip_xy_m[:, 0]))
    assert back.size and back[0] < i_shut, f"{name}: the tip is not back behind the jaw tip before the mouth shuts"
    # Inside when it shuts: every tongue point behind the resting jaw tip, between floor and palate.
    assert np.all(r.joint_xy_m[i_shut, 2:, 0] < jaw_len + 1e-4), (name, r.joint_xy_m[i_shut])
    assert np.all(np.abs(r.joint_xy_m[i_shut, 2:, 1]) < 3e-3), (name, r.joint_xy_m[i_shut])


def tongue_path(plant, r, apart_m=5e-3):
    """``(steepest_deg, excursions)`` of a strike: the steepest the tongue tip hangs below the jaw
    tip (degrees below the head's x axis of the line jaw tip -> tongue tip; 180 is straight back)
    from the tip's first pass over the symphysis to the mouth's first shutting after its peak
    gape, over the samples where the two are more than ``apart_m`` apart; and how many times the
    tip goes out past 30 % of its peak protraction (back in: below 15 %)."""
    jaw_len = plant.segments[0]["length_m"]
    tip, th = r.tongue_tip_xy_m, r.theta_rad[:, 0]
    along = tip[:, 0] * np.cos(th) + tip[:, 1] * np.sin(th)
    i_pass = int(np.argmax(along > jaw_len))
    i_peak = int(np.argmax(r.gape_deg))
    shut = np.flatnonzero((np.arange(r.n_samples) > i_peak) & (r.gape_deg <= 1.0))
    i_shut = int(shut[0]) if shut.size else r.n_samples
    d = (tip - r.jaw_tip_xy_m)[i_pass:i_shut]
    far = np.hypot(d[:, 0], d[:, 1]) > apart_m
    steepest = float(np.degrees(np.arctan2(-d[far, 1], d[far, 0])).max())
    protraction = tip[:, 0] - jaw_len
    limit, out, excursions = 0.3 * protraction.max(), False, 0
    for p in protraction:
        if not out and p > limit:
            out, excursions = True, excursions + 1
        elif out and p < 0.5 * limit:
            out = False
    return steepest, excursions


def test_the_tongue_tip_runs_out_and_back_without_whipping_under_the_head(cycle):
    # Nishikawa & Gans (1996): relative to the head the tip runs straight from the mouth to the
    # prey. Once over the symphysis it never hangs more than 60 degrees below the jaw tip (the
    # mouth presets keep it above: rana-pipiens's flung tongue about 0 degrees, the pulled
    # tongues about -30), and it goes out once.
    name, plant, r = cycle
    steepest, excursions = tongue_path(plant, r)
    assert steepest <= 60.0 and excursions == 1, (name, steepest, excursions)


def test_no_tongue_point_enters_bone_in_the_default_strikes(bone_cycle):
    name, plant, r = bone_cycle
    sub = r.n_samples // 150 or 1
    # Independent geometry (numpy, every 0.1 mm along each capsule, every 2nd sample) ...
    thin = type("R", (), {"n_samples": len(range(0, r.n_samples, sub)), "joint_xy_m": r.joint_xy_m[::sub],
                          "theta_rad": r.theta_rad[::sub],
                          "soft_length_m": r.soft_length_m[::sub] if plant.n_soft else None})
    assert deepest_penetration_m(plant, thin) < 2e-4, name
    # ... and the contact model's own depth at every sample.
    assert r.contact_depth_m.max() < 2e-4, name
    assert r.contact_force_n.max() > 0.0, f"{name}: the tongue should touch bone somewhere in a capture"


def test_contact_outputs_are_named_and_shaped(plant):
    r = plant.simulate(0.05)
    n = r.n_samples
    assert r.contact_force_n.shape == (n, 2) and r.contact_depth_m.shape == (n, 2)
    assert r.contact_generalized_force_n_m.shape == (n, 4) and r.hyoid_offset_m.shape == (n, 2)
    assert np.all(r.contact_force_n >= 0.0) and np.all(r.contact_depth_m >= 0.0)


@pytest.mark.parametrize("env_id", ["frogtongue/TongueTrack-v1", "frogtongue/PreyStrike-v1"])
def test_v1_envs_run_on_the_mouth_plant(env_id):
    env = gym.make(env_id)
    assert env.unwrapped._setup.plants[0].to_dict().get("bone"), "v1 must use a plant with a mouth"
    obs, _ = env.reset(seed=0)
    rng = np.random.default_rng(0)
    for _ in range(200):
        obs, rew, term, trunc, info = env.step(rng.uniform(-1, 1, 3).astype(np.float32))
        assert np.all(np.isfinite(obs)) and np.isfinite(rew)
        if term or trunc:
            obs, _ = env.reset()


def test_bad_mouth_parameters_raise_parameter_errors():
    d = Plant.preset().to_dict()
    d["bone"][0]["outline_m"] = [[0.0, 0.0], [0.01, 0.01], [0.01, 0.0], [0.0, 0.01]]
    with pytest.raises(frogtongue.ParameterError, match=r"bone\[0\]\.outline_m.*crosses itself"):
        Plant.from_dict(d)
    d = Plant.preset().to_dict()
    d["contact"]["force_at_reference_depth_n"] = -1.0
    with pytest.raises(frogtongue.ParameterError, match=r"contact\.force_at_reference_depth_n"):
        Plant.from_dict(d)


def test_the_closing_jaw_cannot_close_through_a_tongue_caught_between_the_jaws():
    # Mouth 20 deg open, the tongue standing up out of it across the gape, muscles silent, the
    # full closing torque on the jaw: the bones push the tongue out of the way or hold the jaw
    # open; nowhere does a tongue point sink more than 0.2 mm into bone.
    plant = Plant.preset()
    y0 = plant.initial_state().copy()
    y0[:4] = [-0.35, 1.135, 0.0, 0.0]  # the tongue at 45 deg, passing 2 mm under the upper-jaw tip
    r = plant.simulate(0.08, start_time_s=0.0, initial_state=y0, excitation={"gg": 0.0, "hg": 0.0},
                       pulses=[{"onset_s": 0.0, "torque_n_m": 1e-4}], output_rate_hz=2000.0)
    assert r.contact_force_n.max() > 1e-3, "the tongue must be caught by bone"
    thin = type("R", (), {"n_samples": r.n_samples // 4, "joint_xy_m": r.joint_xy_m[::4],
                          "theta_rad": r.theta_rad[::4]})
    assert deepest_penetration_m(plant, thin) < 2e-4
    assert r.contact_depth_m.max() < 2e-4


def test_moving_hyoid_origin_enters_the_hyoglossus_velocity():
    # dL/dt of the hyoglossus while the hyoid moves (60-100 ms) is the reported muscle velocity:
    # the path's q-gradient alone would miss the origin's own motion.
    r = Plant.preset().simulate(0.12, output_rate_hz=20000.0)
    t, L, v = r.time_s, r.muscle("hg", "muscle_length_m"), r.muscle("hg", "muscle_velocity_m_s")
    sel = (t > 0.065) & (t < 0.095)
    dl = np.gradient(L, t)
    assert np.abs(np.diff(r.hyoid_offset_m[sel, 0])).max() > 0, "the hyoid must move in the window"
    np.testing.assert_allclose(v[sel], dl[sel], rtol=0, atol=2e-3 * np.abs(v[sel]).max() + 1e-6)
