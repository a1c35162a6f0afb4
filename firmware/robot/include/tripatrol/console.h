/*
 * tripatrol/console.h - the r-one's console commands on the log UART.
 *
 * A robot's UART0 carries the log stream (COBS frames, protocol/framing.md)
 * and, as on every r-one, a console: a line ending in CR or LF whose text
 * is `bx`, `bh` or `br` hands the robot over to the r-one's own boot loader
 * (XMODEM, radio host, radio receiver: protocol/boot.json "ronebl"
 * console).  The same bytes go to the frame decoder and to this
 * recogniser; neither disturbs the other because:
 *   - a console line is recognised only from the start of the stream, a
 *     line end (CR, LF) or a frame delimiter (0x00) to the next line end,
 *     and only when it is exactly two characters: COBS never puts 0x00
 *     inside a frame, and the first byte after a delimiter is a COBS code
 *     byte, 'b' (0x62) only in a frame of 97 bytes or more, which no host
 *     command is;
 *   - a host sends a 0x00 before each frame, so console text typed between
 *     frames never reaches the decoder inside a frame (it is dropped as a
 *     damaged frame at that 0x00);
 *   - the robot itself writes only frames, until it hands over.
 * The recogniser holds two characters and a length: it never buffers a
 * line.
 */
#ifndef TRIPATROL_CONSOLE_H
#define TRIPATROL_CONSOLE_H

#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

typedef struct tp_console {
    uint8_t n;    /* characters of the current line (3: more than a command has) */
    uint8_t c[2]; /* its first two */
} tp_console;

void tp_console_init(tp_console *c);

/* Feed one byte.  Returns 1 + the loader mode (enum tp_log_loader_mode,
 * tripatrol/logrec.h) when a command line has just ended, else 0. */
int tp_console_byte(tp_console *c, uint8_t b);

#ifdef __cplusplus
}
#endif

#endif /* TRIPATROL_CONSOLE_H */
