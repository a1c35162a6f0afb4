"""What `tripatrol image info` says about an image: where it goes, what it
is, what it carries (identity block, trailer) and whether it fits."""
from __future__ import annotations

import hashlib
import zlib
from typing import Optional

from ..errors import TripatrolError
from ..protocol import boot as bootdesc
from . import fit, ident, sign, trailer as trailer_mod
from .load import Image


def _signature(image: Image, t, key: Optional[bytes], boot: bootdesc.Boot) -> dict:
    """Signed or not, by which key id; with a key, whether it verifies."""
    b = sign.block(image.data, boot) if t is not None else None
    d = {"signed": b is not None, "key_id": None, "problems": list(b.problems) if b else [],
         "verified": None}
    if b is not None and b.key_id is not None:
        d["key_id"] = sign.key_id_text(b.key_id)
    if key is not None:
        ok, why = sign.verify(image.data, key, boot)
        d["verified"] = ok
        d["with_key_id"] = sign.key_id_text(sign.key_id(key))
        if not ok:
            d["why"] = why
    return d


def describe(image: Image, target: Optional[str] = None,
             boot: Optional[bootdesc.Boot] = None, key: Optional[bytes] = None) -> dict:
    """Everything known about the image, JSON-ready.  ``fits`` is False with
    ``problems`` (one line each) when it does not fit the map (or no map),
    or, with a key, when the image's signature does not verify under it."""
    boot = boot or bootdesc.get()
    t = trailer_mod.parse(image.data, boot)
    body = image.data[:t.offset] if t is not None else image.data
    identity, why = ident.identify(body, image.base, boot)
    d = {
        "file": image.path, "format": image.kind, "address_from": image.address_from,
        "base": f"0x{image.base:08X}", "size": image.size, "end": f"0x{image.end:08X}",
        "entry": f"0x{image.entry:08X}" if image.entry is not None else None,
        "initial_sp": f"0x{image.initial_sp:08X}" if image.initial_sp is not None else None,
        "reset_vector": f"0x{image.reset_vector:08X}" if image.reset_vector is not None else None,
        "segments": [{"addr": f"0x{s.addr:08X}", "size": len(s.data)} for s in image.segments],
        "crc32": f"0x{zlib.crc32(image.data):08X}", "sha256": hashlib.sha256(image.data).hexdigest(),
        "identity": identity.as_dict() if identity else None, "identity_problem": why,
        "board": identity.board if identity else None,
        "proto_hash": f"0x{identity.proto_hash:08X}" if identity else None,
        "proto_version": identity.proto_version if identity else None,
        "sealed": t is not None, "trailer": t.as_dict(boot) if t is not None else None,
        "signature": _signature(image, t, key, boot),
        "target": None, "map": None, "fits": False, "problems": [],
    }
    sig_problems = list(d["signature"]["problems"])
    if d["signature"].get("why"):
        sig_problems.append(f"with the key given (id {d['signature']['with_key_id']}): "
                            + d["signature"]["why"])
    d["signature"]["refusals"] = sig_problems
    try:
        fmap = fit.pick_map(image, target, boot)
    except TripatrolError as e:
        d["problems"] = [str(e)] + sig_problems
        return d
    d["target"] = fmap.name
    d["map"] = {
        "code": fmap.code, "loader": fmap.loader, "protocols": list(fmap.protocols),
        "trailer": fmap.trailer, "page": fmap.page,
        "run": _region(fmap.run), "stage": _region(fmap.stage) if fmap.stage else None,
        "reserved": [_region(r) for r in fmap.reserved], "ram": _region(fmap.ram),
        "image_max": fmap.image_max,
    }
    d["flashed_size"] = fit.flashed_size(image, fmap, boot)
    d["problems"] = fit.problems(image, fmap, boot) + sig_problems
    d["fits"] = not d["problems"]
    return d


def _region(r: bootdesc.Region) -> dict:
    return {"name": r.name, "base": f"0x{r.base:08X}", "size": r.size, "end": f"0x{r.end:08X}"}


def lines(d: dict) -> list:
    """(name, value) pairs for the terminal."""
    out = [("file", d["file"]), ("format", d["format"]),
           ("board", d["board"] or f"- ({d['identity_problem']})"),
           ("protocol", f"version {d['proto_version']}, hash {d['proto_hash']}"
            if d["identity"] else "-"),
           ("target", d["target"] or "-")]
    m = d["map"]
    if m:
        out.append(("loader", m["loader"]))
        out.append(("run slot", f"{m['run']['base']}..{m['run']['end']} ({m['run']['size']} bytes)"))
        if m["stage"]:
            out.append(("staging slot", f"{m['stage']['base']}..{m['stage']['end']} ({m['stage']['size']} bytes)"))
        for r in m["reserved"]:
            out.append(("reserved", f"{r['base']}..{r['end']} {r['name']}"))
        out.append(("RAM", f"{m['ram']['base']}..{m['ram']['end']}"))
        out.append(("image max", f"{m['image_max']} bytes"
                    + (" (slot - page, trailer included)" if m["trailer"] else "")))
        out.append(("protocols", ", ".join(m["protocols"])))
    out += [("base", f"{d['base']} (from the {d['address_from']})" if d["format"] == "bin" else d["base"]),
            ("size", f"{d['size']} bytes, to {d['end']}"),
            ("entry", d["entry"] or "-"),
            ("initial SP", d["initial_sp"] or "-"),
            ("reset vector", d["reset_vector"] or "-"),
            ("segments", ", ".join(f"{s['addr']}+{s['size']}" for s in d["segments"])),
            ("CRC-32", d["crc32"]), ("SHA-256", d["sha256"])]
    t = d["trailer"]
    if t is None:
        out.append(("sealed", "no" + (f" (flash seals it on the fly: {d['flashed_size']} bytes)"
                                       if m and m["trailer"] else "")))
    else:
        out.append(("sealed", "yes, the trailer verifies" if t["ok"]
                    else "yes, but the trailer does NOT verify: " + "; ".join(t["problems"])))
        out += [("image length", f"{t['image_len']} bytes"), ("load address", t["load_addr"]),
                ("sealed target", f"{t['target']} ({t['target_name'] or 'unknown'})"),
                ("version", t["version"]), ("image CRC-32", t["image_crc"]),
                ("image SHA-256", t["sha256"]), ("trailer CRC-32", t["trailer_crc"])]
    sg = d["signature"]
    if not sg["signed"]:
        said = "no"
    elif sg["key_id"] is None:
        said = "yes, but " + "; ".join(sg["problems"])
    else:
        said = f"yes, key id {sg['key_id']}" + (" (" + "; ".join(sg["problems"]) + ")"
                                                if sg["problems"] else "")
    if sg["verified"] is True:
        said += ", the signature verifies under the key given"
    elif sg["verified"] is False:
        said += f"; NOT valid under the key given (id {sg['with_key_id']})"
    out.append(("signed", said))
    out.append(("fits", "yes" if d["fits"] else "NO"))
    return out
