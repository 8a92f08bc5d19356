"""Soft tongue segments from Python: a plant with axial coordinates simulates and reports its
segment lengths, a rigid plant's output is unchanged in shape, bad axial input is a
ParameterError naming field and bound, and a soft plant too stiff for the step diverges."""

import numpy as np
import pytest

import frogtongue
from frogtongue import Plant


def soft_dict(youngs_modulus_pa=3000.0):
    d = Plant.preset("litoria-caerulea").to_dict()
    for s in d["segment"][1:]:
        s["axial"] = {"youngs_modulus_pa": youngs_modulus_pa, "viscosity_pa_s": 5.0,
                      "min_length_m": 0.5 * s["length_m"], "max_length_m": 2.0 * s["length_m"]}
    return d


def test_a_soft_plant_simulates_and_reports_its_segment_lengths():
    plant = Plant.from_dict(soft_dict())
    assert (plant.n_soft, plant.n_coordinates) == (3, 7)
    assert plant.soft_segment_names == ["tongue1", "tongue2", "tongue3"]
    assert plant.state_size == 2 * 4 + 2 + 2 * 3
    y0 = plant.initial_state()
    np.testing.assert_array_equal(y0[10:13], [0.004, 0.005, 0.005])
    r = plant.simulate(0.15)
    assert r.soft_length_m.shape == (r.n_samples, 3)
    total = r.soft_length_m.sum(axis=1)
    assert total.min() < 0.014 < total.max()  # it shortens and stretches
    assert np.all(r.soft_length_m > 0.0)
    assert r.soft_tissue_force_n.shape == (r.n_samples, 3)


def test_a_rigid_plant_has_no_soft_columns():
    plant = Plant.preset("litoria-caerulea")
    assert plant.n_soft == 0 and plant.n_coordinates == plant.n_segments
    r = plant.simulate(0.02)
    assert "soft_length_m" not in set(r)


@pytest.mark.parametrize("key, value, field, bound", [
    ("youngs_modulus_pa", 0.0, "segment[2].axial.youngs_modulus_pa", "> 0"),
    ("rest_length_m", 0.02, "segment[2].axial.rest_length_m", "in [min_length_m, max_length_m]"),
    ("min_length_m", -0.001, "segment[2].axial.min_length_m", "> 0"),
])
def test_bad_axial_input_names_the_field_and_the_bound(key, value, field, bound):
    d = soft_dict()
    d["segment"][2]["axial"][key] = value
    with pytest.raises(frogtongue.ParameterError) as e:
        Plant.from_dict(d)
    assert field in str(e.value) and bound in str(e.value)


def test_a_soft_plant_too_stiff_for_the_step_diverges():
    plant = Plant.from_dict(soft_dict(youngs_modulus_pa=1e9))
    with pytest.raises(frogtongue.SimulationDiverged):
        plant.simulate(0.05)
