/*
 * rone_msp430.h - the r-one's bottom board: the MSP430 that holds the
 * robot's power, its bump sensors, accelerometer, gyro, battery monitor
 * and LEDs, reached over the shared SPI bus (rone_spi.h) on decoder code
 * 1 in SPI mode 1 at 2 MHz, 8-bit frames.
 *
 * Frames, both ways: bytes 0-2 'B' 'O' 'T', 22 payload bytes, byte 25 the
 * 8-bit sum of bytes 3..24.  The link is full duplex: each byte out clocks
 * one in, and the two streams are not aligned (the MSP430 answers a byte
 * late and starts its frames when it has found ours), so each side keeps
 * the last 26 bytes it received and takes them as a frame whenever they
 * start with the code and end with the right sum.
 *
 * Command frame (LM3S8962 -> MSP430):
 *   3      command: 0x00 normal, 0x01 shutdown, 0x0A reset (power cycle)
 *   4      the system LED's brightness
 *   5      buttons: bit 0 red, 1 green, 2 blue (PF1, PF2, PF3 on the
 *          LM3S8962, active low; read at the start of each frame)
 *   6      beacon (0)
 *   7-21   the 15 LED dimmers: blue 0-4, green 0-4, red 0-4
 *   22-24  0
 * A shutdown or reset frame carries the command alone (bytes 4-24 zero),
 * as the r-one's boot loader sends it.
 *
 * Sensor frame (MSP430 -> LM3S8962):
 *   3      bump bits, 8 sensors (set: contact)
 *   4-9    accelerometer X, Y, Z: MSB, LSB pairs, 12-bit signed, left-justified
 *   10-15  gyro X, Y, Z: MSB, LSB pairs
 *   16     battery: (centivolts - 300) / 2
 *   17     USB power (0/1)
 *   18     the power button
 *   19     version: bits 7-6 hardware (V11 1, V12 2), bits 5-0 software
 *   20-24  reflective sensors (the tile-track build only; not kept)
 * The link is `valid` from the first good frame with a non-zero version.
 *
 * Pacing: tp_rone_msp430_tick moves one byte each call; the board calls
 * it every millisecond from SysTick (the MSP430's interrupt needs about
 * 400 us between bytes), so a frame takes 26 ms each way.  Each byte is
 * one bus transfer: select, the byte, deselect, with the radio's IRQ
 * masked meanwhile (TP_RONE_SPI_QUIET).
 *
 * A power cycle (tp_rone_msp430_power_cycle) turns every frame from the
 * next one into a reset frame, repeated until the power goes, as the
 * r-one's boot loader does; nothing undoes it.
 *
 * Contexts: the tick runs in one context (SysTick); the setters are byte
 * stores any context may make; tp_rone_msp430_read copies several bytes
 * the tick writes, so a reader in another context holds the tick off
 * around it (the board's lock).  All state is the caller's struct.
 */
#ifndef TRIPATROL_RONE_MSP430_H
#define TRIPATROL_RONE_MSP430_H

#include <stddef.h>
#include <stdint.h>

#include "rone_spi.h"

#ifdef __cplusplus
extern "C" {
#endif

#define TP_MSP430_FRAME 26u
#define TP_MSP430_LEDS 15u
#define TP_MSP430_HZ 2000000u
#define TP_MSP430_MODE 1u

#define TP_MSP430_CMD_NORMAL 0x00u
#define TP_MSP430_CMD_SHUTDOWN 0x01u
#define TP_MSP430_CMD_RESET 0x0Au

/* command frame offsets */
#define TP_MSP430_C_CMD 3u
#define TP_MSP430_C_SYSLED 4u
#define TP_MSP430_C_BUTTONS 5u
#define TP_MSP430_C_BEACON 6u
#define TP_MSP430_C_LEDS 7u
/* sensor frame offsets */
#define TP_MSP430_S_BUMP 3u
#define TP_MSP430_S_ACCEL 4u
#define TP_MSP430_S_GYRO 10u
#define TP_MSP430_S_BATTERY 16u
#define TP_MSP430_S_USB 17u
#define TP_MSP430_S_POWER_BUTTON 18u
#define TP_MSP430_S_VERSION 19u
#define TP_MSP430_SUM 25u
/* what is kept of a sensor frame: bytes 3..19 */
#define TP_MSP430_KEEP (TP_MSP430_S_VERSION + 1u - TP_MSP430_S_BUMP)

/* the buttons: PF1 red, PF2 green, PF3 blue, active low */
#define TP_RONE_BUTTON_PINS ((1u << 1) | (1u << 2) | (1u << 3))

typedef struct tp_rone_msp430_sensors {
    uint8_t bump;        /* bit k: bump sensor k in contact */
    int16_t accel[3];    /* X, Y, Z as sent (12 bits, left-justified: / 16 for counts) */
    int16_t gyro[3];     /* X, Y, Z as sent */
    uint16_t battery_cv; /* centivolts */
    uint8_t usb;         /* USB power */
    uint8_t power_button;
    uint8_t version; /* bits 7-6 hardware, 5-0 software */
} tp_rone_msp430_sensors;

typedef struct tp_rone_msp430 {
    tp_rone_spi *bus;
    tp_rone_spi_dev dev; /* code 1, mode 1, 2 MHz, quiet */
    /* sending */
    uint8_t leds[TP_MSP430_LEDS];
    uint8_t sysled;
    uint8_t buttons;          /* as read at the start of the frame */
    volatile uint8_t request; /* 0, or the command every frame carries */
    uint8_t frame_cmd;        /* the command of the frame under way */
    uint8_t tx_pos;           /* its next byte, 0..25 */
    uint8_t tx_sum;           /* the sum of its bytes 3.. sent so far */
    /* receiving */
    uint8_t win[TP_MSP430_FRAME]; /* the last 26 bytes, a ring; win[head] the oldest */
    uint8_t head;
    uint8_t phase;                 /* bytes since the last good frame ended, mod 26 */
    uint8_t synced;                /* a good frame has come */
    volatile uint8_t valid;        /* ... one with a non-zero version */
    uint8_t last[TP_MSP430_KEEP];  /* bytes 3..19 of the last good frame */
    volatile uint32_t good;        /* frames taken */
    volatile uint32_t bad_sum;     /* windows with the code whose sum failed */
    volatile uint32_t resyncs;     /* good frames not a whole number of frames
                                     * after the one before (the stream slipped) */
    volatile uint32_t bus_refused; /* ticks whose byte the bus refused (retried) */
} tp_rone_msp430;

/* ---- the frames (pure) ----------------------------------------------------- */
/* The 8-bit sum of bytes 3..24. */
uint8_t tp_rone_msp430_sum(const uint8_t frame[TP_MSP430_FRAME]);
/* The code and the sum are right. */
int tp_rone_msp430_frame_ok(const uint8_t frame[TP_MSP430_FRAME]);
/* The command frame the state in m sends next (its current request, LEDs
 * and the buttons last read). */
void tp_rone_msp430_command_frame(const tp_rone_msp430 *m, uint8_t frame[TP_MSP430_FRAME]);
/* A sensor frame's bytes 3..19 (payload[0] is byte 3) decoded. */
void tp_rone_msp430_decode(const uint8_t payload[TP_MSP430_KEEP], tp_rone_msp430_sensors *s);
/* One received byte into the sliding window (the tick's receive half). */
void tp_rone_msp430_rx(tp_rone_msp430 *m, uint8_t byte);

/* ---- the driver ------------------------------------------------------------- */
/* The device on bus (code 1, mode 1, 2 MHz, quiet), PF1..PF3 as inputs,
 * all LEDs off, no request.  Returns 0, or -1 (NULL, or the bus clock
 * cannot give 2 MHz or less). */
int tp_rone_msp430_init(tp_rone_msp430 *m, tp_rone_spi *bus);
/* One byte each way; call every millisecond. */
void tp_rone_msp430_tick(tp_rone_msp430 *m);

void tp_rone_msp430_set_leds(tp_rone_msp430 *m, const uint8_t leds[TP_MSP430_LEDS]);
void tp_rone_msp430_set_system_led(tp_rone_msp430 *m, uint8_t brightness);
/* From the next frame on, every frame is a reset: the MSP430 cuts the
 * robot's power and gives it back (the LM3S8962 starts from reset). */
void tp_rone_msp430_power_cycle(tp_rone_msp430 *m);

/* The last good sensor frame (zeros before the first). */
void tp_rone_msp430_read(const tp_rone_msp430 *m, tp_rone_msp430_sensors *s);
uint8_t tp_rone_msp430_bump(const tp_rone_msp430 *m);
uint16_t tp_rone_msp430_battery_cv(const tp_rone_msp430 *m); /* 0 before the first frame */
uint8_t tp_rone_msp430_version(const tp_rone_msp430 *m);
/* The buttons last sent (bit 0 red, 1 green, 2 blue: pressed). */
uint8_t tp_rone_msp430_buttons(const tp_rone_msp430 *m);
/* PF1..PF3 now, as the frame's button bits. */
uint8_t tp_rone_buttons_read(void);

#ifdef __cplusplus
}
#endif

#endif /* TRIPATROL_RONE_MSP430_H */
