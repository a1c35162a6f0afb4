/* rb_xmodem.c - ronebl's XMODEM receiver, quirks kept (ronebl.h). */
#include "ronebl.h"

void rb_xmodem_init(rb_xmodem *x, uint32_t now_ms)
{
    x->phase = RB_XM_WAIT;
    x->size = 0;
    x->got = 0;
    x->addr = 0; /* ronebl writes from the start of flash */
    x->since_ms = now_ms;
    x->errors = 0;
    x->blocks = 0;
    x->naks = 0;
    x->flash_failed = 0;
}

static void nak(rb_xmodem *x, uint32_t now_ms, rb_out *o)
{
    rb_put(o, TP_XM_NAK);
    x->naks++;
    x->since_ms = now_ms;
}

/* a bad block, or a header that ends the transfer */
static void error(rb_xmodem *x, int abort, uint32_t now_ms, rb_out *o)
{
    x->errors++;
    nak(x, now_ms, o);
    if (abort || x->errors >= TP_RONEBL_XM_MAX_ERRORS)
        x->phase = RB_XM_FAIL_PAUSE;
    else
        x->phase = RB_XM_WAIT;
}

static void block_done(rb_xmodem *x, const tp_flash_ops *f, uint32_t now_ms, rb_out *o)
{
    const uint8_t *data = x->buf + 2;
    uint8_t sum = 0;
    uint32_t i;
    for (i = 0; i < x->size; i++)
        sum = (uint8_t)(sum + data[i]);
    /* n against 255 - n and the checksum; never n against the sequence */
    if ((uint8_t)(x->buf[0] + x->buf[1]) != 0xFFu || sum != data[x->size]) {
        error(x, 0, now_ms, o);
        return;
    }
    /* the page under the address first, whatever was written there */
    if (f->erase(f->ctx, x->addr & ~(RB_PAGE - 1u)) < 0)
        x->flash_failed++;
    for (i = 0; i < x->size; i += 4u) {
        const uint32_t w = (uint32_t)data[i] | (uint32_t)data[i + 1] << 8 |
                           (uint32_t)data[i + 2] << 16 | (uint32_t)data[i + 3] << 24;
        if (f->program(f->ctx, x->addr + i, w) < 0)
            x->flash_failed++;
    }
    x->addr += x->size; /* no bound: past 0x3A000 it overwrites ronebl itself */
    x->blocks++;
    rb_put(o, TP_XM_ACK);
    x->since_ms = now_ms;
    x->phase = RB_XM_WAIT;
}

void rb_xmodem_byte(rb_xmodem *x, const tp_flash_ops *f, uint8_t b, uint32_t now_ms, rb_out *o)
{
    switch (x->phase) {
    case RB_XM_WAIT:
        x->since_ms = now_ms;
        if (b == TP_XM_SOH || b == TP_XM_STX) {
            x->size = b == TP_XM_SOH ? TP_XM_BLOCK_SMALL : TP_XM_BLOCK_LARGE;
            x->got = 0;
            x->phase = RB_XM_BODY;
        } else if (b == TP_XM_EOT) {
            rb_put(o, TP_XM_ACK);
            x->phase = RB_XM_EOT_PAUSE;
        } else {
            error(x, 1, now_ms, o); /* CAN, or anything else: NAK and give up */
        }
        return;
    case RB_XM_BODY:
        /* no time-out here: a sender that stops mid-block leaves ronebl waiting */
        x->buf[x->got++] = b;
        if (x->got == x->size + 3u)
            block_done(x, f, now_ms, o);
        return;
    default:
        return; /* the pauses and the end hear nothing */
    }
}

void rb_xmodem_poll(rb_xmodem *x, uint32_t now_ms, rb_out *o)
{
    const uint32_t quiet = now_ms - x->since_ms;
    switch (x->phase) {
    case RB_XM_WAIT:
        /* silence is not an error: NAK, and wait again */
        if (quiet >= TP_RONEBL_XM_START_NAK_MS)
            nak(x, now_ms, o);
        return;
    case RB_XM_EOT_PAUSE:
        if (quiet >= TP_RONEBL_XM_POST_EOT_MS)
            x->phase = RB_XM_DONE;
        return;
    case RB_XM_FAIL_PAUSE:
        if (quiet >= TP_RONEBL_XM_POST_EOT_MS)
            x->phase = RB_XM_FAILED;
        return;
    default:
        return;
    }
}
