"""The robot experiment, calibrated (experiments/hardware.py): the move time
is fitted on one of the paper's four figures and the other three are
predicted with it; the claims judge the predictions."""
import copy
import json

import numpy as np
import pytest

from tripatrol.experiments import claims as C, hardware, plots, report
from tripatrol.experiments.plan import HW_FIT, PAPER, Plan, make_plan, move_distance
from tripatrol.experiments.runs import load_env


@pytest.fixture(autouse=True)
def _cache(tmp_path_factory, monkeypatch):
    monkeypatch.setenv("TRIPATROL_CACHE", str(tmp_path_factory.getbasetemp() / "cache"))


def test_fit_takes_the_closest_mean():
    f = hardware.fit({10: 300.0, 12: 360.0, 14: 420.0}, 370.0)
    assert f["move_rounds"] == 12 and f["mean"] == 360.0
    assert f["error"] == pytest.approx(360 / 370 - 1)
    assert f["interpolated"] == pytest.approx(12 + 10 / 60 * 2)  # towards 14, where the curve crosses 370
    assert not f["at_edge"]
    f = hardware.fit({10: 300.0, 12: 360.0, 14: 420.0}, 335.0)
    assert f["move_rounds"] == 12 and f["interpolated"] == pytest.approx(12 - 25 / 60 * 2)
    # a tie goes to the smaller (faster) move time; an exact hit interpolates to itself
    assert hardware.fit({1: 90.0, 2: 110.0}, 100.0)["move_rounds"] == 1
    assert hardware.fit({1: 90.0, 2: 110.0, 3: 130.0}, 110.0)["interpolated"] == 2.0
    # a falling curve too, and the closest is not the first or the last
    assert hardware.fit({5: 900.0, 6: 700.0, 7: 100.0}, 650.0)["move_rounds"] == 6
    # beyond the grid: the end, flagged, nothing to interpolate
    f = hardware.fit({10: 300.0, 12: 360.0, 14: 420.0}, 500.0)
    assert f["move_rounds"] == 14 and f["at_edge"] and f["interpolated"] is None


class FakeRun:
    """What analyse reads of a RunOutcome: the mean worst idleness of each
    phase's tail is value(policy, phase, move_rounds, seed)."""

    def __init__(self, spec, value, T):
        self.spec, self.value, self.T = spec, value, T
        self.idleness = np.arange(4)

    def idleness_in(self, a, b):
        ph = 1 if b == self.T else 2
        v = self.value(self.spec.policy, ph, self.spec.move_rounds, self.spec.seed, self.spec.loss > 0)
        return np.asarray([v - 1.0, v + 1.0])

    def rounds_per_move(self, a, b):
        return self.spec.move_rounds + 2.0


# per figure: a slope in move rounds (the paper: LRV-v 984 / 365, LFV-e 750 / 485)
SLOPES = {("lrv-v", 1): 40.0, ("lrv-v", 2): 10.0, ("lfv-e", 1): 31.0, ("lfv-e", 2): 20.0}
GRID = (20, 22, 24, 26, 28, 30)


def _linear(p, ph, m, seed, robot_like):
    # robot-like seeds 0 and 1 differ by 2; the ideal run sits 5 lower
    return SLOPES[(p, ph)] * m + (2.0 * seed if robot_like else -5.0)


def _analysed(value=_linear, grid=GRID):
    plan = Plan(hw_move_grid=grid, hw_seeds=2)
    env = load_env("hardware16")
    specs = hardware.specs(plan, env)
    runs = {s.tag: FakeRun(s, value, plan.hw_phase_rounds) for s in specs}
    assert len(runs) == len(specs) == len(grid) * 2 * (1 + plan.hw_seeds)  # tags unique
    return plan, env, hardware.analyse(plan, runs, env)


def test_specs_cover_the_grid_in_both_conditions():
    plan = make_plan(quick=True)
    specs = hardware.specs(plan, load_env("hardware16"))
    rl = [s for s in specs if s.loss > 0]
    assert {s.move_rounds for s in specs} == set(plan.hw_move_grid)
    assert all(s.async_rounds and s.loss == plan.hw_loss for s in rl)
    assert len(rl) == len(plan.hw_move_grid) * 2 * plan.hw_seeds
    assert all(s.additions == ((plan.hw_phase_rounds, 2),) and s.rounds == 2 * plan.hw_phase_rounds for s in specs)
    assert len(make_plan().hw_move_grid) > len(plan.hw_move_grid)


def test_the_fit_and_the_predictions_use_the_fitted_move_time():
    assert HW_FIT == ("lfv-e", 1)
    _, env, h = _analysed()
    ft = h["fit"]
    # LFV-e, one robot: 31 m + 1 (mean of seeds 0 and 1) closest to 750 at m = 24 (745), not 26 (807)
    assert ft["move_rounds"] == 24 and ft["figure"] == "lfv-e/1" and ft["paper"] == 750
    assert ft["mean"] == pytest.approx(745.0)
    assert ft["interpolated"] == pytest.approx(24 + 5 / 62 * 2)
    assert ft["speed_m_s"] == pytest.approx(move_distance(env) / (24 * 0.5))
    assert ft["rounds_per_move"] == 26.0
    for (p, ph), a in SLOPES.items():
        x = h["predictions"][hardware.figure(p, ph)]
        assert x["mean"] == pytest.approx(a * 24 + 1.0) and x["std"] == pytest.approx(1.0)
        assert x["ideal"] == pytest.approx(a * 24 - 5.0)
        assert x["paper"] == PAPER["hardware"][p][ph - 1]
        assert x["fit"] == ((p, ph) == HW_FIT)
    assert h["speedup"]["lrv-v"]["predicted"] == pytest.approx((40 * 24 + 1) / (10 * 24 + 1))
    # each figure fitted alone: LRV-v with 3 robots (10 m + 1 = 365) is off the grid's top
    assert h["alone"]["lrv-v/1"]["move_rounds"] == 24  # 961 against 984
    assert h["alone"]["lrv-v/3"]["move_rounds"] == 30 and h["alone"]["lrv-v/3"]["at_edge"]


def test_a_different_curve_moves_the_fit_and_the_predictions():
    def shifted(p, ph, m, seed, rl):
        return _linear(p, ph, m, seed, rl) + (124.0 if (p, ph) == HW_FIT else 0.0)

    _, _, h = _analysed(shifted)
    assert h["fit"]["move_rounds"] == 20  # 31 x 20 + 125 = 745
    assert h["predictions"]["lrv-v/1"]["mean"] == pytest.approx(40 * 20 + 1)


def test_the_sensitivity_table_is_the_curves():
    _, _, h = _analysed()
    s = C.hardware_sensitivity(h, k=4)
    assert [r["move_rounds"] for r in s["rows"]] == [20, 22, 24, 26, 28]
    for r in s["rows"]:
        m = r["move_rounds"]
        for (p, ph), a in SLOPES.items():
            x = r["figures"][hardware.figure(p, ph)]
            want = a * m + 1.0
            assert x["mean"] == pytest.approx(want)
            assert x["close"] == (abs(want / PAPER["hardware"][p][ph - 1] - 1) <= C.HW_TOLERANCE)
    # within 25% of the paper: LRV-v 1 robot 40 m + 1 in [738, 1230]: all of 20..30;
    # LRV-v 3 robots 10 m + 1 >= 273.75: m = 28, 30; LFV-e 3 robots 20 m + 1 in [363.75, 606.25]: 20..30
    assert s["ranges"]["lrv-v/1"] == [[20, 30]]
    assert s["ranges"]["lrv-v/3"] == [[28, 30]]
    assert s["ranges"]["lfv-e/3"] == [[20, 30]]
    grid = [1, 2, 3, 4, 5, 9, 11]
    assert C._runs_of(grid, [True, True, True, False, True, True, False]) == [[1, 3], [5, 9]]
    assert C._runs_of(grid, [False] * 6 + [True]) == [[11, 11]] and C._runs_of(grid, [False] * 7) == []
    assert [r["move_rounds"] for r in C.hardware_sensitivity(h, k=0)["rows"]] == [24]


def _verdict(M, cid):
    return next(r for r in C.evaluate(M) if r["id"] == cid)["verdict"]


def test_claims_judge_the_predictions_with_the_tolerance():
    _, _, h = _analysed()
    M = {"hardware": h}
    # at m = 24: LRV-v 961 (-2%) and 241 (-34%): one of two; LFV-e 3 robots 481 (-1%); the order holds
    assert _verdict(M, "hardware-lrv-v") == "partly"
    assert _verdict(M, "hardware-lfv-e") == "reproduces"
    assert _verdict(M, "hardware-order") == "reproduces"
    row = next(r for r in C.evaluate(M) if r["id"] == "hardware-lfv-e")
    assert "[used for the fit]" in row["measured"] and "24 rounds of motion" in row["measured"]
    # the verdicts follow the numbers, and the same from results.json
    assert [r["verdict"] for r in C.evaluate(json.loads(json.dumps(M)))] == [r["verdict"] for r in C.evaluate(M)]
    pr = h["predictions"]
    pr["lrv-v/3"]["mean"] = 365 * (1 + C.HW_TOLERANCE) - 0.1
    assert _verdict(M, "hardware-lrv-v") == "reproduces"
    pr["lrv-v/1"]["mean"] = pr["lrv-v/3"]["mean"] = 365 * (1 - C.HW_TOLERANCE) - 0.1
    assert _verdict(M, "hardware-lrv-v") == "does not reproduce"
    # the fit figure is never judged: LFV-e follows its 3-robot prediction only
    pr["lfv-e/1"]["mean"] = 10.0
    assert _verdict(M, "hardware-lfv-e") == "reproduces"
    pr["lfv-e/3"]["mean"] = 485 * (1 + C.HW_TOLERANCE) + 0.1
    assert _verdict(M, "hardware-lfv-e") == "does not reproduce"
    # the order: LRV-v (now 273) below LFV-e with 3 robots, but LFV-e (10) below LRV-v with one
    assert _verdict(M, "hardware-order") == "reproduces"
    pr["lfv-e/1"]["mean"] = 2000.0
    assert _verdict(M, "hardware-order") == "partly"
    # a fit that does not reach the paper's figure calibrates nothing
    M2 = copy.deepcopy(M)
    M2["hardware"]["fit"]["at_edge"] = True
    for cid in ("hardware-lrv-v", "hardware-lfv-e", "hardware-order"):
        assert _verdict(M2, cid) == "not measured"


def test_the_report_and_the_figure(tmp_path):
    _, _, h = _analysed()
    md = report._hardware({"hardware": h}, {"hardware": "hardware.png"})
    assert "**fitted on LFV-e, 1 robot (750 rounds, *paper*)**" in md
    assert "**24 rounds of motion per move**" in md
    assert "*paper* 1 / 3" in md and "984 / 365" in md and "24 (fit)" in md
    assert f"**{h['fit']['speed_m_s']:.3f} m/s**" in md
    out = tmp_path / "hardware.png"
    plots.hardware(h, PAPER["hardware"], str(out))
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_a_small_real_calibration():
    # the emulator itself, short phases: the fit figure grows with the move time,
    # and the fit is the grid value closest to the paper's
    plan = Plan(hw_phase_minutes=2.0, hw_tail_minutes=1.0, hw_seeds=2, hw_move_grid=(1, 3, 5))
    from tripatrol.experiments.runs import patrol_run
    env = load_env("hardware16")
    runs = {s.tag: patrol_run(s) for s in hardware.specs(plan, env)}
    h = hardware.analyse(plan, runs, env)
    c = hardware.curve(h["curves"]["robot-like"], *HW_FIT)
    assert c[5] > c[1]
    target = PAPER["hardware"][HW_FIT[0]][HW_FIT[1] - 1]
    assert h["fit"]["move_rounds"] == min(c, key=lambda m: abs(c[m] - target))
    for x in h["predictions"].values():
        assert x["mean"] == hardware.curve(h["curves"]["robot-like"], x["policy"], x["phase"])[h["fit"]["move_rounds"]]
