"""The Python surface of the plant: construction, parameters, round trips, errors."""

import pickle

import numpy as np
import pytest

import frogtongue
from frogtongue import InputError, ParameterError, Plant


def test_presets_are_listed_and_load():
    assert set(frogtongue.PRESETS) == {"litoria-caerulea", "L-1", "L-2", "L-3", "mallett-2001", "mallett-2001-L-1",
                                       "mallett-2001-L-2", "mallett-2001-L-3", "litoria-caerulea-soft",
                                       "rana-pipiens", "bufo-marinus"}
    for name in frogtongue.PRESETS:
        p = Plant.preset(name)
        assert p.n_segments == 4
        assert p.muscle_names == ["gg", "hg"]


def test_segments_report_si_fields_and_wedge_inertia(plant):
    segs = plant.segments
    assert [s["name"] for s in segs] == ["jaw", "tongue1", "tongue2", "tongue3"]
    for s in segs:
        assert set(s) == {"name", "length_m", "mass_kg", "com_along_m", "com_perp_m", "inertia_kg_m2"}
    jaw = segs[0]
    assert jaw["inertia_kg_m2"] == pytest.approx(jaw["mass_kg"] * jaw["length_m"] ** 2 / 18, rel=1e-12)
    t1 = segs[1]
    r = 0.0015
    assert t1["inertia_kg_m2"] == pytest.approx(t1["mass_kg"] * (3 * r**2 + t1["length_m"] ** 2) / 12, rel=1e-12)


def test_gravity_is_off_by_default(plant):
    assert plant.gravity_m_s2 == (0.0, 0.0)
    d = plant.to_dict()
    d["gravity"]["enabled"] = True
    assert Plant.from_dict(d).gravity_m_s2 == (0.0, -9.81)


def test_gg_is_one_45th_of_hg(plant):
    f = plant.max_isometric_force_n
    assert f["hg"] == pytest.approx(0.40)
    assert f["hg"] / f["gg"] == pytest.approx(45.0)


def test_dict_round_trip_is_exact(plant):
    d = plant.to_dict()
    assert Plant.from_dict(d).to_dict() == d


def test_toml_round_trip_through_a_file(plant, tmp_path):
    path = tmp_path / "frog.toml"
    path.write_text(plant.to_toml())
    assert Plant.from_toml(path).to_dict() == plant.to_dict()


def test_plant_pickles(plant):
    assert pickle.loads(pickle.dumps(plant)).to_dict() == plant.to_dict()


@pytest.mark.parametrize(
    "mutate, field, bound",
    [
        (lambda d: d["segment"][1].__setitem__("mass_kg", -1.0), "segment[1].mass_kg", "> 0"),
        (lambda d: d["segment"][0].__setitem__("length_m", 0.0), "segment[0].length_m", "> 0"),
        (lambda d: d["segment"][2].update({"inertia_kg_m2": 0.0, "shape": None}) or d["segment"][2].pop("shape"),
         "segment[2].inertia_kg_m2", "> 0"),
        (lambda d: d["muscle"][0]["force_length"].update(pt1=1.6), "muscle[0].force_length.pt1", "pt2"),
        (lambda d: d["muscle"][1]["insertion"][0].__setitem__("body", "tongue7"), "muscle[1].insertion[0].body", "tongue7"),
        (lambda d: d["limit"][0].__setitem__("joint", "tail"), "limit[0].joint", "tail"),
        (lambda d: d["initial"].__setitem__("q_rad", [0.0, 1.0]), "initial.q_rad", "4 segments"),
    ],
)
def test_invalid_parameters_name_the_field_and_bound(plant, mutate, field, bound):
    d = plant.to_dict()
    mutate(d)
    with pytest.raises(ParameterError) as exc:
        Plant.from_dict(d)
    assert exc.value.field == field
    assert bound in str(exc.value)
    assert isinstance(exc.value, ValueError)


def test_malformed_toml_file_names_the_field(plant, tmp_path):
    text = plant.to_toml().replace('length_m = 0.021', 'length_m = "long"', 1)
    path = tmp_path / "bad.toml"
    path.write_text(text)
    with pytest.raises(ParameterError) as exc:
        Plant.from_toml(path)
    assert exc.value.field == "segment[0].length_m"


def test_toml_syntax_error_is_a_parameter_error(tmp_path):
    path = tmp_path / "broken.toml"
    path.write_text("name = [unclosed\n")
    with pytest.raises(ParameterError):
        Plant.from_toml(path)


def test_unknown_field_is_rejected(plant):
    d = plant.to_dict()
    d["segment"][0]["mas_kg"] = 1.0
    with pytest.raises(ParameterError, match="mas_kg"):
        Plant.from_dict(d)


def test_unknown_preset_lists_the_presets():
    with pytest.raises(ParameterError, match="litoria-caerulea"):
        Plant.preset("bufo-alvarius")


def test_mass_matrix_is_symmetric_positive_definite(plant, rng):
    for _ in range(10):
        q = rng.uniform(-np.pi, np.pi, 4)
        m = plant.mass_matrix(q)
        assert m.shape == (4, 4)
        np.testing.assert_allclose(m, m.T, rtol=0, atol=0)
        assert np.all(np.linalg.eigvalsh(m) > 0)


def test_rigid_body_accelerations_vanish_at_rest_without_gravity(plant):
    a = plant.rigid_body_accelerations([0.1, 2.0, 0.2, 0.0], [0, 0, 0, 0], [0, 0, 0, 0])
    np.testing.assert_array_equal(a, np.zeros(4))


def test_jaw_torque_alone_accelerates_like_m_inverse(plant):
    q = [0.0, np.pi, 0.0, 0.0]
    tau = np.array([-4.65e-5, 0, 0, 0])
    a = plant.rigid_body_accelerations(q, [0, 0, 0, 0], tau)
    np.testing.assert_allclose(a, np.linalg.solve(plant.mass_matrix(q), tau), rtol=1e-12)


@pytest.mark.parametrize(
    "call",
    [
        lambda p: p.mass_matrix([0.0, np.nan, 0.0, 0.0]),
        lambda p: p.mass_matrix([0.0, 1.0]),
        lambda p: p.mass_matrix([]),
        lambda p: p.mass_matrix([[0.0, 1.0], [2.0, 3.0]]),
        lambda p: p.mass_matrix("abcd"),
        lambda p: p.rigid_body_accelerations([0] * 4, [0] * 4, [np.inf, 0, 0, 0]),
        lambda p: p.simulate(float("nan")),
        lambda p: p.simulate(-0.1),
        lambda p: p.simulate(0.1, dt_s=0.0),
        lambda p: p.simulate(0.1, dt_s=1e-300),  # 1e299 steps: refused at once, not run for ever
        lambda p: p.simulate(0.1, output_rate_hz=1e12),
        lambda p: p.simulate(0.1, output_rate_hz=0.0),
        lambda p: p.simulate(0.1, integrator="euler"),
        lambda p: p.simulate(0.1, excitation={"gg": np.array([0.1, np.nan])}, excitation_rate_hz=1000.0),
        lambda p: p.simulate(0.1, excitation={"gg": np.array([])}, excitation_rate_hz=1000.0),
        lambda p: p.simulate(0.1, excitation={"gg": np.zeros((3, 2))}, excitation_rate_hz=1000.0),
        lambda p: p.simulate(0.1, excitation={"gg": np.zeros(10)}),
        lambda p: p.simulate(0.1, excitation={"gg": -np.ones(10)}, excitation_rate_hz=100.0),
        lambda p: p.simulate(0.1, excitation={"tail": 0.5}),
        lambda p: p.simulate(0.1, excitation={"gg": float("nan")}),
        lambda p: p.simulate(0.1, excitation_scale={"gg": -1.0}),
        lambda p: p.simulate(0.1, pulses=[{"onset_s": 0.0}]),
        lambda p: p.simulate(0.1, pulses=[{"onset_s": 0.0, "torque_n_m": np.nan}]),
        lambda p: p.simulate(0.1, pulses=[{"onset_s": 0.0, "torque_n_m": 1e-5, "duration_s": -1.0}]),
        lambda p: p.simulate(0.1, jaw_torque=[1e-5, 2e-5]),
        lambda p: p.simulate(0.1, initial_state=[0.0] * 3),
        lambda p: p.simulate(0.1, initial_state={"q": [0, 0, 0, np.nan]}),
        lambda p: p.simulate(0.1, initial_state={"q": [0, 3.1, 0, 0], "activation": [0.0, 0.0]}),
    ],
)
def test_bad_input_raises_input_error_never_a_panic(plant, call):
    with pytest.raises(InputError) as exc:
        call(plant)
    assert isinstance(exc.value, ValueError)
    assert "Panic" not in type(exc.value).__name__
    assert exc.value.argument and exc.value.argument in str(exc.value)


def test_errors_share_one_base():
    for cls in (frogtongue.ParameterError, frogtongue.InputError, frogtongue.SimulationDiverged):
        assert issubclass(cls, frogtongue.FrogtongueError)


def test_native_stub_lists_every_native_method():
    import pathlib

    import frogtongue._native as native

    stub = (pathlib.Path(frogtongue.__file__).parent / "_native.pyi").read_text()
    public = [n for n in dir(native.NativePlant) if not n.startswith("_")]
    for name in public:
        assert f"def {name}(" in stub, f"{name} missing from _native.pyi"


def test_native_stub_lists_every_native_function():
    import pathlib

    import frogtongue._native as native

    stub = (pathlib.Path(frogtongue.__file__).parent / "_native.pyi").read_text()
    funcs = [n for n in dir(native) if not n.startswith("_") and callable(getattr(native, n))]
    assert funcs, "the native module exports functions"
    for name in funcs:
        kind = "class" if isinstance(getattr(native, name), type) else "def"
        assert f"{kind} {name}" in stub, f"{name} missing from _native.pyi"
