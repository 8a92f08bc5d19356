"""The paper's experiments (DESIGN §5): each verdict on the 2001 model (the experiments' default
plant), from the measured numbers, the same experiments on the mouth plant, and
``frogtongue reproduce --quick`` end to end on both plants."""

import csv
import math

import numpy as np
import pytest
from PIL import Image

import frogtongue
from frogtongue import experiments as ex
from frogtongue import fit, load_trials
from frogtongue.cli import main


@pytest.fixture(scope="module")
def gg():
    return ex.gg_sensitivity()


def test_gg_sensitivity_unchanged_at_zero_but_not_negligible_below_ten(gg):
    """Our plant: GG at 0 leaves the tip path within the 'negligible' band, as in the paper; but
    GG already moves it at scale 2 (peak C 0.4), not only from 10; large drive stops protraction."""
    by = gg.details["by_scale"]
    thr = gg.details["threshold_mm"]
    # the threshold is 15 % of the tip's own excursion and far above the numerical floor
    assert thr == pytest.approx(ex.NEGLIGIBLE_FRACTION * gg.details["excursion_mm"])
    assert gg.details["numerical_floor_rms_mm"] < 0.05 * thr
    assert by[1.0]["tip_rms_change_mm"] == 0.0
    assert by[0.0]["tip_rms_change_mm"] < thr and by[0.0]["negligible"]
    assert by[0.5]["negligible"]
    assert 1.0 < gg.details["first_non_negligible_scale"] < 10.0
    for s in (10.0, 20.0, 50.0, 100.0):
        assert by[s]["tip_rms_change_mm"] > 5 * thr
        assert by[s]["reach_mm"] < 0.0  # the tongue no longer passes the resting jaw tip
    # the input really is scaled (no clamp at 1): peak C grows with the scale
    assert by[100.0]["peak_excitation"] == pytest.approx(100 * by[1.0]["peak_excitation"], rel=1e-9)
    assert [c[2] for c in gg.claims] == ["agrees", "disagrees", "agrees"]
    assert gg.verdict == "partly"


def test_closing_torque_removed_jaw_and_tongue_paths_deviate():
    o = ex.closing_removed()
    with_, without = o.rows
    assert with_["mouth_closes"] and not without["mouth_closes"]
    assert without["peak_gape_deg"] > 1.5 * with_["peak_gape_deg"]
    assert o.details["jaw"]["relative"] > ex.NEGLIGIBLE_FRACTION
    assert o.details["tongue"]["relative"] > ex.NEGLIGIBLE_FRACTION
    assert o.details["tongue_protraction"]["relative"] > ex.NEGLIGIBLE_FRACTION
    assert o.verdict == "agrees"


def test_momentum_transfer_jaw_share_and_the_balance_closes():
    o = ex.momentum_transfer()
    d = o.details
    assert d["residual_rel"] < 0.01
    # the net terms add up to the momentum change over the window
    net = sum(d["net"].values())
    assert net == pytest.approx(-d["delta_h"], rel=0.02)
    assert d["protracting"]["jaw"] > 0.0
    assert d["share_jaw"] > 0.9
    assert d["share_jaw"] == pytest.approx(d["protracting"]["jaw"] / (d["protracting"]["jaw"] + d["protracting"]["gg"]))
    assert d["t_open_s"] == pytest.approx(0.002, abs=1e-4)
    assert 0.05 < d["t_reach_s"] < 0.12
    assert o.verdict == "agrees"


def test_momentum_terms_close_on_an_arbitrary_posture():
    """The decomposition's balance also closes away from the default strike (muscles active,
    tongue lifted), so the share is not an artefact of one configuration."""
    import frogtongue as ft

    p = ft.Plant.preset("mallett-2001")
    r = p.simulate(0.03, start_time_s=0.0, pulses=[], excitation={"gg": 1.0, "hg": 0.02},
                   initial_state={"q": [-0.4, 1.5, 0.2, -0.1]}, dt_s=1e-5, output_rate_hz=1e5)
    mt = ex.momentum_terms(r, p)
    scale = np.max(np.abs(mt["H"] - mt["H"][0]))
    assert np.max(np.abs(mt["residual"][2:-2] - mt["residual"][2])) < 5e-3 * scale


def test_tongue_shortening_is_not_reproduced_by_our_rigid_tongue():
    """Honest negative: the default GG burst does not shorten the straight rigid tongue before
    opening, and silencing it neither reduces the gape nor makes the tongue accordion."""
    o = ex.tongue_shortening()
    with_, without = o.rows[0], o.rows[1]
    assert with_["length_at_opening_rel"] == pytest.approx(1.0, abs=1e-3)
    assert without["length_at_opening_rel"] == pytest.approx(1.0, abs=1e-3)
    assert without["peak_gape_deg"] == pytest.approx(with_["peak_gape_deg"], rel=0.05)
    assert abs(without["accordion_index"] - with_["accordion_index"]) < 0.05
    assert with_["flipped"] and without["flipped"]
    assert o.verdict == "disagrees"


def test_tongue_shortening_on_the_soft_tongue_has_a_computed_verdict():
    """Experiment 5 on the mechanical puller: GG does shorten the soft segments before the tip
    passes the symphysis, yet silencing it opens the mouth wider (the measured, negative verdict
    of docs/experiments.md)."""
    o = ex.tongue_shortening_soft()
    assert o.key == "tongue_shortening_soft" and o.number == 5
    with_, without = o.rows[0], o.rows[1]
    assert with_["min_segments_rel"] <= 0.90 < without["min_segments_rel"]
    fails = without["peak_gape_deg"] < 0.9 * with_["peak_gape_deg"]
    accordions = without["accordion_index"] - with_["accordion_index"] > 0.05
    assert o.verdict == ("agrees" if fails and accordions else "partly" if fails or accordions else "disagrees")
    assert o.verdict == "disagrees"


def test_dynamic_stability_most_perturbed_strikes_still_protract():
    o = ex.dynamic_stability(n=20, seed=0, sweep=())
    main_rows = [r for r in o.rows if r["amplitude_multiple"] == 1.0]
    assert len(main_rows) == 20
    frac = np.mean([r["protracted"] for r in main_rows])
    assert frac >= 0.9
    assert o.details["fractions"][1.0][0] == pytest.approx(frac)
    # the perturbations respect the limits (jaw opens, tongue lifts) and are within the amplitude
    for r in main_rows:
        assert -3.0 - 1e-9 <= r["dq0_deg"] <= 0.0 and -3.0 - 1e-9 <= r["dq1_deg"] <= 0.0
        assert all(abs(r[f"du{i}_rad_s"]) <= 3.0 for i in range(4))
    assert o.verdict == "agrees"
    again = ex.dynamic_stability(n=20, seed=0, sweep=())
    assert [r["reach_mm"] for r in again.rows] == [r["reach_mm"] for r in o.rows]


@pytest.mark.parametrize("family", ["mallett-2001", "litoria-caerulea"])
def test_table1_on_each_plants_shipped_trials_with_a_tiny_budget(family):
    trials = load_trials(family=family)
    o = ex.table1(family=family, population=8, generations=3, seed=0)
    assert [r["trial"] for r in o.rows] == [t.id for t in trials]
    assert o.details["synthetic"]
    for r in o.rows:
        tr = next(t for t in trials if t.id == r["trial"])
        assert r["plant"] == fit.plant_for_trial(tr).name == frogtongue.family_preset(tr.individual, family)
        for k in fit.SERIES:
            assert r[f"r2_{k}"] is None or 0.0 <= r[f"r2_{k}"] <= 1.0 + 1e-12
        assert 345 <= r["opening_torque_dyn_cm"] <= 585 and 271 <= r["closing_torque_dyn_cm"] <= 549
        assert 0.4 <= r["opening_onset_ms"] <= 10 and 15 <= r["closing_onset_ms"] <= 35
    for k in fit.SERIES:
        v = [r[f"r2_{k}"] for r in o.rows]
        assert o.details["ranges"][k][:2] == (min(v), max(v))
    # the verdict follows from the claims by the stated rule
    assert o.verdict == ex._combine([c[2] for c in o.claims])


def test_momentum_balance_on_the_mouth_plant_needs_the_contact_term():
    """On the mouth plant the tongue-bone contacts act about S: with their moment the balance
    closes as on the 2001 model; without it, it misses by far more than the 1 % criterion."""
    p = frogtongue.Plant.preset("litoria-caerulea")
    o = ex.momentum_transfer(p)
    d = o.details
    assert "contact" in d["net"] and d["residual_rel"] < 0.01
    assert sum(d["net"].values()) == pytest.approx(-d["delta_h"], rel=0.02)
    mt = ex.momentum_terms(ex._momentum_run(p), p)
    rhs = mt["rhs"] - mt["terms"]["contact"]
    res = (mt["H"] - mt["H"][0]) - ex._cumtrapz(rhs, mt["t"])
    assert np.max(np.abs(res)) > 0.05 * np.max(np.abs(mt["H"] - mt["H"][0]))
    # the 2001 model has no contact term at all
    assert "contact" not in ex.momentum_transfer().details["net"]


def test_the_mouth_plant_runs_every_experiment_2_to_6():
    outs = ex.run_plants(("litoria-caerulea",), quick=True)["litoria-caerulea"]
    assert [o.number for o in outs] == [1, 2, 3, 4, 5, 6]
    by = {o.key: o for o in outs}
    assert by["table1"].rows[0]["plant"] == "L-1"
    # the same verdict rules, measured on the mouth plant (docs/experiments.md)
    assert by["closing_removed"].verdict == "agrees" and by["momentum_transfer"].verdict == "agrees"
    assert by["tongue_shortening"].verdict == "disagrees" and by["dynamic_stability"].verdict == "agrees"
    # GG matters later on the mouth plant than on the 2001 model (s = 5 vs 2), still below 10
    assert by["gg_sensitivity"].details["first_non_negligible_scale"] == 5.0
    assert by["gg_sensitivity"].verdict == "partly"


def test_reproduce_quick_writes_every_artifact_for_both_plants(tmp_path, capsys):
    out = tmp_path / "report"
    assert main(["reproduce", "--quick", "--out", str(out)]) == 0
    printed = capsys.readouterr().out
    top = (out / "report.md").read_text(encoding="utf-8")
    keys = ["table1", "gg_sensitivity", "closing_removed", "momentum_transfer", "tongue_shortening",
            "dynamic_stability"]
    for fam in ex.PLANT_FAMILIES:
        report = (out / fam / "report.md").read_text(encoding="utf-8")
        for n, key in enumerate(keys, start=1):
            with open(out / fam / f"{n}-{key}.csv", newline="", encoding="utf-8") as fh:
                rows = list(csv.DictReader(fh))
            assert rows, (fam, key)
            with Image.open(out / fam / f"{n}-{key}.png") as im:
                assert im.format == "PNG" and im.size[0] > 300
            assert f"## {n}." in report and f"({n}-{key}.png)" in report
            assert f"<{fam}> [{n}]" in printed
        assert f"plant = {fam}" in report and f"({fam}/report.md)" in top
        with open(out / fam / "1-table1.csv", newline="", encoding="utf-8") as fh:
            assert len(list(csv.DictReader(fh))) == len(load_trials(family=fam))
        with open(out / fam / "6-dynamic_stability.csv", newline="", encoding="utf-8") as fh:
            assert all(math.isfinite(float(r["reach_mm"])) for r in csv.DictReader(fh))
    # 6 experiments on 2 plants, and experiment 5 again on the soft tongue
    assert printed.count("verdict:") == 13 and printed.count("side by side:") == 6
    assert "[5] rigid vs soft tongue: mallett-2001 DISAGREES | litoria-caerulea DISAGREES | " \
           f"{ex.SOFT_PLANT} DISAGREES" in printed
    soft_dir = out / ex.SOFT_PLANT
    assert "Tongue shortening on the soft tongue" in (soft_dir / "report.md").read_text(encoding="utf-8")
    with open(soft_dir / "5-tongue_shortening_soft.csv", newline="", encoding="utf-8") as fh:
        assert [float(r["min_segments_rel"]) < 0.9 for r in csv.DictReader(fh)][0]
    for line in printed.splitlines():
        if line.strip().startswith("verdict:"):
            assert line.split()[1].lower() in ex.VERDICTS
    # side by side: GG partly and shortening disagrees on both plants, as measured
    assert "| mallett-2001 verdict | litoria-caerulea verdict |" in top
    row2 = top.split("| 2 |")[1].split("\n")[0]
    assert row2.count("**partly**") == 2 and row2.strip().endswith("| no |")
    assert top.split("| 5 |")[1].split("\n")[0].count("**disagrees**") == 2
    assert "[2] side by side: mallett-2001 PARTLY | litoria-caerulea PARTLY" in printed
