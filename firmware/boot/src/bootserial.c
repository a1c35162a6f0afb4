/* bootserial.c - one serial port, both boot protocols (tripatrol/bootserial.h). */
#include <string.h>

#include "tripatrol/bootserial.h"

void tp_bootserial_init(tp_bootserial *b, const tp_bootmap *map, const tp_flash_ops *flash,
                        uint16_t sflash_data_limit, uint32_t now_ms)
{
    memset(b, 0, sizeof *b);
    b->map = map;
    b->flash = flash;
    tp_xmodem_rx_init(&b->xm, &b->stage, map, flash, now_ms);
    tp_sflash_rx_init(&b->sf, &b->stage, map, flash, sflash_data_limit);
    b->mode = TP_BSM_IDLE;
    b->idle_ms = now_ms;
}

static void to_idle(tp_bootserial *b, uint32_t now_ms)
{
    b->mode = TP_BSM_IDLE;
    b->idle_ms = now_ms;
    tp_xmodem_rx_init(&b->xm, &b->stage, b->map, b->flash, now_ms);
}

static void after_xmodem(tp_bootserial *b, uint32_t now_ms)
{
    if (b->xm.state == TP_XMS_DONE) {
        b->action = TP_BSA_RUN;
        b->action_addr = b->map->run_base;
        to_idle(b, now_ms);
    } else if (b->xm.state == TP_XMS_FAILED) {
        to_idle(b, now_ms);
    }
}

void tp_bootserial_byte(tp_bootserial *b, uint8_t byte, uint32_t now_ms, tp_bootio *out)
{
    b->heard = 1;
    if (b->mode == TP_BSM_IDLE) {
        /* both engines share the stage: each starts afresh when chosen */
        if (byte == TP_XM_SOH || byte == TP_XM_STX) {
            b->mode = TP_BSM_XMODEM;
            tp_xmodem_rx_init(&b->xm, &b->stage, b->map, b->flash, now_ms);
        } else {
            b->mode = TP_BSM_SFLASH;
            tp_sflash_rx_init(&b->sf, &b->stage, b->map, b->flash, b->sf.data_limit);
        }
    }
    if (b->mode == TP_BSM_XMODEM) {
        tp_xmodem_rx_byte(&b->xm, byte, now_ms, out);
        after_xmodem(b, now_ms);
        return;
    }
    tp_sflash_rx_byte(&b->sf, byte, now_ms, out);
    if (b->sf.action != TP_SFA_NONE) {
        b->action = b->sf.action == TP_SFA_RUN ? TP_BSA_RUN : TP_BSA_RESET;
        b->action_addr = b->sf.action_addr;
        b->sf.action = TP_SFA_NONE;
        to_idle(b, now_ms);
    }
}

void tp_bootserial_poll(tp_bootserial *b, uint32_t now_ms, tp_bootio *out)
{
    if (b->mode == TP_BSM_SFLASH) {
        tp_sflash_rx_poll(&b->sf, now_ms, out);
        if (b->sf.phase == 0 && now_ms - b->sf.last_ms >= TP_SF_DOWNLOAD_TIMEOUT_MS)
            to_idle(b, now_ms);
        return;
    }
    tp_xmodem_rx_poll(&b->xm, now_ms, out);
    if (b->mode == TP_BSM_XMODEM)
        after_xmodem(b, now_ms);
}

tp_bs_action tp_bootserial_action(tp_bootserial *b, uint32_t *addr)
{
    const tp_bs_action a = (tp_bs_action)b->action;
    if (addr != 0)
        *addr = b->action_addr;
    b->action = TP_BSA_NONE;
    return a;
}
