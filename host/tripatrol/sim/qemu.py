"""Robots of the emulated swarm that run the real robot image under QEMU.

Each QEMU robot is one ``qemu-system-arm -M lm3s6965evb`` process running
build/firmware/qemu-lm3s6965/tripatrol.elf (firmware/boards/qemu-lm3s6965,
``make qemu-image``).  Its UART0 carries the robot's ordinary log stream;
its UART1 the *tether* (protocol/tether.json, tether.md): the deployment
before the first round, then per round what the world delivers to it and
the round tick, answered by what the round sent.  Both UARTs are Unix
sockets in a private temporary folder (no TCP ports to find or to race
for).

The world (host/csrc/world.c) marks these robots external: when one is
due, world.c builds its inbox as for any robot, steps its in-process twin
node on it (the shadow), and calls back here; the inbox goes to QEMU, the
answer replaces the outbox the world reads, and the twin's outbox must be
the same bytes, or the run stops at the first divergence.  Rounds are in
lockstep: the world waits for each QEMU robot's answer.

On the floor (run_emulated(physics=...)) a QEMU patroller's navigation
runs in its image: every IR frame the world's copy of it hears goes to it
too (heard), and every motor period of its body (drive), answered by the
command its navigation gives (wheels), which must be the world's: the
world drives the body with its copy, and the first command that differs
stops the run, as a divergent round does.

Every failure (QEMU missing, the image missing or built for another
protocol, a process that dies, hangs or answers nonsense) is a
TripatrolError naming the robot and the round.  No process outlives its
QemuSwarm: close() kills them, an atexit hook kills what is left, and each
process is started with PR_SET_PDEATHSIG, so the kernel kills it even when
this Python process is killed with SIGKILL.
"""
from __future__ import annotations

import atexit
import os
import select
import shutil
import signal
import socket
import subprocess
import tempfile
import time
import weakref
from typing import Optional, Sequence

import numpy as np

from .. import protocol
from .._core import ffi, lib
from ..errors import RunFailure, TripatrolError
from ..link.framing import FrameDecoder, command_frame, encode_frame

QEMU = os.environ.get("TRIPATROL_QEMU", "qemu-system-arm")
#: seconds a QEMU robot may take to boot, and to answer any one message
BOOT_TIMEOUT = 20.0
ANSWER_TIMEOUT = 10.0
#: icount shift: 2^shift ns of virtual time per instruction; 0 makes the
#: virtual clock count instructions, so the tick counts are exact
ICOUNT_SHIFT = 0
#: UART0 bytes kept from boot until a recorder takes them (tap_log); a
#: robot nobody records gives them up past this many
RAW_KEEP = 1 << 16


def repo_root() -> str:
    return os.path.normpath(os.path.join(os.path.dirname(os.path.abspath(__file__)),
                                         "..", "..", ".."))


def default_image() -> str:
    return os.environ.get("TRIPATROL_QEMU_IMAGE") or os.path.join(
        repo_root(), "build", "firmware", "qemu-lm3s6965", "tripatrol.elf")


def missing() -> Optional[str]:
    """Why QEMU robots cannot run here (None: they can)."""
    if shutil.which(QEMU) is None:
        return f"{QEMU} is not installed (Debian: apt install qemu-system-arm)"
    return None


def tether_protocol():
    return protocol.get("tether.json")


# ---- process hygiene -----------------------------------------------------------
_LIVE: "weakref.WeakSet[QemuRobot]" = weakref.WeakSet()


def _kill_all() -> None:
    for bot in list(_LIVE):
        bot.kill()


atexit.register(_kill_all)


def _die_with_parent() -> None:  # pragma: no cover - runs in the child
    try:
        import ctypes
        libc = ctypes.CDLL(None, use_errno=True)
        libc.prctl(1, signal.SIGKILL)  # PR_SET_PDEATHSIG
    except Exception:  # not Linux: atexit and close() remain
        pass


def _status(rc: Optional[int]) -> str:
    if rc is None:
        return "still running"
    if rc < 0:
        try:
            return f"killed by {signal.Signals(-rc).name}"
        except ValueError:
            return f"killed by signal {-rc}"
    return f"exited with status {rc}"


class QemuRobot:
    """One robot image under QEMU and its two sockets."""

    def __init__(self, index: int, rid: int, label: str, image: str, *,
                 timeout: float = ANSWER_TIMEOUT, icount: Optional[int] = ICOUNT_SHIFT,
                 extra_images: tuple = ()):
        self.index, self.rid, self.label = index, rid, label
        self.image, self.timeout, self.icount = image, float(timeout), icount
        # ELF files QEMU loads beside the image (a stand-in for the r-one's
        # own boot loader at its address, for the hand-over's tests)
        self.extra_images = tuple(extra_images)
        self.proc: Optional[subprocess.Popen] = None
        self.dir: Optional[str] = None
        self.tether: Optional[socket.socket] = None
        self.uart0: Optional[socket.socket] = None
        self._listen: list[socket.socket] = []
        self._tether_dec = FrameDecoder()
        self._log_dec = FrameDecoder()
        self._pending: list[bytes] = []
        self.records: list[bytes] = []  # every log record from UART0
        self._unread = 0  # records not yet taken by take_records()
        # UART0's bytes as they came: kept from boot for a recorder (tap_log),
        # given up past RAW_KEEP bytes if none comes
        self._raw: Optional[bytearray] = bytearray()
        self._tapped = False
        self.boot: dict = {}
        self.ticks: list[int] = []  # per round stepped
        self.rounds = 0
        self.drives = 0  # motor periods its navigation was driven (physics)

    # ---- life ---------------------------------------------------------------------
    def spawn(self) -> None:
        self.dir = tempfile.mkdtemp(prefix="tripatrol-qemu-")
        paths = [os.path.join(self.dir, name) for name in ("uart0", "uart1")]
        for p in paths:
            s = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
            s.bind(p)
            s.listen(1)
            self._listen.append(s)
        cmd = [QEMU, "-M", "lm3s6965evb", "-display", "none", "-monitor", "none",
               "-nodefaults", "-nic", "none",
               "-chardev", f"socket,id=u0,path={paths[0]}",
               "-chardev", f"socket,id=u1,path={paths[1]}",
               "-serial", "chardev:u0", "-serial", "chardev:u1",
               "-semihosting-config", "enable=on,target=native", "-kernel", self.image]
        for extra_image in self.extra_images:
            cmd += ["-device", f"loader,file={extra_image}"]
        if self.icount is not None:
            cmd[1:1] = ["-icount", f"shift={int(self.icount)}"]
        extra = os.environ.get("TRIPATROL_QEMU_ARGS", "").split()  # e.g. -d int (debugging)
        if "-monitor" in extra:
            cmd.remove("-monitor")
            cmd.remove("none")
        cmd += extra
        self._stderr = open(os.path.join(self.dir, "stderr"), "w+b")
        try:
            self.proc = subprocess.Popen(cmd, stdin=subprocess.DEVNULL, stdout=self._stderr,
                                         stderr=self._stderr, preexec_fn=_die_with_parent,
                                         close_fds=True)
        except OSError as e:
            raise RunFailure(f"cannot start {QEMU}: {e.strerror or e}") from None
        _LIVE.add(self)

    def connect(self, deadline: float) -> None:
        conns = []
        for s in self._listen:
            while True:
                left = deadline - time.monotonic()
                self._check_alive("while starting")
                if left <= 0:
                    raise RunFailure(f"{self.label}: QEMU did not connect its UARTs "
                                     f"within {BOOT_TIMEOUT:g} s")
                r, _, _ = select.select([s], [], [], min(left, 0.1))
                if r:
                    c, _ = s.accept()
                    conns.append(c)
                    break
        self.uart0, self.tether = conns
        for s in self._listen:
            s.close()
        self._listen = []
        self.uart0.setblocking(False)
        boot = self.expect("boot", "booting", deadline=deadline)
        self.boot = boot

    def kill(self) -> None:
        p = self.proc
        if p is not None and p.poll() is None:
            try:
                p.kill()
            except OSError:
                pass
            try:
                p.wait(timeout=5)
            except subprocess.TimeoutExpired:  # pragma: no cover
                pass

    def close(self) -> None:
        self.kill()
        _LIVE.discard(self)
        for s in [self.tether, self.uart0, *self._listen]:
            if s is not None:
                try:
                    s.close()
                except OSError:
                    pass
        self.tether = self.uart0 = None
        self._listen = []
        if getattr(self, "_stderr", None) is not None:
            self._stderr.close()
            self._stderr = None
        if self.dir is not None:
            shutil.rmtree(self.dir, ignore_errors=True)
            self.dir = None

    def stderr_tail(self) -> str:
        try:
            with open(os.path.join(self.dir, "stderr"), "rb") as f:
                text = f.read().decode("utf-8", "replace")
        except (OSError, TypeError):
            return ""
        lines = [ln for ln in text.splitlines() if ln.strip() and "Timer with period zero" not in ln
                 and "has no peer" not in ln]
        return lines[-1].strip() if lines else ""

    def _check_alive(self, when: str) -> None:
        if self.proc is not None and self.proc.poll() is not None:
            tail = self.stderr_tail()
            raise RunFailure(f"{self.label}: the QEMU process {_status(self.proc.returncode)} "
                             f"{when}" + (f" ({tail})" if tail else ""))

    # ---- the tether -----------------------------------------------------------------
    def send(self, data: bytes, when: str) -> None:
        try:
            self.tether.sendall(data)
        except OSError:
            self._wait_exit()
            self._check_alive(when)
            raise RunFailure(f"{self.label}: its tether closed {when}") from None

    def _wait_exit(self) -> None:
        if self.proc is not None:
            try:
                self.proc.wait(timeout=1.0)
            except subprocess.TimeoutExpired:
                pass

    def record(self, when: str, deadline: Optional[float] = None) -> bytes:
        """The next tether record from the board."""
        if deadline is None:
            deadline = time.monotonic() + self.timeout
        while not self._pending:
            left = deadline - time.monotonic()
            if left <= 0:
                self._check_alive(when)
                raise RunFailure(f"{self.label}: no answer within {self.timeout:g} s {when}")
            # UART0 is read while waiting: QEMU writes it a byte at a time,
            # blocking (and holding up the whole machine) when it is full
            watch = [self.tether] if self.uart0 is None else [self.tether, self.uart0]
            r, _, _ = select.select(watch, [], [], left)
            if self.uart0 is not None and self.uart0 in r:
                self.pump_log()
            if self.tether not in r:
                continue
            try:
                data = self.tether.recv(65536)
            except OSError:
                data = b""
            if not data:
                self._wait_exit()
                self._check_alive(when)
                raise RunFailure(f"{self.label}: its tether closed {when}")
            self._pending.extend(self._tether_dec.feed(data))
        return self._pending.pop(0)

    def request(self, name: str, values: dict, answer: str, when: str) -> dict:
        P = tether_protocol()
        self.send(encode_frame(P.encode(name, values)), when)
        return self.expect(answer, when)

    def expect(self, answer: str, when: str, deadline: Optional[float] = None) -> dict:
        P = tether_protocol()
        d = P.decode(self.record(when, deadline), "to_host")
        if not d.ok or d.name != answer:
            what = d.name or f"type {d.code}"
            raise RunFailure(f"{self.label}: answered {what} ({d.error or 'unexpected'}) "
                             f"instead of {answer} {when}")
        return d.values

    def deploy_call(self, name: str, values: dict, when: str) -> None:
        ack = self.request(name, values, "ack", when)
        if ack["rc"] != 0:
            raise TripatrolError(f"{self.label}: the image refused its {name} {values} "
                                 f"(firmware code {ack['rc']}) {when}")

    def query(self) -> dict:
        return self.request("query", {}, "stats", "when asked for its counters")

    # ---- the log stream (UART0) ------------------------------------------------------------
    def pump_log(self) -> None:
        while True:
            try:
                data = self.uart0.recv(65536)
            except (BlockingIOError, InterruptedError):
                return
            except OSError:
                return
            if not data:
                return
            if self._raw is not None:
                self._raw += data
                if not self._tapped and len(self._raw) > RAW_KEEP:
                    self._raw = None  # nobody records this robot
            self.records.extend(self._log_dec.feed(data))

    def tap_log(self) -> bool:
        """Keep UART0's bytes for a recorder that writes what the line
        carried (take_log_bytes).  True: they are kept from boot on; False:
        from now on only (the records so far are in self.records)."""
        self._tapped = True
        if self._raw is None:
            self._raw = bytearray()
            return False
        return True

    def take_log_bytes(self) -> bytes:
        """UART0's bytes since tap_log() or the last call (read first)."""
        if self.uart0 is not None:
            self.pump_log()
        if self._raw is None:
            return b""
        out, self._raw = bytes(self._raw), bytearray()
        return out

    def take_records(self) -> list[bytes]:
        self.pump_log()
        new = self.records[self._unread:]
        self._unread = len(self.records)
        return new

    def host_command(self, record: bytes) -> None:
        """A host command (from a log stream's reader) onto its UART0, as a
        host sends one (a 0x00 first: tripatrol/console.h)."""
        try:
            self.uart0.sendall(command_frame(record))
        except OSError:
            pass


class QemuSwarm:
    """The QEMU robots of one World, stepped from world.c's callback."""

    def __init__(self, world, indices: Sequence[int], labels: Sequence[str], *,
                 image: Optional[str] = None, timeout: float = ANSWER_TIMEOUT,
                 round_ms: float = 500.0, shadow: bool = True,
                 icount: Optional[int] = ICOUNT_SHIFT):
        why = missing()
        if why:
            raise TripatrolError(f"--qemu: {why}")
        self.image = image or default_image()
        if not os.path.isfile(self.image):
            raise TripatrolError(f"--qemu: no robot image at {self.image} (build it: make qemu-image)")
        self.world, self.round_ms, self.shadow = world, int(round(round_ms)), bool(shadow)
        self.bots = {int(i): QemuRobot(int(i), int(world.ids[i]), lab, self.image,
                                       timeout=timeout, icount=icount)
                     for i, lab in zip(indices, labels)}
        self.error: Optional[BaseException] = None
        self._handle = ffi.new_handle(self)
        self._wire = ffi.new("uint8_t[]", lib.TP_WORLD_INBOX_MAX * lib.TP_TETHER_RX_WIRE_MAX + 64)
        self._msg = ffi.new("tp_tether_msg *")
        self._closed = False

    # ---- start ------------------------------------------------------------------------
    def start(self) -> None:
        """Boot every image (in parallel), check it, and deploy it as the
        world deployed its twin."""
        for bot in self.bots.values():
            bot.spawn()
        deadline = time.monotonic() + BOOT_TIMEOUT
        for bot in self.bots.values():
            bot.connect(deadline)
            self._check_boot(bot)
        for i, bot in self.bots.items():
            self._deploy(i, bot)
            self._deploy_nav(i, bot)
        w = self.world.w
        w.ext_ctx = self._handle
        w.ext_step = lib.tp_world_ext_cb
        w.ext_shadow = 1 if self.shadow else 0
        w.ext_stop = 0
        self.world.set_external(list(self.bots), self)
        if self.world.physics is not None:
            ph = self.world.physics.ph
            ph.ext_heard = lib.tp_phys_ext_heard_cb
            ph.ext_drive = lib.tp_phys_ext_drive_cb
            ph.ext_ctx = self._handle

    def _check_boot(self, bot: QemuRobot) -> None:
        b = bot.boot
        P = tether_protocol()
        if b["version"] != P.version or b["hash"] != lib.TP_PROTO_HASH:
            raise TripatrolError(f"{bot.label}: the image speaks tether version {b['version']}, "
                                 f"protocol hash 0x{b['hash']:08X}; this host speaks version "
                                 f"{P.version}, hash 0x{lib.TP_PROTO_HASH:08X} (rebuild it: make qemu-image)")
        host = {"node_size": lib.tp_world_node_size(), "nbr_max": lib.TP_NBR_MAX,
                "tri_max": lib.TP_TRI_MAX, "owned_max": lib.TP_OWNED_MAX,
                "radio_tx_max": lib.TP_RADIO_TX_MAX}
        for k, v in host.items():
            if k == "node_size":
                continue  # pointers are 4 bytes on the robot, 8 here
            if b[k] != v:
                raise TripatrolError(f"{bot.label}: the image was built with {k} = {b[k]}, "
                                     f"the emulator with {v}")
        if b["inbox_max"] < lib.TP_WORLD_INBOX_MAX:
            raise TripatrolError(f"{bot.label}: the image takes {b['inbox_max']} messages a round, "
                                 f"the world delivers up to {lib.TP_WORLD_INBOX_MAX}")

    def setup_values(self, i: int) -> dict:
        """The setup message of robot i: every field of its twin's
        tp_node_cfg, as the world initialised it (tp_world_init_robot)."""
        cfg = self.world.w.nodes[i].cfg
        P = tether_protocol()
        v = {}
        for f in P.message("setup").fields:
            if f.name == "seed_hi":
                v[f.name] = int(cfg.seed) >> 32
            elif f.name == "seed_lo":
                v[f.name] = int(cfg.seed) & 0xFFFFFFFF
            elif f.name == "round_ms":
                v[f.name] = self.round_ms
            else:
                v[f.name] = int(getattr(cfg, f.name))
        return v

    def _deploy(self, i: int, bot: QemuRobot) -> None:
        when = "during its deployment"
        bot.deploy_call("setup", self.setup_values(i), when)
        for entry in self.world.deployment(i):
            kind, vals = entry[0], entry[1:]
            if kind == "side":
                bot.deploy_call("side", {"nbr": vals[0]}, when)
            else:
                bot.deploy_call("owned", dict(zip(("tri", "a", "b", "c"), vals)), when)

    def _deploy_nav(self, i: int, bot: QemuRobot) -> None:
        """The world's navigation settings, for a patroller on the floor."""
        ph = self.world.physics
        if ph is None or i < self.world.n_map:
            return
        nav = ph.ph.nav
        bot.deploy_call("nav", {name: int(getattr(nav, name)) for name, _ in ffi.typeof("tp_nav_cfg").fields},
                        "when given the navigation's settings")

    def placed(self, i: int, tri: int, owner: int, a: int, b: int, c: int) -> None:
        """The world placed patroller robot i in tri (tp_world_place_patroller)."""
        bot = self.bots.get(i)
        if bot is not None:
            bot.deploy_call("place", {"tri": tri, "owner": owner, "a": a, "b": b, "c": c},
                            f"when placed in triangle {tri}")

    # ---- the round --------------------------------------------------------------------------
    def step(self, i: int, inbox, outbox) -> None:
        """world.c's callback for external robot i (its twin already
        stepped into outbox when shadowing)."""
        if self.error is not None:
            return
        try:
            self._step(i, inbox, outbox)
        except BaseException as e:  # re-raised by the world after the C call
            self.error = e
            self.world.w.ext_stop = 1

    def _step(self, i: int, inbox, outbox) -> None:
        bot = self.bots[i]
        rnd = self.world.round
        when = f"in round {rnd}"
        n = lib.tp_tether_frame_round(inbox, self._wire, len(self._wire))
        if n == 0:
            raise TripatrolError(f"{bot.label}: round {rnd}: its inbox does not fit the tether")
        bot.send(ffi.buffer(self._wire, n), when)
        rec = bot.record(when)
        msg = self._msg
        if lib.tp_tether_decode(rec, len(rec), msg) != 0 or msg.type != lib.TP_TETHER_SENT:
            d = tether_protocol().decode(rec, "to_host")
            raise RunFailure(f"{bot.label}: answered {d.name or d.code} "
                             f"({d.error or 'not sent'}) to round {rnd}")
        sent = msg.u.sent
        if sent.rx_dropped:
            raise TripatrolError(f"{bot.label}: its receive queues refused {sent.rx_dropped} "
                                 f"of the {inbox.n} messages of round {rnd}")
        got = ffi.addressof(sent, "out")
        if self.shadow and not lib.tp_tether_outbox_equal(outbox, got):
            raise TripatrolError(f"{bot.label} diverged from its emulated twin in round {rnd}: "
                                 f"expected {describe_outbox(outbox)}, got {describe_outbox(got)}")
        if self.shadow:
            now = lib.tp_node_now(ffi.addressof(self.world.w.nodes[i]))
            if sent.now != now:
                raise TripatrolError(f"{bot.label} diverged from its emulated twin in round {rnd}: "
                                     f"its clock reads {sent.now}, the twin's {now}")
        lib.tp_tether_outbox_copy(outbox, got)
        bot.ticks.append(int(sent.ticks))
        bot.rounds += 1
        bot.pump_log()

    # ---- motion in the world (physics) -------------------------------------------------------
    def _patroller_bot(self, p: int) -> QemuRobot:
        return self.bots[self.world.n_map + int(p)]

    def _frame(self) -> bytes:
        n = lib.tp_tether_frame(self._msg, self._wire, len(self._wire))
        return bytes(ffi.buffer(self._wire, n))

    def heard(self, p: int, rid: int, bearing: int, flags: int, range_mm: int, heading: int) -> None:
        if self.error is not None:
            return
        try:
            m = self._msg
            m.type = lib.TP_TETHER_HEARD
            h = m.u.heard
            h.id, h.bearing, h.flags, h.range_mm, h.heading_mrad = rid, bearing, flags, range_mm, heading
            self._patroller_bot(p).send(self._frame(), f"in round {self.world.round}")
        except BaseException as e:  # re-raised by the world after the C call
            self.error = e
            self.world.w.ext_stop = 1

    def drive(self, p: int, theta: int, odometer: int, bumps: int, tv: int, rv: int) -> None:
        if self.error is not None:
            return
        try:
            bot = self._patroller_bot(p)
            when = f"in round {self.world.round} (a motor period)"
            m = self._msg
            m.type = lib.TP_TETHER_DRIVE
            m.u.drive.theta_mrad, m.u.drive.odometer_mm, m.u.drive.bumps = theta, odometer, bumps
            bot.send(self._frame(), when)
            rec = bot.record(when)
            if lib.tp_tether_decode(rec, len(rec), m) != 0 or m.type != lib.TP_TETHER_WHEELS:
                d = tether_protocol().decode(rec, "to_host")
                raise RunFailure(f"{bot.label}: answered {d.name or d.code} ({d.error or 'not wheels'}) "
                                 f"to a motor period {when}")
            got = (int(m.u.wheels.tv), int(m.u.wheels.rv))
            if got != (int(tv), int(rv)):
                raise TripatrolError(f"{bot.label}'s navigation diverged from the world's {when}: it commands "
                                     f"tv {got[0]} mm/s, rv {got[1]} mrad/s; the world's, tv {tv}, rv {rv}")
            bot.drives += 1
        except BaseException as e:  # re-raised by the world after the C call
            self.error = e
            self.world.w.ext_stop = 1

    def raise_error(self) -> None:
        e, self.error = self.error, None
        if e is None:
            raise RunFailure("a QEMU robot stopped the run")
        raise e

    # ---- results ----------------------------------------------------------------------------
    def results(self) -> dict:
        """Per robot id: boot facts, counters, per-round ticks, log records."""
        out = {}
        for bot in self.bots.values():
            stats = bot.query() if bot.proc is not None and bot.proc.poll() is None else {}
            bot.pump_log()
            hz = bot.boot.get("tick_hz") or 1
            ticks = np.asarray(bot.ticks, dtype=np.int64)
            out[bot.rid] = {
                "index": bot.index, "label": bot.label, "boot": dict(bot.boot), "stats": stats,
                "rounds": bot.rounds, "ticks": ticks, "tick_hz": hz, "icount_shift": bot.icount,
                "drives": bot.drives,  # motor periods its navigation was driven (physics)
                # with -icount shift=0 one instruction is one ns of virtual time
                "instructions": (ticks * (10**9 // hz)) if bot.icount == 0 else None,
                "records": list(bot.records),
            }
        return out

    def close(self) -> None:
        if self._closed:
            return
        self._closed = True
        w = self.world.w
        w.ext_step = ffi.NULL
        w.ext_ctx = ffi.NULL
        if self.world.physics is not None:
            ph = self.world.physics.ph
            ph.ext_heard = ph.ext_drive = ph.ext_ctx = ffi.NULL
        self.world.set_external([], None)
        for bot in self.bots.values():
            bot.close()


def describe_outbox(ob) -> str:
    parts = [f"beacon {bytes(ffi.buffer(ob.ir, ob.ir_len)).hex() or '-'}"]
    for k in range(ob.n_radio):
        parts.append(f"radio {bytes(ffi.buffer(ob.radio[k], ob.radio_len[k])).hex()}")
    if ob.has_move:
        m = ob.move
        parts.append(f"move {getattr(m, 'from')}->{m.to}")
    return ", ".join(parts)


@ffi.def_extern()
def tp_world_ext_cb(ctx, i, inbox, outbox):  # pragma: no cover - called from C
    ffi.from_handle(ctx).step(int(i), inbox, outbox)


@ffi.def_extern()
def tp_phys_ext_heard_cb(ctx, p, rid, bearing, flags, range_mm, heading):  # pragma: no cover - from C
    ffi.from_handle(ctx).heard(int(p), int(rid), int(bearing), int(flags), int(range_mm), int(heading))


@ffi.def_extern()
def tp_phys_ext_drive_cb(ctx, p, theta, odometer, bumps, tv, rv):  # pragma: no cover - from C
    ffi.from_handle(ctx).drive(int(p), int(theta), int(odometer), int(bumps), int(tv), int(rv))


def parse_qemu_robots(text_or_list, world) -> tuple[list[int], list[str]]:
    """--qemu ROBOT[,ROBOT...]: robot ids (mapping robots and patrollers
    alike, as the environment and --log-stream name them) or pN for
    patroller N.  Returns (world indices, labels)."""
    items = []
    src = [text_or_list] if isinstance(text_or_list, (str, int)) else list(text_or_list)
    for s in src:
        items += [x.strip() for x in str(s).split(",") if x.strip()]
    if not items:
        raise TripatrolError("--qemu: name at least one robot")
    index = {int(rid): i for i, rid in enumerate(world.ids.tolist())}
    out, labels = [], []
    for it in items:
        if it[:1] in "pP" and it[1:].isdigit():
            p = int(it[1:])
            if p >= world.max_pat:
                raise TripatrolError(f"--qemu {it}: there are {world.max_pat} patrollers (p0..p{world.max_pat - 1})")
            i = world.n_map + p
            label = f"QEMU robot {int(world.ids[i])} (patroller {p})"
        else:
            try:
                rid = int(it)
            except ValueError:
                raise TripatrolError(f"--qemu: {it!r} is neither a robot id nor pN (patroller N)") from None
            if rid not in index:
                raise TripatrolError(f"--qemu: no robot has id {rid} (mapping robots are "
                                     f"0..{world.n_map - 1}; patrollers: p0..p{world.max_pat - 1})")
            i = index[rid]
            label = f"QEMU robot {rid}" + (f" (patroller {i - world.n_map})" if i >= world.n_map else "")
        if i in out:
            raise TripatrolError(f"--qemu: robot {it} named twice")
        out.append(i)
        labels.append(label)
    return out, labels


class _Terminate:
    """SIGTERM and SIGHUP end the run like Ctrl-C, so that finally blocks
    (and the QEMU processes with them) are cleaned up."""

    def __enter__(self):
        self.old = {}
        for sig in (signal.SIGTERM, signal.SIGHUP):
            try:
                self.old[sig] = signal.signal(sig, self._handler)
            except (ValueError, OSError):  # not the main thread
                pass
        return self

    @staticmethod
    def _handler(signum, frame):
        raise KeyboardInterrupt

    def __exit__(self, *exc):
        for sig, h in self.old.items():
            signal.signal(sig, h)


terminate_cleanly = _Terminate
