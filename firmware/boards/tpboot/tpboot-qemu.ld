/* tpboot-qemu.ld - the boot loader under QEMU's lm3s6965evb (protocol/
 * boot.json map "tpboot-qemu"), whose flash writes QEMU does not model, so
 * the slots are SRAM:
 *
 *   flash 0x0000 .. 0x36FF      the boot loader's code
 *   flash 0x3700, 0x37C0        its own key block and its exported table (as
 *                               on the LM3S8962; no key pages: under QEMU
 *                               the loader takes no key update)
 *   0x20000000 .. 0x20001FFF    the loader's RAM (.data, .bss, stack), and
 *                               later the image's: nothing of the loader
 *                               lies above it
 *   0x20002000 .. 0x20008FFF    the run slot
 *   0x20009000 .. 0x2000FFFF    the staging slot
 *
 * The slots belong to no section: QEMU loads nothing there, so what a
 * transfer wrote survives a system reset (which reloads only this ELF's
 * segments).  tests/test_keyblock.py checks the ELF against the map.
 */
MEMORY
{
    FLASH (rx) : ORIGIN = 0x00000000, LENGTH = 0x3700
    FIXED (r)  : ORIGIN = 0x00003700, LENGTH = 0x100
    RAM (rwx)  : ORIGIN = 0x20000000, LENGTH = 0x2000
}
INCLUDE lm3s_sections.ld

SECTIONS
{
    .tp_key 0x3700 : { KEEP(*(.tp_key)) } > FIXED
    .tp_bootapi 0x37C0 : { KEEP(*(.tp_bootapi)) } > FIXED
}
ASSERT(SIZEOF(.tp_key) == 144 && SIZEOF(.tp_bootapi) == 60, "tripatrol: the key block or the table is not boot.json's")
