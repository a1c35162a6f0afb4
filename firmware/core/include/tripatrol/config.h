/*
 * tripatrol/config.h - compile-time capacities and run-time defaults of the
 * firmware core.
 *
 * Every table of a robot has a fixed capacity chosen here; overflow is
 * handled by a documented rule and counted (docs/FIRMWARE.md), never
 * undefined.  A build may override any capacity with -DTP_...=N; the limits
 * checked below keep every index in 8 bits and every table within 32
 * slots.  The defaults fit the r-one
 * (platform.md: 12 neighbours kept, 4-round neighbour timeout) and keep
 * sizeof(tp_node) under 2 KB (tests/c/test_node.c checks it).
 */
#ifndef TRIPATROL_CONFIG_H
#define TRIPATROL_CONFIG_H

/* ---- capacities ------------------------------------------------------ */

/* Neighbour table: deployed triangulation neighbours (sides) plus robots
 * merely heard.  The r-one keeps 12. */
#ifndef TP_NBR_MAX
#define TP_NBR_MAX 12
#endif

/* Triangles a robot knows: the ones it owns, the ones it is a corner of and
 * the ones across a side of an owned triangle.  A corner of degree d is in
 * d triangles; each owned triangle adds at most one more. */
#ifndef TP_TRI_MAX
#define TP_TRI_MAX 24
#endif

/* Triangles one robot owns (deployment refuses more). */
#ifndef TP_OWNED_MAX
#define TP_OWNED_MAX 8
#endif

/* Owner side: the last reply to each of this many patrollers is kept, so
 * that a retried request is answered again instead of decided again. */
#ifndef TP_CACHE_MAX
#define TP_CACHE_MAX 4
#endif

/* Owner side: requests served in one round (more are dropped and counted;
 * the patrollers retry). */
#ifndef TP_REQ_PER_ROUND
#define TP_REQ_PER_ROUND 8
#endif

/* Radio packets sent in one round (replies first, then requests, then
 * owner state; what does not fit waits for the next round). */
#ifndef TP_RADIO_TX_MAX
#define TP_RADIO_TX_MAX 4
#endif

/* Channel budgets, TP_IR_PAYLOAD_MAX and TP_RADIO_PAYLOAD_MAX
 * (protocol/messages.json channels: the IR payload is 6 bytes including the
 * robot id; nRF24L01 packets of 32 bytes = 2 header + 30 data bytes). */
#include "tripatrol/proto_core.h"

/* ---- run-time defaults (tp_node_cfg) --------------------------------- */
#define TP_DEFAULT_NBR_TIMEOUT 4     /* rounds of silence that drop a neighbour */
#define TP_DEFAULT_ANNOUNCE_PERIOD 8 /* rounds between full owner-state announces */
#define TP_DEFAULT_PUBLISH_REPEAT 2  /* rounds a changed owner state is sent */
#define TP_DEFAULT_REPLY_TIMEOUT 3   /* patroller: rounds to wait for a reply */
#define TP_DEFAULT_MAX_RETRIES 6     /* patroller: resends before relocating */
#define TP_DEFAULT_CACHE_TTL 255     /* owner: rounds a cached reply answers retries */
#define TP_DEFAULT_CACHE_HOLD 32     /* owner: rounds before another patroller may evict it */
#define TP_DEFAULT_BACKOFF 4         /* patroller: rounds to wait after a refusal */
#define TP_DEFAULT_LOCATE_WAIT 4     /* patroller: rounds to wait for the corners */

/* ---- limits ---------------------------------------------------------- */
/* Tables of at most 32 slots: a lookup compares them all into a 32-bit
 * mask (tripatrol/idmatch.h). */
#if TP_NBR_MAX < 3 || TP_NBR_MAX > 32
#error "TP_NBR_MAX must be in 3..32"
#endif
#if TP_TRI_MAX < 1 || TP_TRI_MAX > 32
#error "TP_TRI_MAX must be in 1..32"
#endif
#if TP_OWNED_MAX < 1 || TP_OWNED_MAX > TP_TRI_MAX || TP_OWNED_MAX > 32
#error "TP_OWNED_MAX must be in 1..min(TP_TRI_MAX, 32)"
#endif
#if TP_CACHE_MAX < 1 || TP_CACHE_MAX > 250
#error "TP_CACHE_MAX must be in 1..250"
#endif
#if TP_TRI_MAX + TP_CACHE_MAX > 250
#error \
    "TP_TRI_MAX + TP_CACHE_MAX must be at most 250 (the wrap sweep's position is 8-bit and a full sweep must take < 16,384 rounds)"
#endif
#if TP_REQ_PER_ROUND < 1 || TP_REQ_PER_ROUND > 64
#error "TP_REQ_PER_ROUND must be in 1..64"
#endif
#if TP_RADIO_TX_MAX < 1 || TP_RADIO_TX_MAX > 16
#error "TP_RADIO_TX_MAX must be in 1..16"
#endif

#endif /* TRIPATROL_CONFIG_H */
