/* ronebl-qemu.ld - the ronebl stand-in under QEMU's lm3s6965evb, where
 * ronebl lies on an r-one (rbq.h):
 *
 *   flash 0x3A000 .. 0x3FBFF     the stand-in, its vector table first
 *   0x2000C000 .. 0x2000FBFF     its RAM, below the state page
 */
MEMORY
{
    FLASH (rx) : ORIGIN = 0x0003A000, LENGTH = 0x5C00
    RAM (rwx)  : ORIGIN = 0x2000C000, LENGTH = 0x3C00
}
INCLUDE lm3s_sections.ld
