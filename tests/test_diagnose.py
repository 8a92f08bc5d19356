"""agents.diagnose: where in the strike a tracking run loses it (the flip out, or the way back)."""

import json
import pathlib
import sys

import numpy as np
import pytest

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[1]))

import frogtongue as ft  # noqa: E402
from agents import diagnose  # noqa: E402


def _trial(tid="L-1_t3"):
    return {t.id: t for t in ft.load_trials()}[tid]


def _filled(a):
    """The reference's gaps filled by linear interpolation, column by column (an episode has none)."""
    a = np.array(a, dtype=float)
    i = np.arange(len(a))
    for c in range(a.shape[1]):
        ok = np.isfinite(a[:, c])
        a[:, c] = np.interp(i, i[ok], a[ok, c])
    return a


def _episode(tr, tip, ret=-10.0):
    gape = _filled(np.asarray(tr.gape_rad, dtype=float)[:, None])[:, 0]
    return {"time_s": np.asarray(tr.time_s, dtype=float), "tongue_tip_xy_m": tip, "gape_rad": gape, "return": ret}


def test_an_episode_on_the_reference_path_tracks_it():
    tr = _trial()
    out = diagnose.strike_outcome(_episode(tr, _filled(tr.tongue_tip_xy_m)), tr)
    assert out["outcome"] == "tracked" and not out["lost"]
    assert out["outward_error_m"] == pytest.approx(0.0, abs=1e-12)
    assert out["return_error_m"] == pytest.approx(0.0, abs=1e-12)
    assert out["excursion_ratio"] == pytest.approx(1.0)


def test_a_tongue_that_stays_in_misses_the_flip():
    tr = _trial()
    ref = _filled(tr.tongue_tip_xy_m)
    out = diagnose.strike_outcome(_episode(tr, np.repeat(ref[:1], len(ref), axis=0)), tr)
    assert out["outcome"] == "flip missed", out
    assert out["outward_error_m"] > diagnose.FLIP_MISSED_MIN_OUTWARD_ERROR_M
    assert out["excursion_ratio"] == 0.0


def test_a_tongue_left_out_after_its_peak_is_a_failed_retraction():
    # The reference's path out, then held where the reference is farthest from its start.
    tr = _trial()
    ref = _filled(tr.tongue_tip_xy_m)
    k = int(np.argmax(np.hypot(ref[:, 0] - ref[0, 0], ref[:, 1] - ref[0, 1])))
    tip = ref.copy()
    tip[k:] = ref[k]
    out = diagnose.strike_outcome(_episode(tr, tip), tr)
    assert out["outcome"] == "retraction failed", out
    assert out["outward_error_m"] == pytest.approx(0.0, abs=1e-12)
    assert out["return_error_m"] > diagnose.RETRACTION_FAILED_MIN_RETURN_ERROR_M
    # Lost is the return's verdict, beside the paths' (the same paths, two returns).
    assert diagnose.strike_outcome(_episode(tr, tip, ret=diagnose.LOST_RETURN - 1), tr)["lost"]
    assert not diagnose.strike_outcome(_episode(tr, tip, ret=diagnose.LOST_RETURN), tr)["lost"]


def test_an_episode_outside_the_reference_is_refused():
    tr = _trial()
    ep = _episode(tr, _filled(tr.tongue_tip_xy_m))
    ep["time_s"] = ep["time_s"] + 10.0
    with pytest.raises(ValueError, match="fewer than 2 reference frames"):
        diagnose.strike_outcome(ep, tr)


def test_the_shipped_ppo_policy_tracks_l1_t3_with_the_main_jobs_return(tmp_path, capsys):
    from agents.compare import PRETRAINED_DIR

    folder = PRETRAINED_DIR / "ppo_s0"
    expected = json.loads((PRETRAINED_DIR / "expected.json").read_text())["ppo_s0"]  # its L-1_t3 episode
    path = tmp_path / "d.json"
    assert diagnose.main([str(folder), "--trials", "L-1_t3", "--json", str(path)]) == 0
    (row,) = json.loads(path.read_text())
    assert row["trial"] == "L-1_t3" and row["outcome"] == "tracked" and not row["lost"]
    assert row["return"] == pytest.approx(expected, rel=1e-3)  # torch's CPU kernels may move the last digits
    assert "0 of 1 runs lost the strike" in capsys.readouterr().out


def test_a_policy_for_another_task_is_refused():
    from agents.compare import PRETRAINED_DIR

    with pytest.raises(ValueError, match="not a tracking env"):
        diagnose.diagnose(PRETRAINED_DIR / "prey_ppo_s0", ["L-1_t3"])
