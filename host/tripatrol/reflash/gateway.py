"""The gateway engine (firmware/reflash tp_reflash_tx) on the host, for
driving robots through a bridge robot's radio (or build/boot/swarm-host):

    g = Gateway(signed_image, swarm=16, loss=0.3)
    while g.status == "running":
        for msg in g.batch():      # radio messages, the last a POLL
            send(msg)
        for report in reports_heard():
            g.report(report)
        g.end_window()
    g.confirmed      # robot ids whose REPORT VERIFIED the roll call heard

The gateway holds no key: it sends the signed image (image, trailer,
signature block) and the announcement's signature its reflash block
carries.  It ends "done" only when `swarm` robots confirmed VERIFIED (a
roll call at the end: POLL page 0xFF, every robot not yet confirmed
answers; after each roll call a batch opens with CONFIRM messages naming
the confirmed ids, which then keep quiet); "incomplete"
when roll calls without a new confirmation ran out (a robot dead,
refused or never reached); "gave up" when a page never completed.
"""
from __future__ import annotations

from .._core import ffi, lib
from ..image import sign as sign_mod, trailer as trailer_mod
from ..protocol import boot as bootdesc
from .world import ReflashError, _kind

_STATUS = {0: "running", 1: "done", 2: "gave up", 3: "incomplete"}
_MSG_MAX = 32


class Gateway:
    def __init__(self, image: bytes, *, swarm: int = 1, loss: float = 0.1, session: int = 1):
        boot = bootdesc.get()
        if not 1 <= swarm <= 65535 or not 0.0 <= loss < 1.0 or not 0 <= session <= 255:
            raise ReflashError("swarm 1..65535, loss in [0, 1), session 0..255")
        try:
            self._img, self._sig = sign_mod.announcement(bytes(image), boot)
        except sign_mod.SignError as e:
            raise ReflashError(f"the image: {e}") from None
        t = trailer_mod.parse(self._img, boot)
        self.version = t.version
        self._buf = ffi.new("uint64_t[]", (lib.tp_rw_gw_sizeof() + 7) // 8)
        self._g = ffi.cast("tp_rw_gw *", self._buf)
        self._img_c = ffi.from_buffer(self._img)
        self._sig_c = ffi.from_buffer(self._sig)
        if lib.tp_rw_gw_init(self._g, self._img_c, len(self._img), t.version, _kind(t, boot), self._sig_c,
                             session, swarm, int(loss * 1000 + 0.5)) < 0:
            raise ReflashError("the gateway refused the image (more pages than a session carries)")
        self._out = ffi.new("uint8_t[]", _MSG_MAX)
        self.status = "running"

    def batch(self) -> list:
        """The next batch of radio messages (CONFIRM, ANNOUNCE, DATA, ending with POLL)."""
        msgs = []
        while True:
            n = lib.tp_rw_gw_next(self._g, self._out, _MSG_MAX)
            if n == 0:
                return msgs
            msgs.append(bytes(ffi.buffer(self._out, n)))

    def report(self, msg: bytes) -> None:
        """A REPORT heard in the window (anything else is counted and dropped)."""
        lib.tp_rw_gw_report(self._g, msg, len(msg))

    def end_window(self) -> str:
        self.status = _STATUS.get(lib.tp_rw_gw_end_window(self._g), "gave up")
        return self.status

    @property
    def confirmed(self) -> list:
        """The robot ids confirmed VERIFIED of this session, in order."""
        n, count = ffi.new("uint32_t *"), ffi.new("uint32_t *")
        bits = bytes(ffi.buffer(lib.tp_rw_gw_confirmed(self._g, n, count), n[0]))
        return [8 * i + b for i, byte in enumerate(bits) if byte for b in range(8) if byte >> b & 1]

    @property
    def confirmed_count(self) -> int:
        n, count = ffi.new("uint32_t *"), ffi.new("uint32_t *")
        lib.tp_rw_gw_confirmed(self._g, n, count)
        return int(count[0])


__all__ = ["Gateway"]
