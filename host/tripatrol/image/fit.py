"""Does an image fit a flash map?  Checked before a byte is sent.

Each problem is one line naming the addresses: the image starts at the run
slot's base with its vector table there (initial stack pointer in the
map's RAM, reset vector odd and inside the image), it is no larger than
the run slot takes (for a tpboot map, sealed, at most slot size - page),
and it does not touch a reserved region (a boot loader, a state page).
A signed image counts with its signature block.  An image that holds a
boot loader's key block where a loader's map puts it is that loader, not
an image any loader runs: it is refused for every map.
"""
from __future__ import annotations

from typing import Optional

from ..errors import TripatrolError
from ..protocol import boot as bootdesc
from . import trailer as trailer_mod
from .load import Image


class FitError(TripatrolError):
    """An image that does not fit the flash map it is for."""


def body_len(image: Image, boot: Optional[bootdesc.Boot] = None) -> int:
    """Bytes of the image before its trailer (all of it when not sealed)."""
    t = trailer_mod.parse(image.data, boot)
    return t.offset if t is not None else image.size


def flashed_size(image: Image, fmap: bootdesc.FlashMap, boot: Optional[bootdesc.Boot] = None) -> int:
    """Bytes the transfer writes: sealed when the map wants a trailer (a
    signed image with its signature block and its reflash block)."""
    t = trailer_mod.parse(image.data, boot)
    if t is not None:
        return trailer_mod.signed_end(image.data, t, boot)
    return trailer_mod.sealed_size(image.size, boot) if fmap.trailer else image.size


def loader_key_block(image: Image, boot: Optional[bootdesc.Boot] = None) -> Optional[int]:
    """The address of a boot loader's key block in the image (boot.json
    "key_block", at a map's key_block address), or None."""
    boot = boot or bootdesc.get()
    lay = boot.key_block
    for m in boot.maps.values():
        at = m.key_block
        if at is not None and image.base <= at and at + lay.size <= image.end \
                and image.data[at - image.base:at - image.base + 4] == lay.magic_bytes:
            return at
    return None


def key_update_problems(image: Image, fmap: bootdesc.FlashMap, t,
                        boot: Optional[bootdesc.Boot] = None) -> list:
    """A key update (boot.json "key_update") has no vector table: it goes
    to the map's loader as an image does, if that loader keeps key pages."""
    from . import sign
    boot = boot or bootdesc.get()
    out = []
    if not fmap.key_pages:
        out.append(f"a key update: {fmap.name}'s loader keeps no key pages, it takes none")
    if t.target != fmap.code:
        other = boot.map_by_code(t.target)
        out.append(f"the key update is sealed for target {t.target}"
                   f"{f' ({other.name})' if other else ''}, not {fmap.name} ({fmap.code})")
    if image.base != fmap.run.base:
        out.append(f"the key update is sent to 0x{image.base:08X}, {fmap.name}'s loader takes it at its "
                   f"run slot 0x{fmap.run.base:08X}")
    b = sign.block(image.data, boot)
    if b is None or not b.ok:
        out.append("the key update is not signed: a loader takes only a list a key it trusts signed")
    return out


def problems(image: Image, fmap: bootdesc.FlashMap, boot: Optional[bootdesc.Boot] = None) -> list:
    from . import sign
    boot = boot or bootdesc.get()
    t = trailer_mod.parse(image.data, boot)
    if t is not None and t.ok and sign.is_key_update(t, boot):
        return key_update_problems(image, fmap, t, boot)
    out = []
    base = image.base
    kb = loader_key_block(image, boot)
    if kb is not None:
        out.append(f"the image holds a boot loader's key block at 0x{kb:08X}: it is tripatrol's boot "
                   "loader itself, not an image a loader runs (it goes on a board with a debugger)")
    if base != fmap.run.base:
        out.append(f"the image starts at 0x{base:08X}, {fmap.name}'s run slot at 0x{fmap.run.base:08X}")
    n = body_len(image, boot)
    if image.size < 8:
        out.append(f"the image is {image.size} bytes, too short for a vector table at 0x{base:08X}")
    else:
        sp, reset = image.initial_sp, image.reset_vector
        ram = fmap.ram
        # the stack grows down from its initial value: the top of RAM itself is valid
        if not ram.base < sp <= ram.end:
            out.append(f"the initial stack pointer 0x{sp:08X} (at 0x{base:08X}) is outside "
                       f"{fmap.name}'s RAM {ram.span()}: no vector table at the image's base")
        if not reset & 1:
            out.append(f"the reset vector 0x{reset:08X} (at 0x{base + 4:08X}) is even: not Thumb code")
        if not base <= (reset & ~1) < base + n:
            out.append(f"the reset vector 0x{reset:08X} points outside the image "
                       f"0x{base:08X}..0x{base + n:08X}")
    size = flashed_size(image, fmap, boot)
    end = base + size
    what = "sealed image" if fmap.trailer else "image"
    if size > fmap.image_max:
        room = (f" (slot 0x{fmap.run.size:X} - page 0x{fmap.page:X})" if fmap.tpboot else "")
        out.append(f"the {what} is {size} bytes (0x{base:08X}..0x{end:08X}), more than the "
                   f"{fmap.image_max} bytes {fmap.name}'s run slot takes{room}")
    for r in fmap.reserved:
        if r.overlaps(base, end):
            out.append(f"the {what} 0x{base:08X}..0x{end:08X} overlaps {r.name} {r.span()}")
    t = trailer_mod.parse(image.data, boot)
    if t is not None and not t.ok:  # damaged since it was sealed: nothing may take it
        out.append("the image is sealed but its trailer does not verify (" + "; ".join(t.problems) + ")")
    if t is None and fmap.trailer:  # flash seals it on the fly: can it?
        why = trailer_mod.word7_taken(image.data, boot)
        if why:
            out.append(why)
    if t is not None and t.ok:
        if t.target != fmap.code:
            other = boot.map_by_code(t.target)
            out.append(f"the image is sealed for target {t.target}"
                       f"{f' ({other.name})' if other else ''}, not {fmap.name} ({fmap.code})")
        if t.load_addr != base:
            out.append(f"the trailer says the image is linked for 0x{t.load_addr:08X}, "
                       f"it starts at 0x{base:08X}")
    return out


def check(image: Image, fmap: bootdesc.FlashMap, boot: Optional[bootdesc.Boot] = None) -> None:
    """Raise FitError (one line) unless the image fits."""
    p = problems(image, fmap, boot)
    if p:
        raise FitError(f"{image.name} does not fit {fmap.name}: " + "; ".join(p))


def pick_map(image: Image, target: Optional[str] = None,
             boot: Optional[bootdesc.Boot] = None) -> bootdesc.FlashMap:
    """The map named by `target`, else the one a sealed image names, else
    the one whose run slot starts at the image's base."""
    boot = boot or bootdesc.get()
    if target is not None:
        return boot.map(target)
    t = trailer_mod.parse(image.data, boot)
    if t is not None and t.ok and boot.map_by_code(t.target) is not None:
        return boot.map_by_code(t.target)
    maps = boot.maps_at(image.base)
    if len(maps) == 1:
        return maps[0]
    bases = ", ".join(f"{m.name} 0x{m.run.base:08X}" for m in boot.maps.values())
    if not maps:
        raise FitError(f"{image.name} starts at 0x{image.base:08X}, where no flash map runs images "
                       f"({bases}); give --target")
    raise FitError(f"{image.name} starts at 0x{image.base:08X}, the run base of "
                   f"{' and '.join(m.name for m in maps)}: give --target")
