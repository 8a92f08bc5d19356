"""agents.stats (rliable IQM, stratified bootstrap) and agents.excitations (burst timing, cross-correlation)
on data whose answers are known; no training."""

import pathlib
import sys

import numpy as np
import pytest

ROOT = pathlib.Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

pytest.importorskip("rliable")

from agents import excitations, stats  # noqa: E402


def _rows(controller, matrix, trials=("a", "b", "c")):
    return [{"controller": controller, "trial": t, "seed": s, "return": float(matrix[s][j])}
            for s in range(len(matrix)) for j, t in enumerate(trials)]


def test_iqm_is_the_mean_of_the_middle_half_and_inside_its_bootstrap_ci():
    # 4 seeds x 3 trials = 12 scores 1..12: the IQM is the mean of the middle six, 6.5
    m = np.arange(1.0, 13.0).reshape(4, 3)
    rows = _rows("x", m)
    out = stats.rliable_summary(rows, ["x"], ["a", "b", "c"], ["return"])["return"]["x"]
    assert out["iqm"] == pytest.approx(6.5)
    assert out["ci_low"] <= out["iqm"] <= out["ci_high"] and out["ci_high"] - out["ci_low"] > 0.5
    # seeded: the same rows give the same interval
    assert stats.rliable_summary(rows, ["x"], ["a", "b", "c"], ["return"])["return"]["x"] == out
    # an outlier seed moves the mean, hardly the IQM
    m2 = m.copy()
    m2[0] = -1000.0
    out2 = stats.rliable_summary(_rows("x", m2), ["x"], ["a", "b", "c"], ["return"])["return"]["x"]
    assert abs(out2["iqm"] - out["iqm"]) < 2.0


def test_normalized_return_is_zero_for_the_zero_controller_and_one_for_perfect_tracking():
    rows = _rows("zero", [[-100.0, -200.0, -50.0]]) + _rows("good", [[0.0, -100.0, -50.0]])
    stats.add_normalized_return(rows)
    got = {(r["controller"], r["trial"]): r["norm_return"] for r in rows}
    assert got == {("zero", "a"): 0.0, ("zero", "b"): 0.0, ("zero", "c"): 0.0,
                   ("good", "a"): 1.0, ("good", "b"): 0.5, ("good", "c"): 0.0}


def test_burst_timing_finds_onset_peak_and_offset_of_a_known_pulse():
    t = np.arange(0.0, 0.25, 1e-3)
    e = 0.01 + 0.3 * np.exp(-0.5 * ((t - 0.080) / 0.010) ** 2)  # a Gaussian burst at 80 ms, sigma 10 ms
    b = excitations.burst(t, e)
    half = 0.010 * np.sqrt(2.0 * np.log(1.0 / excitations.BURST_FRACTION))  # where it falls to 25 % of its height
    assert b["peak_s"] == pytest.approx(0.080, abs=1e-9)
    assert b["onset_s"] == pytest.approx(0.080 - half, abs=1.01e-3)
    assert b["offset_s"] == pytest.approx(0.080 + half, abs=1.01e-3)
    assert np.isnan(excitations.burst(t, np.full_like(t, 0.2))["peak_s"])  # a flat excitation has no burst


def test_cross_correlation_recovers_a_known_lag():
    t = np.arange(0.0, 0.25, 1e-3)
    c = np.exp(-0.5 * ((t - 0.080) / 0.010) ** 2)
    late = np.exp(-0.5 * ((t - 0.092) / 0.010) ** 2)  # the same burst 12 ms later
    r, lag, r0 = excitations.xcorr(late, c)
    assert lag == 12 and r == pytest.approx(1.0, abs=1e-3) and r0 < r


def test_timings_are_relative_to_the_rollouts_own_mouth_opening():
    n = 250
    time_s = np.arange(n + 1) * 1e-3
    gape = np.clip((time_s - 0.030) * 10.0, 0.0, 1.0)  # opens at 30 ms, reaches 1 rad at 130 ms
    inputs = np.zeros((n, 3))
    inputs[40:60, 1] = 0.3  # GG burst 40..59 ms
    inputs[100:150, 2] = 0.05  # HG burst 100..149 ms
    ro = {"time_s": time_s, "gape_rad": gape, "inputs": inputs}
    t_open = excitations.mouth_opening_s(time_s, gape)
    assert t_open == pytest.approx(0.040)  # 10 % of the peak gape
    d = excitations.timings(ro, reference=ro)
    assert (d["gg"]["onset_ms"], d["gg"]["offset_ms"]) == pytest.approx((0.0, 19.0))
    assert (d["hg"]["onset_ms"], d["hg"]["offset_ms"]) == pytest.approx((60.0, 109.0))
    assert d["gg"]["xcorr_r"] == pytest.approx(1.0) and d["gg"]["xcorr_lag_ms"] == 0.0
    summary = excitations.summarize(excitations.excitation_rows({("ppo", "L-1_t3", 0): ro,
                                                                 ("openloop", "L-1_t3", 0): ro}, ["ppo", "openloop"]))
    assert summary["ppo"]["hg"]["onset_ms"]["mean"] == pytest.approx(60.0)
    assert "| ppo | HG |" in excitations.format_table(summary)
