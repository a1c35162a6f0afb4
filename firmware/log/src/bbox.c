/* bbox.c - the black box: per round the INPUT the core's step took, the
 * OUTPUT digest of what it sent, and now and then a SNAP of the node, all
 * queued on the robot's logger (tripatrol/logrec.h, docs/REPLAY.md). */
#include <string.h>

#include "tripatrol/logrec.h"

#include "tripatrol/bytes.h"
#include "tripatrol/node.h"
#include "tripatrol/snapshot.h"

typedef char bbox_snap_parts_fit
    [((TP_SNAP_MAX + TP_LOG_SNAP_DATA_MAX - 1) / TP_LOG_SNAP_DATA_MAX <= 255) ? 1 : -1];

int tp_logger_snap_due(const tp_logger *l, const struct tp_node *n)
{
    if (!l->en_bbox)
        return 0;
    if (!l->bb_snapped)
        return 1;
    return l->snap_period != 0 && tp_node_now(n) % l->snap_period == 0;
}

unsigned tp_logger_snap_parts(const struct tp_node *n)
{
    const size_t size = tp_snap_size(n);
    return (unsigned)((size + TP_LOG_SNAP_DATA_MAX - 1) / TP_LOG_SNAP_DATA_MAX);
}

int tp_logger_snap_part(tp_logger *l, const struct tp_node *n, unsigned part)
{
    tp_log_rec r;
    const size_t size = tp_snap_size(n);
    const unsigned parts = tp_logger_snap_parts(n);
    if (part >= parts || size > 0xFFFFu)
        return -1;
    tp_log_rec_start(&r, TP_LOG_SNAP, l->robot, tp_node_now(n));
    r.u.snap.snap = l->snap_seq;
    r.u.snap.part = (uint8_t)part;
    r.u.snap.parts = (uint8_t)parts;
    r.u.snap.size = (uint16_t)size;
    r.u.snap.data_len = (uint8_t)tp_snap_encode_part(n, (size_t)part * TP_LOG_SNAP_DATA_MAX,
                                                     r.u.snap.data, TP_LOG_SNAP_DATA_MAX);
    return tp_logger_put(l, &r);
}

void tp_logger_snap_done(tp_logger *l)
{
    l->snap_seq++;
    l->bb_snapped = 1;
}

void tp_logger_snap_cut(tp_logger *l)
{
    l->snap_seq++; /* the parts sent so far belong to no complete snapshot */
    l->snap_cut++;
    l->bb_snapped = 0; /* due again next round */
}

void tp_logger_bbox_input(tp_logger *l, const struct tp_node *n, const tp_inbox *in)
{
    tp_logger_bbox_input_drained(l, n, in, 0, 0);
}

void tp_logger_bbox_input_drained(tp_logger *l, const struct tp_node *n, const tp_inbox *in,
                                  void (*drain)(void *ctx), void *ctx)
{
    tp_log_rec r;
    tp_log_input *ri = &r.u.input;
    unsigned i;
    if (!l->en_bbox)
        return;
    l->bb_open = 1;
    l->bb_events = 0;
    l->bb_ev_crc = 0xFFFFu;
    l->bb_round = tp_node_now(n);
    tp_log_rec_start(&r, TP_LOG_INPUT, l->robot, l->bb_round);
    ri->moved = in != 0 && in->moved ? 1u : 0u;
    ri->astray = in == 0                           ? 0u
                 : in->moved == TP_MOVED_ELSEWHERE ? 1u
                 : in->moved == TP_MOVED_GAVE_UP   ? 2u
                                                   : 0u;
    for (i = 0; in != 0 && i < in->n; i++) {
        const tp_rx *m = &in->rx[i];
        /* what the core could not take is not recorded as taken: it drops
         * messages over 31 bytes whatever they say */
        const uint8_t len = (uint8_t)(m->len > 31u ? 31u : m->len);
        if ((size_t)ri->msgs_len + 2u + len > TP_LOG_INPUT_MSGS_MAX &&
            ri->part < TP_LOG_INPUT_PARTS - 1u) {
            ri->more = 1;
            (void)tp_logger_put(l, &r);
            if (drain != 0)
                drain(ctx);
            ri->part++;
            ri->more = 0;
            ri->msgs_len = 0;
        }
        if ((size_t)ri->msgs_len + 2u + len > TP_LOG_INPUT_MSGS_MAX)
            break; /* cannot happen within TP_ROBOT_INBOX_MAX messages */
        ri->msgs[ri->msgs_len++] = (uint8_t)(((m->chan == TP_CHAN_RADIO) ? 0x80u : 0u) | len);
        ri->msgs[ri->msgs_len++] = m->chan == TP_CHAN_RADIO ? 0u : m->bearing;
        memcpy(&ri->msgs[ri->msgs_len], m->data, len);
        ri->msgs_len = (uint8_t)(ri->msgs_len + len);
    }
    (void)tp_logger_put(l, &r);
}

static uint16_t bbox_move_crc(const tp_move *mv)
{
    uint8_t b[14], *p = b;
    p = tp_put24(p, mv->from > 0xFFFFFFu ? 0xFFFFFFu : mv->from);
    p = tp_put24(p, mv->to > 0xFFFFFFu ? 0xFFFFFFu : mv->to);
    p = tp_put16(p, mv->side_a);
    p = tp_put16(p, mv->side_b);
    p = tp_put16(p, mv->apex);
    p = tp_put16(p, mv->owner);
    return tp_frame_crc(b, (size_t)(p - b));
}

void tp_log_output_digest(tp_log_output *o, const tp_outbox *out, uint8_t n_events, uint16_t ev_crc)
{
    unsigned i;
    memset(o, 0, sizeof *o);
    o->ir_len = out->ir_len;
    o->ir_crc =
        tp_frame_crc(out->ir, out->ir_len > TP_IR_PAYLOAD_MAX ? TP_IR_PAYLOAD_MAX : out->ir_len);
    o->n_radio =
        (uint8_t)(out->n_radio > TP_LOG_OUTPUT_RADIO_MAX ? TP_LOG_OUTPUT_RADIO_MAX : out->n_radio);
    for (i = 0; i < o->n_radio && i < TP_RADIO_TX_MAX; i++) {
        const uint8_t len =
            (uint8_t)(out->radio_len[i] > TP_RADIO_PAYLOAD_MAX ? TP_RADIO_PAYLOAD_MAX
                                                               : out->radio_len[i]);
        o->radio[i].mtype = len > 0 ? out->radio[i][0] : 0u;
        o->radio[i].len = len;
        o->radio[i].crc = tp_frame_crc(out->radio[i], len);
    }
    o->has_move = out->has_move ? 1u : 0u;
    o->move_to = TP_TRI_NONE;
    if (out->has_move) {
        o->move_to = out->move.to > 0xFFFFFFu ? (uint32_t)TP_TRI_NONE : (uint32_t)out->move.to;
        o->move_crc = bbox_move_crc(&out->move);
    }
    o->n_events = n_events;
    o->events_crc = ev_crc;
}

void tp_logger_bbox_output(tp_logger *l, const tp_outbox *out)
{
    tp_log_rec r;
    if (!l->en_bbox || !l->bb_open)
        return;
    l->bb_open = 0;
    tp_log_rec_start(&r, TP_LOG_OUTPUT, l->robot, l->bb_round);
    tp_log_output_digest(&r.u.output, out, l->bb_events, l->bb_ev_crc);
    (void)tp_logger_put(l, &r);
}
