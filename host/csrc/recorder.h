/*
 * recorder.h - the emulator's recorded robots, captured at emulator speed
 * (host only; tripatrol.sim.record drives it, tripatrol.logs.chunkfile
 * writes what it captures).
 *
 * A recorded robot's logger (its black box on) fills its ring during the
 * world's round.  tp_rec_after, after the round, adds the logger's
 * end-of-round records and empties the ring into the robot's open chunk:
 * each record becomes one MCAP Message record of the file's /records
 * channel (the layout of the MCAP specification: opcode, length, channel,
 * sequence, log time, publish time, the record's bytes), stamped with the
 * round's time, and its (log time, offset) goes into the chunk's message
 * index.  Python compresses and writes a chunk when it is full or a flush
 * is due, then clears it (tp_rec_clear).
 *
 * Nothing is decoded or framed here: the records are the firmware logger's
 * own bytes (tp_log_encode made them), and a reader decodes them when the
 * file is read.  That is what makes recording cost about what the
 * emulator's own step costs: the capture path for a serial port frames,
 * deframes and decodes every record, and writes a decoded copy of each.
 */
#ifndef TRIPATROL_RECORDER_H
#define TRIPATROL_RECORDER_H

#include <stddef.h>
#include <stdint.h>

#include "tripatrol/logrec.h"
#include "tripatrol/node.h"
#include "tripatrol/snapshot.h"

/* An MCAP Message record's bytes before its data: opcode (1), record
 * length (8), channel id (2), sequence (4), log time (8), publish time (8). */
#define TP_REC_MSG_HEAD 31u
/* A message index entry: log time (8), offset in the chunk (8). */
#define TP_REC_INDEX_ENTRY 16u
/* What a whole ring takes in a chunk: its bytes, and a message head for
 * each of the most records it holds (each takes its length byte and at
 * least a header there). */
#define TP_REC_RING_BYTES (TP_LOG_RING + (TP_LOG_RING / (TP_LOG_HDR_LEN + 1u)) * TP_REC_MSG_HEAD)
/* A snapshot's parts, at most (TP_SNAP_MAX bytes, TP_LOG_SNAP_DATA_MAX a part). */
#define TP_REC_SNAP_PARTS ((TP_SNAP_MAX + TP_LOG_SNAP_DATA_MAX - 1u) / TP_LOG_SNAP_DATA_MAX)
/* The room a chunk must have for a robot's round to start: a whole ring,
 * and a snapshot's parts drained one by one after it.  An empty chunk of
 * at least this much takes anything one round gives it. */
#define TP_REC_ROOM (TP_REC_RING_BYTES + TP_REC_SNAP_PARTS * (TP_LOG_MAX_LEN + TP_REC_MSG_HEAD))

/* A robot's flag after tp_rec_before/after: its chunk is to be written
 * (FULL: it holds `full` bytes or more; BLOCKED: it had no room, and the
 * call is to be made again for that robot once the chunk is written). */
#define TP_REC_FULL 1
#define TP_REC_BLOCKED 2

typedef struct tp_rec_bot {
    tp_logger *log;             /* the robot's logger, its black box on */
    const struct tp_node *node; /* the robot's node */
    const uint8_t
        *alive;       /* the world's flag: a silent robot takes no snapshot (NULL: always alive) */
    uint16_t channel; /* the /records channel's id in the robot's file */
    uint8_t *chunk;   /* the open chunk's records */
    uint32_t chunk_cap, chunk_len;
    uint8_t *index; /* its message index entries */
    uint32_t index_cap, index_len;
    uint32_t messages;        /* in the open chunk */
    uint64_t t_first, t_last; /* their log times, least and greatest */
    uint32_t seq;             /* the next /records message's sequence number in the file */
    uint32_t taken;           /* records taken from the logger so far */
} tp_rec_bot;

/* A robot to record, its chunk in chunk[0..chunk_cap) (at least
 * TP_REC_ROOM) and its index in index[0..index_cap) (at least
 * tp_rec_index_cap(chunk_cap)), caller-owned.  -1 when they are smaller. */
int tp_rec_bot_init(tp_rec_bot *b, tp_logger *log, const struct tp_node *node, const uint8_t *alive,
                    uint16_t channel, uint8_t *chunk, uint32_t chunk_cap, uint8_t *index,
                    uint32_t index_cap);

/* The index room a chunk of chunk_cap bytes needs (each message takes at
 * least a message head and a record header). */
uint32_t tp_rec_index_cap(uint32_t chunk_cap);

/* Before the world's round: each live robot's snapshot when one is due
 * (its parts drained one by one, as a robot drains them), into its chunk
 * at time t (the round's); flags[i] as above.  The number of robots
 * BLOCKED (their snapshot not begun). */
int tp_rec_before(tp_rec_bot *bots, int n, uint64_t t, uint8_t *flags);

/* After the round: each robot's end-of-round records (tp_logger_end_round)
 * and everything in its ring, into its chunk at time t; flags[i] as above
 * (a BLOCKED robot's records left in its ring: tp_rec_take them once its
 * chunk is written).  The number of robots flagged. */
int tp_rec_after(tp_rec_bot *bots, int n, uint64_t t, uint32_t full, uint8_t *flags);

/* Everything in one robot's ring, into its chunk at time t.  0, or
 * TP_REC_BLOCKED (what did not fit is left in the ring). */
int tp_rec_take(tp_rec_bot *b, uint64_t t);

/* The open chunk was written: start an empty one. */
void tp_rec_clear(tp_rec_bot *b);

#endif /* TRIPATROL_RECORDER_H */
