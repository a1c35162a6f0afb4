/*
 * msp430_model.h - a model of the r-one's bottom board as the LM3S8962
 * sees it over SPI (host only): the MSP430F2132's USCI slave on decoder
 * code 1 and the frame handling of its firmware, written from the facts
 * of the r-one's public firmware (docs/BOARDS.md, the MSP430 link):
 *
 *   - SPI mode 1, at most RSPIM_MSP430_MAX_HZ; one byte in, one byte out;
 *     the byte it clocks out is the one its receive interrupt loaded after
 *     the byte before (a byte of delay);
 *   - frames both ways: 'B' 'O' 'T', 22 payload bytes, byte 25 the 8-bit
 *     sum of bytes 3..24;
 *   - its own frame sync: it keeps the last 26 bytes; out of step it sends
 *     0 and waits until the oldest three are 'B' 'O' 'T' (a whole frame
 *     has just come), then counts bytes; every 26th byte it checks code
 *     and sum, acts on the command when both match and falls out of step
 *     when either fails;
 *   - before its first good command frame it has no sensor frame and sends
 *     zeros; after each good one it sends a sensor frame of its current
 *     values (bump bits, accelerometer and gyro as MSB/LSB pairs, battery
 *     as (centivolts - 300) / 2, USB, power button, version) from the
 *     next byte on (its firmware builds it one frame later: the model is
 *     a frame quicker, which the LM3S side does not depend on);
 *   - commands: 0x00 (and any other not below) takes the system LED,
 *     buttons and 15 LED bytes; 0x01 SHUTDOWN powers off (no byte is
 *     answered any more: MISO reads 0xFF); 0x0A RESET power-cycles the
 *     robot (counted; the model starts again as at power-on); 0xA1
 *     REPROGRAM is counted as misuse (nothing in tripatrol may send it);
 *   - it needs time between bytes (its interrupt; the r-one's firmware
 *     leaves about 400 us): a byte closer than min_gap_us to the one
 *     before is counted in too_fast (a misuse).
 *
 * For tests: inject puts bytes on MISO before its own (garbage: from then
 * on its frames come that many bytes later), corrupt flips bits of one of
 * its next output bytes.  Not modelled: the sensors themselves, the LED timeout,
 * the power button, the 'R' 'O' 'B' expansion frames, the MSP430's own
 * firmware update.
 */
#ifndef TRIPATROL_MSP430_MODEL_H
#define TRIPATROL_MSP430_MODEL_H

#include <stdint.h>

#include "rone_spi_model.h"

#define MSP430M_FRAME 26
#define RSPIM_MSP430_MAX_HZ 2100000u /* the r-one's firmware runs it at 50 MHz / 24 */

typedef struct msp430m {
    rspim_device dev;
    const rspim *bus; /* its clock */
    int powered;
    /* the USCI and the interrupt's frame handling */
    uint8_t txbuf;
    uint8_t win[MSP430M_FRAME]; /* oldest first */
    int sync;
    unsigned idx;
    uint8_t out[MSP430M_FRAME];
    /* what it sends (set by the test) */
    uint8_t bump, vbat, usb, power_button, version;
    int16_t accel[3], gyro[3];
    /* what it got */
    uint8_t leds[15], sysled, buttons;
    uint32_t bytes, frames_ok, bad_sum, lost_code, normal, resets, shutdowns;
    uint32_t power_cycles;
    uint8_t last_cmd_frame[MSP430M_FRAME];
    /* timing */
    uint32_t min_gap_us;
    uint64_t last_ns;
    int had_byte;
    /* MISO: bytes waiting to go out (garbage injected, then its own) */
    uint8_t inject[64];
    unsigned n_inject;
    unsigned corrupt_at; /* 1 + index of the output byte to flip, 0: none */
    uint8_t corrupt_xor;
    /* misuse */
    uint32_t too_fast, reprogram, misuse;
} msp430m;

/* Powered, out of step, no sensor frame yet; plugged at code 1 of bus. */
void msp430m_init(msp430m *m, rspim *bus);
/* The sensor frame the model would send now. */
void msp430m_frame(const msp430m *m, uint8_t f[MSP430M_FRAME]);
void msp430m_inject(msp430m *m, const uint8_t *bytes, unsigned n);
void msp430m_corrupt(msp430m *m, unsigned nth, uint8_t xor_mask);

#endif /* TRIPATROL_MSP430_MODEL_H */
