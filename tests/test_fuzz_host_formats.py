"""Fuzzing the host's readers of input formats (Hypothesis): .hex, .elf,
key files, sweep specs (TOML) and directories of MCAP recordings.

Each property holds for any input: the reader answers with its result or
with a TripatrolError (one line for the user), never another exception;
and a damaged input is never taken for a good one: a cut or changed image
is refused or is byte for byte the same image, a key file is read only in
its one format, a spec's cells are exactly the count of its axes, and a
directory of recordings gives the clean verdict (exit 0) only when every
file in it is whole and of one run.

The normal run takes a short budget (FUZZ_EXAMPLES examples each, 25 by
default; the "ci" profile of conftest.py does not raise it); a long run
sets TRIPATROL_FUZZ_EXAMPLES (tests/fuzz/README.md records one).
"""
from __future__ import annotations

import io
import os
import shutil
import tempfile

from hypothesis import HealthCheck, given, settings, strategies as st

from tripatrol.errors import TripatrolError
from tripatrol.image import fit, keyfile, load, sign, trailer

HERE = os.path.dirname(os.path.abspath(__file__))
FUZZ_EXAMPLES = int(os.environ.get("TRIPATROL_FUZZ_EXAMPLES", "25"))
FUZZ = settings(max_examples=FUZZ_EXAMPLES, deadline=None, derandomize="TRIPATROL_FUZZ_EXAMPLES" not in os.environ,
                suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large,
                                       HealthCheck.function_scoped_fixture])


def _load(data: bytes, name: str, **kw):
    """load.load on data in a file named `name`: the Image, or None when
    refused with an ImageError (any other exception fails the property)."""
    d = tempfile.mkdtemp()
    try:
        p = os.path.join(d, name)
        with open(p, "wb") as f:
            f.write(data)
        try:
            return load.load(p, **kw)
        except load.ImageError:
            return None
    finally:
        shutil.rmtree(d)


# ---- Intel HEX ------------------------------------------------------------------------------------
def _hex(data: bytes, base: int) -> bytes:
    from intelhex import IntelHex
    ih = IntelHex()
    ih.frombytes(data, offset=base)
    out = io.StringIO()
    ih.write_hex_file(out)
    return out.getvalue().encode()


@st.composite
def hex_files(draw):
    """(base, body, text): random bytes, or (half the time) an image sealed
    for a tpboot map, as `image seal -o X.hex` writes it."""
    from test_image import LM3S, QEMU, image_bytes
    if draw(st.booleans()):
        fmap = draw(st.sampled_from([LM3S, QEMU]))
        body = trailer.seal(image_bytes(fmap, draw(st.integers(0x60, 0x300))), fmap, fmap.run.base, 1)
        return fmap.run.base, body, _hex(body, fmap.run.base)
    base = draw(st.sampled_from([0, 0x4000, 0x20002000, 0x12340]))
    body = draw(st.binary(min_size=8, max_size=600))
    return base, body, _hex(body, base)


@FUZZ
@given(hex_files(), st.data())
def test_fuzz_hex_cut_or_changed(f, data):
    base, body, text = f
    full = _load(text, "f.hex")
    assert full is not None and full.data == body and full.base == base
    lines = text.splitlines(keepends=True)
    what = data.draw(st.sampled_from(["cut", "drop a line", "flip", "junk after", "junk line"]))
    if what == "cut":
        n = data.draw(st.integers(0, len(text) - 1))
        bad = text[:n]
    elif what == "drop a line":
        k = data.draw(st.integers(0, len(lines) - 1))
        bad = b"".join(lines[:k] + lines[k + 1:])
    elif what == "flip":
        k = data.draw(st.integers(0, len(text) - 1))
        bad = text[:k] + bytes([text[k] ^ data.draw(st.integers(1, 255))]) + text[k + 1:]
    elif what == "junk after":
        bad = text + data.draw(st.binary(min_size=1, max_size=40))
    else:
        k = data.draw(st.integers(0, len(lines)))
        bad = b"".join(lines[:k] + [data.draw(st.binary(max_size=40)) + b"\n"] + lines[k:])
    got = _load(bad, "f.hex")
    if got is None or bad.strip() == text.strip() or (got.base, got.data) == (base, body):
        return
    # read as another image: only when a whole record went missing from the
    # middle (Intel HEX has no count of its records, nor a checksum over
    # them) or was added; a sealed image then fails its trailer or its map
    assert what in ("drop a line", "junk line"), what
    if trailer.parse(body) is not None:
        from tripatrol.image import info
        assert not info.describe(got)["fits"], what


@FUZZ
@given(st.binary(max_size=400))
def test_fuzz_hex_any_bytes(raw):
    _load(raw, "x.hex")


# ---- ELF ------------------------------------------------------------------------------------------
@st.composite
def elf_files(draw):
    from test_image import LM3S, QEMU, image_bytes
    from test_image_truncation import elf_with_sections
    fmap = draw(st.sampled_from([QEMU, LM3S]))
    size = draw(st.integers(0x60, 0x400))
    return fmap, elf_with_sections(image_bytes(fmap, size), fmap.run.base)


@FUZZ
@given(elf_files(), st.data())
def test_fuzz_elf_cut_or_changed(f, data):
    fmap, raw = f
    full = _load(raw, "f.elf")
    assert full is not None
    if data.draw(st.booleans()):
        n = data.draw(st.integers(0, len(raw) - 1))
        assert _load(raw[:n], "f.elf") is None, f"a cut at {n} of {len(raw)} was read"
    else:
        b = bytearray(raw)
        for _ in range(data.draw(st.integers(1, 6))):
            k = data.draw(st.integers(0, min(len(b) - 1, 200)))  # the headers, mostly
            b[k] = data.draw(st.integers(0, 255))
        _load(bytes(b), "f.elf")  # any answer but a crash


@FUZZ
@given(st.binary(max_size=300))
def test_fuzz_elf_any_bytes(raw):
    _load(b"\x7fELF" + raw, "x.elf")


# ---- sealed .bin ----------------------------------------------------------------------------------
@FUZZ
@given(st.integers(0x60, 0x800), st.booleans(), st.data())
def test_fuzz_sealed_bin_cut(size, signed, data):
    from test_image import LM3S, image_bytes
    img = image_bytes(LM3S, size)
    full = (sign.sign(img, bytes(range(32)), LM3S, LM3S.run.base, 1) if signed
            else trailer.seal(img, LM3S, LM3S.run.base, 1))
    n = data.draw(st.integers(0, len(full) - 1))
    got = _load(full[:n], "s.bin", target="tpboot-lm3s8962") if n else None
    # cut before word 7 the file no longer says it is sealed: the fit check refuses what is left
    assert got is None or (n < 32 and fit.problems(got, LM3S)), f"a cut at {n} of {len(full)} was read"


# ---- key files ------------------------------------------------------------------------------------
def _changed(t) -> bytes:
    """A key file's text with a few bytes replaced at some place."""
    text, at, junk = t
    at %= len(text)
    return text[:at] + junk + text[at + len(junk):]


KEY_TEXTS = st.one_of(st.binary(min_size=32, max_size=32).map(keyfile.private_text),
                      st.binary(min_size=32, max_size=32).map(keyfile.public_text))


@FUZZ
@given(st.one_of(st.binary(max_size=200),
                 KEY_TEXTS,
                 KEY_TEXTS.map(lambda t: t.rstrip(b"\n")),
                 st.binary(min_size=16, max_size=64).map(lambda k: k.hex().encode() + b"\n"),
                 st.tuples(KEY_TEXTS, st.integers(0, 200), st.binary(min_size=1, max_size=3)).map(_changed)))
def test_fuzz_key_files(raw):
    """Each reader gives 32 bytes only for its own file written exactly as
    keygen writes it (the final newline may be left out); anything else
    is one line naming the file."""
    for parse, text in ((sign.parse_private, keyfile.private_text), (sign.parse_public, keyfile.public_text)):
        try:
            key = parse(raw, "k")
        except sign.KeyFileError as e:
            assert str(e).startswith("k: ") and "\n" not in str(e)
            continue
        assert len(key) == 32 and raw in (text(key), text(key).rstrip(b"\n"))


# ---- sweep specs ----------------------------------------------------------------------------------
SCALARS = st.one_of(st.integers(-3, 300), st.booleans(), st.floats(allow_nan=True, allow_infinity=True),
                    st.sampled_from(["hardware16", "paper193", "nope", "lfv-e", "lrv-v", "random", "kernel",
                                     "emulate", "half", "0:50", "5:1", "10:20", "50:1", ""]))
VALUES = st.one_of(SCALARS, st.lists(SCALARS, max_size=4), st.dictionaries(st.text(max_size=3), SCALARS, max_size=2))


@st.composite
def specs(draw):
    from tripatrol.sweep.spec import KEYS
    keys = st.one_of(st.sampled_from(KEYS + ("seeds",)), st.text(max_size=6))
    data = draw(st.dictionaries(keys, VALUES, max_size=9))
    # often a spec that is nearly right
    if draw(st.booleans()):
        data.setdefault("env", "hardware16")
        data.setdefault("policy", ["lfv-e", "random"])
        data.setdefault("robots", [1, 2])
        data.setdefault("steps", 60)
    return data


@FUZZ
@given(specs())
def test_fuzz_sweep_specs(data):
    from tripatrol.sweep import spec
    try:
        cells = spec.grid(data, "s.toml")
    except TripatrolError as e:
        assert str(e).startswith("s.toml: ") and "\n" not in str(e)
        return
    assert len(cells) == spec.count(data) <= spec.MAX_CELLS
    assert len({c["cell"] for c in cells}) == len(cells)


@FUZZ
@given(st.text(max_size=300))
def test_fuzz_sweep_toml_text(text):
    from tripatrol.sweep import spec
    d = tempfile.mkdtemp()
    try:
        p = os.path.join(d, "s.toml")
        with open(p, "w", encoding="utf-8") as f:
            f.write(text)
        try:
            spec.load(p)
        except TripatrolError:
            pass
    finally:
        shutil.rmtree(d)


# ---- directories of recordings --------------------------------------------------------------------
RUNS = {name: sorted(os.path.join(HERE, "replay", name, f) for f in os.listdir(os.path.join(HERE, "replay", name)))
        for name in ("hardware16-lfv-e", "hardware16-random-kill")}


def _what_replay_reads(path_or_bytes) -> tuple:
    """A recording's records, end markers, run metadata and whether it was
    cut: what a replay's verdict rests on."""
    from tripatrol.logs.mcapio import read_raw
    try:
        r = read_raw(path_or_bytes)
    except TripatrolError as e:
        return str(e)
    # (of the run's metadata, replay DIR without --env reads the run's id alone)
    return r.records, r.ends, (r.metadata.get("tripatrol.run") or {}).get("run"), r.truncated, r.damaged


@st.composite
def recording_dirs(draw):
    """A directory: some files of one run, each kept, cut or with bytes
    changed; sometimes a file of the other run too: ([(name, bytes, the
    original's path)], whether another run's file is there)."""
    run = draw(st.sampled_from(sorted(RUNS)))
    files = draw(st.lists(st.sampled_from(RUNS[run]), min_size=1, max_size=3, unique=True))
    out = []
    for f in files:
        raw = open(f, "rb").read()
        how = draw(st.sampled_from(["keep", "keep", "cut", "flip"]))
        if how == "cut":
            raw = raw[:draw(st.integers(0, len(raw) - 1))]
        elif how == "flip":
            b = bytearray(raw)
            for _ in range(draw(st.integers(1, 4))):
                k = draw(st.integers(0, len(b) - 1))
                b[k] ^= draw(st.integers(1, 255))
            raw = bytes(b)
        out.append((os.path.basename(f), raw, f))
    mixed = draw(st.integers(0, 4)) == 0
    if mixed:
        other = next(r for r in RUNS if r != run)
        f = draw(st.sampled_from(RUNS[other]))
        out.append(("other-" + os.path.basename(f), open(f, "rb").read(), f))
    return out, mixed


@settings(FUZZ, max_examples=max(5, FUZZ_EXAMPLES // 3))
@given(recording_dirs())
def test_fuzz_replay_directories(d):
    import contextlib

    from tripatrol.cli import main
    files, mixed = d
    tmp = tempfile.mkdtemp()
    try:
        for name, raw, _ in files:
            with open(os.path.join(tmp, name), "wb") as f:
                f.write(raw)
        def same(name, raw, src, run_too):
            if raw == open(src, "rb").read():
                return True
            a, b = _what_replay_reads(os.path.join(tmp, name)), _what_replay_reads(src)
            return a == b if run_too else a[:2] + a[3:] == b[:2] + b[3:]
        # (a lone file's run id is nothing to check against)
        clean = not mixed and all(same(name, raw, src, len(files) > 1) for name, raw, src in files)
        err = io.StringIO()
        with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(err):
            rc = main(["replay", tmp, "--json"])
            main(["log", "stats", os.path.join(tmp, files[0][0]), "--json"])
        assert rc in (0, 1, 2, 3) and "Traceback" not in err.getvalue()
        if rc == 0:
            def _diff(name, src):
                a, b = _what_replay_reads(os.path.join(tmp, name)), _what_replay_reads(src)
                if isinstance(a, str) or isinstance(b, str):
                    return (name, a if isinstance(a, str) else "-", b if isinstance(b, str) else "-")
                return (name, a[0] == b[0], a[1] == b[1], a[2] == b[2], a[3], b[3], a[4], b[4])
            # the clean verdict only for whole files of one run
            assert clean, [_diff(name, src) for name, _, src in files]
        if clean:
            assert rc == 0, err.getvalue()
    finally:
        shutil.rmtree(tmp)
