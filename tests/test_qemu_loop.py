"""The real robot image in the loop: robots of the emulated swarm that run
firmware/boards/qemu-lm3s6965 under qemu-system-arm, on a tether to the
world (protocol/tether.json, docs/QEMU.md).

- the tether's C codec (the image's) against its JSON description;
- one patroller, lossless and synchronous, on hardware16 and paper193 with
  the start triangle's owner, other mapping robots and the patroller itself
  in QEMU: every QEMU robot sends, every round, the bytes its emulated twin
  sends (the shadow check), and the trajectory equals the all-emulated
  one and the graph kernel's, for every exact policy;
- unsynchronised rounds with loss, two patrollers: still equal;
- UART0 carries the robot's log stream (HELLO, ROUND, ...), also through
  --log-stream;
- the random policy keeps the world's seeds (robot 0's is 0); a twin that
  differs is reported at the round it diverges;
- a QEMU process killed with SIGKILL or stopped (a hang): one error line,
  exit 6, no QEMU left; the CLI killed (SIGTERM, SIGKILL): no QEMU left;
- instructions per round (-icount shift=0) and stack high-water, printed.
"""
import json
import os
import random
import signal
import socket
import subprocess
import sys
import threading
import time

import numpy as np
import pytest

from helpers.qemu_needs import needs_qemu
from tripatrol import protocol
from tripatrol._core import ffi, lib
from tripatrol.env import build
from tripatrol.errors import EXIT_RUN_FAILURE
from tripatrol.link.framing import FrameDecoder
from tripatrol.policies import EXACT_POLICIES
from tripatrol.sim import run_graph
from tripatrol.sim.emulator import run_emulated

pytestmark = needs_qemu("QEMU loop")

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))

MOVES = 300
ROUNDS = 960  # about 3 rounds a move at move_rounds=1: >= 300 moves
CORE_HZ = 50_000_000  # the r-one's clock
ROUND_S = 0.5


# ---- the codec against protocol/tether.json ---------------------------------------
P = protocol.get("tether.json")


def _c_decode(raw: bytes):
    m = ffi.new("tp_tether_msg *")
    return m if lib.tp_tether_decode(raw, len(raw), m) == 0 else None


def _c_encode(m) -> bytes:
    buf = ffi.new("uint8_t[]", 512)
    n = lib.tp_tether_encode(m, buf, 512)
    return bytes(ffi.buffer(buf, n))


def _values(msg, raw_values):
    v = dict(raw_values)
    for f in msg.fields:
        if f.type == "bytes" and isinstance(v.get(f.name), str):
            v[f.name] = bytes.fromhex(v[f.name])
    return v


def test_codes_and_version_come_from_the_json():
    assert P.version == lib.TP_TETHER_VERSION
    for m in P.messages:
        assert getattr(lib, f"TP_TETHER_{m.name.upper()}") == m.code, m.name
    assert P.message("rx").fields[-1].max == lib.TP_TETHER_RX_DATA_MAX


def test_setup_carries_every_node_cfg_field():
    cfg = {name for name, _ in ffi.typeof("tp_node_cfg").fields} - {"events", "seed"}
    setup = {f.name for f in P.message("setup").fields}
    assert cfg | {"seed_hi", "seed_lo", "round_ms"} == setup
    c_setup = {name for name, _ in ffi.typeof("tp_tether_setup").fields}
    assert c_setup == cfg | {"seed", "round_ms"}


def test_nav_carries_every_navigation_setting():
    nav = {name for name, _ in ffi.typeof("tp_nav_cfg").fields}
    assert nav == {f.name for f in P.message("nav").fields}
    assert nav == {name for name, _ in ffi.typeof("tp_tether_nav").fields}


def test_examples_decode_and_encode_the_same_in_c_and_python():
    n = 0
    for m in P.messages:
        for ex in m.examples:
            raw = bytes.fromhex(ex["hex"])
            assert P.encode(m.name, _values(m, ex["values"])) == raw, m.name
            d = P.decode(raw, m.channel)
            assert d.ok and d.name == m.name
            cm = _c_decode(raw)
            assert cm is not None and cm.type == m.code, m.name
            assert _c_encode(cm) == raw, m.name
            n += 1
    assert n >= 6


def _random_values(msg, rs):
    """Random values within the description's rules."""
    v = {}
    for f in msg.fields:
        if f.type in ("u8", "u16", "u32", "i8", "i16"):
            lo, hi = f.range or {"u8": (0, 255), "u16": (0, 65535), "u32": (0, 2**32 - 1),
                                 "i8": (-128, 127), "i16": (-32768, 32767)}[f.type]
            if f.name in ("id", "nbr"):
                hi = min(hi, 65534)
            v[f.name] = rs.randint(lo, hi)
        elif f.type == "bytes":
            n = f.length if f.length is not None else rs.randint(0, f.max)
            v[f.name] = bytes(rs.randrange(256) for _ in range(n))
    if msg.name == "sent":
        ir = [rs.randrange(256) for _ in range(rs.randint(0, 6))]
        radio = [[rs.randrange(256) for _ in range(rs.randint(1, 30))]
                 for _ in range(rs.randint(0, lib.TP_RADIO_TX_MAX))]
        has_move = rs.randint(0, 1)
        v.update(ir_len=len(ir), ir=ir, n_radio=len(radio),
                 radio=[{"len": len(p), "data": p} for p in radio], has_move=has_move,
                 move=[{k: rs.randint(0, 2**16 - 1) for k in
                        ("from", "to", "side_a", "side_b", "apex", "owner")}][:has_move])
    return v


def test_random_messages_survive_python_to_c_and_back():
    rs = random.Random(7)
    for m in P.messages:
        for _ in range(60):
            raw = P.encode(m.name, _random_values(m, rs))
            cm = _c_decode(raw)
            assert cm is not None, (m.name, raw.hex())
            assert _c_encode(cm) == raw, m.name
            # one byte short or long: both sides refuse it
            for bad in (raw[:-1], raw + b"\x00"):
                if m.name == "rx" and len(bad) >= 3 and len(bad) - 3 <= 32:
                    continue  # rx data is what is left: any length up to 32 is valid
                assert _c_decode(bad) is None, (m.name, bad.hex())
                assert not P.decode(bad, m.channel).ok, (m.name, bad.hex())


# ---- equivalence -------------------------------------------------------------------
def _qemu_robots(env, start):
    """The start triangle's owner, its other corners, the robot that hears
    the most robots (a full neighbour table), and the patroller."""
    from tripatrol.sim.world import World
    tris = np.asarray(env.triangles)
    owner = int(env.owners[start])
    w = World(env, "lrv-v", max_patrollers=1, move_rounds=1)
    busiest = int(np.argmax(np.diff(w._keep["link_off"])))
    ids = [owner] + [int(v) for v in tris[start] if v != owner] + [busiest]
    return list(dict.fromkeys(ids)) + ["p0"], busiest


_RESULTS = {}


@pytest.mark.parametrize("env_name", ["hardware16", "paper193"])
@pytest.mark.parametrize("policy", EXACT_POLICIES)
def test_qemu_robots_patrol_as_the_emulated_ones_and_the_kernel(image, env_name, policy):
    env = build(env_name)
    start = env.start[0] if env.start else 0
    robots, busiest = _qemu_robots(env, start)
    res = run_emulated(env, policy, starts=[start], rounds=ROUNDS, move_rounds=1, qemu=robots,
                       qemu_image=image)
    # every round of every QEMU robot was checked against its twin (the
    # run stops at the first divergence); all of them ran every round
    assert len(res.qemu) == len(robots)
    for rid, q in res.qemu.items():
        assert q["rounds"] >= ROUNDS, (rid, q["rounds"])
        assert q["stats"]["rx_dropped"] == 0 and q["stats"]["bad_frames"] == 0
    emulated = run_emulated(env, policy, starts=[start], rounds=ROUNDS, move_rounds=1)
    assert np.array_equal(res.arrivals, emulated.arrivals)
    seq = [t for _, t in res.trajectories()[0]]
    assert len(seq) >= MOVES
    kernel = run_graph(env.graph, policy, [start], len(seq) - 1, trace=True).trace[:, 0]
    assert seq == kernel.tolist()
    _RESULTS[(env_name, policy)] = (res, busiest)


def test_rotor_too_on_paper193(image):
    env = build("paper193")
    start = env.start[0] if env.start else 0
    robots, _ = _qemu_robots(env, start)
    res = run_emulated(env, "rotor", starts=[start], rounds=ROUNDS, move_rounds=1, qemu=robots,
                       qemu_image=image)
    seq = [t for _, t in res.trajectories()[0]]
    assert len(seq) >= MOVES
    assert seq == run_graph(env.graph, "rotor", [start], len(seq) - 1, trace=True).trace[:, 0].tolist()


def test_unsynchronised_and_lossy_runs_match_the_emulated_ones_too(image):
    """Async rounds and loss go through the same world: the inboxes are the
    world's, so the QEMU robots still equal their twins, and the run the
    all-emulated one."""
    env = build("paper193")
    kw = dict(robots=2, rounds=300, move_rounds=2, async_rounds=True, loss=0.1, seed=3)
    res = run_emulated(env, "lfv-e", qemu=[1, 90, "p0", "p1"], qemu_image=image, **kw)
    emulated = run_emulated(env, "lfv-e", **kw)
    assert len(res.arrivals) > 50 and np.array_equal(res.arrivals, emulated.arrivals)
    assert res.messages["lost"] > 0


def test_the_random_policy_keeps_the_worlds_seeds(image):
    """Robot 0 gets seed 0 from the world (seed 0): the image must keep it,
    not draw one (tp_robot_init does when the port has a random source)."""
    env = build("hardware16")
    kw = dict(starts=[0], rounds=300, move_rounds=1)
    res = run_emulated(env, "random", qemu=[0, 2, "p0"], qemu_image=image, **kw)
    assert np.array_equal(res.arrivals, run_emulated(env, "random", **kw).arrivals)


def test_a_divergence_from_the_twin_is_reported_with_its_round(image):
    """The shadow check bites: a twin configured differently after the
    deployment sends other bytes, and the run stops at that round."""
    from tripatrol.errors import TripatrolError
    from tripatrol.sim.qemu import QemuSwarm
    from tripatrol.sim.world import World
    w = World(build("hardware16"), "lfv-e", max_patrollers=1, move_rounds=1)
    swarm = QemuSwarm(w, [2], ["QEMU robot 2"], image=image)
    try:
        swarm.start()
        w.w.nodes[2].cfg.announce_period = 3  # the twin only
        with pytest.raises(TripatrolError, match=r"QEMU robot 2 diverged from its emulated twin "
                                                 r"in round \d+: expected .*radio .*, got "):
            w.run_rounds(60)
    finally:
        swarm.close()


# ---- the log stream on UART0 ----------------------------------------------------------------
def _check_log(records, rid, role):
    proto = protocol.get()
    decoded = [proto.decode(r) for r in records]
    assert all(d.ok for d in decoded), [d for d in decoded if not d.ok][:3]
    assert all(d.robot == rid for d in decoded)
    assert decoded[0].name == "hello" and decoded[0].values["role"] == role
    assert decoded[0].values["hash"] == lib.TP_PROTO_HASH
    rounds = [d.round for d in decoded if d.name == "round"]
    assert len(rounds) > 100 and all(b == (a + 1) & 0xFFFF for a, b in zip(rounds, rounds[1:]))
    seqs = [d.seq for d in decoded]
    assert all(b == (a + 1) & 0xFF for a, b in zip(seqs, seqs[1:]))  # nothing lost
    return {d.name for d in decoded}


def test_uart0_carries_the_robots_log_records(image):
    res, _ = _RESULTS.get(("paper193", "lfv-e")) or (None, None)
    if res is None:
        env = build("paper193")
        res = run_emulated(env, "lfv-e", starts=[0], rounds=300, move_rounds=1,
                           qemu=[int(env.owners[0]), "p0"], qemu_image=image)
    for rid, q in res.qemu.items():
        role = "patroller" if "patroller" in q["label"] else "mapping"
        names = _check_log(q["records"], rid, role)
        assert {"hello", "round", "event"} <= names


def test_log_stream_of_a_qemu_robot(image):
    env = build("hardware16")
    owner = int(env.owners[0])
    got, threads = [], []

    def reader(where):
        host, port = where.split(":")[1:]
        s = socket.create_connection((host, int(port)))
        dec = FrameDecoder()
        while True:
            chunk = s.recv(65536)
            if not chunk:
                break
            got.extend(dec.feed(chunk))
        s.close()

    def announce(text):
        where = text.rsplit(" ", 1)[-1]
        t = threading.Thread(target=reader, args=(where,), daemon=True)
        t.start()
        threads.append(t)

    res = run_emulated(env, "lrv-v", starts=[0], rounds=150, move_rounds=1, qemu=[owner],
                       log_streams=[f"{owner}=tcp:127.0.0.1:0"], announce=announce,
                       wait_timeout=10, qemu_image=image)
    for t in threads:
        t.join(10)
    recs = res.qemu[owner]["records"]
    # the stream carries every record the image wrote, then its own last word
    assert got[:len(recs)] == recs and len(got) == len(recs) + 1
    assert protocol.get().decode(got[-1]).name == "text"
    _check_log(recs, owner, "mapping")


# ---- failures and clean-up -------------------------------------------------------------
def _qemu_children(pid):
    out = []
    for d in os.listdir("/proc"):
        if not d.isdigit():
            continue
        try:
            with open(f"/proc/{d}/stat") as f:
                st = f.read()
        except OSError:
            continue
        comm = st[st.index("(") + 1:st.rindex(")")]
        ppid = int(st[st.rindex(")") + 2:].split()[1])
        if ppid == pid and comm.startswith("qemu-system"):
            out.append(int(d))
    return out


def _gone(pid, timeout=10.0):
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        try:
            with open(f"/proc/{pid}/stat") as f:
                if f.read().split(")")[-1].split()[0] == "Z":
                    return True  # dead, waiting for its (new) parent to reap it
        except OSError:
            return True
        time.sleep(0.05)
    return False


def _cli(image, *extra):
    env = dict(os.environ, TRIPATROL_QEMU_IMAGE=image)
    return subprocess.Popen([sys.executable, "-m", "tripatrol", "sim", "--env", "hardware16",
                             "--emulate", "--policy", "lrv-v", "--starts", "0",
                             "--rounds", "1000000", "--move-rounds", "1", *extra],
                            cwd=ROOT, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True)


def _wait_children(proc, n, timeout=20.0):
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        kids = _qemu_children(proc.pid)
        if len(kids) >= n:
            time.sleep(0.5)  # well into the run
            return kids
        assert proc.poll() is None, proc.communicate()
        time.sleep(0.05)
    raise AssertionError("the QEMU robots did not start")


@pytest.mark.parametrize("sig,says", [(signal.SIGKILL, "killed by SIGKILL"),
                                      (signal.SIGSTOP, "no answer within 2 s")])
def test_a_dead_or_hung_qemu_robot_is_one_error_line_and_a_run_failure(image, sig, says):
    proc = _cli(image, "--qemu", "2,p0", "--qemu-timeout", "2")
    try:
        kids = _wait_children(proc, 2)
        os.kill(kids[0], sig)
        out, err = proc.communicate(timeout=30)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == EXIT_RUN_FAILURE, err
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert len(lines) == 1 and lines[0].startswith("tripatrol: error: QEMU robot "), err
    assert says in lines[0] and "round" in lines[0], lines[0]
    assert "Traceback" not in err
    assert all(_gone(k) for k in kids)


@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGKILL])
def test_no_qemu_process_outlives_the_command(image, sig):
    proc = _cli(image, "--qemu", "3,p0")
    try:
        kids = _wait_children(proc, 2)
        os.kill(proc.pid, sig)
        proc.communicate(timeout=30)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert all(_gone(k) for k in kids), kids


def test_a_missing_image_is_one_clear_error(tmp_path, capsys):
    from tripatrol.cli import main
    os.environ["TRIPATROL_QEMU_IMAGE"] = str(tmp_path / "none.elf")
    try:
        rc = main(["sim", "--env", "hardware16", "--emulate", "--policy", "lrv-v", "--starts", "0",
                   "--rounds", "10", "--move-rounds", "1", "--qemu", "2"])
    finally:
        del os.environ["TRIPATROL_QEMU_IMAGE"]
    assert rc == 2
    assert "make qemu-image" in capsys.readouterr().err


# ---- what a round costs on the Cortex-M3 --------------------------------------------------------
def test_instructions_per_round_and_stack(image):
    """-icount shift=0: one instruction is one ns of virtual time, and the
    image counts its rounds in core clock ticks, so the counts are exact
    and repeatable.  At 50 MHz and about one instruction a cycle, the
    round's work is far inside the 500 ms round."""
    res, busiest = _RESULTS.get(("paper193", "lfv-e")) or (None, None)
    if res is None:
        env = build("paper193")
        robots, busiest = _qemu_robots(env, 0)
        res = run_emulated(env, "lfv-e", starts=[0], rounds=400, move_rounds=1, qemu=robots,
                           qemu_image=image)
    rows = {}
    for rid, q in sorted(res.qemu.items()):
        ins = q["instructions"]
        assert q["icount_shift"] == 0 and ins is not None and len(ins) == q["rounds"]
        st = q["stats"]
        rows[rid] = {"label": q["label"] + (" (hears 12 robots)" if rid == busiest else ""),
                     "rounds": q["rounds"], "insn_max": int(ins.max()),
                     "insn_mean": round(float(ins.mean())),
                     "ms_at_50MHz_max": round(int(ins.max()) / CORE_HZ * 1e3, 3),
                     "stack_used": st["stack_used"], "stack_size": st["stack_size"]}
        assert q["tick_hz"] == CORE_HZ
        assert ins.max() / CORE_HZ < 0.02 * ROUND_S  # under 2% of the round at 1 CPI
        assert st["stack_used"] < 4096
    print("\nQEMU robots, paper193 lfv-e:\n" + json.dumps(rows, indent=1))
