/* tpboot-qemu.ld - the boot loader under QEMU's lm3s6965evb (protocol/
 * boot.json map "tpboot-qemu"), whose flash writes QEMU does not model, so
 * the slots are SRAM:
 *
 *   flash 0x0000 .. 0x3FFF      the boot loader: this image (16 KB)
 *   0x20000000 .. 0x20001FFF    the loader's RAM (.data, .bss, stack), and
 *                               later the image's: nothing of the loader
 *                               lies above it
 *   0x20002000 .. 0x20008FFF    the run slot
 *   0x20009000 .. 0x2000FFFF    the staging slot
 *
 * The slots belong to no section: QEMU loads nothing there, so what a
 * transfer wrote survives a system reset (which reloads only this ELF's
 * segments).
 */
MEMORY
{
    FLASH (rx) : ORIGIN = 0x00000000, LENGTH = 0x4000
    RAM (rwx)  : ORIGIN = 0x20000000, LENGTH = 0x2000
}
INCLUDE lm3s_sections.ld

/* The key block (tools/gen_key_c.py) at the map's key_block address,
 * 0x3F00 in protocol/boot.json, where a robot image reads the key
 * (tests/test_keyblock.py checks the ELF against the map). */
SECTIONS
{
    .tp_key 0x3F00 : { KEEP(*(.tp_key)) } > FLASH
}
