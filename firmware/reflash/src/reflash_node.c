/* reflash_node.c - the robot's re-flash engine with a radio's timing
 * (tripatrol/reflash_node.h). */
#include <string.h>

#include "tripatrol/bootkeys.h"
#include "tripatrol/bootle.h"
#include "tripatrol/reflash_node.h"

int tp_reflash_node_init(tp_reflash_node *n, const tp_reflash_rx_cfg *cfg, uint32_t slot_ms,
                         uint32_t quiet_ms, uint32_t now_ms)
{
    if (n == NULL)
        return -1;
    memset(n, 0, sizeof *n);
    n->slot_ms = slot_ms ? slot_ms : TP_REFLASH_NODE_SLOT_MS;
    n->quiet_ms = quiet_ms ? quiet_ms : TP_REFLASH_NODE_QUIET_MS;
    n->heard_at = now_ms;
    return tp_reflash_rx_init(&n->rx, cfg);
}

void tp_reflash_node_begin(tp_reflash_node *n, uint32_t checked_ms)
{
    if (n == NULL)
        return;
    n->checked = 1;
    n->checked_at = checked_ms;
    tp_reflash_rx_begin(&n->rx);
}

void tp_reflash_node_hear(tp_reflash_node *n, const uint8_t *msg, size_t len, uint32_t now_ms)
{
    if (n == NULL || msg == NULL || len < 1 || msg[0] < 0xE0u)
        return;
    n->heard_at = now_ms;
    {
        /* one verification a check window at most (unsigned: right across the wrap) */
        const uint32_t checks = n->rx.count.checks;
        n->rx.gate = (uint8_t)(!n->checked || now_ms - n->checked_at >= TP_REFLASH_NODE_CHECK_MS);
        tp_reflash_rx_hear(&n->rx, msg, len);
        if (n->rx.count.checks != checks) {
            n->checked = 1;
            n->checked_at = now_ms;
        }
    }
    if (msg[0] == TP_RF_MSG_POLL && len == TP_RF_POLL_LEN) {
        /* the window starts now, whatever the engine made of the POLL */
        n->window_at = now_ms;
        n->window = msg[3] ? msg[3] : 1u;
        n->polled = 1;
    }
}

int tp_reflash_node_poll(tp_reflash_node *n, uint32_t now_ms, tp_reflash_node_send_fn send,
                         void *ctx)
{
    uint8_t out[TP_RF_MSG_MAX];
    int slot;
    if (n == NULL)
        return TP_RFN_QUIET;
    slot = tp_reflash_rx_report_slot(&n->rx);
    if (slot >= 0 && n->polled) {
        /* unsigned differences: right across the clock's wrap */
        const uint32_t since = now_ms - n->window_at, at = (uint32_t)slot * n->slot_ms;
        if (since >= at) {
            const size_t len = tp_reflash_rx_report(&n->rx, out, sizeof out); /* clears it */
            if (since - at >= n->slot_ms || slot >= n->window)
                n->late++;
            else if (len > 0 && send != NULL && send(ctx, out, (uint8_t)len) == 1)
                n->sent++;
            else
                n->unsent++;
        }
    }
    if (n->rx.state == TP_RF_STATE_VERIFIED && n->rx.confirmed)
        return TP_RFN_DONE;
    if (now_ms - n->heard_at >= n->quiet_ms)
        return TP_RFN_QUIET;
    return TP_RFN_BUSY;
}

void tp_reflash_offer_init(tp_reflash_offer *o)
{
    memset(o, 0, sizeof *o);
}

int tp_reflash_offer_hear(tp_reflash_offer *o, const tp_bootmap *map, const tp_bootapi *api,
                          const uint8_t *keys, uint32_t running, const uint8_t *msg, size_t len,
                          uint32_t now_ms, uint32_t check_ms)
{
    int v;
    if (o == NULL || map == NULL || api == NULL || msg == NULL || len < 1 ||
        (msg[0] != TP_RF_MSG_ANNOUNCE && msg[0] != TP_RF_MSG_ANNOUNCE_SIG))
        return 0;
    if (tp_rf_ann_add(&o->ann, msg, len) != 1)
        return 0;
    /* whole: the cheap checks first, the signature last */
    if (!tp_reflash_announce_fits(map, o->ann.head, TP_RF_ANNOUNCE_LEN) ||
        tp_le32(o->ann.head + TP_RF_ANNOUNCE_OFF_VERSION) <=
            tp_reflash_ann_current(&o->ann, running, keys) ||
        tp_keyblock_find(keys, o->ann.sig, api) == NULL) {
        o->refused++;
        tp_rf_ann_clear(&o->ann);
        return 0;
    }
    if (o->checked && now_ms - o->checked_at < (check_ms ? check_ms : TP_REFLASH_NODE_CHECK_MS)) {
        o->deferred++; /* kept whole: looked at again at its next message */
        return 0;
    }
    o->checked = 1;
    o->checked_at = now_ms;
    o->checks++;
    v = tp_reflash_ann_check(&o->ann, map, api, keys, running);
    if (v == TP_RF_ANN_NEWER)
        return 1;
    o->refused++;
    tp_rf_ann_clear(&o->ann);
    return 0;
}
