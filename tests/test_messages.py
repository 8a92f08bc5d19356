"""Error messages read cleanly: plain numbers (never a numpy repr such as ``np.float64(-99.0)``),
"must be finite" for NaN and infinity wherever they are given, and the argument named first; and
the Python side's argument checks come from one module, ``frogtongue._checks``."""

from __future__ import annotations

from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

import frogtongue
from frogtongue import InputError, ParameterError, _checks

NON_FINITE = [np.nan, np.inf, -np.inf, np.float64(np.nan), np.float32(np.inf)]


@pytest.mark.parametrize("value,text", [
    (np.float64(-99.0), "-99.0"), (np.float32(0.5), "0.5"), (np.int64(3), "3"), (np.array(2.5), "2.5"),
    (np.nan, "nan"), (np.float64(np.inf), "inf"), ((np.float64(1.2), 0.8), "(1.2, 0.8)"),
    ([np.float64(1.0), np.int32(2)], "[1.0, 2]"), ("gg", "'gg'"), (np.str_("gg"), "'gg'"), (True, "True"),
    (10**400, str(10**400)),
])
def test_plain_writes_numbers_as_python_does_never_as_numpy_reprs(value, text):
    assert _checks.plain(value) == text


def check(exc: Exception, argument: str, *words: str) -> None:
    msg = str(exc)
    assert msg.startswith(f"{argument}:") or msg.startswith(f"{argument} ="), msg
    assert "np.float" not in msg and "np.int" not in msg and "array(" not in msg, msg
    for w in words:
        assert w in msg, msg


@pytest.mark.parametrize("bad", NON_FINITE)
def test_non_finite_arguments_say_must_be_finite_wherever_they_are_given(plant, bad):
    calls = [
        ("duration_s", lambda: plant.simulate(bad)),
        ("dt_s", lambda: plant.simulate(0.1, dt_s=bad)),
        ("excitation['gg']", lambda: plant.simulate(0.1, excitation={"gg": bad})),
        ("excitation['hg']", lambda: plant.simulate(0.1, excitation={"hg": [0.0, bad]}, excitation_rate_hz=100.0)),
        ("q", lambda: plant.mass_matrix([0.0, bad, 0.0, 0.0])),
        ("initial_state", lambda: plant.simulate(0.1, initial_state=np.r_[plant.initial_state()[:-1], bad])),
        ("rate_hz", lambda: frogtongue.emg.butter(2, 10.0, bad)),
        ("raw", lambda: frogtongue.emg.process(np.r_[np.zeros(100), bad], 1000.0)),
        ("control_dt_s", lambda: gym.make("frogtongue/TongueTrack-v0", control_dt_s=bad)),
        ("muscle_strength_range[1]", lambda: gym.make("frogtongue/PreyStrike-v0", muscle_strength_range=(1.0, bad))),
    ]
    for argument, call in calls:
        with pytest.raises(InputError) as e:
            call()
        check(e.value, argument, "must be finite")


def test_numpy_scalars_in_messages_are_plain_numbers(plant):
    with pytest.raises(InputError) as e:
        plant.simulate(np.float64(-1.0))
    check(e.value, "duration_s", "got -1")
    with pytest.raises(InputError) as e:
        gym.make("frogtongue/TongueTrack-v0", muscle_strength_range=(np.float64(1.2), np.float64(0.8)))
    check(e.value, "muscle_strength_range", "low 1.2 > high 0.8")
    with pytest.raises(InputError) as e:
        frogtongue.metrics.r2(np.ones(5), np.arange(5.0))
    check(e.value, "simulated", "(value 1.0)")


@pytest.mark.parametrize("bad", NON_FINITE)
def test_a_non_finite_parameter_says_must_be_finite_on_every_path(bad):
    d = frogtongue.Plant.preset().to_dict()
    d["muscle"][0]["pcsa_m2"] = bad
    with pytest.raises(ParameterError) as e:
        frogtongue.Plant.from_dict(d)
    check(e.value, "muscle[0].pcsa_m2", "must be finite")
    assert e.value.field == "muscle[0].pcsa_m2"
    d = frogtongue.Plant.preset().to_dict()
    d["initial"]["q_rad"] = np.array([0.0, bad, 0.0, 0.0])
    with pytest.raises(ParameterError) as e:
        frogtongue.Plant.from_dict(d)
    check(e.value, "initial.q_rad[1]", "must be finite")


def test_numpy_values_in_a_parameter_dict_are_accepted():
    d = frogtongue.Plant.preset().to_dict()
    d["segment"][0]["mass_kg"] = np.float32(4e-4)
    d["initial"]["q_rad"] = np.array(d["initial"]["q_rad"])
    p = frogtongue.Plant.from_dict(d)
    assert p.segments[0]["mass_kg"] == float(np.float32(4e-4))


def test_an_out_of_range_parameter_names_field_value_and_bound():
    d = frogtongue.Plant.preset().to_dict()
    d["segment"][1]["mass_kg"] = -1.0
    with pytest.raises(ParameterError) as e:
        frogtongue.Plant.from_dict(d)
    assert str(e.value) == "segment[1].mass_kg = -1: must be > 0"


def test_the_argument_checks_come_from_one_module():
    from frogtongue import emg, metrics, plant
    from frogtongue.envs import _core

    assert plant._number is _checks.number and emg._number is _checks.number and _core.number is _checks.number
    assert _core.value_range is _checks.value_range
    for module in (plant, emg, metrics, _core):
        source = Path(module.__file__).read_text()
        assert "np.isfinite(arr)" not in source and "math.isfinite(v)" not in source, module.__name__
