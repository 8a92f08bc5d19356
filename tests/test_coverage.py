"""agents.coverage: the ``ppo`` row's training trials, chosen to cover each individual's strikes."""

import sys
import pathlib

import numpy as np
import pytest

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[1]))

from agents.coverage import coverage_trials, farthest_point_order, strike_features  # noqa: E402
from agents.train import (AUGMENTED_TRAIN_TRIALS, COVERAGE_TRAIN_TRIALS, EVAL_TRIALS, TRAIN_TRIALS,  # noqa: E402
                          trials_by_id)


def test_farthest_point_order_adds_the_point_farthest_from_all_chosen_each_time():
    # On a line: from 0, the far end (10); then 4, 4 from its nearest chosen point; then 7, 3 from
    # its nearest (4 and 10), against 2's 2 and 1's 1.
    f = np.array([[0.0], [1.0], [2.0], [4.0], [7.0], [10.0]])
    assert farthest_point_order(f, [0], 4) == [0, 5, 3, 4]
    assert farthest_point_order(f, [], 2) == [0, 5]  # no start: from the first row
    # Columns are z-scored: the order does not depend on each feature's unit.
    g = np.random.default_rng(0).normal(size=(30, 4))
    assert farthest_point_order(g * [1.0, 1e3, 1e-3, 7.0], [2, 5], 12) == farthest_point_order(g, [2, 5], 12)


@pytest.mark.parametrize("features, start, n, match", [
    (np.array([[0.0], [np.nan]]), [0], 2, "finite"),
    (np.array([[0.0], [1.0]]), [0], 3, "n: 1..2"),
    (np.array([[0.0], [1.0]]), [0, 0], 2, "distinct"),
    (np.array([[0.0], [1.0]]), [5], 2, "distinct"),
])
def test_farthest_point_order_refuses_bad_input_naming_it(features, start, n, match):
    with pytest.raises(ValueError, match=match):
        farthest_point_order(features, start, n)


def test_the_held_out_trials_can_never_be_training_trials():
    with pytest.raises(ValueError, match="held out"):
        coverage_trials(("L-1_t1",), pool=[3, 4])
    assert not set(COVERAGE_TRAIN_TRIALS) & set(EVAL_TRIALS)


def test_coverage_train_trials_is_what_the_selection_gives_and_spans_its_individuals_strikes():
    c = COVERAGE_TRAIN_TRIALS
    assert len(c) == len(set(c)) == 24 and c[:6] == TRAIN_TRIALS
    # Trial by trial, as the row's sets are: the k-th pick of L-1, L-2, L-3 in turn.
    assert [t.split("_")[0] for t in c[6:]] == ["L-1", "L-2", "L-3"] * 6
    # Recomputed for one individual (59 synthesized trials; the others the same way).
    mine = coverage_trials(("L-1_t1", "L-1_t2"))
    assert mine == tuple(t for t in c if t.startswith("L-1_"))
    # The picks reach the pool's extremes of tongue depth: the deepest of the 59 draws is chosen,
    # and they span at least 80 % of the pool's range of every feature, more than the next draws
    # (t4-t9, the former set, AUGMENTED_TRAIN_TRIALS) do.
    pool = ["L-1_t1", "L-1_t2"] + [f"L-1_t{j}" for j in range(4, 61)]
    f = np.array([strike_features(t) for t in trials_by_id(pool)])

    def span(ids):
        k = [pool.index(t) for t in ids]
        return (f[k].max(0) - f[k].min(0)) / (f.max(0) - f.min(0))

    assert pool[int(np.argmin(f[:, 2]))] in mine
    former = [t for t in AUGMENTED_TRAIN_TRIALS if t.startswith("L-1_")]  # t1, t2, t4-t9
    assert np.all(span(mine) >= 0.8) and np.all(span(mine) >= span(former)), (span(mine), span(former))


def test_whole_strike_features_time_the_tongues_return_and_the_mouths_closing():
    from types import SimpleNamespace

    from agents.coverage import FEATURES, RETURN_FEATURES, whole_strike_features

    t = np.arange(8) * 0.01
    # Out to 10 mm at 30 ms, back within half of it (below 5 mm) first at 50 ms; a gap at 40 ms.
    x = np.array([0.0, 4.0, 8.0, 10.0, np.nan, 4.0, 1.0, 0.0]) * 1e-3
    gape = np.array([0.0, 0.4, 0.8, 0.6, 0.5, 0.3, 0.1, 0.0])  # peak at 20 ms, below 0.4 first at 50 ms
    tr = SimpleNamespace(time_s=t, gape_rad=gape, tongue_tip_xy_m=np.column_stack([x, np.zeros(8)]))
    f = whole_strike_features(tr)
    assert len(f) == len(FEATURES) + len(RETURN_FEATURES)
    assert np.array_equal(f[:4], strike_features(tr))
    assert f[4] == pytest.approx(0.05) and f[5] == pytest.approx(0.05)
    # A tongue that never comes back: its return is timed at the trial's end.
    tr.tongue_tip_xy_m[5:, 0] = 9e-3
    assert whole_strike_features(tr)[4] == pytest.approx(0.07)


def test_whole_strike_train_trials_is_what_the_selection_on_the_whole_strike_gives():
    from agents.coverage import whole_strike_features
    from agents.train import WHOLE_STRIKE_TRAIN_TRIALS

    w = WHOLE_STRIKE_TRAIN_TRIALS
    assert len(w) == len(set(w)) == 24 and w[:6] == TRAIN_TRIALS and not set(w) & set(EVAL_TRIALS)
    assert [t.split("_")[0] for t in w[6:]] == ["L-1", "L-2", "L-3"] * 6
    mine = coverage_trials(("L-1_t1", "L-1_t2"), features=whole_strike_features)
    assert mine == tuple(t for t in w if t.startswith("L-1_"))
    assert mine != tuple(t for t in COVERAGE_TRAIN_TRIALS if t.startswith("L-1_"))  # the way back changes the picks
