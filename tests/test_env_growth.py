"""chain4 growth: the paper's quadratic example, measured."""
import json

import pytest

from tripatrol.cli import main
from tripatrol.worstcase.growth import fit_growth, measure_growth, parse_ks


def test_parse_ks():
    assert parse_ks("1..4") == [1, 2, 3, 4]
    assert parse_ks("1..16:x2") == [1, 2, 4, 8, 16]
    assert parse_ks("8,2,4") == [2, 4, 8]


def test_fit_recovers_laws():
    ks = [1, 2, 4, 8, 16]
    p, e, best = fit_growth(ks, [3 * k ** 2 for k in ks])
    assert best.law == "power" and best.b == pytest.approx(2) and best.a == pytest.approx(3)
    p, e, best = fit_growth(ks, [5 * 1.5 ** k for k in ks])
    assert best.law == "exponential" and best.b == pytest.approx(1.5)


@pytest.mark.parametrize("policy", ["lrv-e", "lrv-v", "lfv-e"])
def test_chain4_cover_time_is_quadratic(policy):
    g = measure_growth("chain4", policy, [2, 4, 8, 16, 32])
    power, expo, best = g.fits["cover_time"]
    assert best.law == "power"
    assert 1.8 <= power.b <= 2.3, power
    # ... while after the cover the refresh time is linear in K (an Euler-like tour)
    assert g.fits["max_refresh"][0].b < 1.3


def test_chain4_lfv_v_refresh_is_quadratic():
    g = measure_growth("chain4", "lfv-v", [2, 4, 8, 16, 32])
    power = g.fits["max_refresh"][0]
    assert g.fits["max_refresh"][2].law == "power"
    assert 1.7 <= power.b <= 2.3, power


def test_strip_is_linear():
    g = measure_growth("strip", "lrv-v", [2, 4, 8, 16])
    assert g.fits["max_refresh"][0].b == pytest.approx(1, abs=0.15)
    assert g.fits["cover_time"][0].b == pytest.approx(1, abs=0.15)


def test_cli_growth(tmp_path, capsys):
    plot = tmp_path / "g.png"
    assert main(["env", "growth", "chain4", "--policy", "lrv-e", "--k", "1..8", "-o", str(plot)]) == 0
    out = capsys.readouterr().out
    assert "cover time:" in out and "K^" in out
    data = plot.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 10000
    assert main(["env", "growth", "chain4", "--policy", "lfv-v", "--k", "2,4,8", "--json"]) == 0
    obj = json.loads(capsys.readouterr().out)
    assert [r["k"] for r in obj["rows"]] == [2, 4, 8]
    assert [r["n"] for r in obj["rows"]] == [8, 16, 32]
    assert obj["fits"]["max_refresh"]["best"] in ("power", "exponential")


def test_lfv_v_refresh_is_unbounded_in_time():
    """The finding docs/ENVIRONMENTS.md reports: on the dual of a strip of 4
    triangles (a path) and on chain4:2 (8 triangles), LFV-v's maximum refresh
    time over (t/2, t] keeps growing, like 2 sqrt(t): no function of n bounds it."""
    from tripatrol.env import build
    from tripatrol.sim import run_graph
    for name in ("strip:2", "chain4:2"):
        env = build(name)
        vals = [run_graph(env.graph, "lfv-v", starts=env.start, steps=t, window=(t // 2, t)).max_refresh
                for t in (10**3, 10**4, 10**5, 10**6)]
        assert vals == sorted(vals) and len(set(vals)) == 4
        for t, v in zip((10**3, 10**4, 10**5, 10**6), vals):
            assert 1.8 * t ** 0.5 <= v <= 2.3 * t ** 0.5, (name, t, v)
    # while LRV-v, LRV-e and LFV-e settle: the same windows give the same value
    env = build("chain4:2")
    for p in ("lrv-v", "lrv-e", "lfv-e"):
        vals = {run_graph(env.graph, p, starts=env.start, steps=t, window=(t // 2, t)).max_refresh
                for t in (10**3, 10**5)}
        assert len(vals) == 1, (p, vals)
