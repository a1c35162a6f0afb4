"""`tripatrol experiment paper --quick`: the report, its figures, tables and claims.

The quick report is generated once for the module (through the CLI, on a
dask LocalCluster of two worker processes); the tests read it, and re-judge its measurements with
values changed to see that every verdict follows the numbers.
"""
import contextlib
import copy
import io
import json
import re
import struct
import time

import pytest

from tripatrol import __version__
from tripatrol.cli import main
from tripatrol.experiments import claims as C

VERDICTS = {"reproduces", "partly", "does not reproduce", "consistent", "not measured"}
FIGURES = ("fig4c.png", "fig4b-trace.png", "fig4d.png", "hardware.png", "worstcases.png", "tour.png")


@pytest.fixture(scope="module")
def quick(tmp_path_factory):
    out = tmp_path_factory.mktemp("paper")
    cache = tmp_path_factory.getbasetemp() / "cache"
    with pytest.MonkeyPatch.context() as mp:
        mp.setenv("TRIPATROL_CACHE", str(cache))
        buf, err = io.StringIO(), io.StringIO()
        t0 = time.monotonic()
        with contextlib.redirect_stdout(buf), contextlib.redirect_stderr(err):
            rc = main(["experiment", "paper", "--quick", "-o", str(out), "--scheduler", "local:2"])
        elapsed = time.monotonic() - t0
    data = json.loads((out / "results.json").read_text())
    return {"dir": out, "rc": rc, "stdout": buf.getvalue(), "stderr": err.getvalue(), "elapsed": elapsed,
            "report": (out / "report.md").read_text(), "M": data["measurements"], "claims": data["claims"]}


def test_quick_run_succeeds_and_prints_the_claims(quick):
    # (how long it takes is a benchmark's business, not a test's: these
    # machines are shared and a time limit here only flakes)
    assert quick["rc"] == 0
    out = quick["stdout"]
    assert "report: " + str(quick["dir"] / "report.md") in out
    for i, row in enumerate(quick["claims"], start=1):
        assert re.search(rf"^\s*{i}\s+{re.escape(row['verdict'])}\s", out, re.M), row
    # off a terminal the progress is a line per finished task, each naming
    # the task and its time, numbered up to the number of tasks
    lines = quick["stderr"].splitlines()
    assert lines, "no progress lines when stderr is not a terminal"
    total = len(lines)
    for i, line in enumerate(lines, start=1):
        assert re.match(rf"experiment paper --quick: {i}/{total} tasks at \d+ s: \S.* \(\d+\.\d s\)$", line), line
    assert "\r" not in quick["stderr"]
    assert any("offline tour" in line for line in lines)


def _png_size(path):
    data = path.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n", f"{path.name} is not a PNG"
    assert data[12:16] == b"IHDR"
    return struct.unpack(">II", data[16:24])


def test_figures_are_real_images(quick):
    for name in FIGURES:
        w, h = _png_size(quick["dir"] / name)
        assert w > 100 and h > 100, (name, w, h)
        assert f"]({name})" in quick["report"], name


def _tables(md):
    """Each markdown table as a list of rows of cells (header first)."""
    tables, cur = [], []
    for line in md.splitlines():
        if line.startswith("|"):
            if re.fullmatch(r"\|(---\|)+", line):
                continue
            cur.append([c.strip() for c in line.strip("|").split("|")])
        elif cur:
            tables.append(cur)
            cur = []
    if cur:
        tables.append(cur)
    return tables


NUM = re.compile(r"^-?[\d,]+(\.\d+)?$")


def _section(md, title):
    start = md.index(title)
    nxt = md.find("\n## ", start + 1)
    return md[start:nxt if nxt > 0 else len(md)]


def test_tables_hold_numbers(quick):
    md, M = quick["report"], quick["M"]
    for title in ("## 1. Figure 4c", "## 2. Figure 4d", "## 3. The robot", "## 4. Worst cases", "## 5. An offline"):
        sec = _section(md, title)
        tabs = _tables(sec)
        assert tabs, title
        for t in tabs:
            for row in t[1:]:
                assert any(NUM.match(c.split(" ")[0]) for c in row), (title, row)
    # Figure 4d: one row per r, every policy cell a number
    fig4d = _tables(_section(md, "## 2. Figure 4d"))[0]
    assert [int(r[0]) for r in fig4d[1:]] == M["fig4d"]["robots"]
    for row in fig4d[1:]:
        for cell in row[3:]:
            assert NUM.match(cell.split(" ")[0]), row
    # the numbers are the run's: the 4c table's first mean is the measured one
    first = M["fig4c"]["policies"]["lrv-v"]["phases"][0]["mean"]
    assert f"{first:,.1f}" in _section(md, "## 1. Figure 4c")


def test_report_says_how_to_rerun_it(quick):
    md = quick["report"]
    assert f"`tripatrol experiment paper -o {quick['dir']} --quick --scheduler local:2 --seed 0`" in md
    assert "| seed | 0 |" in md
    assert f"| tripatrol | {__version__}, commit " in md
    assert "| python | " in md and "| platform | " in md and "| patrol backend | " in md
    assert "paper193" in md and "hardware16" in md
    # the paper's own numbers are labelled as the paper's
    assert "*paper* 1 / 3" in md and "984 / 365" in md


def test_claims_are_the_verdicts_of_the_measurements(quick):
    rows = quick["claims"]
    assert len(rows) == len(C.CLAIMS) >= 14
    assert all(r["verdict"] in VERDICTS for r in rows)
    assert [r["verdict"] for r in C.evaluate(quick["M"])] == [r["verdict"] for r in rows]
    assert not any(r["verdict"] == "not measured" for r in rows), [r for r in rows if r["verdict"] == "not measured"]
    sec = _section(quick["report"], "## 6. Claims")
    for r in rows:
        assert f"**{r['verdict']}**" in sec
        assert r["measured"].replace("|", "/") in sec


def _verdict(M, cid):
    return next(r for r in C.evaluate(M) if r["id"] == cid)["verdict"]


def test_verdicts_follow_the_numbers(quick):
    M = copy.deepcopy(quick["M"])
    n = M["fig4c"]["n"]
    per = {"found": True, "moves": n + 3, "distinct": n, "per_n": (n + 3) / n, "max_visits": 2, "covers_all": True}
    M["fig4c"]["policies"]["lfv-e"]["period"] = per
    assert _verdict(M, "hamiltonian") == "reproduces"
    per["moves"] = 3 * n
    assert _verdict(M, "hamiltonian") == "does not reproduce"

    # the robot experiment: the predictions at the fitted move time are judged
    pr = M["hardware"]["predictions"]
    pr["lrv-v/1"]["mean"], pr["lrv-v/3"]["mean"] = 984.0 * 1.1, 365.0 * 0.9
    assert _verdict(M, "hardware-lrv-v") == "reproduces"
    pr["lrv-v/3"]["mean"] = 2000.0
    assert _verdict(M, "hardware-lrv-v") == "partly"
    pr["lrv-v/1"]["mean"] = 2000.0
    assert _verdict(M, "hardware-lrv-v") == "does not reproduce"
    # LFV-e with one robot is the fit's figure: only its 3-robot prediction is judged
    pr["lfv-e/1"]["mean"], pr["lfv-e/3"]["mean"] = 10.0, 485.0 * 1.1
    assert _verdict(M, "hardware-lfv-e") == "reproduces"
    pr["lfv-e/3"]["mean"] = 2000.0
    assert _verdict(M, "hardware-lfv-e") == "does not reproduce"

    for p in ("lrv-v", "lfv-e"):
        M["fig4d"]["fits"][p].update(beta=1.0, r2_loglog=0.99)
    assert _verdict(M, "speedup") == "reproduces"
    M["fig4d"]["fits"]["lrv-v"]["beta"] = 0.5
    assert _verdict(M, "speedup") == "partly"

    ph = M["fig4c"]["policies"]["lfv-e"]["phases"]
    ph[0]["cv"], ph[1]["cv"] = 0.05, 0.2
    assert _verdict(M, "perturbed") == "reproduces"
    ph[0]["cv"], ph[1]["cv"] = 0.2, 0.05
    assert _verdict(M, "perturbed") == "does not reproduce"

    runs1 = M["fig4d"]["table"]["lfv-e"]["1"]["runs"], M["fig4d"]["table"]["lrv-v"]["1"]["runs"]
    for x in runs1[0]:
        x["cover_round"] = 100
    for x in runs1[1]:
        x["cover_round"] = 50
    M["fig4c"]["policies"]["lfv-e"]["cover_round"] = 30
    M["fig4c"]["policies"]["lrv-v"]["cover_round"] = 20
    assert _verdict(M, "startup") == "reproduces"
    M["fig4c"]["policies"]["lfv-e"]["cover_round"] = 10
    assert _verdict(M, "startup") == "partly"
    for x in runs1[0]:
        x["cover_round"] = 10
    assert _verdict(M, "startup") == "does not reproduce"

    s = M["worst"]["search"]["lrv-v"]
    s["max_per_2nd"] = 1.5
    assert _verdict(M, "vaw") == "does not reproduce"
    s["fit_by_n"] = {"best": "exponential", "formula": "2 * 1.5^n", "exponential": {"c": 1.5}, "power": {"b": 3}}
    assert _verdict(M, "lrv-v-exp") == "reproduces"

    g = M["worst"]["growth"]["lfv-e"]
    g["max_per_nd"] = 5.0
    assert _verdict(M, "lfv-e-nd") == "does not reproduce"


def test_worst_instances_are_saved_and_rerun_exactly(quick, capsys, monkeypatch):
    monkeypatch.setenv("TRIPATROL_CACHE", str(quick["dir"] / "cache"))
    x = quick["M"]["worst"]["search"]["lfv-e"]
    f = quick["dir"] / x["file"]
    assert main(["sim", "--env", str(f), "--policy", "lfv-e", "--starts", ",".join(map(str, x["starts"])),
                 "--steps", str(x["steps"]), "--window", f"{x['window'][0]}:{x['window'][1]}", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["max_refresh"] == x["max_refresh"]


def test_the_yardstick_is_a_closed_walk_through_every_triangle(quick):
    from tripatrol.env import build
    t = quick["M"]["tour"]
    g = build("paper193").graph
    walk = t["walk"]
    assert sorted(set(walk)) == list(range(g.n))
    for u, w in zip(walk, walk[1:] + walk[:1]):
        assert w in g.neighbours(u)
    assert t["length"] == len(walk) >= t["lower_bound"] >= g.n
    assert quick["M"]["fig4d"]["tour_split_moves"]["1"] <= t["length"]


@pytest.mark.parametrize("argv, needle", [
    (["experiment", "nope"], "invalid choice: 'nope'"),
    (["experiment", "paper", "--scheduler", "local:0"], "N >= 1"),
    (["experiment", "paper", "--scheduler", "two"], "'two' is not a scheduler"),
    (["experiment", "paper", "--jobs", "2"], "unrecognized arguments: --jobs"),
    (["experiment"], "required"),
])
def test_bad_input_is_one_line_and_exit_2(argv, needle, capsys):
    with pytest.raises(SystemExit) as e:
        main(argv)
    assert e.value.code == 2
    err = capsys.readouterr().err
    assert needle in err and err.count("\n") == 1, err


def test_unwritable_output_is_one_line(tmp_path, capsys):
    f = tmp_path / "file"
    f.write_text("x")
    assert main(["experiment", "paper", "--quick", "-o", str(f / "sub")]) == 2
    err = capsys.readouterr().err
    assert err.startswith("tripatrol: error: ") and err.count("\n") == 1, err
