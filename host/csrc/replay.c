/* replay.c - re-running recorded rounds (replay.h). */
#include "replay.h"

#include <string.h>

int tp_replay_inbox(const uint8_t *msgs, size_t len, tp_rx *rx, int max)
{
    size_t at = 0;
    int n = 0;
    while (at < len) {
        size_t k;
        if (n >= max || len - at < 2u)
            return -1;
        k = msgs[at] & 0x1Fu;
        if ((msgs[at] & 0x60u) != 0 || len - at - 2u < k)
            return -1;
        rx[n].chan = (msgs[at] & 0x80u) ? TP_CHAN_RADIO : TP_CHAN_IR;
        rx[n].bearing = msgs[at + 1];
        rx[n].len = (uint16_t)k;
        rx[n].data = msgs + at + 2;
        at += 2u + k;
        n++;
    }
    return n;
}

void tp_replay_attach(tp_node *n, tp_logger *box)
{
    n->cfg.events.event = tp_logger_on_event;
    n->cfg.events.ctx = box;
    box->en_bbox = 1;
    box->bb_snapped = 1; /* the replay takes no snapshots of its own */
    box->en_event = 1;
    box->en_round = box->en_drops = box->en_text = 0;
    box->hello_period = 0;
}

int tp_replay_configure(tp_node *n, const tp_node_cfg *cfg)
{
    tp_node scratch;
    const tp_event_sink sink = n->cfg.events;
    const uint64_t seed = n->cfg.seed;
    if (tp_node_init(&scratch, cfg) != TP_NODE_OK || cfg->id != n->cfg.id ||
        cfg->role != n->cfg.role)
        return TP_NODE_EINVAL;
    n->cfg = *cfg;
    n->cfg.events = sink;
    n->nbr_timeout = cfg->nbr_timeout; /* the node's copy of it */
    if (cfg->seed != seed)
        tp_rng_seed(&n->rng, cfg->seed);
    return TP_NODE_OK;
}

int tp_replay_round(tp_node *n, tp_logger *box, const uint8_t *msgs, size_t len, uint8_t moved,
                    tp_outbox *out)
{
    tp_rx rx[TP_REPLAY_RX_MAX];
    tp_inbox in;
    const int k = tp_replay_inbox(msgs, len, rx, TP_REPLAY_RX_MAX);
    if (k < 0)
        return -1;
    in.rx = rx;
    in.n = (uint16_t)k;
    in.moved = moved; /* TP_MOVED_* */
    tp_logger_bbox_input(box, n, &in);
    tp_node_step(n, &in, out);
    tp_logger_bbox_output(box, out);
    return 0;
}
