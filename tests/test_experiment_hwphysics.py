"""The robot experiment predicted from physics (experiments/hwphysics.py):
the cruise speed fitted on one figure, the other three predicted, the
sampled layouts (env hw16:SEED) and the report's section, on the quick
plan."""
import numpy as np
import pytest

from tripatrol.env import build, mesh
from tripatrol.errors import TripatrolError
from tripatrol.experiments import hwphysics, report
from tripatrol.experiments.plan import HW_FIT, PAPER, make_plan
from tripatrol.experiments.runs import patrol_run


@pytest.fixture(scope="module")
def analysed():
    plan = make_plan(quick=True)
    runs = {s.tag: patrol_run(s) for s in hwphysics.fit_specs(plan)}
    cruise = hwphysics.fit(plan, runs)["fit"]["cruise_mms"]
    lay = {s.tag: patrol_run(s) for s in hwphysics.layout_specs(plan, cruise)}
    return plan, runs, hwphysics.analyse(plan, runs, lay)


def test_the_layouts_are_plausible_and_repeatable():
    for seed in range(1, 13):
        e = build(f"hw16:{seed}")
        assert e.robots == 16 and e.n >= 18
        assert mesh.angles_deg(e.points, e.triangles).min() >= 20
        assert mesh.side_lengths(e.points, e.triangles).max() <= 2.0
        e.graph.require_connected("layout")
        assert 0.4 <= e.extra["family"]["spacing_m"] <= 0.6
    a, b = build("hw16:5"), build("hw16:5")
    assert np.array_equal(a.points, b.points)
    assert not np.array_equal(build("hw16:6").points, a.points)
    with pytest.raises(TripatrolError, match="expected the form hw16:SEED"):
        build("hw16:1:2")


def test_the_fit_picks_the_speed_closest_to_the_fit_figure(analysed):
    plan, runs, h = analysed
    ft = h["fit"]
    key = f"{HW_FIT[0]}/{1 if HW_FIT[1] == 1 else 3}"
    means = {c: h["curves"][c][key]["value"]["mean"] for c in h["grid"]}
    assert ft["cruise_mms"] == min(means, key=lambda c: (abs(means[c] - ft["paper"]), c))
    # faster patrollers, shorter idleness: the curve falls with the speed
    assert means[h["grid"][0]] > means[h["grid"][-1]]


def test_predictions_layouts_and_the_split(analysed):
    plan, runs, h = analysed
    preds, lay, imp = h["predictions"], h["layouts"], h["implied"]
    assert len(preds) == 4 and sum(v["fit"] for v in preds.values()) == 1
    for key, v in preds.items():
        p, ph = v["policy"], v["phase"]
        assert v["paper"] == PAPER["hardware"][p][ph - 1]
        assert v["value"]["count"] == plan.hw_seeds and v["value"]["std"] >= 0
        L = lay[key]
        assert len(L["values"]) == plan.hw_layouts and L["min"] <= L["mean"] <= L["max"]
        assert L["paper_inside"] == (L["min"] <= v["paper"] <= L["max"])
        # figure = idleness in moves x rounds a move, both measured
        assert imp[key]["idleness_moves"] * imp[key]["rounds_per_move"] == pytest.approx(v["value"]["mean"])
    assert h["verdict"]["held_out"] == [k for k, v in preds.items() if not v["fit"]]


def test_the_report_section(analysed):
    plan, runs, h = analysed
    hw_calibrated = {"predictions": {k: {"mean": 1.0} for k in h["predictions"]}}
    text = report._hardware_physics({"hardware_physics": h, "hardware": hw_calibrated})
    assert "## 3b. The robot experiment predicted from physics" in text
    assert f"{h['fit']['cruise_mms']} mm/s" in text
    assert "**Verdict.**" in text and "rounds/move the paper needs" in text
