/* xmodem_rx.c - the receiving end of XMODEM-1K into the staging slot
 * (tripatrol/xmodem_rx.h).  Stop-and-wait: a block is written before it is
 * ACKed, so the sender is silent while the flash is busy. */
#include <string.h>

#include "tripatrol/xmodem_rx.h"

void tp_xmodem_rx_init(tp_xmodem_rx *x, tp_stage *stage, const tp_bootmap *map,
                       const tp_flash_ops *flash, uint32_t now_ms)
{
    memset(x, 0, sizeof *x);
    x->stage = stage;
    x->map = map;
    x->flash = flash;
    x->state = TP_XMS_IDLE;
    x->expect = 1;
    x->last_ms = now_ms;
}

static void cancel(tp_xmodem_rx *x, tp_xm_error why, tp_bootio *out)
{
    tp_bootio_put(out, TP_XM_CAN);
    tp_bootio_put(out, TP_XM_CAN);
    x->state = TP_XMS_FAILED;
    x->error = (uint8_t)why;
    x->got = 0;
}

/* a damaged or late block: ask again, or give up after TP_XM_MAX_TRIES */
static void nak(tp_xmodem_rx *x, uint32_t now_ms, tp_bootio *out)
{
    x->got = 0;
    x->last_ms = now_ms;
    if (x->tries >= TP_XM_MAX_TRIES) {
        cancel(x, TP_XME_TRIES, out);
        return;
    }
    x->tries++;
    x->naks++;
    tp_bootio_put(out, TP_XM_NAK);
}

static void block_done(tp_xmodem_rx *x, uint32_t now_ms, tp_bootio *out)
{
    const uint16_t size = (uint16_t)(x->need - 4u);
    const uint8_t n = x->block[1];
    const uint8_t *data = x->block + 3;
    uint8_t sum = 0;
    uint16_t i;

    x->got = 0;
    for (i = 0; i < size; i++)
        sum = (uint8_t)(sum + data[i]);
    if ((uint8_t)(n + x->block[2]) != 0xFFu || sum != data[size]) {
        nak(x, now_ms, out);
        return;
    }
    if (n == x->expect) {
        if (x->state == TP_XMS_IDLE) {
            /* the first good block: only now is the old staging content given up */
            if (tp_stage_begin(x->stage, x->map, x->flash, 0) < 0) {
                cancel(x, TP_XME_STAGE, out);
                return;
            }
            x->state = TP_XMS_RECEIVING;
        }
        if (tp_stage_write(x->stage, data, size) < 0) {
            cancel(x, TP_XME_STAGE, out);
            return;
        }
        x->expect++;
        x->blocks++;
        x->tries = 0;
        tp_bootio_put(out, TP_XM_ACK);
    } else if (x->state == TP_XMS_RECEIVING && n == (uint8_t)(x->expect - 1u)) {
        x->tries = 0; /* our ACK was lost: the sender repeats, it is already written */
        tp_bootio_put(out, TP_XM_ACK);
    } else {
        cancel(x, TP_XME_SEQUENCE, out);
    }
}

void tp_xmodem_rx_byte(tp_xmodem_rx *x, uint8_t b, uint32_t now_ms, tp_bootio *out)
{
    if (x->state == TP_XMS_DONE) {
        if (b == TP_XM_EOT) /* the ACK of EOT was lost */
            tp_bootio_put(out, TP_XM_ACK);
        return;
    }
    if (x->state == TP_XMS_FAILED)
        return;
    if (x->got > 0) {
        x->block[x->got++] = b;
        x->last_ms = now_ms;
        if (x->got == x->need)
            block_done(x, now_ms, out);
        return;
    }
    if (b == TP_XM_CAN) {
        if (++x->cans >= 2u) {
            x->state = TP_XMS_FAILED;
            x->error = TP_XME_CANCELLED;
        }
        return;
    }
    x->cans = 0;
    if (b == TP_XM_SOH || b == TP_XM_STX) {
        x->need = (uint16_t)((b == TP_XM_SOH ? TP_XM_BLOCK_SMALL : TP_XM_BLOCK_LARGE) + 4u);
        x->block[0] = b;
        x->got = 1;
        x->last_ms = now_ms;
    } else if (b == TP_XM_EOT && x->state == TP_XMS_RECEIVING) {
        const int r = tp_stage_finish(x->stage);
        if (r == 0) {
            x->state = TP_XMS_DONE;
            tp_bootio_put(out, TP_XM_ACK);
        } else {
            cancel(x, r == TP_STAGE_EVERIFY ? TP_XME_VERIFY : TP_XME_STAGE, out);
        }
    }
    /* anything else between blocks is line noise */
}

void tp_xmodem_rx_poll(tp_xmodem_rx *x, uint32_t now_ms, tp_bootio *out)
{
    const uint32_t quiet = now_ms - x->last_ms; /* wraps safely */
    if (x->state == TP_XMS_IDLE && x->got == 0) {
        if (quiet >= TP_XM_START_NAK_MS) {
            tp_bootio_put(out, TP_XM_NAK);
            x->last_ms = now_ms;
            x->naks++;
        }
        return;
    }
    if ((x->state == TP_XMS_IDLE || x->state == TP_XMS_RECEIVING) &&
        quiet >= TP_XM_BLOCK_TIMEOUT_MS)
        nak(x, now_ms, out);
}
