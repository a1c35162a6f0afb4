/* rb_loader.c - ronebl from its start: the state word, the banners, the
 * modes and their end (NORMAL written, the power cycle asked for)
 * (ronebl.h). */
#include "ronebl.h"

uint32_t rb_read_word(const tp_flash_ops *f, uint32_t addr)
{
    uint8_t b[4];
    f->read(f->ctx, addr, b, 4);
    return rb_table_word(b, 0);
}

int rb_write_state(const tp_flash_ops *f, uint32_t state, uint32_t subnet)
{
    int bad = f->erase(f->ctx, TP_RONEBL_STATE_PAGE) < 0;
    bad |= f->program(f->ctx, TP_RONEBL_STATE_WORD, state) < 0;
    bad |= f->program(f->ctx, TP_RONEBL_SUBNET_WORD, subnet) < 0;
    return bad ? -1 : 0;
}

/* every mode ends here: NORMAL (with ronebl's subnet), then the power cycle */
static void finish(rb_loader *l)
{
    if (rb_write_state(l->flash, TP_RONEBL_STATE_NORMAL, l->subnet) < 0)
        l->flash_failed++;
    l->mode = RB_M_RESET;
}

static void banner_id(const rb_loader *l, const char *banner, rb_out *o)
{
    rb_text(o, banner);
    rb_text(o, "\n" TP_RONEBL_LINE_ID);
    rb_dec(o, l->id);
    rb_text(o, "\n\n");
}

void rb_start(rb_loader *l, const tp_flash_ops *flash, uint8_t id, uint32_t now_ms, rb_out *o)
{
    const uint32_t window = l->host.window_ms;
    l->flash = flash;
    l->id = id;
    l->subnet = TP_RONEBL_RADIO_SUBNET_DEFAULT;
    l->flash_failed = 0;
    l->state = rb_read_word(flash, TP_RONEBL_STATE_WORD);
    l->host.window_ms = window;
    switch (l->state) {
    case TP_RONEBL_STATE_NORMAL:
        finish(l); /* nothing to do: NORMAL again, and the power cycle */
        return;
    case TP_RONEBL_STATE_HOST:
        banner_id(l, TP_RONEBL_BANNER_HOST, o);
        l->mode = RB_M_DIALOG;
        rb_dialog_init(&l->dlg, rb_read_word(flash, TP_RONEBL_SUBNET_WORD), o);
        return;
    case TP_RONEBL_STATE_RECEIVE:
        banner_id(l, TP_RONEBL_BANNER_RECEIVE, o);
        l->mode = RB_M_REMOTE;
        rb_remote_start(&l->remote, flash, o);
        return;
    case TP_RONEBL_STATE_LIMBO:
        banner_id(l, TP_RONEBL_BANNER_LIMBO, o);
        l->mode = RB_M_LIMBO;
        rb_crc_table(flash, l->remote.local); /* it computes its table in every radio mode */
        rb_text(o, TP_RONEBL_LINE_LOCAL_CRC "\n");
        return;
    case TP_RONEBL_STATE_XMODEM:
        rb_text(o, TP_RONEBL_BANNER_XMODEM "\n\n");
        l->mode = RB_M_XMODEM;
        rb_xmodem_init(&l->xm, now_ms);
        return;
    default: /* BOOT, erased, anything else */
        rb_text(o, TP_RONEBL_BANNER_INVALID "\n\n");
        l->mode = RB_M_INVALID;
        return;
    }
}

static void after_xmodem(rb_loader *l, rb_out *o)
{
    if (l->xm.phase == RB_XM_DONE) {
        finish(l);
    } else if (l->xm.phase == RB_XM_FAILED) {
        rb_text(o, TP_RONEBL_BANNER_XMODEM_FAILED "\n");
        l->mode = RB_M_FAILED; /* the state stays XMODEM */
    }
}

static void rebooting(rb_loader *l, rb_out *o)
{
    rb_text(o, TP_RONEBL_LINE_REBOOTING "\n");
    finish(l);
}

void rb_byte(rb_loader *l, uint8_t b, uint32_t now_ms, rb_out *o)
{
    if (l->mode == RB_M_XMODEM) {
        rb_xmodem_byte(&l->xm, l->flash, b, now_ms, o);
        after_xmodem(l, o);
    } else if (l->mode == RB_M_DIALOG && rb_dialog_byte(&l->dlg, b, o)) {
        l->subnet = l->dlg.subnet;
        l->mode = RB_M_HOST;
        rb_host_start(&l->host, l->flash, l->id, l->subnet, l->dlg.id_min, l->dlg.id_max, now_ms, o);
    }
    /* the radio modes read no serial input */
}

void rb_packet(rb_loader *l, const uint8_t *pkt, uint32_t now_ms, rb_out *o)
{
    (void)now_ms;
    if ((pkt[0] & TP_RONEBL_RADIO_TYPE_MASK) < TP_RONEBL_RADIO_ACCEPT_MIN_TYPE)
        return; /* ronebl's radio takes only its own types */
    switch (l->mode) {
    case RB_M_HOST:
        rb_host_packet(&l->host, l->flash, pkt, o);
        return;
    case RB_M_REMOTE:
        if (rb_remote_packet(&l->remote, l->flash, pkt, l->id, o))
            l->mode = RB_M_FINISHED;
        return;
    case RB_M_FINISHED:
    case RB_M_LIMBO:
        if ((pkt[0] & TP_RONEBL_RADIO_TYPE_MASK) == TP_RONEBL_TYPE_REBOOT)
            rebooting(l, o);
        return;
    default:
        return;
    }
}

void rb_poll(rb_loader *l, uint32_t now_ms, rb_out *o)
{
    if (l->mode == RB_M_XMODEM) {
        rb_xmodem_poll(&l->xm, now_ms, o);
        after_xmodem(l, o);
    } else if (l->mode == RB_M_HOST && rb_host_poll(&l->host, now_ms, o)) {
        rebooting(l, o);
    }
}

uint32_t rb_wake_in(const rb_loader *l, uint32_t now_ms)
{
    uint32_t at, wait;
    if (l->mode == RB_M_XMODEM) {
        const rb_xmodem *x = &l->xm;
        if (x->phase == RB_XM_WAIT)
            wait = TP_RONEBL_XM_START_NAK_MS;
        else if (x->phase == RB_XM_EOT_PAUSE || x->phase == RB_XM_FAIL_PAUSE)
            wait = TP_RONEBL_XM_POST_EOT_MS;
        else
            return UINT32_MAX;
        at = x->since_ms + wait;
    } else if (l->mode == RB_M_HOST) {
        at = l->host.wake_ms;
    } else {
        return UINT32_MAX;
    }
    return (int32_t)(at - now_ms) <= 0 ? 0u : at - now_ms;
}
