/*
 * simwire.h - the POSIX pieces of the host programs that stand in for a
 * robot: its flash kept in a file, and its serial port, a TCP connection on
 * 127.0.0.1 or a pty, paced as a UART at a baud rate would be (10 bits a
 * byte each way), with rings both ways.  Shared by the host programs that
 * stand in for a robot's loader (tpboot-host, rone-host).  POSIX.
 *
 *   w.fd = w.listen_fd = -1; w.who = "prog"; w.byte_us = 10e6 / baud (0: unpaced)
 *   tp_simwire_listen(&w, port) or tp_simwire_pty(&w, link)
 *   poll() w.fd (or w.listen_fd while nobody is connected): tp_simwire_accept,
 *   tp_simwire_read; tp_simwire_next for each byte the pacing lets through;
 *   tp_simwire_put what to send, tp_simwire_write to send it.
 */
#ifndef TRIPATROL_SIMWIRE_H
#define TRIPATROL_SIMWIRE_H

#include <stdint.h>

#define TP_SIMWIRE_RING 65536u

typedef struct tp_simwire {
    const char *who;          /* the program, for its error lines */
    int listen_fd, fd;        /* fd: the connection or the pty master, -1: none */
    int is_pty;
    uint64_t byte_us;         /* per byte at the baud rate, 0: unpaced */
    uint64_t next_rx_us, next_tx_us;
    uint8_t rx[TP_SIMWIRE_RING];         /* received, not yet delivered to the loader */
    uint32_t rx_head, rx_tail;
    uint8_t tx[TP_SIMWIRE_RING];         /* to send */
    uint32_t tx_head, tx_tail;
} tp_simwire;

uint64_t tp_simwire_now_us(void);             /* CLOCK_MONOTONIC */
int tp_simwire_listen(tp_simwire *w, long port); /* prints "listening on PORT"; 0 or -1 */
int tp_simwire_pty(tp_simwire *w, const char *link); /* prints "pty LINK"; 0 or 2 */
void tp_simwire_accept(tp_simwire *w);          /* prints "connected" */
void tp_simwire_read(tp_simwire *w);            /* what came; drops a closed connection */
void tp_simwire_drop(tp_simwire *w);            /* prints "disconnected" (TCP only) */
void tp_simwire_put(tp_simwire *w, const uint8_t *d, uint32_t n);
void tp_simwire_write(tp_simwire *w);           /* send what the pacing allows now */
int tp_simwire_next(tp_simwire *w);             /* the next received byte the pacing allows, or -1 */

/* A flash of size bytes kept in the file at path, mapped shared (a kill -9
 * at any moment leaves it as flash would be), created erased (0xFF) when
 * absent; NULL (said on stderr, as who) when it cannot be, or the file has
 * another size. */
uint8_t *tp_simwire_flash_file(const char *path, uint32_t size, const char *who);

/* The programs' command lines: a decimal integer in [lo, hi] (0, or -1 for
 * anything else), and the one line of a refusal ("WHO: what: arg"; 2). */
int tp_simwire_num(const char *s, long lo, long hi, long *out);
int tp_simwire_fail(const char *who, const char *what, const char *arg);

#endif /* TRIPATROL_SIMWIRE_H */
