/*
 * tripatrol/logcodec.h - the log stream's codec: log records and host
 * commands, encoded and decoded, both ways, by the robot and the host alike.
 *
 * protocol/records.json is the one description of these bytes; the type
 * codes, lengths, field offsets, limits, enums and the record structs
 * (tp_log_rec, tp_log_cmd: member names are the field names) are generated
 * from it into proto_records.h (tools/gen_protocol.py, `make protocol`).
 * protocol/records.md explains it; tests/test_protocol_c.py checks this
 * codec against it (golden vectors both ways, random records, every rule).
 * Big-endian throughout.
 *
 *   record  code bytes     contents (after the 6-byte header)
 *   HELLO   1    25        protocol version and hash, role, capacities, round length,
 *                             the running image's length and CRC-32
 *   EVENT   2    16        one tp_event of the core's event sink (events.h)
 *   ROUND   3    13..229   end-of-round summary: alive neighbours, owned
 *                          triangles with their visit and edge counters
 *   DROPS   4    11..75    drop counters by reason (tp_drop), lost log records
 *   TEXT    5    7..250    a console line
 *   ACK     6    9         answer to a host command
 *   INPUT   7    8..250    black box: the messages a round's step takes in
 *   OUTPUT  8    19..51    black box: a digest of what the step sent and reported
 *   SNAP    9    11..250   black box: a part of a snapshot of the node (snapshot.h)
 *   MOVE_END 10  12        how a patroller's move ended (its navigation's report),
 *                             for which triangle, after how many rounds
 *
 *   header  type u8, robot u16, round u16, seq u8    (every record)
 *
 *   command      code bytes (header: type u8, robot u16 (65535 = all), token u8)
 *   HELLO_REQ    32   4     send a HELLO now
 *   PING         33   4     answered by an ACK
 *   SET_LOG      34   8     what to log and how often
 *   ENTER_LOADER 35   5     hand over to the boot loader
 *
 * On a byte stream every record is one frame (frame.h); on CAN it is
 * mapped to frames by logcan.h.  The robot's logger (logrec.h) queues
 * what this codec encodes.
 */
#ifndef TRIPATROL_LOGCODEC_H
#define TRIPATROL_LOGCODEC_H

#include <stddef.h>
#include <stdint.h>

#include "tripatrol/frame.h"
#include "tripatrol/proto_records.h"
#include "tripatrol/types.h"

#ifdef __cplusplus
extern "C" {
#endif

#define TP_LOG_MAX_LEN TP_FRAME_MAX_RECORD
/* INPUT parts a round may take: the part field's values */
#define TP_LOG_INPUT_PARTS (1u << TP_LOG_INPUT_PART_BITS)

/* Results of decoding (and of tp_logger_command): 0, or a negative
 * tp_log_status; tp_log_strerror says it in words. */
enum tp_log_status {
    TP_LOG_OK = 0,
    TP_LOG_ESHORT = -1, /* shorter than its type needs (or than a header) */
    TP_LOG_ELONG = -2,  /* longer than its type allows */
    TP_LOG_ETYPE = -3,  /* a type code this side does not know */
    TP_LOG_EFIELD = -4, /* a field out of its range, reserved bits set */
    TP_LOG_ENOTUS = -5  /* a command for another robot (tp_logger_command) */
};
/* A tp_log_status in words ("ok" for 0; NULL for a code it does not know). */
const char *tp_log_strerror(int rc);

/* A record of `type` from `robot` at `round`, every other field zero
 * (where each maker of a record starts). */
void tp_log_rec_start(tp_log_rec *r, uint8_t type, tp_robot_id robot, tp_time round);
/* The encoded length of r, or 0 when it breaks a rule (unknown type, a
 * count or value out of range, robot 65535). */
size_t tp_log_len(const tp_log_rec *r);
/* Encode r into buf (capacity cap).  Returns the length, or 0 when r
 * breaks a rule or does not fit. */
size_t tp_log_encode(const tp_log_rec *r, uint8_t *buf, size_t cap);
/* Decode one record (exactly len bytes): a tp_log_status; *out is filled
 * when TP_LOG_OK.  Every length and field is checked. */
int tp_log_decode(const uint8_t *buf, size_t len, tp_log_rec *out);

/* Encode a host command into buf (capacity cap): its length, or 0 when it
 * breaks a rule or does not fit. */
size_t tp_log_cmd_encode(const tp_log_cmd *c, uint8_t *buf, size_t cap);
/* Decode one host command (exactly len bytes): a tp_log_status. */
int tp_log_cmd_decode(const uint8_t *buf, size_t len, tp_log_cmd *out);

/* The rules both directions apply: a ROUND record's fields within their
 * ranges (1/0); the length of a command type (0: unknown). */
int tp_log_round_ok(const tp_log_round *o);
size_t tp_log_cmd_len(uint8_t type);

#ifdef __cplusplus
}
#endif

#endif /* TRIPATROL_LOGCODEC_H */
