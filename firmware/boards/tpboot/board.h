/*
 * board.h - the boot loader's board pieces (LM3S8962, and QEMU's
 * lm3s6965evb with RAM standing in for the flash): a polled UART0 and a
 * polled millisecond clock (the jump into an image and the RAM flash are
 * the LM3S layer's).
 *
 * Build options (-D...):
 *   TPBOOT_QEMU=1     the QEMU build: the tpboot-qemu map, its slots in
 *                     SRAM (firmware/boards/lm3s/ramflash.c); else the tpboot-lm3s8962 map over
 *                     the flash controller (firmware/drivers/lm3s_flash)
 *   TPBOOT_WAIT_MS    the wait window before a runnable image runs (500)
 *   TPBOOT_BAUD       UART0 (230400, 8N1)
 */
#ifndef TPBOOT_BOARD_H
#define TPBOOT_BOARD_H

#include <stdint.h>

#include "tripatrol/bootapi.h"
#include "tripatrol/bootflash.h"
#include "tripatrol/bootimage.h"
#include "tripatrol/bootkeys.h"

#ifndef TPBOOT_QEMU
#define TPBOOT_QEMU 0
#endif
#ifndef TPBOOT_BAUD
#define TPBOOT_BAUD 230400u
#endif

/* ---- the keys (keys.c) ---------------------------------------------------
 * The loader's own key block (build/firmware/tpboot-NAME/key.c, made by
 * tools/gen_key_c.py from `make tpboot-images TPBOOT_PUBKEYS=a.pub,b.pub`):
 * public keys only.  The linker script puts it at the map's key_block
 * address (TP_MAP_*_KEY_BLOCK).  With no key the loader runs unsigned
 * images; else only images signed by a key of the list in force (its own,
 * or a newer one a signed key update put into a key page), none older than
 * the running one. */
extern const uint8_t tpboot_key_block[];
/* the exported table (protocol/boot.json "bootapi"), at TP_MAP_*_BOOTAPI */
extern const tp_bootapi tpboot_api;
/* the key store: the own block, the key pages (none under QEMU), loaded */
void tpboot_keystore(tp_keystore *ks);
/* the key block in force (the table's `keys`) */
const uint8_t *tpboot_keys(void);

/* ---- UART0 by polling (uart_poll.c): no interrupt, no ring ---------------- */
void tpb_uart_init(uint32_t sysclk_hz, uint32_t baud);
/* a received byte, or -1 (none; a byte with a framing/parity/overrun
 * error is dropped) */
int tpb_uart_getc(void);
/* into the FIFO, waiting (boundedly) for room */
void tpb_uart_send(const uint8_t *data, uint32_t n);
/* wait (boundedly) until the last bit left */
void tpb_uart_drain(void);

/* ---- milliseconds from SysTick's counter, polled (mstime.c) --------------
 * SysTick counts the processor clock down from 2^24 - 1 without an
 * interrupt; tpb_ms() adds what it counted since the last call, so it
 * must be called at least once per 2^24 cycles (335 ms at 50 MHz); a
 * longer gap (a long flash operation) only slows the clock. */
void tpb_ms_init(uint32_t sysclk_hz);
uint32_t tpb_ms(void);

/* Running an image is tp_lm3s_jump (firmware/boards/lm3s/jump.c), only
 * for an image tp_image_check passed; under QEMU the slots are SRAM with
 * flash's rules (tp_lm3s_ramflash, firmware/boards/lm3s/ramflash.c): QEMU
 * models no flash writes and keeps RAM across a system reset, so the slots
 * survive the image's resets. */

#endif /* TPBOOT_BOARD_H */
