/* rone-qemu.ld - the r-one's flash map for an image that runs under QEMU's
 * lm3s6965evb beside a stand-in for the r-one's own boot loader:
 *
 *   0x00000 .. 0x39FFF  the application: this image (at most 232 KB)
 *   0x3A000 ..          the loader's stand-in (its own image, loaded beside)
 *   0x20000000 + 63 KB  SRAM for this image
 *   0x2000FC00 + 1 KB   the loader's state page: QEMU models no flash
 *                       writes, so the image writes it here and the
 *                       stand-in reads it here (protocol/boot.json ronebl
 *                       qemu_state_page); QEMU keeps RAM across a reset
 */
MEMORY
{
    FLASH (rx) : ORIGIN = 0x00000000, LENGTH = 0x3A000
    RAM (rwx)  : ORIGIN = 0x20000000, LENGTH = 63K
}
INCLUDE lm3s_sections.ld
