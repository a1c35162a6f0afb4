/* testapp.ld - the test application for the ronebl stand-in under QEMU
 * (rbq.h): at 0x0, its RAM below the XMODEM window. */
MEMORY
{
    FLASH (rx) : ORIGIN = 0x00000000, LENGTH = 0x3A000
    RAM (rwx)  : ORIGIN = 0x20000000, LENGTH = 0x4000
}
INCLUDE lm3s_sections.ld
