"""Firmware images on the host: loading .elf/.bin/.hex (load), the identity
block (ident), sealing with the trailer (trailer), the check against a flash
map (fit) and what `tripatrol image info` prints (info).  Every constant
comes from protocol/boot.json (tripatrol.protocol.boot)."""
