/*
 * tripatrol/bootio.h - the bytes a boot protocol engine answers with.
 *
 * The engines (xmodem_rx.h, sflash_rx.h) are fed one received byte at a
 * time and append their reply to a caller-owned buffer, which the caller
 * then sends; they never block and never touch a UART.  A reply that does
 * not fit is cut and counted (a buffer of TP_BOOTIO_MIN bytes always fits).
 */
#ifndef TRIPATROL_BOOTIO_H
#define TRIPATROL_BOOTIO_H

#include <stdint.h>

/* the longest reply of either engine to one byte or one poll */
#define TP_BOOTIO_MIN 8u

typedef struct tp_bootio {
    uint8_t *buf;
    uint16_t cap;
    uint16_t len;     /* bytes to send */
    uint16_t dropped; /* bytes that did not fit */
} tp_bootio;

/* append one byte (counted in dropped when full) */
void tp_bootio_put(tp_bootio *o, uint8_t b);

#endif /* TRIPATROL_BOOTIO_H */
