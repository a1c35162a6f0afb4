"""The image a swarm re-flash sends: prepared as `tripatrol flash --key`
would send it (loaded, checked against its flash map, sealed, signed; an
image signed already goes as it is)."""
from __future__ import annotations

from typing import Optional

from ..errors import TripatrolError
from ..flash import session
from ..image import fit, load as image_load, sign, trailer


def load_key(path: Optional[str]) -> Optional[bytes]:
    """The private key (its seed) of KEYFILE, or None."""
    return sign.read_private(path) if path is not None else None


def signed_already(args) -> bool:
    """The image is signed already: it is sent as it is."""
    img = image_load.load(args.image, address=args.address, target=args.target)
    t = trailer.parse(img.data)
    return t is not None and t.ok and t.signed()


def prepare(args, key: Optional[bytes]) -> dict:
    """The signed image as `tripatrol flash --key` would send it, and what
    it is: signed now with key (its seed), or signed already (key None)."""
    img = image_load.load(args.image, address=args.address, target=args.target)
    fmap = fit.pick_map(img, args.target)
    if not fmap.trailer:
        raise TripatrolError(f"{fmap.name}'s loader ({fmap.loader}) takes no sealed, signed image: a "
                             "swarm re-flash needs a tpboot map (give --target)")
    version = args.image_version
    if version is None and trailer.parse(img.data) is None:
        # sealed here: one version above what the robots run, which they take
        version = (getattr(args, "running_version", None) or 0) + 1
    p = session.plan(args.image, target=args.target, address=args.address,
                     image_version=version, key=key)
    if p.key_id is None:
        raise TripatrolError(f"{args.image} is not signed: give --key KEYFILE (the lab's private key) "
                             "to sign it")
    return {"plan": p, "image": p.payload, "version": p.version, "key_id": p.key_id}


def second_image(prep: dict, key: Optional[bytes]) -> bytes:
    """The image a `second@ROUND` fault announces: the same body one
    version newer, signed with the same key."""
    if key is None:
        raise TripatrolError("second@ROUND signs a newer image: it needs --key KEYFILE")
    if prep["version"] >= 0xFFFFFFFF:
        raise TripatrolError("second@ROUND needs a version above the image's, which is the largest")
    return sign.sign(prep["image"], key, version=prep["version"] + 1)
