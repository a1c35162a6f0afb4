"""What one flash will send: the image loaded, its flash map picked, checked
to fit, sealed when the map's loader wants a trailer and signed with the
lab's key when one is given; everything checked before a port opens.
FlashError: a flash that cannot start; FlashFailed: one that started and failed."""
from __future__ import annotations

from dataclasses import dataclass
from typing import Optional

from ..errors import RunFailure, TripatrolError
from ..image import fit, ident, load as image_load, sign as sign_mod, trailer as trailer_mod
from ..protocol import boot as bootdesc
from . import xmodem


class FlashError(TripatrolError):
    """A flash that cannot start: the image, the map or the options."""


class FlashFailed(FlashError, RunFailure):
    """A flash that started and did not complete, or whose image the
    device does not then run."""


@dataclass
class Plan:
    """What will be sent, where, how: everything checked before the port opens."""
    image: image_load.Image
    fmap: bootdesc.FlashMap
    protocol: str
    payload: bytes
    sealed: bool
    version: Optional[int]
    identity: Optional[ident.Identity]
    key_id: Optional[bytes] = None    # of the signature the payload carries
    signed_now: bool = False          # signed here with the key given


def plan(path: str, *, protocol: Optional[str] = None, target: Optional[str] = None,
         address: Optional[int] = None, image_version: Optional[int] = None,
         no_run: bool = False, verify: bool = False, tail_small: bool = True,
         key: Optional[bytes] = None, pubkeys: Optional[list] = None,
         boot: Optional[bootdesc.Boot] = None) -> Plan:
    """key: the lab's private key (its seed), to sign an image not signed
    yet; pubkeys: the public keys the loader holds, which the payload must
    verify under (checked before a byte is sent)."""
    boot = boot or bootdesc.get()
    img = image_load.load(path, address=address, target=target, boot=boot)
    fmap = fit.pick_map(img, target, boot)
    proto = protocol or fmap.protocols[0]
    if proto not in fmap.protocols:
        raise FlashError(f"{fmap.name} ({fmap.loader}) speaks {', '.join(fmap.protocols)}, not {proto}")
    if no_run and proto == "xmodem":
        raise FlashError("--no-run: XMODEM cannot tell a loader not to run the image; "
                         "use --protocol stellaris")
    if verify and no_run:
        raise FlashError("--verify needs the image to run: it cannot go with --no-run")
    fit.check(img, fmap, boot)
    t = trailer_mod.parse(img.data, boot)
    signed_now = False
    if fmap.trailer:
        if key is not None:
            payload, signed_now = _signed_payload(img, fmap, t, key, image_version, boot)
        else:
            payload = trailer_mod.seal(img.data, fmap, img.base, image_version, boot)
        sealed = True
        if len(payload) > fmap.image_max:
            raise FlashError(f"{img.name} is {len(payload)} bytes signed, more than the "
                             f"{fmap.image_max} bytes {fmap.name}'s run slot takes")
    else:
        if image_version is not None:
            raise FlashError(f"--image-version: {fmap.name}'s loader takes no trailer to carry it")
        if key is not None or pubkeys is not None:
            raise FlashError(f"--key, --pubkey: {fmap.name}'s loader ({fmap.loader}) checks no signature")
        payload, sealed = img.data, t is not None
    sealed_t = trailer_mod.parse(payload, boot) if sealed else None
    version = sealed_t.version if sealed_t is not None else None
    body = payload[:t.offset] if t is not None else img.data
    identity, why = ident.identify(body, img.base, boot)
    if verify and identity is None:
        raise FlashError(f"--verify compares the device's HELLO with the image's identity block: {why}")
    if proto == "xmodem" and fmap.tpboot:
        padded = xmodem.padded_size(len(payload), boot.xmodem, tail_small)
        if padded > fmap.image_max:
            raise FlashError(f"with XMODEM's padding the image is {padded} bytes, more than the "
                             f"{fmap.image_max} bytes {fmap.name}'s slot takes: use --protocol stellaris")
    blk = sign_mod.block(payload, boot) if sealed else None
    if pubkeys is not None:
        ok, why = sign_mod.verify(payload, pubkeys, boot)
        if not ok:
            raise FlashError(f"{img.name}: a loader holding the public keys given refuses it: {why}")
    return Plan(img, fmap, proto, payload, sealed, version, identity,
                blk.key_id if blk is not None else None, signed_now)


def _signed_payload(img, fmap, t, key: bytes, image_version: Optional[int], boot) -> tuple:
    """(payload, signed here): an image signed already must be signed with
    this key and verify under it (it is then kept, or signed again for a new
    version); any other is signed now."""
    if t is not None and t.ok and t.signed(boot):
        ok, why = sign_mod.verify(img.data, [sign_mod.public_of(key)], boot)
        if not ok:
            raise FlashError(f"{img.name} is signed, but not for --key: {why}")
        if image_version is None or image_version == t.version:
            return trailer_mod.seal(img.data, fmap, img.base, None, boot), False
    try:
        return sign_mod.sign(img.data, key, fmap, img.base, image_version, boot), True
    except sign_mod.SignError as e:
        raise FlashError(str(e)) from None
