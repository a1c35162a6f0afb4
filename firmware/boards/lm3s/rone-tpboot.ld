/* rone-tpboot.ld - the r-one image in the run slot of tripatrol's boot
 * loader on the LM3S8962 (protocol/boot.json map "tpboot-lm3s8962"):
 *
 *   0x00000 .. 0x03FFF  the boot loader: never touched by the image
 *   0x04000 .. 0x21BFF  this image, sealed (its trailer included: at most
 *                       the slot, 0x1E000, less one 1 KB page)
 *   0x20000000 + 64 KB  SRAM, as on the r-one
 */
MEMORY
{
    FLASH (rx) : ORIGIN = 0x00004000, LENGTH = 0x1DC00
    RAM (rwx)  : ORIGIN = 0x20000000, LENGTH = 64K
}
INCLUDE lm3s_sections.ld
