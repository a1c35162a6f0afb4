/* recorder.c - the emulator's recorded robots, captured at emulator speed (recorder.h). */
#include "recorder.h"

#include <string.h>

#include "tripatrol/snapshot.h"

#define REC_OP_MESSAGE 0x05u /* the MCAP specification's opcode of a Message record */

/* v's low `bytes` bytes, little-endian (MCAP's byte order), at p. */
static void rec_le(uint8_t *p, uint64_t v, unsigned bytes)
{
#if defined(__BYTE_ORDER__) && __BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__
    memcpy(p, &v, bytes); /* the host's own order: one store */
#else
    unsigned i;
    for (i = 0; i < bytes; i++)
        p[i] = (uint8_t)(v >> (8u * i));
#endif
}

/* The ring's records, oldest first, into the chunk at time t; one that
 * finds no room stays in the ring (TP_REC_BLOCKED). */
static int rec_drain(tp_rec_bot *b, uint64_t t)
{
    while (b->log->count > 0) {
        uint8_t *m;
        size_t len;
        if (b->chunk_len > b->chunk_cap || b->chunk_cap - b->chunk_len <= TP_REC_MSG_HEAD ||
            b->index_len > b->index_cap || b->index_cap - b->index_len < TP_REC_INDEX_ENTRY)
            return TP_REC_BLOCKED;
        m = b->chunk + b->chunk_len;
        /* (0 when the record does not fit what is left) */
        len = tp_logger_peek(b->log, m + TP_REC_MSG_HEAD,
                             b->chunk_cap - b->chunk_len - TP_REC_MSG_HEAD);
        if (len == 0)
            return TP_REC_BLOCKED;
        tp_logger_drop(b->log);
        m[0] = (uint8_t)REC_OP_MESSAGE;
        rec_le(m + 1, (uint64_t)len + (TP_REC_MSG_HEAD - 9u), 8);
        rec_le(m + 9, b->channel, 2);
        rec_le(m + 11, b->seq, 4);
        rec_le(m + 15, t, 8);
        rec_le(m + 23, t, 8);
        rec_le(b->index + b->index_len, t, 8);
        rec_le(b->index + b->index_len + 8, b->chunk_len, 8);
        b->index_len += TP_REC_INDEX_ENTRY;
        b->chunk_len += (uint32_t)(TP_REC_MSG_HEAD + len);
        if (b->messages == 0 || t < b->t_first)
            b->t_first = t;
        if (b->messages == 0 || t > b->t_last)
            b->t_last = t;
        b->messages++;
        b->seq++;
        b->taken++;
    }
    return 0;
}

uint32_t tp_rec_index_cap(uint32_t chunk_cap)
{
    return (chunk_cap / (TP_REC_MSG_HEAD + TP_LOG_HDR_LEN) + 1u) * TP_REC_INDEX_ENTRY;
}

int tp_rec_bot_init(tp_rec_bot *b, tp_logger *log, const struct tp_node *node, const uint8_t *alive,
                    uint16_t channel, uint8_t *chunk, uint32_t chunk_cap, uint8_t *index,
                    uint32_t index_cap)
{
    if (chunk_cap < TP_REC_ROOM || index_cap < tp_rec_index_cap(chunk_cap))
        return -1;
    b->log = log;
    b->node = node;
    b->alive = alive;
    b->channel = channel;
    b->chunk = chunk;
    b->chunk_cap = chunk_cap;
    b->index = index;
    b->index_cap = index_cap;
    b->seq = 0;
    b->taken = 0;
    tp_rec_clear(b);
    return 0;
}

void tp_rec_clear(tp_rec_bot *b)
{
    b->chunk_len = 0;
    b->index_len = 0;
    b->messages = 0;
    b->t_first = b->t_last = 0;
}

int tp_rec_take(tp_rec_bot *b, uint64_t t)
{
    return rec_drain(b, t);
}

int tp_rec_before(tp_rec_bot *bots, int n, uint64_t t, uint8_t *flags)
{
    int i, blocked = 0;
    for (i = 0; i < n; i++) {
        tp_rec_bot *b = &bots[i];
        unsigned k, parts;
        flags[i] = 0;
        if ((b->alive != NULL && !*b->alive) || !tp_logger_snap_due(b->log, b->node))
            continue;
        if (b->chunk_len > b->chunk_cap || b->chunk_cap - b->chunk_len < TP_REC_ROOM) {
            flags[i] = TP_REC_BLOCKED; /* begun only where it can end */
            blocked++;
            continue;
        }
        parts = tp_logger_snap_parts(b->node);
        for (k = 0; k < parts; k++) {
            if (tp_logger_snap_part(b->log, b->node, k) != 0) {
                tp_logger_snap_cut(b->log);
                break;
            }
            if (rec_drain(b, t) != 0) {
                /* (TP_REC_ROOM holds a ring and every part: not met) */
                tp_logger_snap_cut(b->log);
                flags[i] = TP_REC_BLOCKED;
                blocked++;
                break;
            }
        }
        if (k == parts)
            tp_logger_snap_done(b->log);
    }
    return blocked;
}

int tp_rec_after(tp_rec_bot *bots, int n, uint64_t t, uint32_t full, uint8_t *flags)
{
    int i, flagged = 0;
    for (i = 0; i < n; i++) {
        tp_rec_bot *b = &bots[i];
        tp_logger_end_round(b->log, b->node);
        flags[i] = rec_drain(b, t) != 0 ? TP_REC_BLOCKED : b->chunk_len >= full ? TP_REC_FULL : 0;
        flagged += flags[i] != 0;
    }
    return flagged;
}
