"""Images only the lab can sign (protocol/boot.json "signature"): the
Python signer (tripatrol.image.sign) checked against an independent HMAC
and against the loader's own C check (`tpboot-host --check --key`); the
CLI (`image keygen`, `image sign`, `image info --key`, `flash --key`) with
its one-line errors; and end to end over `tpboot-host --listen --key`: a
signed image flashes by XMODEM and by the Stellaris protocol and runs, an
unsigned one, one signed with another key and an older version are
refused, and the image before keeps running."""
from __future__ import annotations

import hashlib
import hmac
import json
import os
import re
import stat
import struct
import subprocess
import sys

import pytest

from helpers.clirun import cli, one_line_error

from helpers.build_needs import firmware_images, make, needs_toolchain

from test_image import QEMU, image_bytes
from helpers import tpboot_wire as tw
from tripatrol.errors import EXIT_RUN_FAILURE
from tripatrol.image import sign, trailer
from tripatrol.protocol import boot

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
HOST = os.path.join(ROOT, "build", "boot", "tpboot-host-asan")
B = boot.get()
SIG = sign.layout(B)
KEY = bytes(range(0x40, 0x60))           # 32 bytes
OTHER = bytes(range(0x80, 0x90))         # 16 bytes, another key


@pytest.fixture(scope="module")
def host():
    make("tpboot-host")
    return HOST


def keyfile(tmp_path, key: bytes, name: str = "lab.key") -> str:
    p = tmp_path / name
    p.write_bytes((key.hex() + "\n").encode())
    return str(p)


def signed_image(version: int = 1, size: int = 3000, key: bytes = KEY) -> bytes:
    return sign.sign(image_bytes(QEMU, size=size), key, QEMU, QEMU.run.base, version)


def fix_trailer_crc(data: bytearray, t) -> None:
    crc = B.trailer.field("trailer_crc")
    crc.put(data, 0, t.offset)
    import zlib
    crc.put(data, zlib.crc32(bytes(data[t.offset:t.offset + crc.offset])), t.offset)


# ---- the signer ---------------------------------------------------------------------------------

def test_the_block_is_an_independent_hmac_of_image_and_trailer():
    s = signed_image(7)
    t = trailer.parse(s)
    assert t.ok and t.version == 7 and t.flags & SIG.flag_signed and t.signed()
    at = t.offset + t.size
    assert len(s) == at + SIG.size == t.end()
    magic, kid = struct.unpack_from("<II", s, at)
    assert s[at:at + 4] == b"TPSG" and magic == SIG.magic
    assert kid == int.from_bytes(hashlib.sha256(KEY).digest()[:4], "little")
    assert s[at + 8:at + 40] == hmac.new(KEY, s[:at], hashlib.sha256).digest()
    assert sign.verify(s, KEY) == (True, "")
    # deterministic, and signing a signed image again with the key changes nothing
    assert sign.sign(s, KEY) == s == signed_image(7)
    # another key replaces the block; a version given is written (and signed)
    s2 = sign.sign(s, OTHER)
    assert s2[:at] == s[:at] and sign.verify(s2, OTHER)[0] and not sign.verify(s2, KEY)[0]
    s3 = sign.sign(s, KEY, version=8)
    assert trailer.parse(s3).version == 8 and sign.verify(s3, KEY)[0]


def test_sealing_keeps_a_signature_and_will_not_break_it():
    s = signed_image(3)
    assert trailer.seal(s + b"\x1a" * 50, QEMU, QEMU.run.base) == s  # XMODEM padding dropped
    with pytest.raises(trailer.SealError, match="signed"):
        trailer.seal(s, QEMU, QEMU.run.base, 4)


def test_verify_names_each_problem():
    s = signed_image(2)
    t = trailer.parse(s)
    assert "not signed" in sign.verify(trailer.seal(image_bytes(QEMU), QEMU, QEMU.run.base), KEY)[1]
    assert "key id" in sign.verify(s, OTHER)[1]
    assert "cut short" in sign.verify(s[:-10], KEY)[1]
    bad = bytearray(s)
    bad[-1] ^= 1
    assert "does not verify" in sign.verify(bytes(bad), KEY)[1]
    bad = bytearray(s)
    bad[t.offset + t.size] ^= 1
    assert "magic" in sign.verify(bytes(bad), KEY)[1]


#: (content, words of the refusal): every way a key file can be wrong
BAD_KEY_FILES = [
    (b"", "empty"), (b"\n", "an empty line"),
    (b"ab" * 15 + b"\n", "15 bytes"), (b"ab" * 65 + b"\n", "65 bytes"), (b"abc" * 11 + b"\n", "odd"),
    (KEY.hex().encode()[:-1] + b"g\n", "'g' at byte 63"),          # one typo
    (KEY.hex().encode() + b"\r\n", "a carriage return at byte 64"),
    (b" " + KEY.hex().encode() + b"\n", "a space at byte 0"),
    (KEY.hex().encode() + b"\n\n", "a second line at byte 64"),
    (KEY.hex().encode() + b"\n" + KEY.hex().encode() + b"\n", "a second line"),
    (KEY[:20] + bytes(12), "not a hex digit"),                        # 32 raw bytes: no longer a key
    (bytes(range(0x80, 0xA0)), "byte 0x80 at byte 0"),
    (b"0" * 5000, "more than a key file's"),
]


def test_key_files_have_one_format(tmp_path):
    assert sign.read_key(keyfile(tmp_path, KEY)) == KEY
    (tmp_path / "nonl").write_bytes(KEY.hex().upper().encode())    # upper case, no final newline
    assert sign.read_key(str(tmp_path / "nonl")) == KEY
    assert sign.read_key(keyfile(tmp_path, bytes(16), "k16")) == bytes(16)   # the smallest and largest
    assert sign.read_key(keyfile(tmp_path, bytes(range(64)), "k64")) == bytes(range(64))
    for i, (content, words) in enumerate(BAD_KEY_FILES):
        (tmp_path / f"bad{i}").write_bytes(content)
        with pytest.raises(sign.KeyFileError, match=re.escape(words)) as e:
            sign.read_key(str(tmp_path / f"bad{i}"))
        assert str(e.value).count("\n") == 0 and "one line of hexadecimal digits" in str(e.value)
    with pytest.raises(sign.KeyFileError, match="no such key file"):
        sign.read_key(str(tmp_path / "missing"))
    with pytest.raises(sign.KeyFileError, match="is a directory"):
        sign.read_key(str(tmp_path))


def test_a_typo_is_never_another_key(tmp_path):
    """Every one-character change of a good key file is refused or reads as
    a key of another id, said so by its key id (never silently the same
    length of other raw bytes)."""
    good = (KEY.hex() + "\n").encode()
    for at in range(len(good)):
        for c in b"g 0\n\r\x00":
            bad = good[:at] + bytes([c]) + good[at + 1:]
            if bad == good:
                continue
            try:
                key = sign.parse_key(bad, "k")
            except sign.KeyFileError:
                continue
            assert c in b"0" and len(key) == len(KEY) and key != KEY, (at, c)


# ---- the C check agrees -------------------------------------------------------------------------

def check(host, tmp_path, data: bytes, *args, key=None, mp="qemu"):
    """tpboot-host --check's (status, verdict) for `data`; key: on its
    standard input (--key-stdin)."""
    p = tmp_path / "img.bin"
    p.write_bytes(data)
    more = ["--key-stdin"] if key is not None else []
    r = subprocess.run([host, "--check", str(p), "--map", mp, *more, *args], capture_output=True,
                       input=key or b"", timeout=20)
    return r.returncode, r.stdout.decode().strip()


def tamperings(s: bytes) -> dict:
    """What a forger can do without the key, each with the CRC-32s made to
    match where it changed them: the loader must see it by the MAC."""
    import zlib
    t = trailer.parse(s)
    out = {}
    b = bytearray(s)
    b[1000] ^= 0x10
    B.trailer.field("image_crc").put(b, zlib.crc32(bytes(b[:t.offset])), t.offset)
    fix_trailer_crc(b, t)
    out["an image byte"] = bytes(b)
    b = bytearray(s)
    B.trailer.field("version").put(b, 99, t.offset)
    fix_trailer_crc(b, t)
    out["the version"] = bytes(b)
    b = bytearray(s)
    b[t.offset + t.size + 4] ^= 1
    out["the key id"] = bytes(b)
    b = bytearray(s)
    b[-5] ^= 0x80
    out["the MAC"] = bytes(b)
    out["the block cut"] = s[:-12]
    out["the block gone"] = s[:t.offset + t.size]
    out["another key"] = sign.sign(s, OTHER)
    kid = struct.unpack_from("<I", s, t.offset + t.size + 4)[0]
    b = bytearray(sign.sign(s, OTHER))
    struct.pack_into("<I", b, t.offset + t.size + 4, kid)
    out["another key, this key's id"] = bytes(b)
    return out


def test_the_loader_checks_what_python_signed(host, tmp_path):
    s = signed_image(4)
    assert check(host, tmp_path, s, key=KEY) == (0, "ok")
    assert check(host, tmp_path, s) == (0, "ok")  # no key: the block is ignored
    assert check(host, tmp_path, s, key=OTHER) == (1, "bad signature")
    unsigned = trailer.seal(image_bytes(QEMU, size=3000), QEMU, QEMU.run.base, 4)
    assert check(host, tmp_path, unsigned, key=KEY) == (1, "unsigned")
    assert check(host, tmp_path, unsigned) == (0, "ok")
    for what, data in tamperings(s).items():
        assert sign.verify(data, KEY)[0] is False, what
        assert check(host, tmp_path, data, key=KEY) == (1, "bad signature"), what
    # a flipped image byte left as it is: the CRC-32 sees it first
    b = bytearray(s)
    b[1000] ^= 0x10
    assert check(host, tmp_path, bytes(b), key=KEY) == (1, "bad crc")


def test_the_host_programs_take_the_key_on_stdin_only(host, tmp_path, swarm_host_exe):
    """tpboot-host and swarm-host read no key file and take no key on their
    command line: the key's raw bytes come on standard input, checked for
    its length; the old options are refused, saying so."""
    s = signed_image(1, key=bytes(range(64)))
    assert check(host, tmp_path, s, key=bytes(range(64))) == (0, "ok")
    assert check(host, tmp_path, s, key=bytes(range(16)))[0] == 1
    for bad in (b"", bytes(15), bytes(65)):
        r = subprocess.run([host, "--check", str(tmp_path / "img.bin"), "--key-stdin"], input=bad,
                           capture_output=True, timeout=20)
        assert r.returncode == 2 and b"16..64" in r.stderr and r.stderr.count(b"\n") == 1
    r = subprocess.run([host, "--check", str(tmp_path / "img.bin"), "--key", keyfile(tmp_path, KEY)],
                       capture_output=True, text=True, timeout=20)
    assert r.returncode == 2 and "--key-stdin" in r.stderr
    r = subprocess.run([swarm_host_exe, "--image", str(tmp_path / "img.bin"), "--key-hex", KEY.hex(),
                        "--robots", "2", "--listen", "0"], capture_output=True, text=True, timeout=20)
    assert r.returncode == 2 and "--key-stdin" in r.stderr
    for bad in (b"", bytes(15), bytes(65)):
        r = subprocess.run([swarm_host_exe, "--image", str(tmp_path / "img.bin"), "--key-stdin",
                            "--robots", "2", "--listen", "0"], input=bad, capture_output=True, timeout=20)
        assert r.returncode == 2 and b"16..64" in r.stderr


@pytest.fixture(scope="module")
def swarm_host_exe():
    make("swarm-host")
    from helpers import keyed_hosts
    return keyed_hosts.SWARM_HOST


def test_tools_gen_key_c_reads_the_same_keys(tmp_path):
    out = tmp_path / "key.c"
    r = subprocess.run([sys.executable, os.path.join(ROOT, "tools", "gen_key_c.py"), str(out),
                        keyfile(tmp_path, KEY)], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    assert f"key id {sign.key_id_text(sign.key_id(KEY))}" in r.stdout
    text = out.read_text()
    assert "0x40, 0x41" in text and "key_len 32" in text  # the block's bytes: tests/test_keyblock.py
    assert stat.S_IMODE(os.stat(out).st_mode) == 0o600
    # every file the host refuses, refused the same way (one reader: keyfile.py)
    for i, (content, words) in enumerate(BAD_KEY_FILES):
        (tmp_path / f"bad{i}").write_bytes(content)
        r = subprocess.run([sys.executable, os.path.join(ROOT, "tools", "gen_key_c.py"),
                            str(tmp_path / f"b{i}.c"), str(tmp_path / f"bad{i}")], capture_output=True, text=True)
        assert r.returncode == 2 and words in r.stderr and not (tmp_path / f"b{i}.c").exists(), content
    r = subprocess.run([sys.executable, os.path.join(ROOT, "tools", "gen_key_c.py"), str(tmp_path / "n.c")],
                       capture_output=True, text=True)
    assert r.returncode == 0 and "no key" in r.stdout and "key_len 0" in (tmp_path / "n.c").read_text()
    (tmp_path / "bad").write_bytes(bytes(3))
    r = subprocess.run([sys.executable, os.path.join(ROOT, "tools", "gen_key_c.py"), str(tmp_path / "b.c"),
                        str(tmp_path / "bad")], capture_output=True, text=True)
    assert r.returncode == 2 and r.stderr.count("\n") == 1 and not (tmp_path / "b.c").exists()


# ---- the CLI ------------------------------------------------------------------------------------

def test_keygen(tmp_path):
    p = str(tmp_path / "lab.key")
    r = cli("image", "keygen", "-o", p)
    assert r.returncode == 0, r.stderr
    key = sign.read_key(p)
    assert len(key) == sign.KEYGEN_BYTES
    assert open(p).read() == key.hex() + "\n"
    assert stat.S_IMODE(os.stat(p).st_mode) == 0o600
    assert f"key id {sign.key_id_text(sign.key_id(key))}" in r.stdout
    one_line_error(cli("image", "keygen", "-o", p), "exists", "--force")
    assert sign.read_key(p) == key
    os.chmod(p, 0o644)
    assert cli("image", "keygen", "-o", p, "--force").returncode == 0
    assert sign.read_key(p) != key and stat.S_IMODE(os.stat(p).st_mode) == 0o600
    one_line_error(cli("image", "keygen", "-o", str(tmp_path / "no" / "dir" / "k")), "cannot write")


def test_keygen_never_follows_a_link(tmp_path):
    """-o LINK --force replaces the link itself; the file it pointed at is
    left as it was.  Without --force even a dangling link is an existing
    file.  No temporary file is left behind."""
    target = tmp_path / "precious"
    target.write_text("keep me\n")
    link = tmp_path / "lab.key"
    link.symlink_to(target)
    one_line_error(cli("image", "keygen", "-o", str(link)), "exists", "--force")
    r = cli("image", "keygen", "-o", str(link), "--force")
    assert r.returncode == 0, r.stderr
    assert target.read_text() == "keep me\n"
    assert not link.is_symlink() and stat.S_IMODE(os.stat(link).st_mode) == 0o600
    assert len(sign.read_key(str(link))) == sign.KEYGEN_BYTES
    dangling = tmp_path / "d.key"
    dangling.symlink_to(tmp_path / "nowhere")
    one_line_error(cli("image", "keygen", "-o", str(dangling)), "exists")
    assert not (tmp_path / "nowhere").exists()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["d.key", "lab.key", "precious"]


def test_sign_and_info(tmp_path):
    k = keyfile(tmp_path, KEY)
    src = tmp_path / "q.bin"
    src.write_bytes(image_bytes(QEMU, size=3000))
    out = tmp_path / "s.bin"
    r = cli("image", "sign", str(src), "--key", k, "-o", str(out), "--version", "5")
    assert r.returncode == 0, r.stderr
    kid = sign.key_id_text(sign.key_id(KEY))
    assert f"signed for tpboot-qemu at 0x{QEMU.run.base:08X}, version 5, key id {kid}" in r.stdout
    assert out.read_bytes() == signed_image(5)
    # .hex output: the same bytes at the run base
    r = cli("image", "sign", str(src), "--key", k, "-o", str(tmp_path / "s.hex"), "--version", "5")
    assert r.returncode == 0, r.stderr
    from intelhex import IntelHex
    ih = IntelHex(str(tmp_path / "s.hex"))
    assert ih.minaddr() == QEMU.run.base and ih.tobinstr() == signed_image(5)
    r = cli("image", "info", str(out))
    assert r.returncode == 0, r.stderr
    assert f"yes, key id {kid}" in r.stdout
    r = cli("image", "info", str(out), "--key", k, "--json")
    d = json.loads(r.stdout)
    assert r.returncode == 0 and d["signature"]["signed"] and d["signature"]["verified"] is True
    assert d["signature"]["key_id"] == kid and d["flashed_size"] == len(signed_image(5))
    one_line_error(cli("image", "info", str(out), "--key", keyfile(tmp_path, OTHER, "o.key")),
                   "refuses it", "key id")
    one_line_error(cli("image", "info", str(src), "--key", k), "not sealed")
    r = cli("image", "info", str(src))
    assert r.returncode == 0 and "signed" in r.stdout


def test_sign_errors_are_one_line(tmp_path):
    k = keyfile(tmp_path, KEY)
    src = tmp_path / "q.bin"
    src.write_bytes(image_bytes(QEMU, size=3000))
    o = str(tmp_path / "o.bin")
    one_line_error(cli("image", "sign", str(src), "--key", str(tmp_path / "nope"), "-o", o), "no such key file")
    (tmp_path / "bad.key").write_bytes(b"xyz")
    one_line_error(cli("image", "sign", str(src), "--key", str(tmp_path / "bad.key"), "-o", o), "not a hex digit")
    one_line_error(cli("image", "sign", str(src), "--key", k, "-o", o, "--target", "rone"))
    one_line_error(cli("image", "sign", str(tmp_path / "missing.bin"), "--key", k, "-o", o), "no such file")
    one_line_error(cli("image", "sign", str(src), "--key", k, "-o", str(tmp_path / "x" / "y.bin")),
                   "cannot write")
    # an image that fits sealed but not with its signature block
    room = QEMU.image_max - B.trailer.size
    big = tmp_path / "big.bin"
    big.write_bytes(image_bytes(QEMU, size=room))
    assert cli("image", "seal", str(big), "-o", str(tmp_path / "bs.bin")).returncode == 0
    one_line_error(cli("image", "sign", str(big), "--key", k, "-o", o), "more than")


def test_flash_key_errors_are_one_line(tmp_path):
    k = keyfile(tmp_path, KEY)
    s = tmp_path / "other.bin"
    s.write_bytes(signed_image(1, key=OTHER))
    port = "socket://127.0.0.1:9"
    one_line_error(cli("flash", str(s), "--port", port, "--key", k), "not for --key", "key id")
    one_line_error(cli("flash", str(s), "--port", port, "--key", str(tmp_path / "nope")), "no such key file")
    tampered = bytearray(signed_image(1))
    tampered[-1] ^= 1
    (tmp_path / "t.bin").write_bytes(bytes(tampered))
    one_line_error(cli("flash", str(tmp_path / "t.bin"), "--port", port, "--key", k), "does not verify")
    rone = tmp_path / "r.bin"
    from test_image import RONE
    rone.write_bytes(image_bytes(RONE, size=3000))
    one_line_error(cli("flash", str(rone), "--port", port, "--target", "rone", "--key", k),
                   "checks no signature")
    one_line_error(cli("flash", str(tmp_path / "t.bin"), "--port", port, "--image-version", "9"))


# ---- end to end over the loader's serial port ---------------------------------------------------

def flash(ld: tw.Loader, path: str, *args: str):
    return cli("flash", path, "--port", f"socket://127.0.0.1:{ld.port}", "--timeout", "5", "--json", *args)


def test_end_to_end_only_signed_newer_images_run(host, tmp_path):
    k = keyfile(tmp_path, KEY)
    fl = str(tmp_path / "flash.bin")
    unsigned = tmp_path / "u.bin"
    unsigned.write_bytes(image_bytes(QEMU, size=3000))
    ld = tw.Loader(host, fl, "--map", "qemu", "--wait-ms", "0", key=KEY)
    try:
        assert ld.expect(lambda line: line.startswith("key id ")) == \
            f"key id {sign.key_id(KEY):08x}"
        ld.expect(lambda line: line == "wait")
        # an unsigned image: XMODEM's EOT is answered CAN, exit 6 (the
        # transfer failed: a failure while running); nothing runs
        r = flash(ld, str(unsigned))
        one_line_error(r, "refused", status=EXIT_RUN_FAILURE)
        ld.expect(lambda line: line.startswith("failed xmodem") and "verdict=unsigned" in line)
        # signed on the fly (XMODEM): it runs
        r = flash(ld, str(unsigned), "--key", k, "--image-version", "3")
        assert r.returncode == 0, r.stderr
        res = json.loads(r.stdout)
        assert res["signed"] and res["signed_now"] and res["key_id"] == sign.key_id_text(sign.key_id(KEY))
        v3 = ld.expect(lambda line: line.startswith("run "))
        assert v3.startswith("run version=3 ")
        # a signed image by the Stellaris protocol, version 4: it runs
        s4 = tmp_path / "s4.bin"
        s4.write_bytes(signed_image(4, size=5000))
        r = flash(ld, str(s4), "--protocol", "stellaris", "--data-size", "252")
        assert r.returncode == 0, r.stderr
        assert json.loads(r.stdout)["signed_now"] is False
        v4 = ld.expect(lambda line: line.startswith("run "))
        assert v4.startswith("run version=4 ")
        # refused, each way, and version 4 keeps running
        other = tmp_path / "other.bin"
        other.write_bytes(signed_image(9, key=OTHER))
        old = tmp_path / "old.bin"
        old.write_bytes(signed_image(2))
        for path, verdict in ((other, "bad signature"), (old, "old version"), (unsigned, "unsigned")):
            r = flash(ld, str(path))
            one_line_error(r, "refused", "lab's key", status=EXIT_RUN_FAILURE)
            ld.expect(lambda line: line.startswith("failed xmodem") and f"verdict={verdict}" in line)
            r = flash(ld, str(path), "--protocol", "stellaris", "--data-size", "252")
            one_line_error(r, "FLASH_FAIL", "lab's key", status=EXIT_RUN_FAILURE)
            ld.expect(lambda line: line.startswith("failed stellaris") and f"verdict={verdict}" in line)
        # the same version again is allowed (a re-flash)
        r = flash(ld, str(s4))
        assert r.returncode == 0, r.stderr
        assert ld.expect(lambda line: line.startswith("run ")) == v4
    finally:
        ld.close()
    assert not [line for line in ld.lines if line.startswith("run ")
                and not (line.startswith("run version=3 ") or line.startswith("run version=4 "))]
    # after a reset the loader runs version 4, the last good one
    ld = tw.Loader(host, fl, "--map", "qemu", "--wait-ms", "0", "--once", key=KEY)
    try:
        assert ld.expect(lambda line: line.startswith("run ") or line == "wait") == v4
    finally:
        ld.close()
    # the same flash under a loader with another key: nothing runs
    ld = tw.Loader(host, fl, "--map", "qemu", "--wait-ms", "0", "--once", key=OTHER)
    try:
        assert ld.expect(lambda line: line.startswith("run ") or line == "wait") == "wait"
    finally:
        ld.close()


@needs_toolchain("the real robot images")
def test_real_images_signed_pass_the_c_check(host, tmp_path):
    """The robot's images linked for the tpboot maps, signed here, verify in C under the key."""
    firmware_images()
    from tripatrol.image import load
    for board, mp in (("lm3s8962-tpboot", "lm3s8962"), ("lm3s8962-qemu-tpboot", "qemu")):
        path = os.path.join(ROOT, "build", "firmware", board, "tripatrol.bin")
        fmap = B.map("tpboot-lm3s8962" if mp == "lm3s8962" else "tpboot-qemu")
        # a .bin has no address: an image this large has its reset vector
        # inside both maps' readings, so the map is given
        img = load.load(path, target=fmap.name)
        real = sign.sign(img.data, KEY, fmap, img.base, 12)
        assert check(host, tmp_path, real, key=KEY, mp=mp) == (0, "ok"), board
        assert check(host, tmp_path, real, key=OTHER, mp=mp) == (1, "bad signature"), board
