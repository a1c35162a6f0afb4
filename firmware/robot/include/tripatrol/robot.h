/*
 * tripatrol/robot.h - a running robot: the patrol core, its logger and the
 * round loop over a platform's port (port.h).
 *
 * A board holds one tp_robot (static, in .bss), fills a tp_port with its
 * drivers and runs:
 *
 *   tp_robot_cfg cfg;
 *   tp_robot_cfg_default(&cfg, id, TP_ROLE_MAPPING);
 *   tp_robot_init(&robot, &cfg, &port);         HELLO queued
 *   tp_node_add_neighbour(&robot.node, ...);    deployment, as for any tp_node
 *   SysTick:   tp_robot_tick(&robot);           every round_ms
 *   main loop: for (;;) { tp_robot_poll(&robot); wait for an interrupt; }
 *
 * A round (tp_robot_round): the messages the port's queues hold become the
 * inbox (IR first, then radio, each in arrival order; at most
 * TP_ROBOT_INBOX_MAX, the rest stay queued for the next round), the core
 * steps, the beacon, the radio packets and a move go out through the port,
 * the logger adds its end-of-round records, and as many queued records as
 * the sinks have room for are sent.  Nothing here blocks or allocates;
 * every buffer is inside tp_robot.
 */
#ifndef TRIPATROL_ROBOT_H
#define TRIPATROL_ROBOT_H

#include <stddef.h>
#include <stdint.h>

#include "tripatrol/console.h"
#include "tripatrol/frame.h"
#include "tripatrol/logrec.h"
#include "tripatrol/node.h"
#include "tripatrol/port.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Messages one round takes from the port's queues. */
#ifndef TP_ROBOT_INBOX_MAX
#define TP_ROBOT_INBOX_MAX 32
#endif
#if TP_ROBOT_INBOX_MAX < 1 || TP_ROBOT_INBOX_MAX > 255
#error "TP_ROBOT_INBOX_MAX must be in 1..255"
#endif

/* Black box: ring and sink bytes a round keeps free, beyond its snapshot,
 * its INPUT and an EVENT per message, for its OUTPUT, its end-of-round
 * records and the room a sink wastes when the next record does not fit;
 * a snapshot that would eat into them waits for a quieter round. */
#ifndef TP_ROBOT_LOG_RESERVE
#define TP_ROBOT_LOG_RESERVE (2u * TP_LOG_MAX_LEN)
#endif

/* 0: a platform without a CAN sink (an r-one, whose CAN0 pins are IR
 * receivers): port.can is never used, and the CAN framing is not linked. */
#ifndef TP_ROBOT_CAN
#define TP_ROBOT_CAN 1
#endif

typedef struct tp_robot_cfg {
    tp_node_cfg node;
    uint16_t round_ms;      /* the round length the HELLO record reports */
    uint8_t seed_from_port; /* 1 (default): node.seed is drawn from the
                               port's random source; 0: node.seed is kept
                               (a deployment that gives every robot its
                               seed, as the emulator's world does) */
    uint32_t image_len;     /* the running image: its bytes in flash and */
    uint32_t image_crc;     /* their CRC-32, for HELLO (0, 0: not known) */
} tp_robot_cfg;

typedef struct tp_robot_stats {
    uint32_t rounds;
    uint32_t ir_unsent, radio_unsent; /* the port had no room */
    uint32_t log_frames, can_frames;  /* sent to the sinks */
    uint32_t host_commands, host_bad; /* commands applied / frames refused */
    uint32_t late;                    /* ticks skipped: rounds fell behind */
    uint32_t log_unsendable;          /* records no sink could carry (dropped) */
    uint32_t round_ms_max;            /* the longest round, by the port's clock */
    uint32_t loader_refused;          /* asked to enter the loader: none, or it returned */
} tp_robot_stats;

typedef struct tp_robot {
    tp_node node;
    tp_logger log;
    tp_port port;
    tp_robot_stats stats;
    /* Written by interrupts only: */
    volatile uint8_t ticks; /* rounds the tick asked for (wraps) */
    volatile uint8_t moved; /* the port reported a move ended (TP_MOVED_*) */
    /* Written by the main loop only (so no update of one is lost): */
    uint8_t ticks_run;    /* ticks answered */
    tp_frame_decoder cmd; /* host commands arriving as bytes */
    tp_console console;   /* and the console's command lines among them */
    tp_rx rx[TP_ROBOT_INBOX_MAX];
    tp_outbox out;
    tp_tri_id move_to;    /* the last move started (TP_TRI_NONE: none), for MOVE_END */
    uint16_t move_rounds; /* rounds since it started (saturating) */
} tp_robot;

void tp_robot_cfg_default(tp_robot_cfg *cfg, tp_robot_id id, uint8_t role);

/* Initialise the node (tp_node_init rules) and the logger, wire the core's
 * events into the logger and queue a HELLO.  With cfg->seed_from_port the
 * random policy's seed is 64 bits from the port's random source (when it
 * has one).  TP_NODE_EINVAL on a bad cfg. */
int tp_robot_init(tp_robot *r, const tp_robot_cfg *cfg, const tp_port *port);

/* ISR-safe: a round is due / the move asked for is done (in the triangle
 * asked for) / has ended, and how (TP_MOVED_*, io.h: a navigation layer's
 * verdict). */
void tp_robot_tick(tp_robot *r);
void tp_robot_moved(tp_robot *r);
void tp_robot_move_ended(tp_robot *r, uint8_t how);

/* Run one round now (boards that keep the time themselves, the tether). */
void tp_robot_round(tp_robot *r);

/* A tick came that no round has answered yet (a board's sleep test). */
int tp_robot_due(const tp_robot *r);

/* Run the rounds that are due and send what the log sinks have room for.
 * Returns the rounds run. */
int tp_robot_poll(tp_robot *r);

/* Send queued log records while the sinks have room (also part of poll).
 * With both a UART and a CAN sink every record goes to both, when both
 * have room for it. */
void tp_robot_drain_log(tp_robot *r);

/* Commands from the host: bytes of COBS frames (a UART), or one whole
 * command record (CAN, reassembled by its driver).  Main loop only, never
 * from an interrupt: they queue answers in the logger the loop drains (an
 * interrupt handler buffers the bytes, as firmware/boards/lm3s does). */
void tp_robot_host_bytes(tp_robot *r, const uint8_t *data, size_t len);
void tp_robot_host_record(tp_robot *r, const uint8_t *rec, size_t len);

/* Hand the robot over to its boot loader in a mode of tp_log_loader_mode:
 * a TEXT record says so, the log is drained into the sinks (what they
 * take now), then the port's loader.enter, which does not return when it
 * succeeds.  The console and ENTER_LOADER come here; a board calls it for
 * the loader's own radio request.  Main loop only.  Returns (counted in
 * stats.loader_refused) when the port has no loader or it failed. */
void tp_robot_enter_loader(tp_robot *r, uint8_t mode, const char *why);

#ifdef __cplusplus
}
#endif

#endif /* TRIPATROL_ROBOT_H */
