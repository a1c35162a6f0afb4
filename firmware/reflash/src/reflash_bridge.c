/* reflash_bridge.c - the gateway robot's serial-to-radio bridge
 * (tripatrol/reflash_bridge.h). */
#include <string.h>

#include "tripatrol/reflash_bridge.h"

int tp_reflash_bridge_init(tp_reflash_bridge *b, const tp_reflash_bridge_cfg *cfg)
{
    if (b == NULL || cfg == NULL || cfg->send == NULL || cfg->out == NULL)
        return -1;
    memset(b, 0, sizeof *b);
    b->cfg = *cfg;
    if (b->cfg.slot_ms == 0)
        b->cfg.slot_ms = TP_REFLASH_NODE_SLOT_MS;
    if (b->cfg.margin_ms == 0)
        b->cfg.margin_ms = TP_REFLASH_BRIDGE_MARGIN_MS;
    tp_frame_decoder_init(&b->dec);
    return 0;
}

int tp_reflash_bridge_busy(const tp_reflash_bridge *b)
{
    return b != NULL && (b->poll_queued || b->state != TP_RFB_IDLE);
}

/* Offers the queue to the radio while no window is open; the radio taking
 * a POLL opens one (nothing after it is sent before the window ends). */
static void bridge_pump(tp_reflash_bridge *b, uint32_t now_ms)
{
    while (b->q_count > 0 && b->state == TP_RFB_IDLE) {
        const uint8_t *m = b->q[b->q_head];
        const uint8_t len = b->q_len[b->q_head];
        if (b->cfg.send(b->cfg.send_ctx, m, len) != 1)
            return; /* the radio is full: again at the next poll */
        b->stats.relayed++;
        b->q_head = (uint8_t)((b->q_head + 1u) % TP_REFLASH_BRIDGE_QUEUE);
        b->q_count--;
        if (m[0] == TP_RF_MSG_POLL) {
            const uint32_t window = m[3] ? m[3] : 1u; /* as the robots count it */
            b->poll_queued = 0;
            b->state = TP_RFB_OPEN;
            b->open_at = now_ms;
            b->length = window * b->cfg.slot_ms + b->cfg.margin_ms;
        }
    }
}

/* One record from the host: queued for the radio, or dropped and counted. */
static void bridge_record(tp_reflash_bridge *b, const uint8_t *rec, size_t len)
{
    uint8_t at;
    if (len == 0 || rec[0] < 0xE0u) {
        b->stats.not_reflash++;
        return;
    }
    if (len > TP_RF_MSG_MAX) {
        b->stats.too_long++;
        return;
    }
    if (rec[0] == TP_RF_MSG_POLL && len != TP_RF_POLL_LEN) {
        b->stats.bad_poll++;
        return;
    }
    if (tp_reflash_bridge_busy(b)) {
        b->stats.busy++;
        return;
    }
    if (b->q_count >= TP_REFLASH_BRIDGE_QUEUE) {
        b->stats.full++;
        return;
    }
    at = (uint8_t)((b->q_head + b->q_count) % TP_REFLASH_BRIDGE_QUEUE);
    memcpy(b->q[at], rec, len);
    b->q_len[at] = (uint8_t)len;
    b->q_count++;
    if (rec[0] == TP_RF_MSG_POLL)
        b->poll_queued = 1;
}

void tp_reflash_bridge_host(tp_reflash_bridge *b, const uint8_t *data, size_t len, uint32_t now_ms)
{
    size_t i;
    if (b == NULL || data == NULL)
        return;
    for (i = 0; i < len; i++) {
        const int n = tp_frame_decoder_feed(&b->dec, data[i], b->rec);
        if (n < 0)
            continue;
        bridge_record(b, b->rec, (size_t)n);
        bridge_pump(b, now_ms); /* at once: the queue is small */
    }
}

void tp_reflash_bridge_hear(tp_reflash_bridge *b, const uint8_t *msg, size_t len, uint32_t at_ms)
{
    uint8_t wire[TP_REFLASH_BRIDGE_WIRE];
    size_t n;
    if (b == NULL)
        return;
    /* unsigned: a message stamped before the window opened is outside too */
    if (b->state != TP_RFB_OPEN || at_ms - b->open_at >= b->length) {
        b->stats.outside++;
        return;
    }
    if (msg == NULL || !((len == TP_RF_REPORT_LEN && msg[0] == TP_RF_MSG_REPORT) ||
                         (len == TP_RF_TALLY_LEN && msg[0] == TP_RF_MSG_TALLY))) {
        b->stats.not_report++;
        return;
    }
    n = tp_frame_encode(msg, len, wire, sizeof wire);
    if (n > 0 && b->cfg.out(b->cfg.out_ctx, wire, n) == 1)
        b->stats.reports++;
    else
        b->stats.out_lost++;
}

void tp_reflash_bridge_poll(tp_reflash_bridge *b, uint32_t now_ms)
{
    if (b == NULL)
        return;
    if (b->state == TP_RFB_OPEN && now_ms - b->open_at >= b->length)
        b->state = TP_RFB_ENDING;
    if (b->state == TP_RFB_ENDING) {
        /* the frame of the POLL code alone: the window is over */
        static const uint8_t over[1] = {TP_RF_MSG_POLL};
        uint8_t wire[TP_REFLASH_BRIDGE_WIRE];
        const size_t n = tp_frame_encode(over, sizeof over, wire, sizeof wire);
        if (n == 0 || b->cfg.out(b->cfg.out_ctx, wire, n) != 1)
            return; /* no room yet: the host waits for it */
        b->stats.windows++;
        b->state = TP_RFB_IDLE;
    }
    bridge_pump(b, now_ms);
}
