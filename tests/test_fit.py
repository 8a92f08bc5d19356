"""The open-loop fitter: recovery of known parameters, determinism, the CLI and its errors."""

import json

import numpy as np
import pytest

import frogtongue as ft
from frogtongue import fit
from frogtongue.cli import main

RATE = 1000.0
X_TRUE = [ft.units.dyn_cm_to_n_m(480), 0.003, ft.units.dyn_cm_to_n_m(400), 0.028, 0.3, 0.05]


def self_generated_trial(x=X_TRUE):
    """A trial made by the model itself: known pulses and scales, smooth EMG envelopes."""
    plant = ft.Plant.preset("mallett-2001")
    t_exc = np.arange(-0.02, 0.25, 1 / RATE)
    gg = np.exp(-0.5 * (t_exc / 0.008) ** 2)
    hg = np.exp(-0.5 * ((t_exc - 0.11) / 0.03) ** 2)
    frames = -0.02 + np.arange(31) / 120.0
    r = plant.simulate(
        frames[-1] - frames[0], start_time_s=frames[0],
        pulses={"opening_torque_n_m": x[0], "opening_onset_s": x[1], "closing_torque_n_m": x[2],
                "closing_onset_s": x[3], "closing_duration_s": 1e3},
        excitation={"gg": gg, "hg": hg}, excitation_rate_hz=RATE, excitation_start_s=t_exc[0],
        excitation_scale={"gg": x[4], "hg": x[5]}, output_rate_hz=120.0)
    return ft.Trial(
        id="self-1", species="Litoria caerulea", individual="default", body_mass_g=30.0, frame_rate_hz=120.0,
        time_s=r.time_s.copy(), gape_rad=r.gape_rad.copy(), jaw_tip_xy_m=r.jaw_tip_xy_m.copy(),
        tongue_tip_xy_m=r.tongue_tip_xy_m.copy(), provenance={"kind": "synthetic", "generator": "tests", "seed": 0},
        emg={"gg": gg, "hg": hg}, emg_time_s=t_exc, emg_rate_hz=RATE, emg_kind="envelope")


@pytest.fixture(scope="module")
def trial():
    return self_generated_trial()


@pytest.fixture(scope="module")
def fitted(trial):
    return fit.fit_trial(trial, ft.Plant.preset("mallett-2001"), population=24, generations=40, seed=1, progress=False)


def test_true_parameters_reproduce_the_trial_exactly(trial):
    e = fit.evaluate(trial, X_TRUE, ft.Plant.preset("mallett-2001"))
    assert e["score"] == pytest.approx(1.0, abs=1e-12)
    for k in fit.SERIES:
        assert e["r2"][k] == pytest.approx(1.0, abs=1e-12)


def test_fit_recovers_known_parameters(fitted):
    """r² > 0.99 on every series. Tolerances: torques within 5 %, onsets within 1 ms, the HG
    scale within 25 %. The GG scale is not asserted: GG barely moves the plant (the paper's
    finding, and ours), so the data determine it weakly."""
    for k in fit.SERIES:
        assert fitted.r2[k] > 0.99, (k, fitted.r2)
    x = fitted.x
    assert x[0] == pytest.approx(X_TRUE[0], rel=0.05)
    assert x[2] == pytest.approx(X_TRUE[2], rel=0.05)
    assert abs(x[1] - X_TRUE[1]) < 1e-3
    assert abs(x[3] - X_TRUE[3]) < 1e-3
    assert x[5] == pytest.approx(X_TRUE[5], rel=0.25)


def test_fit_is_deterministic_for_a_seed(trial):
    kw = dict(population=8, generations=3, progress=False)
    a = fit.fit_trial(trial, ft.Plant.preset("mallett-2001"), seed=5, **kw)
    b = fit.fit_trial(trial, ft.Plant.preset("mallett-2001"), seed=5, **kw)
    c = fit.fit_trial(trial, ft.Plant.preset("mallett-2001"), seed=6, **kw)
    assert a.x == b.x and a.history == b.history
    assert a.x != c.x


def test_fitted_parameters_stay_within_the_paper_ranges(fitted):
    p = fitted.params
    assert 345 <= p["opening_torque_dyn_cm"] <= 585
    assert 271 <= p["closing_torque_dyn_cm"] <= 549
    assert 0.0004 <= p["opening_onset_s"] <= 0.010
    assert 0.015 <= p["closing_onset_s"] <= 0.035


def test_simulate_fit_matches_the_fitter_rollout(trial, fitted):
    sim = fit.simulate_fit(fitted, trial, ft.Plant.preset("mallett-2001"), output_rate_hz=120.0)
    r2 = ft.metrics.r2(sim.tongue_tip_xy_m[:, 0], trial.tongue_tip_xy_m[:, 0])
    assert r2 == pytest.approx(fitted.r2["tongue_x"], abs=1e-9)


def test_fit_cli_writes_the_table_row_json_and_png(trial, tmp_path, capsys):
    folder = tmp_path / "self-1"
    ft.write_trial(trial, folder)
    out = tmp_path / "fit"
    rc = main(["fit", str(folder), "--out", str(out), "--population", "8", "--generations", "2", "--quiet",
               "--preset", "litoria-caerulea"])
    assert rc == 0
    text = capsys.readouterr().out
    assert "self-1" in text and "T_o" in text
    d = json.loads((out / "fit.json").read_text())
    assert set(d["r2"]) == {"gape", "jaw_x", "jaw_y", "tongue_x", "tongue_y"}
    assert set(d["rmse"]) == set(d["r2"])
    assert {"opening_torque_dyn_cm", "opening_onset_s", "closing_torque_dyn_cm", "closing_onset_s",
            "scale_gg", "scale_hg"} <= set(d["params"])
    assert d["settings"]["seed"] == 0
    assert (out / "fit.png").stat().st_size > 10_000


def test_fit_cli_on_a_malformed_trial_reports_the_loader_error(trial, tmp_path, capsys):
    folder = tmp_path / "broken"
    ft.write_trial(trial, folder)
    kin = folder / "kinematics.csv"
    lines = kin.read_text().splitlines()
    lines[0] = lines[0].replace("time_s", "time_min")
    kin.write_text("\n".join(lines) + "\n")
    with pytest.raises(ft.TrialFormatError):
        ft.load_trial(folder)
    rc = main(["fit", str(folder), "--out", str(tmp_path / "o"), "--quiet"])
    assert rc == 2
    err = capsys.readouterr().err
    assert "kinematics.csv" in err


def test_bad_bounds_are_rejected(trial):
    with pytest.raises(ft.InputError):
        fit.fit_trial(trial, ft.Plant.preset("mallett-2001"), bounds="loose", progress=False)
    with pytest.raises(ft.InputError):
        fit.fit_trial(trial, ft.Plant.preset("mallett-2001"), bounds={"opening_torque_dyn_cm": (600, 300)}, generations=1,
                      population=4, progress=False)
