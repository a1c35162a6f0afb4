"""`tripatrol sweep plot`: the figure's content (means and error bars over
seeds, one line per hue, one subplot per facet, failed cells left out) and
the one-line errors for what would make it wrong."""
import math

import numpy as np
import pandas as pd
import pytest

from helpers.clirun import cli, one_line_error
from tripatrol.errors import TripatrolError
from tripatrol.sweep import results
from tripatrol.sweep.plot import plot, points


def _results(rows):
    """A RESULTS table with every column and dtype the sweep writes (kernel
    cells), from dicts of what differs."""
    base = dict(mode="kernel", env="paper193", policy="lfv-e", robots=1, steps=1000, window="0:1000",
                seed=0, max_refresh=0, mean_refresh=0.0, seconds=0.01)
    return results.frame([{**base, **r, "cell": f"c{i}"} for i, r in enumerate(rows)])


def _grid(policies=("lfv-e", "lrv-v"), robots=(1, 2, 4), seeds=(0, 1, 2), envs=("paper193",)):
    rows = []
    for e, env in enumerate(envs):
        for p, pol in enumerate(policies):
            for r in robots:
                for s in seeds:
                    # a known value per cell: easy to average by hand
                    rows.append(dict(env=env, policy=pol, robots=r, seed=s,
                                     max_refresh=100.0 * (e + 1) / r + 10 * p + s * s,
                                     mean_refresh=50.0 / r + s))
    return _results(rows)


def _errorbar_data(ax):
    """(x, y, yerr_low, yerr_high) of each errorbar container of ax, in order."""
    out = []
    for c in ax.containers:
        line, (bars,) = c.lines[0], c.lines[2]
        xs, ys = line.get_data()
        segs = bars.get_segments()
        lo = np.asarray([ys[i] - min(s[:, 1]) for i, s in enumerate(segs)])
        hi = np.asarray([max(s[:, 1]) - ys[i] for i, s in enumerate(segs)])
        out.append((np.asarray(xs, float), np.asarray(ys, float), lo, hi, c.get_label()))
    return out


def test_means_and_std_error_bars_equal_hand_computed(tmp_path):
    df = _grid()
    d = plot(df, x="robots", y="max_refresh", hue="policy", out=str(tmp_path / "f.png"))
    assert (tmp_path / "f.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert len(d.axes) == 1 and d.failed == 0
    lines = _errorbar_data(d.axes[0])
    assert [l[4] for l in lines] == ["lfv-e", "lrv-v"]
    legend = d.figure.legends[0]
    assert legend.get_title().get_text() == "policy" and [t.get_text() for t in legend.texts] == ["lfv-e", "lrv-v"]
    for p, (xs, ys, lo, hi, _) in enumerate(lines):
        assert list(xs) == [1, 2, 4]
        for r, y, a, b in zip(xs, ys, lo, hi):
            v = [100.0 / r + 10 * p + s * s for s in (0, 1, 2)]
            assert y == pytest.approx(sum(v) / 3)
            sd = math.sqrt(sum((u - sum(v) / 3) ** 2 for u in v) / 3)  # over the seeds (ddof 0)
            assert a == pytest.approx(sd) and b == pytest.approx(sd)
    assert "standard deviation over seeds (3 seeds per point)" in d.caption
    assert d.figure.get_suptitle().endswith(d.caption)


def test_minmax_spread_and_the_table():
    t, failed, missing = points(_grid(policies=("lfv-e",)), "robots", "max_refresh", spread="minmax")
    assert list(t.columns) == ["robots", "mean", "lo", "hi", "n"] and (failed, missing) == (0, 0)
    row = t[t.robots == 2].iloc[0]
    assert (row["lo"], row["hi"], row["n"]) == (50.0, 54.0, 3)
    assert row["mean"] == pytest.approx((50 + 51 + 54) / 3)


def test_facets_make_one_shared_subplot_each_in_a_grid(tmp_path):
    df = _grid(envs=("a", "b", "c", "d", "e"))
    d = plot(df, x="robots", y="max_refresh", hue="policy", facet="env", out=str(tmp_path / "f.svg"))
    assert (tmp_path / "f.svg").read_text().lstrip().startswith("<?xml")
    assert len(d.axes) == 5 and len(d.figure.axes) == 5  # 2 x 3 grid, the sixth removed
    assert [a.get_title() for a in d.axes] == [f"env = {e}" for e in "abcde"]
    ys = {a.get_title(): _errorbar_data(a)[0][1] for a in d.axes}
    for e, env in enumerate("abcde"):  # lfv-e, robots 1, 2, 4
        assert ys[f"env = {env}"] == pytest.approx([100.0 * (e + 1) / r + 5 / 3 for r in (1, 2, 4)])
    lims = {a.get_ylim() for a in d.axes}
    assert len(lims) == 1  # shared y
    # each column's lowest subplot is labelled, even above the removed cell
    assert sum(1 for a in d.axes if a.get_xlabel() == "robots") == 3


def test_failed_cells_are_left_out_and_counted(tmp_path):
    df = _grid(policies=("lfv-e",))
    bad = (df.robots == 2) & (df.seed == 2)
    df.loc[bad, "error"] = "TripatrolError: boom"
    df.loc[bad, "max_refresh"] = np.nan
    df.loc[(df.robots == 4) & (df.seed == 0), "error"] = "x"  # failed, yet a value: still left out
    d = plot(df, x="robots", y="max_refresh", out=str(tmp_path / "f.pdf"))
    assert (tmp_path / "f.pdf").read_bytes()[:5] == b"%PDF-"
    assert d.failed == 2 and "2 failed cells left out" in d.caption
    t = d.points.set_index("robots")
    assert t.loc[2, "n"] == 2 and t.loc[2, "mean"] == pytest.approx((50 + 51) / 2)
    assert t.loc[4, "n"] == 2 and t.loc[4, "mean"] == pytest.approx((26 + 29) / 2)
    assert "1 to" not in d.caption and "2 to 3 seeds per point" in d.caption


def test_a_blank_error_is_success():
    df = _grid(policies=("lfv-e",))
    df["error"] = ""
    t, failed, _ = points(df, "robots", "max_refresh")
    assert failed == 0 and list(t.n) == [3, 3, 3]


def test_log_axis_for_two_decades_and_linear_below():
    wide = _grid(policies=("lfv-e",), robots=(1, 10, 100))
    assert plot(wide, x="robots", y="max_refresh").axes[0].get_xscale() == "log"
    assert plot(_grid(policies=("lfv-e",), robots=(1, 5, 50)), x="robots",
                y="max_refresh").axes[0].get_xscale() == "linear"


def test_categorical_x_is_ordered_ticks():
    df = _grid(policies=("rotor", "lfv-e", "lrv-v"), robots=(2,))
    d = plot(df, x="policy", y="max_refresh")
    ax = d.axes[0]
    assert [t.get_text() for t in ax.get_xticklabels()] == ["lfv-e", "lrv-v", "rotor"]
    (xs, ys, _, _, _), = _errorbar_data(ax)
    assert list(xs) == [0, 1, 2]
    assert ys == pytest.approx([60 + 5 / 3, 70 + 5 / 3, 50 + 5 / 3])  # lfv-e, lrv-v, rotor (p = 1, 2, 0)


def test_a_boolean_x_is_categorical_and_hues_sit_side_by_side():
    em = _grid(policies=("lfv-e", "lrv-v"), robots=(2,)).assign(mode="emulate", steps=pd.NA, rounds=3000,
                                                                  loss=0.0)
    df = pd.concat([em.assign(**{"async": False}), em.assign(**{"async": True}, max_refresh=em.max_refresh + 7)],
                   ignore_index=True)
    df["async"] = df["async"].astype("boolean")
    d = plot(df, x="async", y="max_refresh", hue="policy")
    ax = d.axes[0]
    assert [t.get_text() for t in ax.get_xticklabels()] == ["False", "True"]
    (x0, y0, _, _, _), (x1, y1, _, _, _) = _errorbar_data(ax)
    assert list(x0) == [-0.125, 0.875] and list(x1) == [0.125, 1.125]  # around 0 and 1
    assert y0 == pytest.approx([50 + 5 / 3, 57 + 5 / 3]) and y1 == pytest.approx([60 + 5 / 3, 67 + 5 / 3])
    assert ax.lines[0].get_linestyle() == "None"  # no line between categories


def test_where_picks_the_rows_and_a_varying_parameter_is_an_error():
    df = pd.concat([_grid(policies=("lfv-e",)).assign(window="0:1000"),
                    _grid(policies=("lfv-e",)).assign(window="500:1000", max_refresh=0)], ignore_index=True)
    with pytest.raises(TripatrolError) as e:
        points(df, "robots", "max_refresh")
    msg = str(e.value)
    assert "\n" not in msg and "window (0:1000, 500:1000)" in msg and "--where window=0:1000" in msg
    assert "--hue" in msg
    t, _, _ = points(df, "robots", "max_refresh", where=["window=500:1000"])
    assert list(t["mean"]) == [0.0, 0.0, 0.0]
    t, _, _ = points(df, "robots", "max_refresh", where={"window": "0:1000"})
    assert list(t["mean"]) == pytest.approx([100 + 5 / 3, 50 + 5 / 3, 25 + 5 / 3])
    # put on the hue instead: no error, two lines
    assert len(plot(df, x="robots", y="max_refresh", hue="window").axes[0].containers) == 2
    t, _, _ = points(df, "robots", "max_refresh", where=["window=0:1000,500:1000", "robots=1,4"], hue="window")
    assert sorted(t.robots.unique()) == [1, 4] and len(t) == 4


def test_where_on_numbers_and_booleans():
    df = _grid(policies=("lfv-e",))
    df["loss"] = pd.array([0.0, 0.25, 0.0] * 3, dtype="Float64")
    df["async"] = pd.array([True, False, True] * 3, dtype="boolean")
    t, _, _ = points(df, "robots", "max_refresh", where=["loss=0", "async=true"])
    assert list(t.n) == [2, 2, 2]
    t, _, _ = points(df, "robots", "max_refresh", where=["loss=.25"])
    assert list(t["mean"]) == pytest.approx([101, 51, 26])  # seed 1 only
    df.loc[df.seed == 2, "loss"] = pd.NA
    t, _, _ = points(df, "robots", "max_refresh", where=["loss=NA"])
    assert list(t["mean"]) == pytest.approx([104, 54, 29])  # seed 2 only
    with pytest.raises(TripatrolError, match=r"differ in loss \(0, NA\)"):  # a lossless run is not a repeat of NA
        points(df, "robots", "max_refresh", where=["loss=0,NA"])
    with pytest.raises(TripatrolError, match="async is true or false"):
        points(df, "robots", "max_refresh", where=["async=maybe"])


def test_kernel_and_emulator_cells_are_not_averaged_together():
    k = _grid(policies=("lfv-e",), robots=(2,))
    em = k.assign(mode="emulate", steps=pd.NA, rounds=3000, loss=0.0, max_refresh=7)
    df = pd.concat([k, em], ignore_index=True)
    with pytest.raises(TripatrolError) as e:
        points(df, "robots", "max_refresh")
    assert "mode (emulate, kernel)" in str(e.value) and "steps (1000, NA)" in str(e.value)
    t, _, _ = points(df, "robots", "max_refresh", hue="mode")
    assert list(t["mode"]) == ["emulate", "kernel"] and list(t["mean"]) == pytest.approx([7, 50 + 5 / 3])
    # on an axis of its own, a parameter that does not apply to a cell leaves it out
    d = plot(df, x="rounds", y="max_refresh")
    assert d.missing == 3 and "3 without a value of max_refresh/rounds left out" in d.caption
    with pytest.raises(TripatrolError, match="no cell that succeeded has a value of max_refresh and rounds"):
        points(k, "rounds", "max_refresh")


@pytest.mark.parametrize("kwargs, words", [
    (dict(x="agents", y="max_refresh"), ["no column 'agents'", "columns: cell, mode, env, policy, robots"]),
    (dict(x="robot", y="max_refresh"), ["no column 'robot' in the results (did you mean 'robots'?)"]),
    (dict(x="robots", y="max_refresh", hue="colour"), ["no column 'colour'"]),
    (dict(x="robots", y="max_refresh", where=["colour=red"]), ["no column 'colour'"]),
    (dict(x="robots", y="policy"), ["'policy' is not numeric", "'lfv-e'"]),
    (dict(x="robots", y="max_refresh", where=["robots=3"]), ["no rows left after --where robots=3"]),
    (dict(x="robots", y="max_refresh", where=["robots=three"]), ["robots is a number"]),
    (dict(x="robots", y="max_refresh", where=["robots"]), ["not KEY=VALUE"]),
    (dict(x="robots", y="max_refresh", hue="robots"), ["must be different columns"]),
    (dict(x="robots", y="max_refresh", spread="sem"), ["unknown spread 'sem'"]),
    (dict(x="robots", y="max_refresh", out="f.jpg"), ["unknown image format .jpg", ".png, .svg or .pdf"]),
    (dict(x="robots", y="max_refresh", out="f"), ["(no extension)"]),
    (dict(x="seed", y="max_refresh"), ["differ in policy (lfv-e, lrv-v)", "--where policy=lfv-e"]),
])
def test_errors_are_one_line(kwargs, words):
    with pytest.raises(TripatrolError) as e:
        plot(_grid(), **kwargs)
    msg = str(e.value)
    assert "\n" not in msg
    for w in words:
        assert w in msg, (w, msg)


def test_no_rows_left_when_every_cell_failed():
    df = _grid(policies=("lfv-e",))
    df["error"] = "boom"
    with pytest.raises(TripatrolError, match="no rows left: all 9 cells failed"):
        points(df, "robots", "max_refresh")


def test_unwritable_output_is_one_line(tmp_path):
    with pytest.raises(TripatrolError, match="cannot write"):
        plot(_grid(), x="robots", y="max_refresh", hue="policy", out=str(tmp_path / "no" / "such" / "f.png"))


# --- through a RESULTS file and the command line ----------------------------------------

def _write(path, df):
    """RESULTS as a sweep leaves it (results.Writer: journal, folded into the table)."""
    with results.Writer(str(path)) as w:
        for row in df.to_dict("records"):
            w.add({k: (None if v is pd.NA else v) for k, v in row.items()})
    return str(path)


@pytest.mark.parametrize("ext", ["csv", "parquet"])
def test_a_results_file_reads_back_to_the_same_points(tmp_path, ext):
    df = _grid()
    df.loc[(df.robots == 4) & (df.seed == 1), "error"] = "boom"
    back = results.read(_write(tmp_path / f"r.{ext}", df))
    want = points(df, "robots", "max_refresh", hue="policy")
    got = points(back, "robots", "max_refresh", hue="policy")
    assert got[1:] == want[1:] == (2, 0)
    pd.testing.assert_frame_equal(got[0], want[0])


def test_cli_plot_writes_a_png(tmp_path):
    path = _write(tmp_path / "r.parquet", _grid(envs=("a", "b")))
    out = tmp_path / "f.png"
    r = cli("sweep", "plot", path, "--x", "robots", "--y", "max_refresh", "--hue", "policy", "--facet", "env",
            "--where", "steps=1000", "--spread", "minmax", "-o", str(out))
    assert r.returncode == 0, r.stderr
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and str(out) in r.stdout


@pytest.mark.parametrize("args, words", [
    (["--x", "robot", "--y", "max_refresh", "--hue", "policy"], ["no column 'robot'", "did you mean 'robots'"]),
    (["--x", "robots", "--y", "max_refresh"], ["differ in policy", "--where policy=lfv-e"]),
    (["--x", "robots", "--y", "policy", "--hue", "env"], ["not numeric"]),
])
def test_cli_plot_bad_input_is_one_line(tmp_path, args, words):
    path = _write(tmp_path / "r.csv", _grid())
    r = cli("sweep", "plot", path, *args, "-o", str(tmp_path / "f.png"))
    one_line_error(r, *words)
    assert not (tmp_path / "f.png").exists()
