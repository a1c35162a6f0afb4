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


def _signature(image: Image, t, pubs: Optional[list], boot: bootdesc.Boot) -> dict:
    """Signed or not, by which key id, the signature and the bytes it
    covers (so that any Ed25519 library checks it); with public keys,
    whether it verifies under one of them."""
    b = sign.block(image.data, boot) if t is not None else None
    d = {"signed": b is not None, "alg": None, "key_id": None, "signature": None,
         "signed_range": None, "problems": list(b.problems) if b else [], "verified": None}
    if b is not None and b.key_id is not None:
        d["alg"] = sign.layout(boot).alg
        d["key_id"] = sign.key_id_text(b.key_id)
        d["signature"] = b.signature.hex()
        d["signed_range"] = list(sign.signed_range(t))
        r = sign.reflash_block(image.data, boot)
        d["reflash"] = {"signature": r.signature.hex() if r is not None and r.ok else None,
                        "problems": list(r.problems) if r is not None else
                        ["no reflash block: a swarm re-flash cannot send it (sign it again)"]}
    if pubs is not None:
        ok, why = sign.verify(image.data, pubs, boot)
        d["verified"] = ok
        d["with_key_ids"] = [sign.key_id_text(sign.key_id(k, boot)) for k in pubs]
        if not ok:
            d["why"] = why
    return d


def _key_update(image: Image, t, boot: bootdesc.Boot) -> Optional[dict]:
    """A key update's list: its seq and the ids of its keys."""
    if t is None or not t.ok or not sign.is_key_update(t, boot):
        return None
    kb, ku = boot.key_block, boot.key_update
    at = ku.field("keys").offset
    v = kb.unpack(image.data, at)
    n, w = min(int(v["count"]), boot.keys_max), boot.signature.pub_len
    keys = [bytes(v["keys"][w * i:w * (i + 1)]) for i in range(n)]
    return {"seq": int(v["seq"]), "count": int(v["count"]),
            "key_ids": [sign.key_id_text(sign.key_id(k, boot)) for k in keys]}


def describe(image: Image, target: Optional[str] = None,
             boot: Optional[bootdesc.Boot] = None, pubs: Optional[list] = None) -> dict:
    """Everything known about the image, JSON-ready.  ``fits`` is False with
    ``problems`` (one line each) when it does not fit the map (or no map),
    or, with public keys, when the image's signature does not verify under
    one of them."""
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
        "signature": _signature(image, t, pubs, boot), "key_update": _key_update(image, t, boot),
        "target": None, "map": None, "fits": False, "problems": [],
    }
    sig_problems = list(d["signature"]["problems"])
    if d["signature"].get("why"):
        sig_problems.append(f"with the public keys given ({', '.join(d['signature']['with_key_ids'])}): "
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
        said = (f"yes, {sg['alg']}, key id {sg['key_id']}, over bytes {sg['signed_range'][0]}.."
                f"{sg['signed_range'][1]}" + (" (" + "; ".join(sg["problems"]) + ")" if sg["problems"] else ""))
    if sg["verified"] is True:
        said += ", the signature verifies under a public key given"
    elif sg["verified"] is False:
        said += f"; NOT valid under the public keys given ({', '.join(sg['with_key_ids'])})"
    out.append(("signed", said))
    if sg.get("reflash") is not None:
        rf = sg["reflash"]
        out.append(("re-flash", "the announcement's signature is there" if rf["signature"]
                    else "; ".join(rf["problems"])))
    ku = d.get("key_update")
    if ku is not None:
        out.append(("key update", f"seq {ku['seq']}, {ku['count']} key{'s' if ku['count'] != 1 else ''}: "
                                  + ", ".join(ku["key_ids"])))
    out.append(("fits", "yes" if d["fits"] else "NO"))
    return out
