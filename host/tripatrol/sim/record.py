"""Recording an emulated experiment as a lab records a real one.

``tripatrol sim --emulate --record DIR`` gives each recorded robot the
firmware's own logger with its black box on (INPUT, OUTPUT and SNAP
records next to the usual ones), and writes what that logger sends to
``DIR/robot-ID.mcap``: the same records, in the same kind of file, as
``tripatrol log capture`` leaves of a lab robot, so ``tripatrol replay``
and ``tripatrol log`` read both.  The records are taken at emulator speed:
each round, C (host/csrc/recorder.c) empties every recorded robot's
logger into an MCAP chunk of its own, and a full chunk is compressed and
written (tripatrol.logs.chunkfile).  No record is framed, decoded or seen
by Python on the way; a reader decodes them (a capture from a serial port
decodes every record as it comes and writes a decoded copy beside it,
which costs about a millisecond per robot and round).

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
import uuid

from .._core import ffi, lib
from ..errors import RunFailure, TripatrolError
from ..link.framing import DROP_REASONS, encode_frame
from ..logs.capture import END_CLOSED, Capture, summary_metadata
from ..logs.chunkfile import ChunkFile, WriterThread
from ..logs.mcapio import LogWriter
from ..logs.records import end_marker
from ..logs.robotlog import RobotLogger
from ..protocol import get, load
from .world import ROLE_MAPPING, ROLE_PATROLLER

#: seconds between the flushes of the recorded robots' files (as a capture's)
FLUSH_EVERY = 0.5


def run_metadata(env, policy: str, seed: int, proto=None) -> dict:
    """What says which run a recording is of, written into each of its
    files (the "tripatrol.run" metadata): an id new for each run, the
    environment (its name, its digest: tripatrol.env.model.Env.digest, and
    its triangles), the policy and seed, and the protocol hash.  `replay
    DIR` refuses files of two runs, and `replay --env E` a run of another
    environment."""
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


#: the bytes at which a robot's chunk is written (LogWriter's chunk size),
#: lowered when many robots are recorded so that their chunks together
#: stay within RECORD_MEMORY
CHUNK_BYTES, MIN_CHUNK_BYTES, RECORD_MEMORY = 64 * 1024, 4 * 1024, 128 * 1024 * 1024


class Recorders:
    """The recorded robots of one emulated run (none when ``where`` is None)."""

    def __init__(self, world, where, robots=None, *, round_ms: float = 500.0, snap_period=None,
                 source: str = "", streamed=(), swarm=None, force: bool = False,
                 run: dict | None = None):

        self.world = world
        self.run = run
        self.live: list[_Emulated] = []
        self.qemu: list[_QemuRecord] = []
        self._bots = None  # the emulated robots' tp_rec_bot[] (recorder.h), once they are all open
        self._thread = None  # the WriterThread their chunks go to, then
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
                self.live.append(_Emulated(int(rid), i, lg, self._file(where, int(rid), source)))
            self._open_chunks()
        except BaseException:
            self.close()
            raise

    def _file(self, where, rid, source):
        return ChunkFile(os.path.join(where, f"robot-{rid}.mcap"), self.proto,
                         f"emulator robot {rid}" + (f" ({source})" if source else ""),
                         extra={"robot": rid, "emulated": "yes"}, run=self.run)

    def _open_chunks(self) -> None:
        """Every emulated robot's chunk, in one tp_rec_bot array for C."""
        n = len(self.live)
        if not n:
            return
        self._full = max(MIN_CHUNK_BYTES, min(CHUNK_BYTES, RECORD_MEMORY // n - int(lib.TP_REC_ROOM)))
        cap = self._full + int(lib.TP_REC_ROOM)
        bots = ffi.new("tp_rec_bot[]", n)
        self._flags = ffi.new("uint8_t[]", n)
        for k, e in enumerate(self.live):
            e.chunk = ffi.new("uint8_t[]", cap)
            e.index = ffi.new("uint8_t[]", lib.tp_rec_index_cap(cap))
            rc = lib.tp_rec_bot_init(bots + k, e.lg.ptr, ffi.addressof(self.world.w.nodes[e.i]),
                                     ffi.addressof(self.world.w.bots[e.i], "alive"), e.file.records_channel,
                                     e.chunk, cap, e.index, len(e.index))
            if rc != 0:
                raise TripatrolError("the recorder's chunks are too small (a bug)")
            e.bot = bots + k
        self._bots, self._n = bots, n
        self._last_flush = time.monotonic()
        self._thread = WriterThread()

    def _later(self, fn, *args) -> None:
        """fn(*args) in the writer thread, after what it has; here when there is none."""
        if self._thread is not None:
            self._thread.submit(fn, *args)
        else:
            fn(*args)

    def _write(self, e: "_Emulated") -> None:
        """e's open chunk, to be compressed and written into its file (by
        the writer thread: a copy of its bytes goes there); the chunk
        starts empty again."""
        b = e.bot
        if b.messages:
            records, index = ffi.buffer(b.chunk, b.chunk_len)[:], ffi.buffer(b.index, b.index_len)[:]
            self._thread.submit(e.file.chunk, records, int(b.messages), int(b.t_first), int(b.t_last), index,
                                size=len(records) + len(index))
            lib.tp_rec_clear(b)

    def _flagged(self) -> list:
        import numpy as np
        flags = np.frombuffer(ffi.buffer(self._flags, self._n), dtype=np.uint8)
        return [(self.live[k], int(flags[k])) for k in np.flatnonzero(flags)]

    def _qemu(self, rid, i, bot, where, source):
        """A QEMU robot: its black box on by SET_LOG, its UART0 to its file,
        through the capture path (its file holds the bytes its UART0 carried)."""
        path = os.path.join(where, f"robot-{rid}.mcap")
        writer = LogWriter(path, self.proto, f"QEMU robot {rid}" + (f" ({source})" if source else ""),
                           extra={"robot": rid, "emulated": "qemu", "image": bot.image}, run=self.run)
        rec = _QemuRecord(rid, i, bot, Capture(writer, self.proto))
        self.qemu.append(rec)  # closed by close() from here on
        # the line's bytes since boot (the boot HELLO, ...); had they been
        # given up, the records so far framed again as the image framed them
        bot.pump_log()
        if not bot.tap_log():
            self._feed_records(rec, list(bot.records))
        self._pump(rec)
        self._black_box_on(rec)

    def _feed_records(self, rec, recs) -> None:
        if recs:
            rec.cap.feed_bytes(b"".join(encode_frame(r) for r in recs), self._now())

    def _now(self, ahead: int = 0) -> int:
        """The emulated time of the world's round (`ahead` rounds on)."""
        return self.t0 + (self.world.round + ahead) * self.round_ns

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
                        raise RunFailure(f"{bot.label} refused its SET_LOG (black box on): "
                                         f"{d.values.get('status')}")
                    return
            rec.acked = len(bot.records)
            if time.monotonic() > deadline:
                raise RunFailure(f"{bot.label} did not acknowledge its SET_LOG (black box on) "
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
        """Snapshots due, from each recorded robot's state before its step
        (stamped with the coming round's time, as its other records)."""
        if self._bots is None:
            return
        t = self._now(1)
        if lib.tp_rec_before(self._bots, self._n, t, self._flags):
            for e, _ in self._flagged():  # no room for a snapshot: its chunk first
                self._write(e)
                if lib.tp_rec_before(e.bot, 1, t, self._flags) != 0:
                    raise TripatrolError(f"robot {e.rid}: an empty chunk has no room for its snapshot (a bug)")

    def after_round(self) -> None:
        """Each recorded robot's records of the round into its chunk; the
        full chunks into their files; every file flushed twice a second."""
        if self._bots is not None:
            t = self._now()
            if lib.tp_rec_after(self._bots, self._n, t, self._full, self._flags):
                for e, flag in self._flagged():
                    self._write(e)
                    if flag == lib.TP_REC_BLOCKED and lib.tp_rec_take(e.bot, t) != 0:
                        raise TripatrolError(f"robot {e.rid}: an empty chunk has no room for a round (a bug)")
            if time.monotonic() - self._last_flush >= FLUSH_EVERY:
                for e in self.live:
                    self._write(e)
                    self._later(e.file.flush)
                self._last_flush = time.monotonic()
        for rec in self.qemu:
            self._pump(rec)
            if rec.cap.writer.due():
                rec.cap.writer.flush()

    def paths(self) -> dict[int, str]:
        out = {e.rid: e.file.path for e in self.live}
        out.update({rec.rid: rec.cap.writer.path for rec in self.qemu})
        return dict(sorted(out.items()))

    def close(self) -> None:
        """Each file ends as a stream that ended cleanly: the end marker
        (how many records were sent), then the file's summary."""
        t = self._now()
        try:
            for e in self.live:
                self.world.detach_logger(e.i)
                if e.bot is not None:
                    if lib.tp_rec_take(e.bot, t) != 0:
                        self._write(e)
                        if lib.tp_rec_take(e.bot, t) != 0:
                            raise TripatrolError(f"robot {e.rid}: an empty chunk has no room for its ring (a bug)")
                    self._write(e)
                    records, lost = int(e.bot.taken), int(e.lg.ptr.lost)
                else:  # (a run that failed before its chunks were open)
                    records, lost = 0, 0
                stats = _stats(e, records, lost, END_CLOSED)
                self._later(_end_file, e.file, t, e.rid, records, stats,
                            summary_metadata(stats, [int(lib.TP_PROTO_HASH)] if records else []))
        finally:
            self.live, self._bots = [], None
            if self._thread is not None:
                thread, self._thread = self._thread, None
                thread.close()
        for rec in self.qemu:
            try:
                self._pump(rec)
            except Exception:  # a dead QEMU: its file ends with what came
                pass
            # the end marker: every record the line carried, the next
            # sequence number after its last record's
            recs = rec.bot.records
            seq = (recs[-1][5] + 1) & 0xFF if recs and len(recs[-1]) > 5 else 0
            end = end_marker(self.proto, rec.rid, int(self.world.w.nodes[rec.i].now), seq, len(recs))
            rec.cap.feed_bytes(encode_frame(end), t)
            rec.cap.finish(END_CLOSED)
        self.qemu = []


def _end_file(file, t: int, robot: int, records: int, stats: dict, summary: dict) -> None:
    """A recorded robot's file ends as a capture's whose stream ended: its
    end marker, its last status, its summary."""
    file.stream_end(t, robot, records)
    file.status(time.time_ns(), stats)
    file.close(summary)


def _stats(e: "_Emulated", records: int, lost: int, end: str) -> dict:
    """An emulated robot's final counters, as a capture's (Capture.stats)
    would count its records: its logger's records are well formed (the
    firmware's encoder made them and nothing lay between), none came as
    bytes or CAN frames, and its lost records are those its logger lost
    (a full ring), each a gap in its sequence numbers."""
    return {"records": records, "unknown": 0, "unknown_types": {}, "malformed": 0, "bad_frames": 0,
            "frame_drops": {r: 0 for r in DROP_REASONS}, "bytes": 0, "can_frames": 0,
            "robots": [e.rid] if records else [], "lost": lost, "ended": [e.rid],
            "elapsed": round(time.monotonic() - e.opened, 3), "end": end}


class _Emulated:
    """One recorded emulated robot: its logger, its file, its chunk."""

    def __init__(self, rid, i, lg, file):
        self.rid, self.i, self.lg, self.file = rid, i, lg, file
        self.bot = self.chunk = self.index = None  # its tp_rec_bot and its buffers, once open
        self.opened = time.monotonic()


class _QemuRecord:
    """One recorded QEMU robot: its QemuRobot and its file's capture."""

    def __init__(self, rid, i, bot, cap):
        self.rid, self.i, self.bot, self.cap = rid, i, bot, cap
        self.acked = 0  # records already searched for the SET_LOG's ACK
