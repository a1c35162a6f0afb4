/* tpboot.c - the boot loader's logic over any platform (tpboot.h). */
#include "tripatrol/tpboot.h"

#include <stddef.h>

static void note(tpboot *t, tpboot_event ev)
{
    if (t->note != NULL)
        t->note(t->note_ctx, ev, &t->info);
}

/* The image runs next.  Its log stream is framed with 0x00 delimiters; a
 * 0x00 first ends whatever the start NAKs left in a host's frame decoder
 * (as the robots' fault path does), so the image's first frame decodes. */
static void run_now(tpboot *t)
{
    tp_bootio_put(&t->out, 0x00);
    t->todo = TPBOOT_DO_RUN;
    note(t, TPBOOT_EV_RUN);
}

/* Install a staged image if there is one; then is the run slot's image
 * runnable?  1 with t->info filled, else 0. */
static int settle(tpboot *t)
{
    tp_boot_action a = tp_boot_decide(t->map, t->flash);
    if (a == TP_BOOT_INSTALL) {
        note(t, TPBOOT_EV_INSTALL);
        if (tp_boot_install(t->map, t->flash) < 0)
            note(t, TPBOOT_EV_INSTALL_FAILED);
        a = tp_boot_decide(t->map, t->flash);
    }
    /* decide said RUN: check again for the info (and because only an
     * image that verifies now is ever run) */
    if (a == TP_BOOT_RUN &&
        tp_image_check(t->map, t->flash, t->map->run_base, &t->info) == TP_IMAGE_OK)
        return 1;
    return 0;
}

void tpboot_start(tpboot *t, const tp_bootmap *map, const tp_flash_ops *flash, uint32_t wait_ms,
                  uint16_t sf_limit, tpboot_note_fn note_fn, void *note_ctx, uint32_t now_ms)
{
    t->map = map;
    t->flash = flash;
    t->wait_ms = wait_ms;
    t->sf_limit = sf_limit;
    t->note = note_fn;
    t->note_ctx = note_ctx;
    t->todo = TPBOOT_DO_NOTHING;
    t->window = 0;
    t->sf_staged = 0;
    t->staged_said = 0;
    t->info.image_len = t->info.version = t->info.image_crc = 0;
    t->info.entry = t->info.stack = 0;
    t->out.buf = t->out_buf;
    t->out.cap = TPBOOT_OUT_CAP;
    t->out.len = 0;
    t->out.dropped = 0;
    tp_bootserial_init(&t->bs, map, flash, sf_limit, now_ms);
    if (settle(t)) {
        t->window = 1;
        t->window_at = now_ms;
        note(t, TPBOOT_EV_WINDOW);
        if (wait_ms == 0)
            tpboot_poll(t, now_ms);
    } else {
        note(t, TPBOOT_EV_WAIT);
    }
}

/* The port asked for RUN or RESET, or a transfer just completed. */
static void serve_action(tpboot *t)
{
    uint32_t addr = 0;
    const tp_bs_action a = tp_bootserial_action(&t->bs, &addr);
    (void)addr;
    if (t->bs.sf.staged && !t->sf_staged) {
        note(t, TPBOOT_EV_STAGED);
        t->staged_said = 1;
    }
    t->sf_staged = t->bs.sf.staged;
    if (a == TP_BSA_RUN) {
        /* RUN's address is not obeyed: only the run slot's verified image
         * ever runs (images are linked for it).  An XMODEM transfer that
         * verified asks for RUN with its image staged, not yet installed. */
        if (!t->staged_said && tp_boot_decide(t->map, t->flash) == TP_BOOT_INSTALL)
            note(t, TPBOOT_EV_STAGED);
        t->staged_said = 0;
        if (settle(t)) {
            run_now(t);
        } else {
            note(t, TPBOOT_EV_WAIT);
        }
    } else if (a == TP_BSA_RESET) {
        t->todo = TPBOOT_DO_RESET;
        note(t, TPBOOT_EV_RESET);
    }
}

void tpboot_byte(tpboot *t, uint8_t b, uint32_t now_ms)
{
    tp_bootserial_byte(&t->bs, b, now_ms, &t->out);
    if (t->window && t->bs.heard) {
        t->window = 0;
        note(t, TPBOOT_EV_HEARD);
    }
    serve_action(t);
}

void tpboot_poll(tpboot *t, uint32_t now_ms)
{
    tp_bootserial_poll(&t->bs, now_ms, &t->out);
    if (t->window && t->bs.heard) {
        t->window = 0;
        note(t, TPBOOT_EV_HEARD);
    }
    if (t->window && now_ms - t->window_at >= t->wait_ms) {
        t->window = 0;
        /* the image verified at reset; check it once more as it runs now */
        if (tp_image_check(t->map, t->flash, t->map->run_base, &t->info) == TP_IMAGE_OK) {
            run_now(t);
        } else {
            note(t, TPBOOT_EV_WAIT);
        }
    }
    serve_action(t);
}

tpboot_do tpboot_next(tpboot *t)
{
    const tpboot_do d = (tpboot_do)t->todo;
    t->todo = TPBOOT_DO_NOTHING;
    return d;
}
