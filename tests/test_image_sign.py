"""Images only the lab can sign, with no secret on any robot (protocol/
boot.json "signature"): the Python signer (tripatrol.image.sign) checked
against `cryptography` directly (a plain Ed25519 call with the public key
verifies `signed_range`, and the reflash block's signature verifies over
a statement recomputed here from the page chain) and against the
loader's own C check (`tpboot-host --check --pubkeys-stdin`); key files
(PEM, one reader, an old HMAC key refused by name); the CLI (`image
keygen`, `image sign`, `image info --pubkey`, `image keylist`, `flash
--key/--pubkey`) with its one-line errors; and end to end over
`tpboot-host --listen --pubkeys-stdin`: a signed image flashes by XMODEM
and by the Stellaris protocol and runs, an unsigned one, one signed with
another key and an older version are refused; a signed key update
replaces the list (kept in the key pages over a restart), after which the
revoked key's images are refused and the new key's run."""
from __future__ import annotations

import base64
import hashlib
import json
import math
import os
import re
import stat
import struct
import subprocess
import sys
import zlib

import pytest
from cryptography.exceptions import InvalidSignature
from cryptography.hazmat.primitives.serialization import load_pem_private_key, load_pem_public_key

from helpers import tpboot_wire as tw
from helpers.build_needs import firmware_images, make, needs_toolchain
from helpers.clirun import cli, one_line_error
from test_image import LM3S, QEMU, image_bytes
from tripatrol.errors import EXIT_RUN_FAILURE
from tripatrol.image import keyfile as kf, sign, trailer
from tripatrol.protocol import boot

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
HOST = os.path.join(ROOT, "build", "boot", "tpboot-host-asan")
B = boot.get()
SIG = sign.layout(B)
SEED = bytes(range(0x40, 0x60))          # the lab's private key (a test's: anyone may read it)
OTHER = bytes(range(0x80, 0xA0))         # another lab's
PUB = sign.public_of(SEED)
OTHER_PUB = sign.public_of(OTHER)
L = 2 ** 252 + 27742317777372353535851937790883648493


def boot_doc() -> dict:
    with open(os.path.join(ROOT, "protocol", "boot.json"), encoding="utf-8") as f:
        return json.load(f)


@pytest.fixture(scope="module")
def host():
    make("tpboot-host")
    return HOST


def keyfiles(tmp_path, seed: bytes = SEED, name: str = "lab.key") -> tuple:
    """(private key file, public key file) of seed, as keygen writes them."""
    p = tmp_path / name
    p.write_bytes(kf.private_text(seed))
    q = tmp_path / (name + ".pub")
    q.write_bytes(kf.public_text(sign.public_of(seed)))
    return str(p), str(q)


def signed_image(version: int = 1, size: int = 3000, seed: bytes = SEED, fmap=QEMU) -> bytes:
    return sign.sign(image_bytes(fmap, size=size), seed, fmap, fmap.run.base, version)


def fix_trailer_crc(data: bytearray, t) -> None:
    crc = B.trailer.field("trailer_crc")
    crc.put(data, zlib.crc32(bytes(data[t.offset:t.offset + crc.offset])), t.offset)


def verifies(pub: bytes, sig: bytes, msg: bytes) -> bool:
    from cryptography.hazmat.primitives.asymmetric.ed25519 import Ed25519PublicKey
    try:
        Ed25519PublicKey.from_public_bytes(pub).verify(sig, msg)
        return True
    except InvalidSignature:
        return False


def statement_here(sent: bytes, t) -> bytes:
    """The re-flash statement recomputed from boot.json's words alone (a
    second reading of the page chain, apart from the C one): pages of k x
    payload bytes, the image's k x payload - hash_len then the next page's
    hash, the last page only its bytes' packets (0xFF after them); page 0's
    hash in the ANNOUNCE's fields 2..29; 'TPAN' and the map code first."""
    rf = boot_doc()["reflash"]
    k, pl, hl = rf["k"], rf["payload"], rf["hash_len"]
    per = k * pl - hl
    pages = math.ceil(len(sent) / per)
    nxt = b""
    for p in reversed(range(pages)):
        chunk = sent[p * per:(p + 1) * per]
        if p + 1 < pages:
            page = chunk + nxt
        else:
            page = chunk + b"\xff" * (-len(chunk) % pl)
        nxt = hashlib.sha256(page).digest()[:hl]
    kind = rf["kinds"]["keys" if t.flags & SIG.flag_keys else "image"]
    fields = struct.pack("<IIBBBB", t.version, len(sent), k, pl, kind, 0) + nxt
    return struct.pack("<II", int(rf["statement_magic"], 16), t.target) + fields


# ---- the signer ---------------------------------------------------------------------------------

def test_the_block_is_ed25519_of_image_and_trailer():
    s = signed_image(7)
    t = trailer.parse(s)
    assert t.ok and t.version == 7 and t.flags & SIG.flag_signed and t.signed()
    at = t.offset + t.size
    assert t.end() == at + SIG.size and len(s) == t.end() + B.reflash_block.size
    assert s[at:at + 4] == b"TPSG" and struct.unpack_from("<I", s, at)[0] == SIG.magic
    assert s[at + 4:at + 12] == hashlib.sha256(PUB).digest()[:8] == sign.key_id(PUB)
    # a plain Ed25519 check of bytes [0, image_len + 72) with the public key
    assert sign.signed_range(t) == (0, at)
    assert verifies(PUB, s[at + 12:at + 76], s[:at])
    assert not verifies(OTHER_PUB, s[at + 12:at + 76], s[:at])
    assert sign.verify(s, [PUB]) == (True, "")
    assert sign.verify(s, [OTHER_PUB, PUB]) == (True, "")
    # deterministic (RFC 8032), and signing a signed image again changes nothing
    assert sign.sign(s, SEED) == s == signed_image(7)
    # another key replaces both signatures; a version given is written (and signed)
    s2 = sign.sign(s, OTHER)
    assert s2[:at] == s[:at] and sign.verify(s2, [OTHER_PUB])[0] and not sign.verify(s2, [PUB])[0]
    s3 = sign.sign(s, SEED, version=8)
    assert trailer.parse(s3).version == 8 and sign.verify(s3, [PUB])[0]


def test_the_reflash_block_signs_the_announcement():
    """The reflash block's signature verifies, with `cryptography`, over
    the statement recomputed here from the page chain: the C chain
    (tp_rw_statement) and this reading agree, small and large images,
    last pages full and short."""
    for size in (200, 1024, 3000, 9000, 20000):
        s = signed_image(5, size=size)
        t = trailer.parse(s)
        r = sign.reflash_block(s)
        assert r is not None and r.ok and s[t.end():t.end() + 4] == b"TPRF"
        sent = s[:t.end()]
        want = statement_here(sent, t)
        assert sign.statement(sent, t) == want, size
        assert verifies(PUB, r.signature, want)
        sent2, sig72 = sign.announcement(s)
        assert sent2 == sent and sig72 == sign.key_id(PUB) + r.signature
    # a key update's statement says its kind
    u = sign.key_update([OTHER_PUB], 3, SEED, LM3S)
    tu = trailer.parse(u)
    assert statement_here(u[:tu.end()], tu)[8 + 10] == boot_doc()["reflash"]["kinds"]["keys"]
    assert sign.statement(u[:tu.end()], tu) == statement_here(u[:tu.end()], tu)


def test_sealing_keeps_a_signature_and_will_not_break_it():
    s = signed_image(3)
    assert trailer.seal(s + b"\x1a" * 50, QEMU, QEMU.run.base) == s  # XMODEM padding dropped
    t = trailer.parse(s)
    assert trailer.seal(s[:t.end()], QEMU, QEMU.run.base) == s[:t.end()]  # no reflash block: none added
    with pytest.raises(trailer.SealError, match="signed"):
        trailer.seal(s, QEMU, QEMU.run.base, 4)


def test_verify_names_each_problem():
    s = signed_image(2)
    t = trailer.parse(s)
    assert "not signed" in sign.verify(trailer.seal(image_bytes(QEMU), QEMU, QEMU.run.base), [PUB])[1]
    assert "key id" in sign.verify(s, [OTHER_PUB])[1]
    assert "cut short" in sign.verify(s[:t.end() - 10], [PUB])[1]
    assert "reflash block is cut short" in sign.verify(s[:-10], [PUB])[1]
    bad = bytearray(s)
    bad[t.end() - 1] ^= 1
    assert "does not verify" in sign.verify(bytes(bad), [PUB])[1]
    bad = bytearray(s)
    bad[-1] ^= 1
    assert "announcement" in sign.verify(bytes(bad), [PUB])[1]
    bad = bytearray(s)
    bad[t.offset + t.size] ^= 1
    assert "magic" in sign.verify(bytes(bad), [PUB])[1]
    assert sign.verify(s[:t.end()], [PUB]) == (True, "")  # signed without a reflash block
    with pytest.raises(sign.SignError, match="no re-flash announcement"):
        sign.announcement(s[:t.end()])


#: (content, words of the refusal): every way a private key file can be wrong
def bad_private_files() -> list:
    good = kf.private_text(SEED)
    b64 = good.split(b"\n")[1]
    return [
        (b"", "empty"), (b"\n", "1 line:"),
        (good.replace(b"\n", b"\r\n"), "a carriage return at byte 27"),
        (good + b"\n", "4 lines"), (b" " + good, "line 1 is not the BEGIN line"),
        (good.replace(b"END PRIVATE", b"END PUBLIC"), "line 3 is not the END line"),
        (good.replace(b64, b64[:-1] + b"?"), "not base64"),
        (good.replace(b64, b64[:-4]), "not an Ed25519 key"),
        (good.replace(b64, base64.b64encode(b"\x30\x2e" + bytes(46))), "not an Ed25519 key"),
        (kf.public_text(PUB), "a public key: signing needs the private key"),
        (good.replace(b"PRIVATE KEY", b"ENCRYPTED PRIVATE KEY"), "an encrypted key"),
        (good.replace(b"PRIVATE KEY", b"RSA PRIVATE KEY"), "line 1 is '-----BEGIN RSA PRIVATE KEY-----'"),
        (bytes(range(0x80, 0xA0)), "byte 0x80 at byte 0"),
        (b"0" * 5000, "more than a key file's"),
        # an old HMAC lab key (one line of hex): refused by name
        (bytes(range(32)).hex().encode() + b"\n", "a lab key of the old kind"),
        (bytes(range(16)).hex().encode(), "a lab key of the old kind"),
    ]


def test_key_files_have_one_format(tmp_path):
    p, q = keyfiles(tmp_path)
    assert sign.read_private(p) == SEED and sign.read_public(q) == PUB
    # exactly what OpenSSL and cryptography read and write
    priv = load_pem_private_key(open(p, "rb").read(), password=None)
    assert sign.public_of(SEED) == priv.public_key().public_bytes_raw()
    assert load_pem_public_key(open(q, "rb").read()).public_bytes_raw() == PUB
    (tmp_path / "nonl").write_bytes(kf.private_text(SEED)[:-1])       # no final newline
    assert sign.read_private(str(tmp_path / "nonl")) == SEED
    for i, (content, words) in enumerate(bad_private_files()):
        (tmp_path / f"bad{i}").write_bytes(content)
        with pytest.raises(sign.KeyFileError, match=re.escape(words)) as e:
            sign.read_private(str(tmp_path / f"bad{i}"))
        assert str(e.value).count("\n") == 0 and str(e.value).startswith(str(tmp_path / f"bad{i}"))
    with pytest.raises(sign.KeyFileError, match="a private key: give its public key"):
        sign.read_public(p)
    with pytest.raises(sign.KeyFileError, match="old kind.*keygen"):
        sign.read_public(str(tmp_path / f"bad{len(bad_private_files()) - 1}"))
    with pytest.raises(sign.KeyFileError, match="no such key file"):
        sign.read_private(str(tmp_path / "missing"))
    with pytest.raises(sign.KeyFileError, match="is a directory"):
        sign.read_private(str(tmp_path))
    # lists of public keys: at most keys_max, none twice
    qs = [keyfiles(tmp_path, bytes([i]) * 32, f"k{i}")[1] for i in range(B.keys_max + 1)]
    assert sign.read_publics(",".join(qs[:B.keys_max])) == [sign.public_of(bytes([i]) * 32)
                                                             for i in range(B.keys_max)]
    with pytest.raises(sign.KeyFileError, match="at most 4"):
        sign.read_publics(",".join(qs))
    with pytest.raises(sign.KeyFileError, match="twice"):
        sign.read_publics(f"{qs[0]},{qs[0]}")


def test_a_typo_is_never_the_same_key(tmp_path):
    """Every one-character change of a good key file is refused, or reads
    as another key (another key id): never silently the same one."""
    good = kf.private_text(SEED)
    for at in range(len(good)):
        for c in b"A/ \n\r\x00-":
            bad = good[:at] + bytes([c]) + good[at + 1:]
            if bad == good:
                continue
            try:
                seed = sign.parse_private(bad, "k")
            except sign.KeyFileError:
                continue
            assert seed != SEED, (at, c)


# ---- the C check agrees -------------------------------------------------------------------------

def check(host, tmp_path, data: bytes, *args, pubs=None, mp="qemu"):
    """tpboot-host --check's (status, verdict) for `data`; pubs: the loader's
    own public keys, on its standard input (--pubkeys-stdin)."""
    p = tmp_path / "img.bin"
    p.write_bytes(data)
    more = ["--pubkeys-stdin"] if pubs is not None else []
    r = subprocess.run([host, "--check", str(p), "--map", mp, *more, *args], capture_output=True,
                       input=b"".join(pubs or []), timeout=20)
    return r.returncode, r.stdout.decode().strip()


def tamperings(s: bytes) -> dict:
    """What a forger can do without the private key, each with the CRC-32s
    made to match where it changed them: the loader must see it by the
    signature."""
    t = trailer.parse(s)
    at = t.offset + t.size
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
    b[at + 4] ^= 1
    out["the key id"] = bytes(b)
    for name, off in (("R", 12 + 5), ("S", 12 + 40)):
        b = bytearray(s)
        b[at + off] ^= 0x04
        out[f"a bit of {name}"] = bytes(b)
    b = bytearray(s)
    sv = int.from_bytes(b[at + 44:at + 76], "little") + L
    b[at + 44:at + 76] = sv.to_bytes(32, "little")
    out["S + L (a non-canonical S)"] = bytes(b)
    out["the block cut"] = s[:t.end() - 12]
    out["the block gone"] = s[:at]
    out["another key"] = sign.sign(s, OTHER)
    b = bytearray(sign.sign(s, OTHER))
    b[at + 4:at + 12] = s[at + 4:at + 12]
    out["another key, this key's id"] = bytes(b)
    return out


def test_the_loader_checks_what_python_signed(host, tmp_path):
    s = signed_image(4)
    assert check(host, tmp_path, s, pubs=[PUB]) == (0, "ok")
    assert check(host, tmp_path, s, pubs=[OTHER_PUB, PUB]) == (0, "ok")
    assert check(host, tmp_path, s) == (0, "ok")  # no key: the block is not checked
    assert check(host, tmp_path, s, pubs=[OTHER_PUB]) == (1, "bad signature")
    unsigned = trailer.seal(image_bytes(QEMU, size=3000), QEMU, QEMU.run.base, 4)
    assert check(host, tmp_path, unsigned, pubs=[PUB]) == (1, "unsigned")
    assert check(host, tmp_path, unsigned) == (0, "ok")
    for what, data in tamperings(s).items():
        assert sign.verify(data, [PUB])[0] is False, what
        assert check(host, tmp_path, data, pubs=[PUB]) == (1, "bad signature"), what
    # a flipped image byte left as it is: the CRC-32 sees it first
    b = bytearray(s)
    b[1000] ^= 0x10
    assert check(host, tmp_path, bytes(b), pubs=[PUB]) == (1, "bad crc")


def test_the_host_programs_take_public_keys_on_stdin(host, tmp_path, swarm_host_exe):
    """tpboot-host and swarm-host read no key file: their loaders' public
    keys come raw on standard input, 1..4 of 32 bytes; the old options
    (a secret key on stdin, in a file, in hex) are refused, saying so."""
    s = signed_image(1)
    assert check(host, tmp_path, s, pubs=[bytes(32), bytes(32), OTHER_PUB, PUB]) == (0, "ok")
    for bad in (b"", bytes(31), bytes(33), bytes(5 * 32)):
        r = subprocess.run([host, "--check", str(tmp_path / "img.bin"), "--pubkeys-stdin"], input=bad,
                           capture_output=True, timeout=20)
        assert r.returncode == 2 and b"1..4 public keys" in r.stderr and r.stderr.count(b"\n") == 1
    for old in (["--key-stdin"], ["--key", "lab.key"]):
        r = subprocess.run([host, "--check", str(tmp_path / "img.bin"), *old], capture_output=True,
                           text=True, timeout=20)
        assert r.returncode == 2 and "--pubkeys-stdin" in r.stderr, old
    for old in (["--key-hex", "00" * 32], ["--key-stdin"]):
        r = subprocess.run([swarm_host_exe, "--image", str(tmp_path / "img.bin"), *old, "--robots", "2",
                            "--listen", "0"], capture_output=True, text=True, timeout=20)
        assert r.returncode == 2 and "--pubkeys-stdin" in r.stderr
    for bad in (b"", bytes(31), bytes(5 * 32)):
        r = subprocess.run([swarm_host_exe, "--image", str(tmp_path / "img.bin"), "--pubkeys-stdin",
                            "--robots", "2", "--listen", "0"], input=bad, capture_output=True, timeout=20)
        assert r.returncode == 2 and b"1..4 public keys" in r.stderr


@pytest.fixture(scope="module")
def swarm_host_exe():
    make("swarm-host")
    from helpers import keyed_hosts
    return keyed_hosts.SWARM_HOST


def gen_key_c(tmp_path, out: str, *files: str):
    return subprocess.run([sys.executable, os.path.join(ROOT, "tools", "gen_key_c.py"),
                           str(tmp_path / out), *([",".join(files)] if files else [])],
                          capture_output=True, text=True)


def test_tools_gen_key_c_reads_the_same_keys(tmp_path):
    p, q = keyfiles(tmp_path)
    _, q2 = keyfiles(tmp_path, OTHER, "other.key")
    r = gen_key_c(tmp_path, "key.c", q, q2)
    assert r.returncode == 0, r.stderr
    assert f"2 public keys (key id {sign.key_id(PUB).hex()}, {sign.key_id(OTHER_PUB).hex()})" in r.stdout
    text = (tmp_path / "key.c").read_text()
    first = ", ".join(f"0x{b:02x}" for b in PUB[:4])  # the block's bytes: tests/test_keyblock.py
    assert first in text and "tpboot_key_block[144]" in text
    # every private key file the host refuses, refused too; and a private key where a public one goes
    for i, (content, _words) in enumerate(bad_private_files()):
        if content == kf.public_text(PUB):
            continue  # (a public key file: the one thing it takes)
        (tmp_path / f"bad{i}").write_bytes(content)
        r = gen_key_c(tmp_path, f"b{i}.c", str(tmp_path / f"bad{i}"))
        assert r.returncode == 2 and r.stderr.count("\n") == 1 and not (tmp_path / f"b{i}.c").exists(), content
    r = gen_key_c(tmp_path, "p.c", p)
    assert r.returncode == 2 and "a private key: give its public key" in r.stderr
    assert not (tmp_path / "p.c").exists()
    r = gen_key_c(tmp_path, "d.c", q, q)
    assert r.returncode == 2 and "twice" in r.stderr
    qs = [keyfiles(tmp_path, bytes([i]) * 32, f"k{i}")[1] for i in range(5)]
    r = gen_key_c(tmp_path, "5.c", *qs)
    assert r.returncode == 2 and "at most 4" in r.stderr
    r = gen_key_c(tmp_path, "n.c")
    assert r.returncode == 0 and "no key" in r.stdout and "count 0" in (tmp_path / "n.c").read_text()


# ---- the CLI ------------------------------------------------------------------------------------

def test_keygen(tmp_path):
    p = str(tmp_path / "lab.key")
    r = cli("image", "keygen", "-o", p)
    assert r.returncode == 0, r.stderr
    seed, pub = sign.read_private(p), sign.read_public(p + ".pub")
    assert sign.public_of(seed) == pub
    assert stat.S_IMODE(os.stat(p).st_mode) == 0o600
    assert stat.S_IMODE(os.stat(p + ".pub").st_mode) == 0o644
    assert f"key id {sign.key_id(pub).hex()}" in r.stdout and "TPBOOT_PUBKEYS=" in r.stdout
    one_line_error(cli("image", "keygen", "-o", p), "exists", "--force")
    assert sign.read_private(p) == seed
    # the public key alone there also stops a new pair (it would no longer match)
    os.unlink(p)
    one_line_error(cli("image", "keygen", "-o", p), "lab.key.pub exists", "--force")
    assert not os.path.exists(p)
    assert cli("image", "keygen", "-o", p, "--force").returncode == 0
    assert sign.read_private(p) != seed and stat.S_IMODE(os.stat(p).st_mode) == 0o600
    assert sign.public_of(sign.read_private(p)) == sign.read_public(p + ".pub")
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
    assert len(sign.read_private(str(link))) == 32
    dangling = tmp_path / "d.key"
    dangling.symlink_to(tmp_path / "nowhere")
    one_line_error(cli("image", "keygen", "-o", str(dangling)), "exists")
    assert not (tmp_path / "nowhere").exists()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["d.key", "lab.key", "lab.key.pub", "precious"]


def test_sign_and_info(tmp_path):
    p, q = keyfiles(tmp_path)
    _, oq = keyfiles(tmp_path, OTHER, "o.key")
    src = tmp_path / "q.bin"
    src.write_bytes(image_bytes(QEMU, size=3000))
    out = tmp_path / "s.bin"
    r = cli("image", "sign", str(src), "--key", p, "-o", str(out), "--version", "5")
    assert r.returncode == 0, r.stderr
    kid = sign.key_id(PUB).hex()
    assert f"signed for tpboot-qemu at 0x{QEMU.run.base:08X}, version 5, ed25519 key id {kid}" in r.stdout
    assert out.read_bytes() == signed_image(5)
    # .hex output: the same bytes at the run base
    r = cli("image", "sign", str(src), "--key", p, "-o", str(tmp_path / "s.hex"), "--version", "5")
    assert r.returncode == 0, r.stderr
    from intelhex import IntelHex
    ih = IntelHex(str(tmp_path / "s.hex"))
    assert ih.minaddr() == QEMU.run.base and ih.tobinstr() == signed_image(5)
    r = cli("image", "info", str(out))
    assert r.returncode == 0, r.stderr
    assert f"yes, ed25519, key id {kid}, over bytes 0.." in r.stdout
    r = cli("image", "info", str(out), "--pubkey", f"{oq},{q}", "--json")
    d = json.loads(r.stdout)
    sg = d["signature"]
    assert r.returncode == 0 and sg["signed"] and sg["verified"] is True
    assert sg["alg"] == "ed25519" and sg["key_id"] == kid and d["flashed_size"] == len(signed_image(5))
    # what anyone needs to check it with any Ed25519 library, without tripatrol
    data = out.read_bytes()
    a, b = sg["signed_range"]
    load_pem_public_key(open(q, "rb").read()).verify(bytes.fromhex(sg["signature"]), data[a:b])
    with pytest.raises(InvalidSignature):
        load_pem_public_key(open(oq, "rb").read()).verify(bytes.fromhex(sg["signature"]), data[a:b])
    assert sg["reflash"]["signature"] == sign.reflash_block(data).signature.hex()
    one_line_error(cli("image", "info", str(out), "--pubkey", oq), "refuses it", "key id")
    one_line_error(cli("image", "info", str(src), "--pubkey", q), "not sealed")
    one_line_error(cli("image", "info", str(out), "--pubkey", p), "a private key: give its public key")
    r = cli("image", "info", str(src))
    assert r.returncode == 0 and "signed" in r.stdout


def test_sign_errors_are_one_line(tmp_path):
    p, q = keyfiles(tmp_path)
    src = tmp_path / "q.bin"
    src.write_bytes(image_bytes(QEMU, size=3000))
    o = str(tmp_path / "o.bin")
    one_line_error(cli("image", "sign", str(src), "--key", str(tmp_path / "nope"), "-o", o), "no such key file")
    (tmp_path / "bad.key").write_bytes(b"xyz")
    one_line_error(cli("image", "sign", str(src), "--key", str(tmp_path / "bad.key"), "-o", o))
    one_line_error(cli("image", "sign", str(src), "--key", q, "-o", o), "a public key: signing needs")
    (tmp_path / "old.key").write_bytes(bytes(range(32)).hex().encode() + b"\n")
    one_line_error(cli("image", "sign", str(src), "--key", str(tmp_path / "old.key"), "-o", o),
                   "a lab key of the old kind", "keygen")
    one_line_error(cli("image", "sign", str(src), "--key", p, "-o", o, "--target", "rone"))
    one_line_error(cli("image", "sign", str(tmp_path / "missing.bin"), "--key", p, "-o", o), "no such file")
    one_line_error(cli("image", "sign", str(src), "--key", p, "-o", str(tmp_path / "x" / "y.bin")),
                   "cannot write")
    # an image that fits sealed but not with its signature block
    room = QEMU.image_max - B.trailer.size
    big = tmp_path / "big.bin"
    big.write_bytes(image_bytes(QEMU, size=room))
    assert cli("image", "seal", str(big), "-o", str(tmp_path / "bs.bin")).returncode == 0
    one_line_error(cli("image", "sign", str(big), "--key", p, "-o", o), "more than")


def test_flash_key_errors_are_one_line(tmp_path):
    p, q = keyfiles(tmp_path)
    _, oq = keyfiles(tmp_path, OTHER, "o.key")
    s = tmp_path / "other.bin"
    s.write_bytes(signed_image(1, seed=OTHER))
    port = "socket://127.0.0.1:9"
    one_line_error(cli("flash", str(s), "--port", port, "--key", p), "not for --key", "key id")
    one_line_error(cli("flash", str(s), "--port", port, "--pubkey", q), "refuses it", "key id")
    one_line_error(cli("flash", str(s), "--port", port, "--key", str(tmp_path / "nope")), "no such key file")
    tampered = bytearray(signed_image(1))
    tampered[trailer.parse(bytes(tampered)).end() - 1] ^= 1
    (tmp_path / "t.bin").write_bytes(bytes(tampered))
    one_line_error(cli("flash", str(tmp_path / "t.bin"), "--port", port, "--key", p), "does not verify")
    rone = tmp_path / "r.bin"
    from test_image import RONE
    rone.write_bytes(image_bytes(RONE, size=3000))
    one_line_error(cli("flash", str(rone), "--port", port, "--target", "rone", "--key", p),
                   "checks no signature")
    one_line_error(cli("flash", str(tmp_path / "t.bin"), "--port", port, "--image-version", "9"))


def test_keylist(tmp_path, host):
    """image keylist writes a key update the loader's C check takes under
    the key that signed it, and info describes it."""
    p, q = keyfiles(tmp_path)
    _, oq = keyfiles(tmp_path, OTHER, "o.key")
    out = tmp_path / "keys.bin"
    r = cli("image", "keylist", f"{q},{oq}", "--key", p, "--seq", "4", "-o", str(out))
    assert r.returncode == 0, r.stderr
    assert "seq 4" in r.stdout and sign.key_id(OTHER_PUB).hex() in r.stdout
    data = out.read_bytes()
    assert data == sign.key_update([PUB, OTHER_PUB], 4, SEED, LM3S)
    t = trailer.parse(data)
    assert t.ok and t.load_addr == 0 and t.version == 4 and sign.is_key_update(t)
    assert check(host, tmp_path, data, pubs=[PUB], mp="lm3s8962") == (0, "ok")
    assert check(host, tmp_path, data, pubs=[OTHER_PUB], mp="lm3s8962") == (1, "bad signature")
    assert check(host, tmp_path, data, mp="lm3s8962") == (1, "bad keys")  # a loader without keys
    r = cli("image", "info", str(out), "--target", "tpboot-lm3s8962", "--pubkey", q, "--json")
    assert r.returncode == 0, r.stderr
    d = json.loads(r.stdout)
    assert d["fits"] and d["key_update"] == {"seq": 4, "count": 2, "key_ids": [sign.key_id(PUB).hex(),
                                                                               sign.key_id(OTHER_PUB).hex()]}
    r = cli("image", "info", str(out))
    assert r.returncode == 0 and "key update" in r.stdout and "seq 4" in r.stdout
    one_line_error(cli("image", "keylist", q, "--key", p, "--seq", "1", "-o", str(out)), "exists")
    one_line_error(cli("image", "keylist", q, "--key", p, "--seq", "1", "--target", "tpboot-qemu",
                       "-o", str(tmp_path / "k2.bin")), "keeps no key pages")
    one_line_error(cli("image", "keylist", q, "--key", q, "--seq", "1", "-o", str(tmp_path / "k3.bin")),
                   "a public key: signing needs")


# ---- end to end over the loader's serial port ---------------------------------------------------

def flash(ld: tw.Loader, path: str, *args: str):
    return cli("flash", path, "--port", f"socket://127.0.0.1:{ld.port}", "--timeout", "5", "--json", *args)


def test_end_to_end_only_signed_newer_images_run(host, tmp_path):
    p, q = keyfiles(tmp_path)
    fl = str(tmp_path / "flash.bin")
    unsigned = tmp_path / "u.bin"
    unsigned.write_bytes(image_bytes(QEMU, size=3000))
    ld = tw.Loader(host, fl, "--map", "qemu", "--wait-ms", "0", pubkeys=[PUB])
    try:
        assert ld.expect(lambda line: line.startswith("keys ")) == f"keys seq=0 {sign.key_id(PUB).hex()}"
        ld.expect(lambda line: line == "wait")
        # an unsigned image: XMODEM's EOT is answered CAN, exit 6 (the
        # transfer failed: a failure while running); nothing runs
        r = flash(ld, str(unsigned))
        one_line_error(r, "refused", status=EXIT_RUN_FAILURE)
        ld.expect(lambda line: line.startswith("failed xmodem") and "verdict=unsigned" in line)
        # signed on the fly (XMODEM), checked against the loader's key first: it runs
        r = flash(ld, str(unsigned), "--key", p, "--pubkey", q, "--image-version", "3")
        assert r.returncode == 0, r.stderr
        res = json.loads(r.stdout)
        assert res["signed"] and res["signed_now"] and res["key_id"] == sign.key_id(PUB).hex()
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
        other.write_bytes(signed_image(9, seed=OTHER))
        old = tmp_path / "old.bin"
        old.write_bytes(signed_image(2))
        for path, verdict in ((other, "bad signature"), (old, "old version"), (unsigned, "unsigned")):
            r = flash(ld, str(path))
            one_line_error(r, "refused", "public keys", status=EXIT_RUN_FAILURE)
            ld.expect(lambda line, v=verdict: line.startswith("failed xmodem") and f"verdict={v}" in line)
            r = flash(ld, str(path), "--protocol", "stellaris", "--data-size", "252")
            one_line_error(r, "FLASH_FAIL", "public keys", status=EXIT_RUN_FAILURE)
            ld.expect(lambda line, v=verdict: line.startswith("failed stellaris") and f"verdict={v}" in line)
        # the same version again is allowed (a re-flash)
        r = flash(ld, str(s4))
        assert r.returncode == 0, r.stderr
        assert ld.expect(lambda line: line.startswith("run ")) == v4
    finally:
        ld.close()
    assert not [line for line in ld.lines if line.startswith("run ")
                and not (line.startswith("run version=3 ") or line.startswith("run version=4 "))]
    # after a reset the loader runs version 4, the last good one
    ld = tw.Loader(host, fl, "--map", "qemu", "--wait-ms", "0", "--once", pubkeys=[PUB])
    try:
        assert ld.expect(lambda line: line.startswith("run ") or line == "wait") == v4
    finally:
        ld.close()
    # the same flash under a loader with another key: nothing runs
    ld = tw.Loader(host, fl, "--map", "qemu", "--wait-ms", "0", "--once", pubkeys=[OTHER_PUB])
    try:
        assert ld.expect(lambda line: line.startswith("run ") or line == "wait") == "wait"
    finally:
        ld.close()


def test_end_to_end_a_key_update_revokes_a_key(host, tmp_path):
    """Over the LM3S8962 map (its key pages in the flash file): A's image
    runs; a key update A signed, {B} seq 1, goes by XMODEM and is installed;
    from then on A's images are refused and B's run, also after a restart
    (the list lives in the key pages), and the update sent again is refused
    as not newer."""
    p, q = keyfiles(tmp_path)
    bp, bq = keyfiles(tmp_path, OTHER, "b.key")
    fl = str(tmp_path / "flash.bin")
    a1 = tmp_path / "a1.bin"
    a1.write_bytes(signed_image(1, seed=SEED, fmap=LM3S))
    upd = tmp_path / "keys.bin"
    assert cli("image", "keylist", bq, "--key", p, "--seq", "1", "-o", str(upd)).returncode == 0
    ld = tw.Loader(host, fl, "--map", "lm3s8962", "--wait-ms", "0", pubkeys=[PUB])
    try:
        ld.expect(lambda line: line == "wait")
        assert flash(ld, str(a1)).returncode == 0
        assert ld.expect(lambda line: line.startswith("run ")).startswith("run version=1 ")
        r = flash(ld, str(upd))
        assert r.returncode == 0, r.stderr
        assert ld.expect(lambda line: line.startswith("keys ")) == f"keys seq=1 {sign.key_id(OTHER_PUB).hex()}"
        assert ld.lines[-3:-1] == ["install", "wait"]  # A's image in the run slot no longer runs
        a2 = tmp_path / "a2.bin"
        a2.write_bytes(signed_image(2, seed=SEED, fmap=LM3S))
        one_line_error(flash(ld, str(a2)), "refused", status=EXIT_RUN_FAILURE)
        ld.expect(lambda line: line.startswith("failed xmodem") and "verdict=bad signature" in line)
        b2 = tmp_path / "b2.bin"
        b2.write_bytes(signed_image(2, seed=OTHER, fmap=LM3S))
        assert flash(ld, str(b2), "--pubkey", bq).returncode == 0
        assert ld.expect(lambda line: line.startswith("run ")).startswith("run version=2 ")
    finally:
        ld.close()
    ld = tw.Loader(host, fl, "--map", "lm3s8962", "--wait-ms", "0", pubkeys=[PUB])
    try:
        assert ld.expect(lambda line: line.startswith("keys ")) == f"keys seq=1 {sign.key_id(OTHER_PUB).hex()}"
        assert ld.expect(lambda line: line.startswith("run ") or line == "window").startswith("window")
        one_line_error(flash(ld, str(upd)), "refused", status=EXIT_RUN_FAILURE)
        ld.expect(lambda line: line.startswith("failed xmodem") and "verdict=bad signature" in line)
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
        real = sign.sign(img.data, SEED, fmap, img.base, 12)
        assert check(host, tmp_path, real, pubs=[PUB], mp=mp) == (0, "ok"), board
        assert check(host, tmp_path, real, pubs=[OTHER_PUB], mp=mp) == (1, "bad signature"), board
