"""Recording an emulated experiment as a lab records a real one.

``tripatrol sim --emulate --record DIR`` gives each recorded robot the
firmware's own logger with its black box on (INPUT, OUTPUT and SNAP
records next to the usual ones), and writes what that logger sends to
``DIR/robot-ID.mcap`` through the same capture path ``tripatrol log
capture`` uses for a serial port (framed, deframed, decoded, written): an
emulated experiment and a lab experiment leave the same kind of files, and
``tripatrol replay`` reads both.

A robot run under QEMU (``--qemu``) is recorded as a lab records a real
robot: the host turns its black box on with a SET_LOG host command on its
UART0 (every other setting as the image's logger has it by default), and
its file holds what its UART0 carried, the image's own logger's records,
not an emulated twin's.  Its snapshots come every
TP_LOG_DEFAULT_SNAP_PERIOD rounds (SET_LOG does not carry a period).

Time in the files is emulated: round k of the world is at k * round_ms
after the start of the recording.

Each file says which run it is of (``run_metadata``: the "tripatrol.run"
metadata record), and a directory that holds recordings already is refused
unless told to replace them (``claim_dir``): a run recorded into another's
directory would otherwise mix with it, and `replay DIR` rebuild one
experiment from two.
"""
from __future__ import annotations

import os
import time

from .._core import ffi, lib
from ..errors import TripatrolError
from .world import ROLE_MAPPING, ROLE_PATROLLER


def run_metadata(env, policy: str, seed: int, proto=None) -> dict:
    """What says which run a recording is of, written into each of its
    files (the "tripatrol.run" metadata): an id new for each run, the
    environment (its name, its digest: tripatrol.env.model.Env.digest, and
    its triangles), the policy and seed, and the protocol hash.  `replay
    DIR` refuses files of two runs, and `replay --env E` a run of another
    environment."""
    import uuid
    from ..protocol import get
    proto = proto or get()
    return {"run": uuid.uuid4().hex, "env": env.name or "", "env_digest": env.digest(),
            "triangles": env.n, "policy": policy, "seed": seed,
            "protocol_hash": f"0x{proto.hash:08X}"}


def recordings_in(where) -> list[str]:
    """The log files (.mcap) a directory holds: what `replay DIR` would read."""
    try:
        return sorted(f for f in os.listdir(where) if f.endswith(".mcap"))
    except FileNotFoundError:
        return []
    except NotADirectoryError:
        raise TripatrolError(f"--record {where}: not a directory") from None
    except OSError as e:
        raise TripatrolError(f"--record {where}: cannot read it ({e.strerror or e})") from None


def claim_dir(where, force: bool = False, remove: bool = False) -> None:
    """Refuse to record into a directory that holds recordings already
    (a run recorded there would mix with them, and its files replace some
    of theirs), unless `force`; with `remove` (and force), delete them."""
    old = recordings_in(where)
    if old and not force:
        shown = ", ".join(old[:3]) + (f" and {len(old) - 3} more" if len(old) > 3 else "")
        raise TripatrolError(f"--record {where} holds {len(old)} recording(s) already ({shown}): a run "
                             "recorded there would mix with them; give another DIR, or --force to "
                             "replace them")
    if old and remove:
        for f in old:
            try:
                os.unlink(os.path.join(where, f))
            except OSError as e:
                raise TripatrolError(f"--record {where}: cannot remove {f} ({e.strerror or e})") from None


def parse_robot_ids(text: str) -> list[int]:
    """'3,5,7-9' -> [3, 5, 7, 8, 9] (robot ids)."""
    out: list[int] = []
    for part in str(text).split(","):
        part = part.strip()
        if not part:
            continue
        try:
            if "-" in part:
                lo, hi = (int(x) for x in part.split("-", 1))
                if hi < lo or hi - lo > 100000:
                    raise ValueError
                out.extend(range(lo, hi + 1))
            else:
                out.append(int(part))
        except ValueError:
            raise TripatrolError(f"--record-robots: {part!r} is not a robot id or a range A-B") from None
    if not out:
        raise TripatrolError("--record-robots: no robot ids given")
    return sorted(set(out))


class Recorders:
    """The recorded robots of one emulated run (none when ``where`` is None)."""

    def __init__(self, world, where, robots=None, *, round_ms: float = 500.0, snap_period=None,
                 source: str = "", streamed=(), swarm=None, force: bool = False,
                 run: dict | None = None):
        from ..logs.robotlog import RobotLogger
        from ..protocol import load

        self.world, self.live = world, []
        self.run = run
        self.qemu: list[_QemuRecord] = []
        self.sent: dict[int, int] = {}
        if where is None:
            return
        index = {int(rid): i for i, rid in enumerate(world.ids.tolist())}
        total = world.n_map + world.max_pat
        ids = list(robots) if robots is not None else [int(world.ids[i]) for i in range(total)]
        period = int(lib.TP_LOG_DEFAULT_SNAP_PERIOD)
        if swarm is not None and snap_period is not None and int(snap_period) != period:
            for rid in ids:
                if index.get(int(rid)) in swarm.bots:
                    raise TripatrolError(f"--snap-period {snap_period}: robot {rid} runs under QEMU, "
                                         f"whose image takes a snapshot every {period} rounds (its "
                                         "logger's default: SET_LOG carries no period); record it "
                                         "without --snap-period, or leave it out of --record-robots")
        for rid in ids:  # every robot checked before a file is touched
            i = index.get(int(rid))
            if i is None or i >= total:
                pats = [int(world.ids[k]) for k in range(world.n_map, total)]
                raise TripatrolError(f"--record-robots: no robot has id {rid} "
                                     f"(mapping robots are 0..{world.n_map - 1}, patrollers "
                                     + (", ".join(map(str, pats)) if pats else "none") + ")")
            if int(rid) in streamed:
                raise TripatrolError(f"robot {rid} is both streamed (--log-stream) and recorded "
                                     "(--record): its one logger can feed one of them")
        claim_dir(where, force)
        try:
            os.makedirs(where, exist_ok=True)
        except OSError as e:
            raise TripatrolError(f"--record: cannot make the directory {where}: {e.strerror or e}") from None
        claim_dir(where, force, remove=True)
        self.proto = load()
        self.round_ns = int(float(round_ms) * 1e6)
        self.t0 = time.time_ns()
        try:
            for rid in ids:
                i = index[int(rid)]
                role = ROLE_PATROLLER if i >= world.n_map else ROLE_MAPPING
                if swarm is not None and i in swarm.bots:
                    self._qemu(int(rid), i, swarm.bots[i], where, source)
                    continue
                lg = RobotLogger(int(rid), role, int(round_ms))
                if snap_period is not None:
                    lg.black_box(int(snap_period))
                else:
                    lg.black_box()
                world.attach_logger(i, lg)
                world.attach_black_box(i)
                lg.hello(world.w.nodes[i].now)
                self.live.append((int(rid), i, lg, self._writer(where, int(rid), source)))
            self.sent = {rid: 0 for rid, _, _, _ in self.live}
        except BaseException:
            self.close()
            raise

    def _writer(self, where, rid, source, what=None, extra=None):
        from ..logs.capture import Capture
        from ..logs.mcapio import LogWriter
        path = os.path.join(where, f"robot-{rid}.mcap")
        writer = LogWriter(path, self.proto, (what or f"emulator robot {rid}") + (f" ({source})" if source else ""),
                           extra=extra or {"robot": rid, "emulated": "yes"}, run=self.run)
        return Capture(writer, self.proto)

    def _qemu(self, rid, i, bot, where, source):
        """A QEMU robot: its black box on by SET_LOG, its UART0 to its file."""
        cap = self._writer(where, rid, source, what=f"QEMU robot {rid}",
                           extra={"robot": rid, "emulated": "qemu", "image": bot.image})
        rec = _QemuRecord(rid, i, bot, cap)
        self.qemu.append(rec)  # closed by close() from here on
        # the line's bytes since boot (the boot HELLO, ...); had they been
        # given up, the records so far framed again as the image framed them
        bot.pump_log()
        if not bot.tap_log():
            self._feed_records(rec, list(bot.records))
        self._pump(rec)
        self._black_box_on(rec)

    def _feed_records(self, rec, recs) -> None:
        from ..link.framing import encode_frame
        if recs:
            rec.cap.feed_bytes(b"".join(encode_frame(r) for r in recs), self._now())

    def _now(self) -> int:
        return self.t0 + self.world.round * self.round_ns

    def _black_box_on(self, rec) -> None:
        """SET_LOG with the black box on and the rest as the image's logger
        starts (tp_logger_init): events, ROUND, DROPS and TEXT on, the
        default periods; then wait for its ACK on UART0."""
        token = 0xB0
        cmd = self.proto.encode("set_log", {
            "robot": rec.rid, "token": token,
            "mask": {"event": 1, "round": 1, "drops": 1, "text": 1, "bbox": 1, "reserved": 0},
            "round_period": int(lib.TP_LOG_DEFAULT_ROUND_PERIOD),
            "drops_period": int(lib.TP_LOG_DEFAULT_DROPS_PERIOD),
            "hello_period": int(lib.TP_LOG_DEFAULT_HELLO_PERIOD)})
        bot = rec.bot
        bot.host_command(cmd)
        deadline = time.monotonic() + bot.timeout
        code = self.proto.message("set_log").code
        while True:
            # a query makes the image drain its log (the ACK) even if it is
            # busy with the tether; it changes nothing in the robot
            bot.query()
            self._pump(rec)
            for raw in bot.records[rec.acked:]:
                d = self.proto.decode(raw)
                if d.ok and d.name == "ack" and d.values.get("cmd") == code and d.values.get("token") == token:
                    if d.values.get("status") not in (0, "ok"):
                        raise TripatrolError(f"{bot.label} refused its SET_LOG (black box on): "
                                             f"{d.values.get('status')}")
                    return
            rec.acked = len(bot.records)
            if time.monotonic() > deadline:
                raise TripatrolError(f"{bot.label} did not acknowledge its SET_LOG (black box on) "
                                     f"within {bot.timeout:g} s")
            time.sleep(0.005)

    def _pump(self, rec) -> None:
        """What rec's UART0 carried since the last call, into its file."""
        data = rec.bot.take_log_bytes()
        if data:
            rec.cap.feed_bytes(data, self._now())

    def __bool__(self) -> bool:
        return bool(self.live) or bool(self.qemu)

    def before_round(self) -> None:
        """Snapshots due, from each recorded robot's state before its step."""
        for _, i, lg, _ in self.live:
            if self.world.w.bots[i].alive:
                lg.snapshot_if_due(ffi.addressof(self.world.w.nodes[i]))

    def after_round(self) -> None:
        """Each recorded robot's records of the round go to its file."""
        from ..link.framing import encode_frame
        t = self.t0 + self.world.round * self.round_ns
        for rid, i, lg, cap in self.live:
            lg.end_round(ffi.addressof(self.world.w.nodes[i]))
            recs = lg.take()
            if recs:
                cap.feed_bytes(b"".join(encode_frame(r) for r in recs), t)
                self.sent[rid] += len(recs)
            if cap.writer.due():
                cap.writer.flush()
        for rec in self.qemu:
            self._pump(rec)
            if rec.cap.writer.due():
                rec.cap.writer.flush()

    def paths(self) -> dict[int, str]:
        out = {rid: cap.writer.path for rid, _, _, cap in self.live}
        out.update({rec.rid: rec.cap.writer.path for rec in self.qemu})
        return dict(sorted(out.items()))

    def close(self) -> None:
        """Each file ends as a stream that ended cleanly: the end marker
        (how many records were sent), then the file's summary."""
        from ..link.framing import encode_frame
        from ..logs.capture import END_CLOSED
        from ..logs.records import end_marker
        t = self.t0 + self.world.round * self.round_ns
        for rid, i, lg, cap in self.live:
            self.world.detach_logger(i)
            rest = lg.take()
            sent = self.sent.get(rid, 0) + len(rest)
            end = end_marker(self.proto, rid, int(self.world.w.nodes[i].now), int(lg.ptr.seq), sent)
            cap.feed_bytes(b"".join(encode_frame(r) for r in rest + [end]), t)
            cap.finish(END_CLOSED)
        self.live = []
        for rec in self.qemu:
            try:
                self._pump(rec)
            except Exception:  # noqa: BLE001 - a dead QEMU: its file ends with what came
                pass
            # the end marker: every record the line carried, the next
            # sequence number after its last record's
            recs = rec.bot.records
            seq = (recs[-1][5] + 1) & 0xFF if recs and len(recs[-1]) > 5 else 0
            end = end_marker(self.proto, rec.rid, int(self.world.w.nodes[rec.i].now), seq, len(recs))
            rec.cap.feed_bytes(encode_frame(end), t)
            rec.cap.finish(END_CLOSED)
        self.qemu = []


class _QemuRecord:
    """One recorded QEMU robot: its QemuRobot and its file's capture."""

    def __init__(self, rid, i, bot, cap):
        self.rid, self.i, self.bot, self.cap = rid, i, bot, cap
        self.acked = 0  # records already searched for the SET_LOG's ACK
