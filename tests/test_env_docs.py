"""The env docstrings (Gymnasium v5 layout) agree with the actual spaces and kwarg defaults, and
docs/envs.md carries the same tables."""

import ast
import inspect
import pathlib

import gymnasium as gym
import numpy as np
import pytest

import frogtongue
from frogtongue.envs import PreyCaptureEnv, PreyStrikeEnv, TongueTrackEnv
from frogtongue.envs._core import sector_box

SECTIONS = ["Description", "Action Space", "Observation Space", "Rewards", "Starting State", "Episode End",
            "Arguments", "Version History"]
CLASSES = [TongueTrackEnv, PreyStrikeEnv, PreyCaptureEnv]
F32_MAX = float(np.finfo(np.float32).max)


def section(cls, name):
    doc = inspect.getdoc(cls)
    start = doc.index(f"## {name}\n")
    nxt = doc.find("\n## ", start + 1)
    return doc[start: nxt if nxt >= 0 else len(doc)]


def tables(text):
    """Every markdown table of ``text``, as (header, rows)."""
    out, rows = [], []
    for line in text.splitlines() + [""]:
        line = line.strip()
        if line.startswith("|"):
            if not set(line) <= set("|- "):
                rows.append([c.strip() for c in line.strip("|").split("|")])
        elif rows:
            out.append((rows[0], rows[1:]))
            rows = []
    return out


def table(text):
    return tables(text)[0]


@pytest.mark.parametrize("cls", CLASSES)
def test_docstring_has_the_v5_sections_in_order(cls):
    doc = inspect.getdoc(cls)
    positions = [doc.index(f"## {s}\n") for s in SECTIONS]
    assert positions == sorted(positions)


@pytest.mark.parametrize("cls", CLASSES)
def test_arguments_table_matches_the_signature(cls):
    head, rows = table(section(cls, "Arguments"))
    assert head[:3] == ["Parameter", "Type", "Default"]
    params = [p for p in inspect.signature(cls.__init__).parameters.values() if p.name != "self"]
    assert [r[0] for r in rows] == [p.name for p in params]
    for r, p in zip(rows, params):
        documented = ast.literal_eval(r[2].strip("`"))
        assert documented == p.default and type(documented) is type(p.default), p.name


@pytest.mark.parametrize("cls", CLASSES)
def test_action_table_matches_both_action_modes(cls):
    head, rows = table(section(cls, "Action Space"))
    t_max = inspect.signature(cls.__init__).parameters["max_jaw_torque_n_m"].default
    sym = {"-T_max": -t_max, "T_max": t_max, "e_max": 1.0}  # e_max: max_excitation, default (1, 1)
    norm = cls().action_space
    raw = cls(action_mode="raw").action_space
    assert norm == gym.spaces.Box(-1.0, 1.0, (3,), np.float32) and len(rows) == 3
    for j, r in enumerate(rows):
        assert int(r[0]) == j
        assert (float(r[2]), float(r[3])) == (norm.low[j], norm.high[j])
        lo, hi = (sym[v] if v in sym else float(v) for v in r[4:6])
        assert (np.float32(lo), np.float32(hi)) == (raw.low[j], raw.high[j])


def symbols(env):
    """Values of the Min/Max symbols of the observation tables, computed independently."""
    u = env.unwrapped
    setup = u._setup
    jaw = max(p.segments[0]["length_m"] for p in setup.plants)
    reach = max(sum(s["length_m"] for s in p.segments) for p in setup.plants)
    w = inspect.signature(type(u).__init__).parameters["max_speed_rad_s"].default
    sym = {"0": 0.0, "1": 1.0, "F": F32_MAX, "-F": -F32_MAX, "w": w, "-w": -w, "Lj": jaw * (1 + 1e-6),
           "-Lj": -jaw * (1 + 1e-6), "R": reach * (1 + 1e-6), "-R": -reach * (1 + 1e-6)}
    return sym, reach * (1 + 1e-6)


@pytest.mark.parametrize("cls", CLASSES)
def test_observation_table_matches_the_space(cls):
    env = cls()
    head, rows = table(section(cls, "Observation Space"))
    assert head == ["Num", "Name", "Description", "Min", "Max", "Unit"]
    layout = env._driver.obs_layout
    assert len(rows) == env.observation_space.shape[0] == len(layout)
    sym, reach = symbols(env)
    if cls is TongueTrackEnv:
        # ref_min/ref_max: the range of each series over the trials, resampled as documented.
        series = {"gape": [], "jaw_tip_x": [], "jaw_tip_y": [], "tongue_tip_x": [], "tongue_tip_y": []}
        for tid in env.trial_ids:
            env.reset(seed=0, options={"trial": tid})
            ref = env.reference()
            for k, col in zip(series, ("gape_rad", "jaw_tip_x_m", "jaw_tip_y_m", "tongue_tip_x_m", "tongue_tip_y_m")):
                series[k].append(ref[col])
    else:
        box = sector_box((0.023, 0.029), (-0.7, 0.0))
    for j, r in enumerate(rows):
        num, name, _desc, lo, hi, unit = r
        assert int(num) == j and name == layout[j][0] and unit == layout[j][1], r
        if lo == "ref_min":
            key = name.replace("target_", "").split("_plus_")[0]
            lo_v, hi_v = float(np.min(np.concatenate(series[key]))), float(np.max(np.concatenate(series[key])))
        elif lo == "box":
            lo_v, hi_v = (box[0], box[1]) if name.endswith("_x") else (box[2], box[3])
        elif lo == "box-R":
            axis = (box[0], box[1]) if name.endswith("_x") else (box[2], box[3])
            lo_v, hi_v = axis[0] - reach, axis[1] + reach
        else:
            lo_v, hi_v = sym[lo], sym[hi]
        assert env.observation_space.low[j] == np.float32(lo_v), name
        assert env.observation_space.high[j] == np.float32(hi_v), name
    assert env.observation_structure == {r[1]: int(r[0]) for r in rows}


@pytest.mark.parametrize("cls", CLASSES)
def test_soft_observation_table_matches_a_soft_plant(cls):
    """The second table of the observation section: what a plant with soft segments appends."""
    rigid, env = cls(), cls(plant="litoria-caerulea-soft")
    (head, rows), = tables(section(cls, "Observation Space"))[1:]
    assert head == ["Num", "Name", "Description", "Min", "Max", "Unit"]
    d = rigid.observation_space.shape[0]
    assert f"(D = {d} entries)" in " ".join(section(cls, "Observation Space").split())
    plant = env._setup.plants[0]
    segs = {s["name"]: s for s in plant.to_dict()["segment"]}
    soft = plant.soft_segment_names
    ns = len(soft)
    layout = env._driver.obs_layout
    assert len(layout) == d + 2 * ns and [e[0] for e in layout[:d]] == [e[0] for e in rigid._driver.obs_layout]
    (num_l, name_l, _, lo_l, hi_l, unit_l), (num_r, name_r, _, lo_r, hi_r, unit_r) = rows
    assert (num_l, num_r) == ("D + j", "D + ns + j")
    for j, seg in enumerate(soft):
        lmax = segs[seg]["axial"]["max_length_m"]
        for k, name, lo, hi, unit, (lo_v, hi_v) in ((d + j, name_l, lo_l, hi_l, unit_l, (0.0, 2 * lmax)),
                                                     (d + ns + j, name_r, lo_r, hi_r, unit_r, (-F32_MAX, F32_MAX))):
            assert layout[k][0] == name.replace("<segment>", seg) and layout[k][1] == unit
            assert (lo, hi) in (("0", "2·Lmax"), ("-F", "F"))
            assert env.observation_space.low[k] == np.float32(lo_v) and env.observation_space.high[k] == np.float32(hi_v)
    # R counts each soft segment at twice its max_length_m
    reach = sum(2 * s["axial"]["max_length_m"] if "axial" in s else s["length_m"] for s in segs.values())
    ix = env.observation_structure["tongue_tip_x"]
    assert env.observation_space.high[ix] == np.float32(reach * (1 + 1e-6))


def test_docs_page_carries_the_docstring_tables():
    page = (pathlib.Path(frogtongue.__file__).resolve().parents[2] / "docs" / "envs.md").read_text()
    for cls in CLASSES:
        for name in ("Action Space", "Observation Space", "Arguments"):
            for line in section(cls, name).splitlines():
                line = line.strip()
                if line.startswith("|") and not set(line) <= set("|- "):
                    assert line in page, f"{cls.__name__} {name}: {line!r} missing from docs/envs.md"


def test_native_env_batch_methods_are_stubbed():
    stub = (pathlib.Path(frogtongue.__file__).parent / "_native.pyi").read_text()
    batch = gym.make("frogtongue/TongueTrack-v0").unwrapped._driver.native
    for name in (n for n in dir(type(batch)) if not n.startswith("_")):
        assert f"def {name}(" in stub, f"NativeEnvBatch.{name} missing from _native.pyi"
