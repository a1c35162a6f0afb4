/* tpboot-lm3s8962.ld - the boot loader on the LM3S8962 (protocol/boot.json
 * map "tpboot-lm3s8962"):
 *
 *   0x00000 .. 0x036FF  the boot loader's code (the link fails if it does
 *                       not fit)
 *   0x03700             its own key block (public keys; tools/gen_key_c.py)
 *   0x037C0             its exported table (keys.c: protocol/boot.json
 *                       "bootapi"), where an application finds the verifier
 *   0x03800, 0x03C00    the two key pages, which the loader alone writes
 *                       (a key update's list): erased in this image, so a
 *                       loader flashed with a debugger starts from its own
 *                       list again
 *   0x04000 .. 0x21FFF  the run slot (images are linked for 0x4000)
 *   0x22000 .. 0x3FFFF  the staging slot (its last page: the seal marks)
 *   0x20000000 + 64 KB  SRAM (the loader's, then the image's)
 * tests/test_keyblock.py checks the ELF against the map.
 */
MEMORY
{
    FLASH (rx)   : ORIGIN = 0x00000000, LENGTH = 0x3700
    FIXED (r)    : ORIGIN = 0x00003700, LENGTH = 0x100
    KEYPAGES (r) : ORIGIN = 0x00003800, LENGTH = 0x800
    RAM (rwx)    : ORIGIN = 0x20000000, LENGTH = 64K
}
INCLUDE lm3s_sections.ld

SECTIONS
{
    .tp_key 0x3700 : { KEEP(*(.tp_key)) } > FIXED
    .tp_bootapi 0x37C0 : { KEEP(*(.tp_bootapi)) } > FIXED
    .tp_keypages 0x3800 : { BYTE(0xFF); . = 0x800; } > KEYPAGES =0xFF
}
ASSERT(SIZEOF(.tp_key) == 144 && SIZEOF(.tp_bootapi) == 60, "tripatrol: the key block or the table is not boot.json's")
