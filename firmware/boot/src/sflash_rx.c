/* sflash_rx.c - the device end of the Stellaris serial boot loader protocol
 * into the staging slot (tripatrol/sflash_rx.h). */
#include <string.h>

#include "tripatrol/sflash_rx.h"

enum { PH_SIZE = 0, PH_SUM, PH_DATA, PH_DRAIN };

static uint32_t be32(const uint8_t *p)
{
    return ((uint32_t)p[0] << 24) | ((uint32_t)p[1] << 16) | ((uint32_t)p[2] << 8) | (uint32_t)p[3];
}

void tp_sflash_rx_init(tp_sflash_rx *s, tp_stage *stage, const tp_bootmap *map,
                       const tp_flash_ops *flash, uint16_t data_limit)
{
    memset(s, 0, sizeof *s);
    s->stage = stage;
    s->map = map;
    s->flash = flash;
    if (data_limit == 0)
        data_limit = TP_SF_DATA_DEFAULT;
    if (data_limit > TP_SF_DATA_MAX)
        data_limit = TP_SF_DATA_MAX;
    s->data_limit = data_limit;
    s->phase = PH_SIZE;
    s->status = TP_SF_STATUS_SUCCESS;
}

static void reply(tp_bootio *out, uint8_t code)
{
    tp_bootio_put(out, 0x00);
    tp_bootio_put(out, code);
}

static uint8_t download(tp_sflash_rx *s, uint32_t addr, uint32_t size)
{
    s->downloading = 0;
    s->staged = 0;
    if (addr != s->map->run_base || size == 0 || size > tp_bootmap_image_max(s->map))
        return TP_SF_STATUS_INVALID_ADR;
    /* erases only the seal page: the rest lazily, as the data comes */
    if (tp_stage_begin(s->stage, s->map, s->flash, size) < 0)
        return TP_SF_STATUS_FLASH_FAIL;
    s->downloading = 1;
    return TP_SF_STATUS_SUCCESS;
}

static uint8_t send_data(tp_sflash_rx *s, const uint8_t *data, uint32_t n)
{
    tp_stage *st = s->stage;
    if (!s->downloading)
        return TP_SF_STATUS_INVALID_CMD;
    if (n > st->announced - st->next) {
        s->downloading = 0;
        return TP_SF_STATUS_INVALID_CMD;
    }
    if (tp_stage_write(st, data, n) < 0) {
        s->downloading = 0;
        return TP_SF_STATUS_FLASH_FAIL;
    }
    if (st->next < st->announced)
        return TP_SF_STATUS_SUCCESS;
    s->downloading = 0;
    if (tp_stage_finish(st) < 0)
        return TP_SF_STATUS_FLASH_FAIL;
    s->staged = 1;
    return TP_SF_STATUS_SUCCESS;
}

static void packet_done(tp_sflash_rx *s, tp_bootio *out)
{
    const uint8_t len = (uint8_t)(s->size - 2u);
    const uint8_t *d = s->data;
    uint8_t sum = 0, i;

    for (i = 0; i < len; i++)
        sum = (uint8_t)(sum + d[i]);
    if (len == 0 || sum != s->sum) {
        s->bad++;
        reply(out, TP_SF_NAK);
        return;
    }
    s->packets++;
    reply(out, TP_SF_ACK);
    switch (d[0]) {
    case TP_SF_CMD_PING:
        s->status = len == 1 ? TP_SF_STATUS_SUCCESS : TP_SF_STATUS_INVALID_CMD;
        break;
    case TP_SF_CMD_GET_STATUS:
        if (len != 1) {
            s->status = TP_SF_STATUS_INVALID_CMD;
            break;
        }
        /* a 1-byte packet, which the host ACKs */
        tp_bootio_put(out, 3);
        tp_bootio_put(out, s->status);
        tp_bootio_put(out, s->status);
        break;
    case TP_SF_CMD_DOWNLOAD:
        s->status = len == 9 ? download(s, be32(d + 1), be32(d + 5)) : TP_SF_STATUS_INVALID_CMD;
        break;
    case TP_SF_CMD_SEND_DATA:
        s->status = send_data(s, d + 1, (uint32_t)len - 1u);
        break;
    case TP_SF_CMD_RUN:
        if (len != 5)
            s->status = TP_SF_STATUS_INVALID_CMD;
        else if (be32(d + 1) != s->map->run_base) /* only what tp_boot_decide picks runs */
            s->status = TP_SF_STATUS_INVALID_ADR;
        else {
            s->status = TP_SF_STATUS_SUCCESS;
            s->action = TP_SFA_RUN;
            s->action_addr = be32(d + 1);
        }
        break;
    case TP_SF_CMD_RESET:
        if (len != 1)
            s->status = TP_SF_STATUS_INVALID_CMD;
        else {
            s->status = TP_SF_STATUS_SUCCESS;
            s->action = TP_SFA_RESET;
        }
        break;
    default:
        s->status = TP_SF_STATUS_UNKNOWN_CMD;
        break;
    }
}

void tp_sflash_rx_byte(tp_sflash_rx *s, uint8_t b, uint32_t now_ms, tp_bootio *out)
{
    s->last_ms = now_ms;
    switch (s->phase) {
    case PH_SIZE:
        /* zeros before a packet; 0xCC is the host's ACK of a status reply
         * (as a size it would carry 201 payload bytes, never a multiple of 4) */
        if (b == 0x00 || b == TP_SF_ACK)
            return;
        if (b < 3u) { /* no room for a command byte */
            s->bad++;
            reply(out, TP_SF_NAK);
            return;
        }
        s->size = b;
        s->phase = PH_SUM;
        return;
    case PH_SUM:
        /* auto-baud (as a packet, 83 bytes: never what a host sends) */
        if (s->size == TP_SF_AUTOBAUD && b == TP_SF_AUTOBAUD) {
            s->phase = PH_SIZE;
            reply(out, TP_SF_ACK);
            return;
        }
        s->sum = b;
        s->got = 0;
        s->phase = (uint32_t)s->size - 2u > (uint32_t)s->data_limit + 1u ? PH_DRAIN : PH_DATA;
        return;
    case PH_DATA:
        s->data[s->got++] = b;
        if (s->got == (uint8_t)(s->size - 2u)) {
            s->phase = PH_SIZE;
            packet_done(s, out);
        }
        return;
    default: /* PH_DRAIN: too long for us; read to its end, answer nothing */
        if (++s->got == (uint8_t)(s->size - 2u)) {
            s->phase = PH_SIZE;
            s->bad++;
        }
        return;
    }
}

void tp_sflash_rx_poll(tp_sflash_rx *s, uint32_t now_ms, tp_bootio *out)
{
    (void)out;
    if (s->phase != PH_SIZE && now_ms - s->last_ms >= TP_SF_REPLY_TIMEOUT_MS) {
        s->phase = PH_SIZE;
        s->bad++;
    }
}
