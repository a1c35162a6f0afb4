/*
 * tripatrol/port.h - everything a platform supplies to run a robot.
 *
 * The patrol core (firmware/core) is pure: a round is tp_node_step(node,
 * inbox, outbox) over caller-owned state.  The robot loop (firmware/robot,
 * tp_robot_round) turns that into a running robot, and every contact it has
 * with the world goes through the pieces below.  Each piece is a function
 * table entry with a context of its own, so one board may take its radio
 * from one driver and its log sink from another, and a test may replace any
 * one of them.  A piece left NULL is simply not there (no radio, no log).
 *
 *   round tick   the platform's timer calls tp_robot_tick() once per round
 *                (ISR-safe: it only sets a flag); its main loop calls
 *                tp_robot_poll(), which runs the round when one is due.
 *   ir, radio    what was heard: queues (rxq.h) the platform fills, from
 *                interrupts on a robot; sending: one beacon per round
 *                (`ir.send`, which the platform puts on the air after a
 *                random delay inside the round, as the r-one does) and up to
 *                TP_RADIO_TX_MAX radio packets (`radio.send`, broadcast, no
 *                acknowledgement).
 *   motion       a patroller's move: `motion.start` begins it; the platform
 *                reports its end with tp_robot_moved() (ISR-safe).
 *   log          the log sink: bytes of COBS frames (`log.write`, a UART)
 *                and/or CAN frames (`can.send`); both are non-blocking and
 *                say how much room they have, so a frame is sent whole or
 *                stays queued in the logger.
 *   commands     bytes from the host (UART RX) or whole command records
 *                (CAN), handed over from the main loop with
 *                tp_robot_host_bytes() / tp_robot_host_record().
 *   random       32 random bits: the random policy's seed at boot (unless
 *                the deployment gives it: tp_robot_cfg.seed_from_port); the
 *                board also draws its transmit delays from it.
 *   clock        milliseconds since boot: the robot measures its rounds
 *                with it (tp_robot_stats.round_ms_max).  A board without a
 *                wall clock (QEMU in lockstep) counts its busy core time.
 *   loader       hand the robot over to its boot loader (the r-one's own,
 *                through its state page) in a mode of tp_log_loader_mode:
 *                asked for on the console (bx, bh, br), by the host command
 *                ENTER_LOADER, or by the board (the loader's radio
 *                PROGRAM_TIME).  It does not return when it succeeds; NULL:
 *                the robot has no loader to hand over to.
 *
 * What each board supplies, and which of these the r-one's custom IR
 * hardware must implement, is in docs/BOARDS.md.
 */
#ifndef TRIPATROL_PORT_H
#define TRIPATROL_PORT_H

#include <stddef.h>
#include <stdint.h>

#include "tripatrol/events.h"
#include "tripatrol/logcan.h"
#include "tripatrol/rxq.h"
#include "tripatrol/types.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Send one message: returns 1 when it was taken, 0 when the platform had
 * no room (the robot counts it; the core resends what matters). */
typedef struct tp_port_send {
    void *ctx;
    int (*send)(void *ctx, const uint8_t *data, uint8_t len);
} tp_port_send;

typedef struct tp_port_motion {
    void *ctx;
    void (*start)(void *ctx, const tp_move *m);
} tp_port_motion;

/* A byte sink (UART): room() bytes can be written now without blocking. */
typedef struct tp_port_bytes {
    void *ctx;
    size_t (*room)(void *ctx);
    void (*write)(void *ctx, const uint8_t *data, size_t len);
} tp_port_bytes;

/* A CAN sink: room() frames can be queued now. */
typedef struct tp_port_can {
    void *ctx;
    unsigned (*room)(void *ctx);
    void (*send)(void *ctx, const tp_can_frame *f);
} tp_port_can;

typedef struct tp_port_u32 {
    void *ctx;
    uint32_t (*get)(void *ctx);
} tp_port_u32;

typedef struct tp_port_loader {
    void *ctx;
    void (*enter)(void *ctx, uint8_t mode);
} tp_port_loader;

typedef struct tp_port {
    tp_rxq *ir_rx;      /* filled by the platform (may be NULL) */
    tp_rxq *radio_rx;   /* filled by the platform (may be NULL) */
    tp_port_send ir;    /* this round's beacon */
    tp_port_send radio; /* a radio packet */
    tp_port_motion motion;
    tp_port_bytes log;     /* COBS frames of log records */
    tp_port_can can;       /* CAN frames of log records */
    tp_port_u32 random;    /* 32 random bits */
    tp_port_u32 clock_ms;  /* milliseconds since boot */
    tp_port_loader loader; /* the boot loader to hand over to (may be NULL) */
} tp_port;

#ifdef __cplusplus
}
#endif

#endif /* TRIPATROL_PORT_H */
