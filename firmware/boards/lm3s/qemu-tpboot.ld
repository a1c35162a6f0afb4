/* qemu-tpboot.ld - the QEMU image in the run slot of tripatrol's boot
 * loader under QEMU's lm3s6965evb (protocol/boot.json map "tpboot-qemu"),
 * whose slots are SRAM because QEMU models no flash writes:
 *
 *   0x20000000 .. 0x20001FFF  this image's RAM (.data, .bss, the stack
 *                             reserve at its top): 8 KB
 *   0x20002000 .. 0x20008BFF  this image, sealed (the run slot, 0x7000,
 *                             less one 1 KB page)
 *
 * The image runs from RAM the loader copied it into; its start-up copies
 * .data out of it as from flash.
 */
MEMORY
{
    FLASH (rx) : ORIGIN = 0x20002000, LENGTH = 0x6C00
    RAM (rwx)  : ORIGIN = 0x20000000, LENGTH = 0x2000
}
INCLUDE lm3s_sections.ld
