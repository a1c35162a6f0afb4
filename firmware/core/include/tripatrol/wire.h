/*
 * tripatrol/wire.h - the messages robots exchange, encoded and decoded.
 *
 * protocol/messages.json is the one description of these bytes (types,
 * fields, bit widths, ranges; the same schema as protocol/records.json);
 * protocol/messages.md explains it, and tests/test_firmware_protocol.py
 * checks these encoders and decoders against the table.  Multi-byte fields
 * are big-endian, bit fields most significant bit first; the first byte of
 * every message is its type code.
 *
 *   code type     chan   bytes  contents
 *   1    BEACON   IR     5      role, robot id, claims version
 *   2    OWNER    radio  16/27  sender, claims version, 1-2 owned triangles
 *                               (id, the two other corners, visit age, visits)
 *   3    REQUEST  radio  14     patroller -> owner: "where next from tri?",
 *                               with its sequence number and the arrival to record
 *   4    REPLY    radio  20     owner -> patroller: next triangle, its owner,
 *                               the side to cross and the far corner
 *   5    REFUSAL  radio  10     owner -> patroller: why not (reply_status)
 *
 * Decoding checks every length and field range and never reads past `len`.
 * It is context-free: whether a message names our own id or a triangle
 * impossible for us is checked by the node (node.c), which counts both.
 * Encoding checks the same ranges, so whatever the core sends decodes.
 */
#ifndef TRIPATROL_WIRE_H
#define TRIPATROL_WIRE_H

#include <stddef.h>
#include <stdint.h>

#include "tripatrol/bytes.h"
#include "tripatrol/config.h"
#include "tripatrol/types.h"

#ifdef __cplusplus
extern "C" {
#endif

/* The type codes (enum tp_msg_type: TP_MSG_BEACON .. TP_MSG_REFUSAL, and
 * TP_MSG_TYPES one more than the largest; a REPLY is a tp_reply with status
 * TP_REPLY_OK, a REFUSAL one with any other status), the lengths
 * (TP_WIRE_<TYPE>_LEN), the field offsets, the drop reasons and the reply
 * statuses are protocol/messages.json's and records.json's, generated: */
#include "tripatrol/proto_core.h"

/* the owner message's names here (proto_core.h: its REC field) */
#define TP_WIRE_OWNER_HDR_LEN TP_WIRE_OWNER_LEN(0)
#define TP_WIRE_OWNER_RECS_MAX TP_WIRE_OWNER_REC_MAX

/* Why a message was dropped (tp_drop: an index into tp_stats.drop; 0 =
 * accepted; tp_drop_name gives its name):
 *   TRUNCATED      empty, or shorter than its type needs
 *   OVERSIZED      longer than its channel or its type allows
 *   UNKNOWN_TYPE   type code not in tp_msg_type
 *   WRONG_CHANNEL  a beacon on the radio, a packet on IR
 *   BAD_FIELD      reserved bits set, value out of range, non-canonical
 *   OWN_ID         claims to come from this robot
 *   BAD_TRIANGLE   an impossible triangle (corners, id, sides)
 *   CONFLICT       contradicts what this robot owns or knows
 *
 * The status of a reply (enum tp_reply_status, tp_reply_status_name):
 *   OK         go to `next` across (side_a, side_b)
 *   NO_EXIT    the triangle has no live neighbour: stay
 *   NOT_OWNER  the robot asked does not own that triangle
 *   NOT_ALIVE  the owner hears neither other corner of it
 *   BUSY       the owner cannot keep another patroller's reply */

typedef struct tp_beacon {
    tp_robot_id id;
    uint8_t role; /* tp_role */
    uint8_t ver;  /* the sender's claims version (see OWNER) */
} tp_beacon;

typedef struct tp_owner_rec {
    tp_tri_id tri;
    tp_robot_id a, b; /* the two corners other than the sender, a < b */
    uint16_t age;     /* rounds since the last visit, <= TP_AGE_CAP, or TP_AGE_NEVER */
    tp_count visits;
} tp_owner_rec;

typedef struct tp_owner_msg {
    tp_robot_id sender;
    uint8_t ver;
    uint8_t n; /* 1..TP_WIRE_OWNER_RECS_MAX */
    tp_owner_rec rec[TP_WIRE_OWNER_RECS_MAX];
} tp_owner_msg;

typedef struct tp_request {
    tp_robot_id patroller, owner;
    uint8_t seq;
    uint8_t arrived; /* 1: record the arrival in `tri` (from `from`) first */
    tp_tri_id tri;   /* the triangle the patroller stands in */
    tp_tri_id from;  /* the triangle it came from, or TP_TRI_NONE */
    uint8_t since;   /* rounds since it arrived (arrived = 1), else 0 */
} tp_request;

typedef struct tp_reply {
    tp_robot_id owner, patroller;
    uint8_t seq;
    uint8_t status; /* tp_reply_status */
    tp_tri_id tri;  /* the triangle asked about */
    /* status OK only: */
    tp_tri_id next;
    tp_robot_id next_owner;
    tp_robot_id side_a, side_b; /* the side to cross, side_a < side_b */
    tp_robot_id apex;           /* the corner of `next` opposite that side */
} tp_reply;

typedef struct tp_msg {
    uint8_t type;       /* tp_msg_type (REPLY and REFUSAL both use u.reply) */
    union tp_msg_body { /* named: Python reads it through cffi */
        tp_beacon beacon;
        tp_owner_msg owner;
        tp_request request;
        tp_reply reply;
    } u;
} tp_msg;

/* Decode `len` bytes heard on `chan`.  Returns TP_DROP_NONE and fills *out,
 * or the reason for dropping (then *out is unspecified). */
tp_drop tp_wire_decode(uint8_t chan, const uint8_t *buf, size_t len, tp_msg *out);

/* Why a message on IR that is not a well-formed beacon is dropped (the
 * order of tp_wire_decode's checks; called by tp_wire_decode_beacon). */
tp_drop tp_wire_beacon_drop(const uint8_t *buf, size_t len);

/* The IR channel carries beacons only, and a robot hears a dozen a round:
 * these two are the whole IR path of tp_wire_decode / tp_wire_encode (same
 * checks, same drop reasons), callable without building a tp_msg.  The
 * decoder is inline: a beacon as robots send it is told by its length and
 * two bytes; anything else goes to tp_wire_beacon_drop. */
static inline tp_drop tp_wire_decode_beacon(const uint8_t *buf, size_t len, tp_beacon *out)
{
    if (len == TP_WIRE_BEACON_LEN && buf != 0 && buf[0] == TP_MSG_BEACON &&
        (buf[1] & 0x7Fu) == 0) { /* the role bit, no reserved ones */
        out->role = (uint8_t)(buf[1] >> 7);
        out->id = tp_get16(buf + 2);
        out->ver = buf[4];
        if (out->id != TP_ROBOT_NONE)
            return TP_DROP_NONE;
    }
    { /* (never TP_DROP_NONE: said so that a compiler knows *out is set) */
        const tp_drop d = tp_wire_beacon_drop(buf, len);
        return d != TP_DROP_NONE ? d : TP_DROP_BAD_FIELD;
    }
}
size_t tp_wire_encode_beacon(const tp_beacon *b, uint8_t *buf, size_t cap);

/* Most radio messages are OWNER messages: tp_wire_decode on the radio of
 * one whose first byte says TP_MSG_OWNER, into the owner message alone
 * (same checks, same drop reasons; a well-formed message of another type
 * gives TP_DROP_UNKNOWN_TYPE). */
tp_drop tp_wire_decode_owner(const uint8_t *buf, size_t len, tp_owner_msg *out);

/* Check a decoded or to-be-encoded message (the range rules of the table;
 * a REPLY must have status OK, a REFUSAL any other). */
tp_drop tp_wire_check(const tp_msg *m);

/* Encode into buf (capacity cap).  Returns the length, or 0 when the
 * message breaks a rule of tp_wire_check or does not fit. */
size_t tp_wire_encode(const tp_msg *m, uint8_t *buf, size_t cap);

/* The channel a message type travels on. */
uint8_t tp_wire_channel(uint8_t type);

/* The message type that carries a reply of this status. */
static inline uint8_t tp_wire_reply_type(uint8_t status)
{
    return status == TP_REPLY_OK ? (uint8_t)TP_MSG_REPLY : (uint8_t)TP_MSG_REFUSAL;
}

#ifdef __cplusplus
}
#endif

#endif /* TRIPATROL_WIRE_H */
