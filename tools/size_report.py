#!/usr/bin/env python3
"""Flash, RAM and worst-case stack of one LM3S image, against a budget.

    size_report.py --elf tripatrol.elf --map tripatrol.map --ci-dir OBJDIR
                   [--indirect FILE] [--isrs a,b] [--flash-budget N] [--ram-budget N]

Flash: every allocated input section of the link map placed in flash
(vectors, code, constants, the .data image), by part of the tree (core,
log, port, robot, board layer, board, each driver, the C library).
RAM: .data + .bss (from the map, by part, and the largest objects from
`nm`, with the robot's own parts from the image's .tp_sizes section when
the board records it) + the stack reserve (__stack_size).  Stack: the
worst case of tools/stack_usage.py (main's deepest path plus the deepest
interrupt handler plus the deepest handler of the fast level above it)
and the fault path (which restarts at the top of the
reserve), both of which must fit the reserve.

Exits 1 when flash or RAM exceeds its budget or the stack does not fit
its reserve.  Standard library only (plus the cross binutils).
"""
from __future__ import annotations

import argparse
import os
import re
import subprocess
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import stack_usage

SECTION = re.compile(r"^ (\.[^\s]+|COMMON)(?:\s*\n\s+|\s+)0x([0-9a-f]+)\s+0x([0-9a-f]+)\s+(\S.*)$", re.M)
FLASH_END = 0x20000000


def part_of(obj: str) -> str:
    if ".a(" in obj or obj.endswith(".a"):
        return "C library (newlib nano, libgcc)"
    m = re.search(r"obj/firmware/(core|log|port|robot)/", obj)
    if m:
        return "tripatrol " + m.group(1)
    m = re.search(r"obj/firmware/boards/([^/]+)/", obj)
    if m:
        return "board " + m.group(1)
    m = re.search(r"obj/firmware/drivers/([^/]+)/", obj)
    if m:
        return "driver " + m.group(1)
    return os.path.basename(obj)


def map_sections(path: str):
    with open(path, encoding="utf-8") as f:
        text = f.read()
    text = text[text.index("Linker script and memory map"):]
    out = []
    for name, addr, size, obj in SECTION.findall(text):
        addr, size = int(addr, 16), int(size, 16)
        if size == 0 or addr == 0 and not name.startswith((".vectors", ".text")):
            continue
        if name.startswith((".debug", ".comment", ".ARM.attributes", ".tp_sizes")):
            continue
        out.append((name, addr, size, obj.strip()))
    return out


def symbols(nm: str, elf: str) -> dict[str, tuple[int, int, str]]:
    res = subprocess.run([nm, "-S", "--radix=d", elf], capture_output=True, text=True, check=True)
    table = {}
    for line in res.stdout.splitlines():
        p = line.split()
        if len(p) == 4:
            table[p[3]] = (int(p[0]), int(p[1]), p[2])
        elif len(p) == 3:
            table[p[2]] = (int(p[0]), 0, p[1])
    return table


def tp_sizes(readelf: str, elf: str) -> list[int]:
    res = subprocess.run([readelf, "-x", ".tp_sizes", elf], capture_output=True, text=True)
    words = []
    for line in res.stdout.splitlines():
        m = re.match(r"\s+0x[0-9a-f]+ ((?:[0-9a-f]{8} ?){1,4})", line)
        if m:
            for w in m.group(1).split():
                words.append(int.from_bytes(bytes.fromhex(w), "little"))
    return words if words and words[0] == 0x54505A31 else []


def main(argv: list[str]) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--elf", required=True)
    ap.add_argument("--map", required=True)
    ap.add_argument("--ci-dir", required=True)
    ap.add_argument("--indirect")
    ap.add_argument("--isrs", default="")
    ap.add_argument("--fast-isrs", default="")
    ap.add_argument("--nm", default="arm-none-eabi-nm")
    ap.add_argument("--readelf", default="arm-none-eabi-readelf")
    ap.add_argument("--flash-budget", type=int, default=32768)
    ap.add_argument("--ram-budget", type=int, default=8192)
    a = ap.parse_args(argv[1:])
    ok = True

    secs = map_sections(a.map)
    syms = symbols(a.nm, a.elf)
    stack_size = syms.get("__stack_size", (0, 0, ""))[0]
    flash_parts: dict[str, int] = {}
    ram_parts: dict[str, int] = {}
    data = bss = 0
    for name, addr, size, obj in secs:
        part = part_of(obj)
        if name.startswith(".data"):
            flash_parts[part] = flash_parts.get(part, 0) + size  # its image in flash
            ram_parts[part] = ram_parts.get(part, 0) + size
            data += size
        elif name.startswith(".bss") or name == "COMMON":
            ram_parts[part] = ram_parts.get(part, 0) + size
            bss += size
        elif addr < FLASH_END:
            flash_parts[part] = flash_parts.get(part, 0) + size
    flash = syms["__flash_used"][0] if "__flash_used" in syms else sum(flash_parts.values())
    ram = data + bss + stack_size

    print(f"== {a.elf}")
    verdict = "ok" if flash <= a.flash_budget else "OVER BUDGET"
    print(f"flash {flash} bytes (budget {a.flash_budget}: {verdict}; the r-one's application "
          f"region is {syms.get('__flash_length', (0,))[0]})")
    ok &= flash <= a.flash_budget
    for part, n in sorted(flash_parts.items(), key=lambda kv: -kv[1]):
        print(f"  {n:7d}  {part}")
    verdict = "ok" if ram <= a.ram_budget else "OVER BUDGET"
    print(f"RAM   {ram} bytes = .data {data} + .bss {bss} + stack reserve {stack_size} "
          f"(budget {a.ram_budget}: {verdict})")
    ok &= ram <= a.ram_budget
    for part, n in sorted(ram_parts.items(), key=lambda kv: -kv[1]):
        print(f"  {n:7d}  {part}")
    print("  largest objects:")
    big = sorted(((v[1], k) for k, v in syms.items() if v[2] in "bBdD" and v[1] >= 64), reverse=True)
    z = tp_sizes(a.readelf, a.elf)
    for size, name in big:
        note = ""
        if z and name == "robot":
            note = (f"  (tp_robot: tp_node {z[2]}, tp_logger {z[3]} with its ring of {z[4]}, "
                    f"command decoder {z[5]}, inbox + outbox {z[6]})")
        elif z and name == "ir_rx_buf":
            note = f"  (IR queue: {z[7]} slots)"
        elif z and name == "radio_rx_buf":
            note = f"  (radio queue: {z[8]} slots)"
        elif z and name.startswith("uart"):
            note = f"  (TX ring {z[10]} + RX ring {z[11]})"
        print(f"  {size:7d}  {name}{note}")
    print(f"  {stack_size:7d}  stack reserve (__stack_size)")

    g = stack_usage.load_graph(stack_usage.ci_files(a.ci_dir))
    table = stack_usage.load_indirect(a.indirect) if a.indirect else {}
    isrs = [s for s in a.isrs.split(",") if s]
    fast = [s for s in a.fast_isrs.split(",") if s]
    total, _m, _i, _d, sok = stack_usage.report(g, "tp_lm3s_reset_handler", isrs, table, 32, fast_isrs=fast)
    ok &= sok
    fault = 0
    if "tp_lm3s_fault_c" in g.frame:
        fault, _p, _e, _u = stack_usage.analyse(g, "tp_lm3s_fault_c", table, 32)
        print(f"  fault path (tp_lm3s_fault_c, from the top of the reserve): {fault} bytes")
    worst = max(total, fault)
    verdict = "ok" if worst <= stack_size else "DOES NOT FIT"
    print(f"stack worst case {worst} bytes of the {stack_size}-byte reserve: {verdict}")
    ok &= worst <= stack_size
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main(sys.argv))
