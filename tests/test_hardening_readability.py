"""What people read: `log show` times and "none", `log stats` robot ids,
`env show` legend and a directory given as the picture, the report's
figures (Fig. 4d's linear panel, coinciding lines, colour bars) and the
report's citation of the claims module."""
import os
import re

import pytest

from helpers.logutil import standin_rounds, wire
from tripatrol import protocol
from tripatrol._core import lib
from tripatrol.cli import main
from tripatrol.experiments import plots, report
from tripatrol.logs.capture import Capture
from tripatrol.logs.mcapio import LogWriter

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


@pytest.fixture
def figures(monkeypatch):
    """The figures the plotting functions make, kept instead of saved."""
    import matplotlib.pyplot as plt
    kept = []

    def keep(fig, path, *a, **kw):
        kept.append(fig)
    monkeypatch.setattr(plots, "_save", keep)
    from tripatrol.env import draw
    monkeypatch.setattr(draw, "_save", keep)
    yield kept
    for f in kept:
        plt.close(f)


# ---- log show / stats -------------------------------------------------------------------

def test_log_show_prints_dates_and_none(tmp_path, capsys):
    path = str(tmp_path / "s.mcap")
    rounds, produced = standin_rounds(robot=3, n=30)
    cap = Capture(LogWriter(path, protocol.get(), "test"), protocol.get())
    cap.feed_bytes(wire(produced))
    cap.finish()
    assert main(["log", "show", path]) == 0
    out = capsys.readouterr().out
    lines = out.splitlines()
    assert lines and all(re.match(r"\d{4}-\d\d-\d\d \d\d:\d\d:\d\d\.\d{3}Z  robot ", l) for l in lines)
    assert "subject=none" in out and "tri=none" in out and "cur=none" in out
    assert f"={lib.TP_TRI_NONE}" not in out and f"subject={lib.TP_ROBOT_NONE}" not in out
    assert main(["log", "stats", path]) == 0
    out = capsys.readouterr().out
    assert re.search(r"^robot ids +3$", out, re.M)


# ---- env show -----------------------------------------------------------------------

def test_env_show_has_a_legend(tmp_path, figures):
    assert main(["env", "show", "paper193", "-o", str(tmp_path / "e.png")]) == 0
    texts = [t.get_text() for ax in figures[0].axes if ax.get_legend() for t in ax.get_legend().get_texts()]
    assert any("dual graph" in t for t in texts) and any("owner" in t for t in texts)
    assert any("triangulation" in t for t in texts)


def test_env_show_to_a_directory_says_so(tmp_path, capsys):
    assert main(["env", "show", "paper193", "-o", str(tmp_path)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "is a directory" in err[0] and "unknown picture format" not in err[0]


# ---- the report's figures ------------------------------------------------------------

def _fig4d():
    rs = [1, 2, 4, 8]
    val = {"lrv-v": [1000, 520, 270, 140], "lfv-v": [1100, 560, 290, 150], "lrv-e": [1000, 520, 270, 140],
           "lfv-e": [1200, 600, 300, 160], "random": [40000, 20000, 9000, 4000], "rotor": [30000, 1500, 300, 150]}
    table = {p: {str(r): {"avg": {"mean": v, "min": 0.9 * v, "max": 1.1 * v}} for r, v in zip(rs, vs)}
             for p, vs in val.items()}
    return {"robots": rs, "rounds_per_move_1": 3.0, "n": 193, "table": table, "env": "paper193",
            "placements": 1, "best_single": {"avg": 1000, "policy": "lrv-v"}}


def test_fig4d_linear_panel_is_scaled_to_the_local_policies(figures):
    plots.fig4d(_fig4d(), None, "x.png")
    ax = figures[0].axes[0]
    top = ax.get_ylim()[1]
    assert 1200 * 1.1 <= top <= 2000  # the local policies fill the panel
    labels = [h.get_label() for h in ax.get_lines()]
    assert any(l.startswith("random above the panel") for l in labels)
    assert any(l.startswith("rotor above the panel") for l in labels)


def _worst():
    rows = [{"k": k, "n": 4 * k, "d": 2 * k, "max_refresh": 10 * k, "cover_time": 7 * k} for k in (1, 2, 4)]
    other = [dict(r, max_refresh=30 * r["k"]) for r in rows]
    by_n = {str(n): {"max_refresh": 2 * n, "d": n - 1} for n in range(2, 8)}
    return {"growth": {"lrv-v": {"rows": rows}, "lfv-v": {"rows": other}, "lrv-e": {"rows": rows},
                       "lfv-e": {"rows": other}},
            "search": {p: {"best_by_n": by_n} for p in ("lrv-v", "lfv-v", "lrv-e", "lfv-e")},
            "search_params": {"max_evals": 10}}


def test_coinciding_lines_both_show(figures):
    plots.worstcases(_worst(), "x.png")
    for ax in figures[0].axes:
        lines = {l.get_label(): l for l in ax.get_lines()}
        v = next(l for k, l in lines.items() if k.startswith("LRV-V") and "cover" not in k)
        e = next(l for k, l in lines.items() if k.startswith("LRV-E") and "cover" not in k)
        # the later one is named as the same, and the two are drawn differently
        assert "(= LRV-V)" in e.get_label()
        assert (v.get_marker(), v.get_linewidth()) != (e.get_marker(), e.get_linewidth())
        assert v.get_linewidth() > e.get_linewidth()  # the one underneath is the wider


def test_walks_have_a_colour_bar(figures):
    from tripatrol.env import resolve
    env = resolve("paper193")
    walk = list(range(0, 40))
    plots.walk(env, walk, "x.png", "trace")
    fig = figures[0]
    assert len(fig.axes) == 2  # the picture and its colour bar
    assert "move" in fig.axes[1].get_ylabel()


def test_the_report_cites_the_claims_module_where_it_is():
    text = report._claims([])
    cited = re.search(r"`([^`]*claims\.py)`", text).group(1)
    assert os.path.isfile(os.path.join(ROOT, cited)), cited
