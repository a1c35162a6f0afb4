/*
 * tripatrol/bootflash.h - the flash a boot loader writes, as operations.
 *
 * The boot loader's logic (bootslot.c) never touches a flash controller: it
 * calls these, which a platform supplies.  On an LM3S board they drive the
 * flash controller (firmware/drivers/lm3s_flash); under QEMU, which does not
 * model flash writes, a RAM stand-in with flash's rules; on the host, a
 * simulated flash that can lose power at any operation.
 *
 * Flash rules every implementation keeps: erasing a page (TP_MAP_*_PAGE
 * bytes, aligned) sets all its bytes to 0xFF; programming a 32-bit word
 * (aligned) can only clear bits (1 -> 0) of what is there.
 */
#ifndef TRIPATROL_BOOTFLASH_H
#define TRIPATROL_BOOTFLASH_H

#include <stdint.h>

typedef struct tp_flash_ops {
    /* erase the page starting at addr: 0, or < 0 when it failed */
    int (*erase)(void *ctx, uint32_t addr);
    /* program the word at addr (4-byte aligned): 0, or < 0 when it failed */
    int (*program)(void *ctx, uint32_t addr, uint32_t word);
    /* copy n bytes from addr into dst (flash is memory-mapped on a robot) */
    void (*read)(void *ctx, uint32_t addr, uint8_t *dst, uint32_t n);
    void *ctx;
} tp_flash_ops;

#endif /* TRIPATROL_BOOTFLASH_H */
