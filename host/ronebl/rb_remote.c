/* rb_remote.c - ronebl's radio remote: the CRC table, the segments that
 * differ, the queries answered (ronebl.h).  Called by rb_loader.c, which
 * owns the mode. */
#include <string.h>

#include "ronebl.h"

void rb_remote_start(rb_remote *r, const tp_flash_ops *f, rb_out *o)
{
    memset(r, 0, sizeof *r);
    rb_crc_table(f, r->local);
    rb_text(o, TP_RONEBL_LINE_LOCAL_CRC "\n");
}

/* ronebl's own tables: which segments differ (from the local table) */
static void mark_needed(rb_remote *r)
{
    uint32_t s;
    for (s = 0; s < RB_SEGMENTS; s++)
        r->needed[s] = r->local[s] != rb_table_word(r->recv, s);
}

static int lowest_needed(const rb_remote *r)
{
    uint32_t s;
    for (s = 0; s < RB_SEGMENTS; s++)
        if (r->needed[s])
            return (int)s;
    return -1;
}

/* the whole program area's table again: finished when nothing differs */
static int check_all(rb_remote *r, const tp_flash_ops *f)
{
    rb_crc_table(f, r->local);
    mark_needed(r);
    return lowest_needed(r) < 0;
}

/* the segment last written to: its CRC again, and no longer needed if it matches */
static int check_segment(rb_remote *r, const tp_flash_ops *f, uint32_t s)
{
    r->local[s] = rb_segment_crc(f, s);
    if (r->local[s] != rb_table_word(r->recv, s))
        return 0;
    r->needed[s] = 0;
    return 1;
}

static void take_table(rb_remote *r, const tp_flash_ops *f, const uint8_t *pkt, rb_out *o)
{
    const uint32_t at = (uint32_t)pkt[1] * RB_DATA;
    uint32_t i, w;
    for (i = 0; i < RB_DATA && at + i < RB_TABLE_BYTES; i++) {
        r->recv[at + i] = pkt[RB_HEAD + i];
        r->table_bytes++; /* repeats count too */
    }
    for (w = 0; w < RB_TABLE_WORDS && rb_table_word(r->recv, w) != 0; w++)
        ;
    if (r->table_bytes < RB_TABLE_BYTES && w < RB_TABLE_WORDS)
        return; /* not complete by either rule */
    if (rb_crc32(0, r->recv, 4u * RB_SEGMENTS) != rb_table_word(r->recv, RB_SEGMENTS))
        return; /* checked again with the next chunk */
    rb_text(o, TP_RONEBL_LINE_TABLE_COMPLETE "\n");
    r->table_done = 1;
    mark_needed(r);
    /* each segment that differs erased once, before any of it comes */
    for (w = 0; w < RB_SEGMENTS; w++) {
        uint32_t pg;
        if (!r->needed[w])
            continue;
        for (pg = 0; pg < RB_SEG_SIZE; pg += RB_PAGE)
            (void)f->erase(f->ctx, w * RB_SEG_SIZE + pg);
    }
}

static void reply(rb_remote *r, uint8_t what, uint8_t host, uint8_t id, rb_out *o)
{
    uint8_t *p = rb_emit(o);
    if (p == 0)
        return;
    /* ronebl's own subnet, 0 in a remote */
    rb_pack(p, TP_RONEBL_TYPE_QUERY, TP_RONEBL_RADIO_SUBNET_DEFAULT, what, host, id);
    r->replies++;
}

static void take_query(rb_remote *r, const tp_flash_ops *f, const uint8_t *pkt, uint8_t id, rb_out *o)
{
    int s;
    if (pkt[2] != id)
        return;
    if (!r->table_done) {
        reply(r, TP_RONEBL_RADIO_QUERY_CRC_TABLE, pkt[3], id, o);
        return;
    }
    (void)check_segment(r, f, r->last_segment);
    s = lowest_needed(r);
    if (s >= 0)
        reply(r, (uint8_t)s, pkt[3], id, o);
    else
        r->finished = (uint8_t)check_all(r, f); /* finished: it answers no more */
}

static void take_segment(rb_remote *r, const tp_flash_ops *f, const uint8_t *pkt, rb_out *o)
{
    const uint32_t s = pkt[1], sub = pkt[2];
    const uint32_t addr = s * RB_SEG_SIZE + sub * RB_DATA;
    const uint32_t n = sub == RB_LAST_SUB ? RB_LAST_BYTES : RB_DATA;
    uint32_t i;
    if (!r->table_done)
        return;
    if (s >= RB_SEGMENTS || sub > RB_LAST_SUB) {
        r->dropped++; /* ronebl would index out of its tables */
        return;
    }
    if (!r->needed[s])
        return;
    /* over what the erase left, or an earlier copy of the same bytes */
    for (i = 0; i < n; i += 4u)
        (void)f->program(f->ctx, addr + i, rb_table_word(pkt + RB_HEAD + i, 0));
    r->written++;
    r->last_segment = (uint8_t)s;
    if (sub != RB_LAST_SUB)
        return;
    if (check_segment(r, f, s)) {
        r->received++;
        rb_text(o, TP_RONEBL_LINE_SEGMENT_RECEIVED);
        rb_dec(o, s);
        rb_text(o, TP_RONEBL_LINE_SEGMENT_RECEIVED_1 "\n");
        if (lowest_needed(r) < 0)
            r->finished = (uint8_t)check_all(r, f);
    } else {
        r->corrupted++;
        rb_text(o, TP_RONEBL_LINE_SEGMENT_CORRUPTED);
        rb_dec(o, s);
        rb_text(o, TP_RONEBL_LINE_SEGMENT_CORRUPTED_1 "\n");
    }
}

/* returns 1 when the remote has just finished */
int rb_remote_packet(rb_remote *r, const tp_flash_ops *f, const uint8_t *pkt, uint8_t id, rb_out *o)
{
    if (r->finished)
        return 0;
    switch (pkt[0] & TP_RONEBL_RADIO_TYPE_MASK) {
    case TP_RONEBL_TYPE_CRC_TABLE:
        if (!r->table_done)
            take_table(r, f, pkt, o);
        break;
    case TP_RONEBL_TYPE_QUERY:
        take_query(r, f, pkt, id, o);
        break;
    case TP_RONEBL_TYPE_SEGMENTS:
        take_segment(r, f, pkt, o);
        break;
    default:
        break; /* REBOOT too: an unfinished remote ignores it */
    }
    if (r->finished) {
        rb_text(o, TP_RONEBL_LINE_ALL_RECEIVED "\n");
        return 1;
    }
    return 0;
}
