/*
 * rone_ir.h - the r-one's infrared link, frame-compatible with the
 * robot's own firmware (roneos): the portable half.  Pure C over the
 * caller's tp_rone_ir; no registers (those are rone_ir_hw.h).
 *
 * The hardware.  8 emitters (emitter k at 45 k degrees counter-clockwise
 * from the robot's forward) share one 38 kHz carrier whose pulse width is
 * the power (0..255); 8 demodulating receivers (receiver i at
 * 22.5 + 45 i degrees).  A timer tick every 100 us sends and samples.
 *
 * The frame, in transmit order (one bit = 8 ticks = 800 us, 1250 bit/s):
 *
 *   start        1 bit   all emitters          at the frame's power
 *   orientation  8 bits  bit k: emitter k alone at the frame's power
 *   payload      P bits  byte 0 first, each byte LSB first; all
 *                        emitters, lit for 1, dark for 0
 *   check        C bits  LSB first, lit for 1 (tp_rone_ir_check)
 *   space        1 bit   dark
 *   range       21 slots one tick each, all emitters at the slot's power
 *                        (tp_rone_ir_slot_power: slot 0 and slot 20 dark)
 *
 * 8 (10 + P + C) + 21 ticks: (10 + P + C) x 0.8 ms + 2.1 ms.  A receiver
 * has no length field to go by, so P is a deployment's constant: every
 * robot must use the same (tripatrol's beacon: 40 bits).
 *
 * The check.  P < 9: C = P, the inverted payload byte 0 masked to P bits.
 * P >= 9: C = 16, a CRC-16 over ceil(P / 8) bytes (unused high bits of the
 * last byte zero): CRC-16/ARC's reflected table, init 0, no final XOR,
 * except that table entry 0 is 0x0001, so a message of zeros (a dark
 * frame) does not check.
 *
 * Receiving (tp_rone_ir_step, once per tick with the 8 receivers' sample).
 * One state machine for all receivers, as the r-one's.  Idle, a tick with
 * any receiver active is tick 0 (detection); bits are sampled at tick 4
 * mod 8 (mid-bit: start at 4, orientation bit k at 4 + 8 (k + 1), ...);
 * range slot s at tick 8 (10 + P + C) + s; at the tick after slot 20 the
 * frame is processed: the first receiver whose check is good defines the
 * message, the others with the same check and payload add their receiver
 * bit, the emitters they heard in the orientation bits and the range
 * slots they heard.  ONE message per frame (the r-one pushes one per
 * matching receiver).  A receiver with a good check but another payload
 * is counted (rx_other) and dropped.  What differs from the r-one, none of
 * it visible on the air:
 *   - a receiver takes part only where the frame's own light shows: lit
 *     at ticks 2..6 (the start bit), dark at the space bit's sample, lit
 *     in range slot 1 or 2 (full power, as far as the data bits carry).
 *     The check has a zero initial value, so another frame seen a whole
 *     bit early or late passes it as often as not (the bits shifted out
 *     and in are 0); such a window always fails one of the three.  The
 *     r-one's own 8-bit frames pass a shifted look just as easily;
 *   - a detection with no receiver lit through ticks 2..6 was no frame
 *     and is abandoned at once (rx_abandoned; the r-one stays deaf for a
 *     frame's time);
 *   - receiver r is checked in range slot 3 + r, so no tick computes all
 *     8 checks; the processing tick's own sample may start the next frame
 *     (the r-one looks again a tick later).
 *
 * What a message says.  bearing: where the sender is, in this robot's
 * frame: the centre of the longest run of adjacent receivers that heard it
 * (wrapping from 7 to 0; of equal runs the one through receiver 0 from 7,
 * else the one starting at the lowest receiver, as the r-one's scan
 * chooses).  A run of n receivers from i is centred at 16 (2 i + n) binary
 * units (256 a turn, counter-clockwise from forward: tp_bearing), exact,
 * no trigonometry: single receivers give odd multiples of 16, pairs
 * multiples of 32.  All 8 receivers: no bearing (TP_RONE_IR_F_NO_BEARING,
 * bearing 0).  orientation: where this robot is in the sender's frame, the
 * same rule over the emitter bits heard, emitter k at 32 k: a run of n from
 * k is centred at 16 (2 k + n - 1); none or all 8 heard:
 * TP_RONE_IR_F_NO_ORIENTATION, orientation 0.  range_mm: the range table's
 * millimetres of the highest slot heard (the weakest power that still
 * reached), 0 if none.
 *
 * Own frames.  A robot hears its own frame's reflections.  A frame heard
 * while this robot's own frame was on the air (at its detection or at its
 * start bit's sample: ours decodes only if it began by then) whose payload
 * is the one sent is an echo: counted (rx_echoes) and dropped, or
 * delivered with TP_RONE_IR_F_ECHO when cfg.echoes is set (the r-one keeps
 * them as obstacle data; tripatrol does not use them, and its core would
 * drop a beacon with its own id as a duplicate-id drop, a counter meant for
 * a real fault).
 *
 * Sending.  tp_rone_ir_send hands a payload over (from any context the
 * tick may pre-empt: a mailbox the tick empties); the tick puts it on the
 * air.  With cfg.backoff_ticks = 0 it starts at the next tick, as the
 * r-one's does.  Otherwise it listens first: while the receiver is busy
 * with a frame it waits, and once the receiver is idle again it waits a
 * further random 1..backoff_ticks ticks of silence (robots that waited for
 * the same frame then start apart, and the later one hears the earlier one
 * and waits again); after cfg.defer_max_ticks it goes whatever it hears
 * (tx_forced).  A frame's 40 bits take 55 ms; without listening two robots
 * of a 500 ms round collide about one time in five per pair.
 *
 * Contexts.  tp_rone_ir_step runs in the tick interrupt and calls
 * cfg.on_msg from there.  tp_rone_ir_send may run in a lower-priority
 * interrupt or the main loop.  Each counter has one writer.
 */
#ifndef TRIPATROL_RONE_IR_H
#define TRIPATROL_RONE_IR_H

#include <stddef.h>
#include <stdint.h>

#include "tripatrol/types.h"

#ifdef __cplusplus
extern "C" {
#endif

#define TP_RONE_IR_RECEIVERS 8u
#define TP_RONE_IR_EMITTERS 8u
#define TP_RONE_IR_TICK_US 100u
#define TP_RONE_IR_BIT_TICKS 8u   /* ticks per bit */
#define TP_RONE_IR_SAMPLE_TICK 4u /* a bit is sampled at this tick of its 8 */
#define TP_RONE_IR_ORIENT_BITS 8u
#define TP_RONE_IR_RANGE_SLOTS 21u /* one tick each */
#define TP_RONE_IR_CRC_FROM 9u     /* payloads of this many bits and more: CRC-16 */
#define TP_RONE_IR_CRC_BITS 16u
#define TP_RONE_IR_PAYLOAD_BITS_MAX 48u
#define TP_RONE_IR_PAYLOAD_MAX 6u /* bytes */
#define TP_RONE_IR_POWER_MAX 255u
#define TP_RONE_IR_ALL 0xFFu /* every emitter / receiver */

/* ---- the frame ------------------------------------------------------------ */

/* C, the check's bits, for a payload of p bits (0 for p = 0 or p > 48). */
unsigned tp_rone_ir_check_bits(unsigned p);
/* The check of a payload of p bits (ceil(p / 8) bytes, unused bits zero). */
uint16_t tp_rone_ir_check(const uint8_t *payload, unsigned p);
/* Ticks of a whole frame: 8 (10 + p + C) + 21 (0 for a bad p). */
unsigned tp_rone_ir_frame_ticks(unsigned p);
/* The power emitted in range slot s (0..20; 0 for slots 0 and 20, which
 * the r-one leaves dark) and the range table's millimetres of slot s (how
 * far that slot's power carries; slot 20's table power is 80, 120 mm, but
 * it never goes out). */
uint8_t tp_rone_ir_slot_power(unsigned s);
uint16_t tp_rone_ir_slot_range_mm(unsigned s);

/* What the emitters do for one tick: `mask` bit k = emitter k enabled,
 * lit at `power` (0: dark, whatever the mask). */
typedef struct tp_rone_ir_emit {
    uint8_t mask;
    uint8_t power;
} tp_rone_ir_emit;

/* A frame ready to go out. */
typedef struct tp_rone_ir_frame {
    uint8_t data[TP_RONE_IR_PAYLOAD_MAX];
    uint16_t check;
    uint8_t bits;  /* P */
    uint8_t power; /* of the start, orientation and payload bits */
} tp_rone_ir_frame;

/* Fill f with a payload of p bits (ceil(p / 8) bytes of data) and its
 * check.  Returns 0, or -1 for a bad p or power 0, or unused bits set. */
int tp_rone_ir_frame_build(tp_rone_ir_frame *f, const uint8_t *data, unsigned p, uint8_t power);
/* The transmit schedule: the emitters in tick t of the frame (t = 0 is the
 * start bit's first tick); past the end, idle: {0xFF, 0}. */
tp_rone_ir_emit tp_rone_ir_frame_emit(const tp_rone_ir_frame *f, unsigned t);

/* ---- decoding -------------------------------------------------------------- */
#define TP_RONE_IR_F_NO_BEARING 0x01u     /* all 8 receivers: bearing 0 */
#define TP_RONE_IR_F_NO_ORIENTATION 0x02u /* no emitter, or all 8: orientation 0 */
#define TP_RONE_IR_F_ECHO 0x04u           /* our own frame (cfg.echoes only) */

/* The longest run of adjacent set bits of an 8-bit ring (ties as above):
 * its first bit (*start) and length (*len, 0..8). */
void tp_rone_ir_run(uint8_t bits, unsigned *start, unsigned *len);
/* Bearing of a receiver set: 0 and *b, or -1 (none, or all 8) and *b = 0. */
int tp_rone_ir_bearing(uint8_t receivers, tp_bearing *b);
/* Orientation of an emitter set: 0 and *o, or -1 (none, or all 8), *o = 0. */
int tp_rone_ir_orientation(uint8_t emitters, tp_bearing *o);
/* Millimetres of the highest range slot in bits (bit s = slot s), 0 if none. */
uint16_t tp_rone_ir_range_mm(uint32_t range_bits);

/* ---- the driver ------------------------------------------------------------ */

/* One frame heard. */
typedef struct tp_rone_ir_msg {
    uint8_t data[TP_RONE_IR_PAYLOAD_MAX];
    uint8_t len;         /* ceil(P / 8); bits above P are zero */
    uint8_t receivers;   /* bit r: receiver r heard it */
    uint8_t emitters;    /* bit k: the sender's emitter k was heard (orientation bits) */
    uint8_t flags;       /* TP_RONE_IR_F_* */
    uint32_t range_bits; /* bit s: range slot s heard */
    tp_bearing bearing;
    tp_bearing orientation;
    uint16_t range_mm;
} tp_rone_ir_msg;

typedef void (*tp_rone_ir_fn)(void *ctx, const tp_rone_ir_msg *m);

typedef struct tp_rone_ir_cfg {
    uint8_t payload_bits;     /* P, 1..48: the deployment's */
    uint8_t power;            /* 1..255: start, orientation, payload (255) */
    uint8_t echoes;           /* 1: deliver own frames flagged; 0: count and drop */
    uint8_t backoff_ticks;    /* 0: send at once; else listen, back off 1..this */
    uint16_t defer_max_ticks; /* the longest a frame waits to go out (ticks; 0: four frames) */
    uint32_t seed;            /* the backoff's random numbers */
    tp_rone_ir_fn on_msg;     /* from the tick; may be NULL */
    void *ctx;
} tp_rone_ir_cfg;

typedef struct tp_rone_ir_stats {
    uint32_t tx_frames;     /* frames put on the air */
    uint32_t tx_busy;       /* send refused: a frame still waiting or going out */
    uint32_t tx_rejected;   /* send of the wrong length, or with unused bits set */
    uint32_t tx_deferred;   /* frames that waited for the channel to fall quiet */
    uint32_t tx_forced;     /* frames that went after defer_max_ticks anyway */
    uint32_t rx_frames;     /* frames heard from others (delivered) */
    uint32_t rx_echoes;     /* our own frames heard (delivered only with cfg.echoes) */
    uint32_t rx_bad;        /* frames no receiver got a good check of */
    uint32_t rx_other;      /* receivers with a good check of another payload (dropped) */
    uint32_t rx_abandoned;  /* detections with a dark start bit: no frame */
    uint32_t rx_no_bearing; /* frames heard on all 8 receivers */
} tp_rone_ir_stats;

/* The receiver's state: samples kept as bytes of the 8 receivers (bit r =
 * receiver r) where the message ORs over receivers, per receiver where
 * each is checked on its own. */
typedef struct tp_rone_ir_rx {
    uint16_t t;    /* ticks since detection; 0xFFFF: idle */
    uint8_t echo;  /* detected while our frame was on the air */
    uint8_t start; /* receivers lit through the start bit */
    uint8_t space; /* receivers lit in the space bit */
    uint8_t set;   /* receivers of the message so far (judged in the range slots) */
    uint8_t first; /* the receiver that defines it */
    uint8_t orient[TP_RONE_IR_ORIENT_BITS];                     /* sample of orientation bit k */
    uint8_t range[TP_RONE_IR_RANGE_SLOTS];                      /* sample of range slot s */
    uint8_t data[TP_RONE_IR_RECEIVERS][TP_RONE_IR_PAYLOAD_MAX]; /* per receiver */
    uint16_t check[TP_RONE_IR_RECEIVERS];
    uint8_t echo_data[TP_RONE_IR_PAYLOAD_MAX]; /* what we were sending */
} tp_rone_ir_rx;

typedef struct tp_rone_ir {
    tp_rone_ir_cfg cfg;
    uint8_t check_bits; /* C */
    uint8_t bytes;      /* ceil(P / 8) */
    uint16_t frame_ticks;
    /* the mailbox: send fills it while `full` is 0, the tick empties it */
    volatile uint8_t full;
    volatile uint8_t mail[TP_RONE_IR_PAYLOAD_MAX];
    /* the transmitter (the tick's) */
    uint8_t tx_state; /* TP_RONE_IR_TX_* */
    uint8_t on_air;   /* the emission of this tick belongs to a frame */
    uint8_t backoff;  /* ticks of silence still to wait */
    uint16_t tx_t;    /* next tick of the frame to emit */
    uint16_t waited;  /* ticks the frame has waited */
    uint32_t rng;
    tp_rone_ir_frame frame;
    tp_rone_ir_rx rx;
    tp_rone_ir_msg msg; /* the message handed to on_msg (kept off the stack) */
    tp_rone_ir_stats stats;
} tp_rone_ir;

#define TP_RONE_IR_TX_IDLE 0u
#define TP_RONE_IR_TX_WAIT 1u /* a frame taken, waiting for quiet */
#define TP_RONE_IR_TX_ON 2u   /* on the air */

/* Defaults for p payload bits: power 255, echoes dropped, no listening
 * (the r-one's behaviour), defer_max_ticks four frames, seed 1. */
void tp_rone_ir_cfg_default(tp_rone_ir_cfg *cfg, unsigned p);
/* 0, or -1 (bad payload_bits or power; ir is then unusable). */
int tp_rone_ir_init(tp_rone_ir *ir, const tp_rone_ir_cfg *cfg);
/* Hand a payload over: 1 taken, 0 busy (a frame waiting or on the air),
 * -1 rejected (len is not ceil(P / 8), or bits above P are set).  The
 * bytes are copied. */
int tp_rone_ir_send(tp_rone_ir *ir, const uint8_t *data, size_t len);
/* One tick: `heard` has bit r set when receiver r is active now.  Returns
 * what the emitters must do from the next tick on (the caller applies it
 * at the start of the next tick, before sampling, so the edges do not
 * jitter with this function's run time). */
tp_rone_ir_emit tp_rone_ir_step(tp_rone_ir *ir, uint8_t heard);
/* 1 while a frame waits or is on the air (or sits in the mailbox). */
int tp_rone_ir_busy(const tp_rone_ir *ir);

/* A point where a test may let the tick run in the middle of
 * tp_rone_ir_send (the tick pre-empts it on a robot).  Empty on a robot. */
#ifndef TP_RONE_IR_PREEMPT
#define TP_RONE_IR_PREEMPT(ir, where) ((void)0)
#endif

#ifdef __cplusplus
}
#endif

#endif /* TRIPATROL_RONE_IR_H */
