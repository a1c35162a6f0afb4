"""Policy names, as the C core knows them (one list, in policy.c)."""
from __future__ import annotations

from ._core import ffi, lib
from .errors import TripatrolError

#: every policy, in the order of the C enum
POLICIES: tuple[str, ...] = tuple(
    ffi.string(lib.tp_policy_name(i)).decode() for i in range(lib.TP_POLICY_COUNT)
)
#: the four policies of the exact contract (docs/SEMANTICS.md): the keyed
#: ones, as policy.c says (tp_policy_is_keyed)
EXACT_POLICIES: tuple[str, ...] = tuple(p for i, p in enumerate(POLICIES) if lib.tp_policy_is_keyed(i))


def policy_id(name: str) -> int:
    """The C enum value of a policy name; TripatrolError if unknown."""
    p = lib.tp_policy_from_name(str(name).encode())
    if p < 0:
        raise TripatrolError(f"unknown policy {name!r} (choose from {', '.join(POLICIES)})")
    return p
