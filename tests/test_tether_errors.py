"""tp_tether_decode says why it refused a record (a tp_tether_err, in words
through tp_tether_strerror), for each kind of damage."""
from tripatrol._core import ffi, lib


def _decode(raw: bytes) -> int:
    m = ffi.new("tp_tether_msg *")
    return lib.tp_tether_decode(raw, len(raw), m)


def _side(nbr: int) -> bytes:
    m = ffi.new("tp_tether_msg *")
    m.type = lib.TP_TETHER_SIDE
    m.u.side.nbr = nbr
    buf = ffi.new("uint8_t[]", 64)
    n = lib.tp_tether_encode(m, buf, 64)
    assert n == lib.TP_TETHER_SIDE_LEN
    return bytes(ffi.buffer(buf, n))


def _words(rc: int) -> str:
    return ffi.string(lib.tp_tether_strerror(rc)).decode()


def test_a_good_record_decodes():
    assert _decode(_side(7)) == lib.TP_TETHER_OK == 0


def test_each_damage_has_its_code():
    good = _side(7)
    assert _decode(b"") == lib.TP_TETHER_ELENGTH
    assert _decode(good[:-1]) == lib.TP_TETHER_ELENGTH
    assert _decode(good + b"\x00") == lib.TP_TETHER_ELENGTH
    assert _decode(bytes([0xEE]) + good[1:]) == lib.TP_TETHER_EUNKNOWN
    # a side with no neighbour is out of range (TP_ROBOT_NONE)
    none = bytes([good[0]]) + lib.TP_ROBOT_NONE.to_bytes(2, "big")
    assert _decode(none) == lib.TP_TETHER_ERANGE


def test_the_codes_are_negative_and_named_apart():
    codes = [lib.TP_TETHER_EUNKNOWN, lib.TP_TETHER_ELENGTH, lib.TP_TETHER_ERANGE]
    assert all(c < 0 for c in codes) and len(set(codes)) == 3
    words = {_words(c) for c in codes}
    assert len(words) == 3 and _words(lib.TP_TETHER_OK) == "ok"
    assert lib.tp_tether_strerror(-99) == ffi.NULL  # a code it does not know
