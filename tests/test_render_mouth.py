"""Pictures of the plant with a mouth (issue 10, item 6): the env frames, the animation and the
strike figure draw the skull, palate and lower jaw as bone and show where the tongue touches it;
plants without bones (mallett-2001, the -v0 envs) are drawn exactly as before."""

import hashlib
import warnings

import gymnasium as gym
import numpy as np
import pytest
from PIL import Image

import frogtongue as ft
from frogtongue import animate as an
from frogtongue._bones import Bones, capsule_contact, capsule_outline
from frogtongue.cli import main, plot_strike
from frogtongue.render import BONE, CONTACT, _Canvas, draw_frame

# SHA-256 (first 32 hex digits) of the frames of seeded -v0 episodes, 160x120, rendered by the
# build before bones were drawn (commit d649032): a plant without bones must look the same.
GOLDEN_V0_FRAMES = {
    "frogtongue/TongueTrack-v0": "7f49351d73a82095c883f2d16aadb6ac",
    "frogtongue/PreyStrike-v0": "133f5c294a58dee09ab8de2a4e81a8ba",
}


def _make(env_id, **kw):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DeprecationWarning)  # the -v0 ids say they are superseded
        return gym.make(env_id, render_mode="rgb_array", **kw)


def v0_frames_digest(env_id):
    env = _make(env_id, render_width=160, render_height=120)
    env.reset(seed=3)
    rng = np.random.default_rng(7)
    h = hashlib.sha256(env.render().tobytes())
    for k in range(60):
        env.step(rng.uniform(-1, 1, 3).astype(np.float32))
        if k % 6 == 5:
            h.update(env.render().tobytes())
    return h.hexdigest()[:32]


@pytest.mark.parametrize("env_id", sorted(GOLDEN_V0_FRAMES))
def test_frames_of_plants_without_bones_are_unchanged_byte_for_byte(env_id):
    assert v0_frames_digest(env_id) == GOLDEN_V0_FRAMES[env_id]


def test_vector_env_frames_of_plants_without_bones_match_the_single_env():
    v = gym.make_vec("frogtongue/PreyStrike-v0", num_envs=2, render_mode="rgb_array", render_width=96,
                     render_height=72)
    v.reset(seed=[5, 6])
    single = _make("frogtongue/PreyStrike-v0", render_width=96, render_height=72)
    single.reset(seed=6)
    assert np.array_equal(v.render()[1], single.render())
    assert "bone_outlines_m" not in single.unwrapped._driver.scene(0)


def test_vector_env_frames_of_a_mouth_plant_match_the_single_env():
    v = gym.make_vec("frogtongue/TongueTrack-v1", num_envs=2, render_mode="rgb_array", render_width=96,
                     render_height=72)
    v.reset(seed=[5, 6])
    single = gym.make("frogtongue/TongueTrack-v1", render_mode="rgb_array", render_width=96, render_height=72)
    single.reset(seed=6)
    for _ in range(20):
        v.step(np.tile(np.array([-0.8, -0.5, -1.0], np.float32), (2, 1)))
        single.step(np.array([-0.8, -0.5, -1.0], np.float32))
    frame = single.render()
    assert np.array_equal(v.render()[1], frame) and _is(frame, BONE).sum() > 50


def _pixel(frame, xy_m, reach_m):
    h, w = frame.shape[:2]
    x, y = _Canvas(w, h, reach_m).px(xy_m)
    return frame[int(y), int(x)]


def _is(frame, colour, tol=0):
    return (np.abs(frame.astype(int) - np.asarray(colour)).sum(axis=2) <= tol)


def test_mouth_env_frame_draws_the_head_as_bone_where_the_bones_are():
    env = gym.make("frogtongue/TongueTrack-v1", render_mode="rgb_array").unwrapped
    env.reset(seed=0)
    frame = env.render()
    scene = env._driver.scene(0)
    reach = scene["reach_m"]
    assert len(scene["bone_outlines_m"]) == 2
    # the snout (inside the skull, in front of the eye) and the chin (inside the mandible)
    assert tuple(_pixel(frame, (0.020, 0.004), reach)) == BONE
    j = np.asarray(scene["joint_xy_m"])
    c, s = (j[1] - j[0]) / np.hypot(*(j[1] - j[0]))
    mandible = j[0] + np.array([c * 0.012 + s * 0.0026, s * 0.012 - c * 0.0026])  # jaw frame (12, -2.6) mm
    assert tuple(_pixel(frame, mandible, reach)) == BONE
    assert _is(frame, BONE).sum() > 500
    # the plant without bones keeps its stylized head there
    old = _make("frogtongue/TongueTrack-v0")
    old.reset(seed=0)
    f0 = old.render()
    assert tuple(_pixel(f0, (0.020, 0.004), reach)) != BONE and _is(f0, BONE).sum() == 0


def test_bone_outlines_follow_the_jaw_as_the_core_does():
    """World outlines from joint positions alone equal those from the result's own angles."""
    plant = ft.Plant.preset()
    r = plant.simulate(0.1, output_rate_hz=500.0)
    bones = Bones.of(plant)
    assert bones.names == ("skull", "mandible") and bones.bodies == (-1, 0)
    assert bones.pairs == ((1, 2, 3), (2, 3))  # as mouth.rs: not the capsule hinged to the jaw
    d = plant.to_dict()
    for i in (0, 25, 50):
        for b, poly in zip(d["bone"], bones.world(r.joint_xy_m[i])):
            pts = np.asarray(b["outline_m"])
            if b["body"] == "jaw":
                th = r.theta_rad[i, 0]
                c, s = np.cos(th), np.sin(th)
                pts = r.joint_xy_m[i, 0] + pts @ np.array([[c, s], [-s, c]])
            np.testing.assert_allclose(poly, pts, atol=1e-15)
    assert len(Bones.of(ft.Plant.preset("mallett-2001"))) == 0
    assert Bones.of(ft.Plant.preset("mallett-2001")).scene(r.joint_xy_m[0]) == {}


def test_capsule_contact_depth_and_point():
    square = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]])
    depth, pt = capsule_contact(square, np.array([0.2, 1.1]), np.array([0.7, 1.1]), 0.25)
    assert depth == pytest.approx(0.15) and pt[1] == pytest.approx(1.0) and 0.2 - 1e-12 <= pt[0] <= 0.7 + 1e-12
    depth, pt = capsule_contact(square, np.array([1.5, 1.5]), np.array([2.0, 2.0]), 0.5)  # corner
    assert depth == pytest.approx(0.5 - np.sqrt(0.5)) and np.allclose(pt, [1.0, 1.0])
    depth, _ = capsule_contact(square, np.array([-1.0, 0.5]), np.array([2.0, 0.5]), 0.1)  # through
    assert depth == pytest.approx(0.1)
    depth, _ = capsule_contact(square, np.array([0.5, 0.4]), np.array([0.5, 0.6]), 0.1)  # inside
    assert depth == pytest.approx(0.1 + 0.4)
    assert capsule_contact(square, np.array([3.0, 3.0]), np.array([4.0, 3.0]), 0.5)[0] < 0
    outline = capsule_outline((0.0, 0.0), (1.0, 0.0), 0.2)
    assert np.allclose(np.hypot(*(outline[:11] - (1.0, 0.0)).T), 0.2) and outline[:, 1].max() == pytest.approx(0.2)


@pytest.mark.parametrize("preset", ["litoria-caerulea", "L-1", "L-2", "L-3"])
def test_the_geometric_contact_agrees_with_the_cores_contact_force(preset):
    """What the env pictures show (a capsule closer to a bone than its radius) is where the
    core's Hunt–Crossley force is > 0, over a whole default capture cycle."""
    plant = ft.Plant.preset(preset)
    r = plant.simulate(0.3, output_rate_hz=2000.0)
    bones = Bones.of(plant)
    force = r.contact_force_n
    assert (force > 0).any(axis=0).all()  # both bones are touched in the default strike
    geo = np.array([[bool(h) for h in bones.contacts(r.joint_xy_m[i])] for i in range(r.n_samples)])
    depth = r.contact_depth_m
    differ = geo != (force > 0)
    # where they differ (none when this was written), the penetration is a rounding of zero
    assert np.all(depth[differ] < 1e-7), (differ.sum(), depth[differ].max(initial=0))


def _contact_scene():
    bones = Bones.of(ft.Plant.preset())
    # the tongue folded back along the mouth floor, the distal segments pressed 0.1 mm into it
    joints = [(0.0, 0.0), (0.021, 0.0), (0.017, -0.0001), (0.012, -0.0001), (0.007, -0.0001)]
    scene = {"joint_xy_m": joints, "muscle_paths": [], "activation": [0.0, 0.0], "muscle_names": [], "reach_m": 0.035}
    scene.update(bones.scene(joints))
    return scene


def test_a_tongue_pressed_on_bone_shows_the_contact_colour_at_the_contact():
    scene = _contact_scene()
    assert scene["bone_contacts_m"][0] == [] and len(scene["bone_contacts_m"][1]) >= 1
    frame = draw_frame(scene)
    pt = scene["bone_contacts_m"][1][0]
    assert pt[1] == pytest.approx(-0.0015)  # on the buccal floor
    assert tuple(_pixel(frame, pt, scene["reach_m"])) == CONTACT
    free = dict(scene, bone_contacts_m=[[], []])
    assert _is(draw_frame(free), CONTACT).sum() == 0 and _is(frame, CONTACT).sum() > 50


def test_mouth_env_shows_contacts_while_the_tongue_touches_bone():
    env = gym.make("frogtongue/PreyStrike-v1", render_mode="rgb_array", render_width=240, render_height=180).unwrapped
    env.reset(seed=0, options={"prey_xy_m": (0.025, -0.005)})
    seen_on = seen_off = False
    for k in range(120):
        env.step(np.array([-0.8 if k < 40 else 0.8, -0.6 if k < 30 else -1.0, -1.0 if k < 60 else 0.6], np.float32))
        scene = env._driver.scene(0)
        touched = any(scene["bone_contacts_m"])
        frame = env.render()
        n_contact = _is(frame, CONTACT).sum()
        if touched:
            seen_on = True
            assert n_contact > 0, k
        else:
            seen_off = True
            assert n_contact == 0, k
    assert seen_on and seen_off


@pytest.fixture(scope="module")
def strike():
    return ft.Plant.preset().simulate(0.25, output_rate_hz=1000.0)


def test_animation_draws_the_bones_and_the_contacts(tmp_path, strike):
    plant = ft.Plant.preset()
    info = an.animate(strike, tmp_path / "s.gif", plant=plant, max_frames=20)
    assert info["bones"] == ["skull", "mandible"]
    idx = an.frame_indices(strike.n_samples, 20)
    expected = int((strike.contact_force_n[idx] > 0).any(axis=1).sum())
    assert info["contact_frames"] == expected > 0
    sc = an.bone_scene(strike, Bones.of(plant), int(idx[-1]))
    assert [bool(h) for h in sc["bone_contacts_m"]] == list(strike.contact_force_n[idx[-1]] > 0)
    with Image.open(tmp_path / "s.gif") as im:
        im.seek(0)
        rgb = np.asarray(im.convert("RGB"))
    assert _is(rgb, (0xE8, 0xDC, 0xC0), tol=24).sum() > 300  # the bone colour, through the GIF palette
    old = ft.Plant.preset("mallett-2001")
    info0 = an.animate(old.simulate(0.1), tmp_path / "m.gif", plant=old, max_frames=4)
    assert "bones" not in info0 and "contact_frames" not in info0


def test_strike_figure_draws_the_bones_and_the_contacts(tmp_path, strike):
    drawn = plot_strike(strike, str(tmp_path / "strike.png"), "t", plant=ft.Plant.preset())
    assert drawn == {"bones": ["skull", "mandible"],
                     "contact_samples": int((strike.contact_force_n > 0).any(axis=1).sum())}
    rgb = np.asarray(Image.open(tmp_path / "strike.png").convert("RGB"))
    assert _is(rgb, (0xE8, 0xDC, 0xC0), tol=6).sum() > 1000
    old = ft.Plant.preset("mallett-2001")
    assert plot_strike(old.simulate(0.1), str(tmp_path / "old.png"), "t", plant=old) == {"bones": [],
                                                                                        "contact_samples": 0}
    rgb = np.asarray(Image.open(tmp_path / "old.png").convert("RGB"))
    assert _is(rgb, (0xE8, 0xDC, 0xC0), tol=6).sum() == 0


def test_cli_strike_writes_the_figure_with_bones(tmp_path, capsys):
    assert main(["strike", "--duration", "0.05", "--out", str(tmp_path)]) == 0
    rgb = np.asarray(Image.open(tmp_path / "strike.png").convert("RGB"))
    assert _is(rgb, (0xE8, 0xDC, 0xC0), tol=6).sum() > 1000
