/* io.c - sending and reporting within a round (tripatrol/io.h). */
#include "tripatrol/io.h"

int tp_io_send(tp_io *io, const tp_msg *m)
{
    tp_outbox *out = io->out;
    size_t len;
    if (out->n_radio >= TP_RADIO_TX_MAX) {
        io->stats->tx_deferred++;
        return 0;
    }
    len = tp_wire_encode(m, out->radio[out->n_radio], TP_RADIO_PAYLOAD_MAX);
    if (len == 0) /* what the core builds always encodes; never send junk */
        return -1;
    out->radio_len[out->n_radio++] = (uint8_t)len;
    io->stats->tx[m->type]++;
    return 1;
}

void tp_io_event(const tp_io *io, uint8_t kind, uint8_t arg, tp_robot_id robot, tp_tri_id tri,
                 tp_tri_id tri2)
{
#ifndef TP_NO_EVENTS
    if (io->sink != NULL && io->sink->event != NULL) {
        tp_event e;
        e.kind = kind;
        e.arg = arg;
        e.round = io->now;
        e.robot = robot;
        e.tri = tri;
        e.tri2 = tri2;
        io->sink->event(io->sink->ctx, &e);
    }
#else
    (void)io;
    (void)kind;
    (void)arg;
    (void)robot;
    (void)tri;
    (void)tri2;
#endif
}
