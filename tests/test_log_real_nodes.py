"""Real robots' log streams: firmware nodes wired by hand (tests/helpers/fwworld.py),
each with the C logger on its event hook, streamed by the stream server over
TCP and captured by `tripatrol log capture`: the records captured are the
records the robots' firmware produced, record for record, and they tell the
patrol that happened."""
import pytest

from helpers.fwworld import Net, grid
from helpers.logutil import Server
from tripatrol import protocol
from tripatrol.cli import main
from tripatrol.logs.mcapio import read_log
from tripatrol.logs.robotlog import RobotLogger


def _attach(node, role):
    lg = RobotLogger(node.id, role, 500)
    node._node.cfg.events.event = lg.event_hook  # tp_logger_on_event
    node._node.cfg.events.ctx = lg.ctx
    lg.hello(node.now)
    return lg


@pytest.fixture(scope="module")
def patrol():
    pts, tris = grid(3, 2)
    net = Net(pts, tris, policy="lfv-e", move_rounds=2)
    pat = net.add_patroller(4)
    loggers = {k: _attach(n, 1 if k == pat else 0) for k, n in net.nodes.items()}
    rounds = {k: [] for k in net.nodes}
    for _ in range(120):
        net.step()
        for k, n in net.nodes.items():
            loggers[k].end_round(n._node)
            rounds[k].append(loggers[k].take())
    return net, pat, rounds, loggers


def test_the_firmware_logs_the_patrol(patrol):
    net, pat, rounds, loggers = patrol
    p = protocol.get()
    arrivals = decisions = 0
    last_visits = 0
    for k, per_round in rounds.items():
        recs = [p.decode(r) for rs in per_round for r in rs]
        assert all(d.ok for d in recs)
        assert [d.seq for d in recs] == [i & 0xFF for i in range(len(recs))]  # from the boot HELLO on, no gap
        if k == pat:
            assert any(d.name == "event" and d.values["kind"] == "move" for d in recs)
            continue
        arrivals += sum(d.name == "event" and d.values["kind"] == "arrival" for d in recs)
        decisions += sum(d.name == "event" and d.values["kind"] == "decision" for d in recs)
        summaries = [d for d in recs if d.name == "round"]
        assert len(summaries) == 120 and summaries[-1].round == net.nodes[k].now
        last_visits += sum(t["visits"] for t in summaries[-1].values["owned"])
        assert loggers[k].lost == 0
    moves = len(net.pat[pat]["trajectory"]) - 1
    assert moves > 20
    assert decisions >= moves and arrivals >= moves
    assert last_visits == arrivals  # each arrival event is a visit in the owner's counters


def test_a_real_robots_stream_captured_over_tcp(patrol, tmp_path):
    net, pat, rounds, _ = patrol
    owner = net.owner_of[4]  # the owner of the patroller's start triangle
    robot = net.nodes[owner].id
    srv = Server("tcp:127.0.0.1:0", rounds=rounds[owner], robot=robot)
    path = str(tmp_path / "real.mcap")
    assert main(["log", "capture", "--port", "socket://" + srv.where[4:], "-o", path, "--quiet"]) == 0
    assert srv.join() is None
    log = read_log(path)
    produced = [r for rs in rounds[owner] for r in rs]
    assert [r.raw for r in log.records] == produced
    assert log.book.robots == [robot]
    assert any(r.name == "event" and r.values["kind"] == "decision" for r in log.records)
