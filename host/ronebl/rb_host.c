/* rb_host.c - ronebl's radio host: PROGRAM_TIME, the CRC table, a query
 * per robot answered with what it asks for, REBOOT (ronebl.h).  Called
 * by rb_loader.c, which owns the mode. */
#include "ronebl.h"

/* the next time has come (wrap-safe) */
static int due(uint32_t now_ms, uint32_t at_ms)
{
    return (int32_t)(now_ms - at_ms) >= 0;
}

static void send_table(rb_host *h, rb_out *o)
{
    uint8_t bytes[RB_TABLE_BYTES];
    uint32_t c, i;
    for (i = 0; i < RB_TABLE_WORDS; i++) {
        bytes[4 * i] = (uint8_t)h->table[i];
        bytes[4 * i + 1] = (uint8_t)(h->table[i] >> 8);
        bytes[4 * i + 2] = (uint8_t)(h->table[i] >> 16);
        bytes[4 * i + 3] = (uint8_t)(h->table[i] >> 24);
    }
    for (c = 0; c < RB_CHUNKS; c++) {
        uint8_t *p = rb_emit(o);
        if (p == 0)
            continue;
        rb_pack(p, TP_RONEBL_TYPE_CRC_TABLE, h->subnet, (uint8_t)c, 0, h->id);
        for (i = 0; i < RB_DATA && c * RB_DATA + i < RB_TABLE_BYTES; i++)
            p[RB_HEAD + i] = bytes[c * RB_DATA + i]; /* the last chunk zero-filled */
        h->sent.crc_table++;
    }
}

/* the host sends its own program area */
static void send_segment(rb_host *h, const tp_flash_ops *f, uint8_t seg, rb_out *o)
{
    uint32_t sub, dots = 0;
    for (sub = 0; sub < RB_SUBS; sub++) {
        const uint32_t off = sub * RB_DATA;
        const uint32_t n = off + RB_DATA <= RB_SEG_SIZE ? RB_DATA : RB_SEG_SIZE - off;
        uint8_t *p = rb_emit(o);
        if (p != 0) {
            rb_pack(p, TP_RONEBL_TYPE_SEGMENTS, h->subnet, seg, (uint8_t)sub, h->id);
            f->read(f->ctx, (uint32_t)seg * RB_SEG_SIZE + off, p + RB_HEAD, n);
            h->sent.segments++;
        }
        /* a dot for every dot_bytes sent (the last packet's 28 counted whole) */
        if ((sub + 1u) * RB_DATA - dots * TP_RONEBL_RADIO_DOT_BYTES >= TP_RONEBL_RADIO_DOT_BYTES) {
            rb_text(o, ".");
            dots++;
        }
    }
}

void rb_host_start(rb_host *h, const tp_flash_ops *f, uint8_t id, uint32_t subnet, uint8_t id_min,
                   uint8_t id_max, uint32_t now_ms, rb_out *o)
{
    const uint32_t window = h->window_ms;
    rb_airtime zero = {0, 0, 0, 0, 0, 0};
    h->phase = RB_H_PROGRAM_TIME;
    h->id = id;
    h->subnet = (uint8_t)(subnet & 3u);
    h->id_min = id_min;
    h->id_max = id_max;
    h->attempts = 0;
    h->same = 0;
    h->prev_segment = TP_RONEBL_RADIO_QUERY_CRC_TABLE;
    h->closed = 0;
    h->started = 0;
    h->robot = id_min;
    h->count = 0;
    h->wake_ms = now_ms;
    h->window_ms = window != 0 ? window : TP_RONEBL_RADIO_QUERY_WAIT_MS;
    h->timed_out = 0;
    h->bad_replies = 0;
    h->sent = zero;
    rb_crc_table(f, h->table);
    rb_text(o, TP_RONEBL_LINE_LOCAL_CRC "\n" TP_RONEBL_LINE_PROGRAM_TIME "\n");
}

static void start_robot(rb_host *h, rb_out *o)
{
    rb_text(o, TP_RONEBL_LINE_QUERYING);
    rb_dec(o, h->robot);
    h->attempts = 0;
    h->same = 0;
    h->closed = 0;
    h->started = 1;
}

/* the query's window is over (or the robot was given up): query again,
 * or go on to the next robot, or to REBOOT */
static void next_query(rb_host *h, uint32_t now_ms, rb_out *o)
{
    uint8_t *p;
    if (!h->started) {
        start_robot(h, o);
    } else if (h->closed || h->attempts >= TP_RONEBL_RADIO_QUERY_ATTEMPTS) {
        rb_text(o, "\n");
        h->robot++;
        if (h->robot > h->id_max) {
            rb_text(o, TP_RONEBL_LINE_REBOOT "\n");
            h->phase = RB_H_REBOOT;
            h->count = 0;
            h->wake_ms = now_ms;
            return;
        }
        start_robot(h, o);
    }
    h->attempts++;
    p = rb_emit(o);
    if (p != 0) {
        rb_pack(p, TP_RONEBL_TYPE_QUERY, h->subnet, 0, (uint8_t)h->robot, h->id);
        h->sent.query++;
    }
    rb_text(o, ".");
    h->wake_ms = now_ms + h->window_ms;
}

/* returns 1 when the host is done (REBOOT sent, the last gap over) */
int rb_host_poll(rb_host *h, uint32_t now_ms, rb_out *o)
{
    uint8_t *p;
    if (h->phase == RB_H_DONE)
        return 1;
    if (!due(now_ms, h->wake_ms))
        return 0;
    switch (h->phase) {
    case RB_H_PROGRAM_TIME:
        p = rb_emit(o);
        if (p != 0) {
            rb_pack(p, TP_RONEBL_TYPE_PROGRAM_TIME, h->subnet, h->id_min, h->id_max, h->id);
            h->sent.program_time++;
        }
        h->wake_ms = now_ms + TP_RONEBL_RADIO_PROGRAM_TIME_GAP_MS;
        if (++h->count == TP_RONEBL_RADIO_PROGRAM_TIME_REPEATS) {
            rb_text(o, TP_RONEBL_LINE_CRC_TABLE "\n");
            h->phase = RB_H_CRC_TABLE;
            h->count = 0;
        }
        return 0;
    case RB_H_CRC_TABLE:
        send_table(h, o);
        h->wake_ms = now_ms + TP_RONEBL_RADIO_CRC_TABLE_GAP_MS;
        if (++h->count == TP_RONEBL_RADIO_CRC_TABLE_REPEATS) {
            /* the first query when the transition is over */
            h->wake_ms += TP_RONEBL_RADIO_TRANSITION_MS;
            h->phase = RB_H_QUERY;
            h->robot = h->id_min;
            h->started = 0;
        }
        return 0;
    case RB_H_QUERY:
        next_query(h, now_ms, o);
        return 0;
    case RB_H_REBOOT:
        p = rb_emit(o);
        if (p != 0) {
            rb_pack(p, TP_RONEBL_TYPE_REBOOT, h->subnet, 0, 0, h->id);
            h->sent.reboot++;
        }
        h->wake_ms = now_ms + TP_RONEBL_RADIO_REBOOT_GAP_MS;
        if (++h->count == TP_RONEBL_RADIO_REBOOT_REPEATS)
            h->phase = RB_H_LAST_GAP;
        return 0;
    case RB_H_LAST_GAP:
        h->phase = RB_H_DONE;
        return 1;
    default:
        return 1;
    }
}

void rb_host_packet(rb_host *h, const tp_flash_ops *f, const uint8_t *pkt, rb_out *o)
{
    uint8_t seg;
    /* only while a query waits, only the queried robot's reply to this host */
    if (h->phase != RB_H_QUERY || h->closed || !h->started)
        return;
    if ((pkt[0] & TP_RONEBL_RADIO_TYPE_MASK) != TP_RONEBL_TYPE_QUERY || pkt[2] != h->id ||
        pkt[3] != (uint8_t)h->robot)
        return;
    seg = pkt[1];
    h->sent.replies++;
    if (seg == TP_RONEBL_RADIO_QUERY_CRC_TABLE) {
        rb_text(o, "\n" TP_RONEBL_LINE_CRC_TABLE "\n");
        send_table(h, o);
    } else if (seg < RB_SEGMENTS) {
        rb_text(o, "\n" TP_RONEBL_LINE_SEGMENT);
        rb_dec(o, seg);
        send_segment(h, f, seg, o);
        rb_text(o, "\n");
    } else {
        h->bad_replies++; /* ronebl would read past its flash */
        return;
    }
    h->attempts = 0; /* a reply: the robot gets 7 more queries */
    if (seg == h->prev_segment) {
        if (h->same > TP_RONEBL_RADIO_SEGMENT_REQUEST_TIMEOUT) {
            rb_text(o, TP_RONEBL_LINE_TIMED_OUT);
            rb_dec(o, h->robot);
            rb_text(o, TP_RONEBL_LINE_TIMED_OUT_1 "\n");
            h->timed_out++;
            h->closed = 1; /* the rest of this window hears nothing */
            return;
        }
        h->same++;
    } else {
        h->prev_segment = seg;
        h->same = 0;
    }
}
