/* tpboot-lm3s8962.ld - the boot loader on the LM3S8962 (protocol/boot.json
 * map "tpboot-lm3s8962"):
 *
 *   0x00000 .. 0x03FFF  the boot loader: this image (16 KB; the link fails
 *                       if it does not fit)
 *   0x04000 .. 0x21FFF  the run slot (images are linked for 0x4000)
 *   0x22000 .. 0x3FFFF  the staging slot (its last page: the seal marks)
 *   0x20000000 + 64 KB  SRAM (the loader's, then the image's)
 */
MEMORY
{
    FLASH (rx) : ORIGIN = 0x00000000, LENGTH = 0x4000
    RAM (rwx)  : ORIGIN = 0x20000000, LENGTH = 64K
}
INCLUDE lm3s_sections.ld

/* The key block (tools/gen_key_c.py) at the map's key_block address,
 * 0x3F00 in protocol/boot.json, where a robot image reads the key
 * (tests/test_keyblock.py checks the ELF against the map). */
SECTIONS
{
    .tp_key 0x3F00 : { KEEP(*(.tp_key)) } > FLASH
}
