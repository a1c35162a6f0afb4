"""A QEMU robot recorded through its UART, as a lab records a real robot,
and replayed through the host's C core (docs/QEMU.md, "Recording a QEMU
robot"; host/tripatrol/sim/record.py).

- `--record DIR` with a mapping robot under QEMU: its file holds exactly
  what the image's UART0 carried (its own logger's records, the black box
  turned on by a SET_LOG host command and acknowledged), not an emulated
  twin's;
- `tripatrol replay` on that file is identical for every recorded round:
  the image's core (Cortex-M3, under QEMU) and the host's core do the same
  on the same inputs; the file holds complete snapshots, none cut;
- what the image logged is what its emulated twin logs when recorded
  instead (but for the SET_LOG's ACK and the sequence numbers it shifts);
- the emulated robots' files of the same run replay identical too;
- a --snap-period the image cannot be given is refused in one line.
"""
import os

import pytest

from helpers.qemu_needs import needs_qemu
from tripatrol import protocol
from tripatrol._core import lib
from tripatrol.cli import main
from tripatrol.env import build
from tripatrol.errors import TripatrolError
from tripatrol.logs.mcapio import read_log
from tripatrol.replay import read_tape, replay, robots_in
from tripatrol.sim.emulator import run_emulated

pytestmark = needs_qemu("QEMU replay")

QEMU_ROBOT = 3  # a mapping robot of hardware16 owning four triangles
RUN = dict(policy="lfv-e", robots=1, rounds=150, move_rounds=2)


@pytest.fixture(scope="module")
def recorded(image, tmp_path_factory):
    """One run: robot 3 under QEMU, every robot recorded."""
    where = str(tmp_path_factory.mktemp("qemu-record"))
    res = run_emulated(build("hardware16"), qemu=[QEMU_ROBOT], qemu_image=image, record=where, **RUN)
    return res, where


def test_the_qemu_robots_file_is_what_its_uart0_carried(recorded):
    res, where = recorded
    path = os.path.join(where, f"robot-{QEMU_ROBOT}.mcap")
    assert res.recorded[QEMU_ROBOT] == path
    log = read_log(path)
    meta = log.metadata["tripatrol.capture"]
    assert meta["emulated"] == "qemu" and meta["source"].startswith(f"QEMU robot {QEMU_ROBOT}")
    # record for record what the image wrote on UART0, nothing lost or bad
    uart = res.qemu[QEMU_ROBOT]["records"]
    assert [r.raw for r in log.records] == uart
    summary = log.metadata["tripatrol.summary"]
    assert (summary["lost"], summary["bad_frames"], summary["malformed"]) == ("0", "0", "0")
    assert log.ends == {QEMU_ROBOT: len(uart)}
    # the boot HELLO, the ACK of the host's SET_LOG, then the black box's rounds
    proto = protocol.get()
    decoded = [proto.decode(r) for r in uart]
    assert all(d.ok and d.robot == QEMU_ROBOT for d in decoded)
    assert decoded[0].name == "hello" and decoded[0].values["hash"] == lib.TP_PROTO_HASH
    acks = [d.values for d in decoded if d.name == "ack"]
    assert acks == [{"cmd": proto.message("set_log").code, "token": acks[0]["token"], "status": "ok"}]
    names = [d.name for d in decoded]
    assert names.index("ack") < names.index("snap") < names.index("input")
    assert {"round", "drops", "event", "output"} <= set(names)  # the other defaults stay on


def test_the_qemu_robot_replays_identical_for_all_its_rounds(recorded):
    res, where = recorded
    log = read_log(os.path.join(where, f"robot-{QEMU_ROBOT}.mcap"))
    assert robots_in(log) == [QEMU_ROBOT]
    tape = read_tape(log)
    # every round the image ran is on the tape, complete (warm-up included)
    assert len(tape.rounds) == res.qemu[QEMU_ROBOT]["rounds"] >= RUN["rounds"]
    assert all(r.complete for r in tape.rounds) and tape.gaps == 0
    # complete snapshots (at the first black-box round, then every
    # TP_LOG_DEFAULT_SNAP_PERIOD rounds), none cut: a cut snapshot uses up
    # a snapshot number, so the numbers run 0, 1, ... without a gap
    period = int(lib.TP_LOG_DEFAULT_SNAP_PERIOD)
    assert tape.broken_snapshots == 0 and len(tape.snapshots) >= 1
    assert [s.round for s in tape.snapshots] == list(range(0, len(tape.rounds), period))
    snaps = [r.values for r in log.records if r.name == "snap"]
    parts = snaps[0]["parts"]
    assert [s["snap"] for s in snaps] == [k // parts for k in range(len(snaps))]
    assert all(len(s.data) == snaps[k * parts]["size"] for k, s in enumerate(tape.snapshots))
    # through the host's core, from the first snapshot: the same outputs
    # and events, every round
    v = replay(tape)
    assert v.identical, (v.first_divergence.round, v.first_divergence.what)
    assert v.rounds == len(tape.rounds) and v.skipped == 0
    assert (v.first_round, v.last_round) == (tape.rounds[0].round, tape.rounds[-1].round)
    # and from the later snapshot, as `tripatrol replay --from` would
    later = tape.snapshots[-1].round
    v2 = replay(tape, start=later)
    assert v2.identical and v2.first_round == later and v2.last_round == tape.rounds[-1].round


def test_the_image_logs_what_its_emulated_twin_logs(recorded, tmp_path, image):
    """The same run with robot 3 emulated and recorded: the same records,
    but for the ACK of the SET_LOG (an emulated recorder turns the black
    box on directly), the sequence numbers the ACK shifts, and HELLO's
    image fields: the image reports itself as it is in QEMU's flash, an
    emulated robot has no image (0, 0)."""
    import zlib
    res, where = recorded
    twin = run_emulated(build("hardware16"), record=str(tmp_path), record_robots=[QEMU_ROBOT], **RUN)
    assert twin.arrivals.tolist() == res.arrivals.tolist()
    image_fields = 8  # HELLO ends with image_len u32, image_crc u32

    def body(path):
        out, hellos = [], []
        for r in read_log(path).records:
            if r.name == "hello":
                hellos.append((r.values["image_len"], r.values["image_crc"]))
                out.append(r.raw[:5] + r.raw[6:-image_fields])
            elif r.name != "ack":
                out.append(r.raw[:5] + r.raw[6:])  # all but the seq byte
        return out, hellos
    twin_body, twin_hellos = body(twin.recorded[QEMU_ROBOT])
    qemu_body, qemu_hellos = body(os.path.join(where, f"robot-{QEMU_ROBOT}.mcap"))
    assert twin_body == qemu_body
    assert twin_hellos and set(twin_hellos) == {(0, 0)}
    with open(os.path.splitext(image)[0] + ".bin", "rb") as f:
        flashed = f.read()
    assert set(qemu_hellos) == {(len(flashed), zlib.crc32(flashed))}


def test_the_emulated_robots_of_the_same_run_replay_identical(recorded, capsys):
    res, where = recorded
    env = build("hardware16")
    files = sorted(f for f in os.listdir(where) if f.endswith(".mcap"))
    assert len(files) == len(env.points) + RUN["robots"] == len(res.recorded)
    for rid, path in res.recorded.items():
        if rid == QEMU_ROBOT:
            continue
        log = read_log(path)
        assert log.metadata["tripatrol.capture"]["emulated"] == "yes"
        tape = read_tape(log)
        v = replay(tape)
        assert v.identical and v.rounds == len(tape.rounds) and v.skipped == 0, (rid, v.to_dict())
    # the whole directory through the command, as a lab would check it
    assert main(["replay", where]) == 0
    out = capsys.readouterr().out
    assert f"{len(files)} of {len(files)} robots identical" in out


def test_a_snap_period_the_image_cannot_take_is_refused(image, tmp_path):
    with pytest.raises(TripatrolError, match=rf"--snap-period 10: robot {QEMU_ROBOT} runs under QEMU"):
        run_emulated(build("hardware16"), qemu=[QEMU_ROBOT], qemu_image=image, record=str(tmp_path),
                     snap_period=10, **dict(RUN, rounds=5))
    # its default period is the image's: accepted
    res = run_emulated(build("hardware16"), qemu=[QEMU_ROBOT], qemu_image=image,
                       record=str(tmp_path / "ok"), record_robots=[QEMU_ROBOT],
                       snap_period=int(lib.TP_LOG_DEFAULT_SNAP_PERIOD), **dict(RUN, rounds=5))
    assert replay(read_tape(read_log(res.recorded[QEMU_ROBOT]))).identical
