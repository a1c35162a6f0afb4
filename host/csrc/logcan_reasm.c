/* logcan_reasm.c - CAN frames back into log records (logcan_reasm.h). */
#include "logcan_reasm.h"

#include <string.h>

void tp_can_reasm_init(tp_can_reasm *r, tp_can_slot *slots, uint16_t n_slots)
{
    uint16_t i;
    int k;
    r->slot = slots;
    r->n_slots = slots ? n_slots : 0;
    r->clock = 0;
    r->records = 0;
    for (k = 0; k < TP_CAN_DROP_COUNT; k++)
        r->dropped[k] = 0;
    for (i = 0; i < r->n_slots; i++)
        slots[i].type = 0;
}

static tp_can_slot *logcan_find(tp_can_reasm *r, uint8_t type, tp_robot_id robot)
{
    uint16_t i;
    for (i = 0; i < r->n_slots; i++)
        if (r->slot[i].type == type && r->slot[i].robot == robot)
            return &r->slot[i];
    return 0;
}

/* A slot for a new record: a free one, else the oldest (counted). */
static tp_can_slot *logcan_take(tp_can_reasm *r)
{
    tp_can_slot *oldest = 0;
    uint16_t i;
    for (i = 0; i < r->n_slots; i++) {
        tp_can_slot *s = &r->slot[i];
        if (s->type == 0)
            return s;
        if (oldest == 0 ||
            (uint32_t)(r->clock - s->started) > (uint32_t)(r->clock - oldest->started))
            oldest = s;
    }
    if (oldest != 0)
        r->dropped[TP_CAN_DROP_EVICTED]++;
    return oldest;
}

static int logcan_copy_out(const uint8_t *src, size_t n, uint8_t *rec)
{
    size_t i;
    for (i = 0; i < n; i++)
        rec[i] = src[i];
    return (int)n;
}

const char *tp_can_drop_name(int reason)
{
    static const char *const names[TP_CAN_DROP_COUNT] = {"foreign", "orphan",     "sequence",
                                                         "length",  "incomplete", "evicted"};
    return reason >= 0 && reason < TP_CAN_DROP_COUNT ? names[reason] : 0;
}

int tp_can_reasm_feed(tp_can_reasm *r, uint32_t id, int extended, const uint8_t *data, uint8_t dlc,
                      uint8_t *rec)
{
    const uint8_t type = (uint8_t)((id >> TP_CAN_TYPE_SHIFT) & 0x3Fu);
    const uint8_t kind = (uint8_t)((id >> TP_CAN_KIND_SHIFT) & 0x3u);
    const uint8_t index = (uint8_t)((id >> TP_CAN_INDEX_SHIFT) & 0x1Fu);
    const tp_robot_id robot = (tp_robot_id)(id & 0xFFFFu);
    tp_can_slot *s;
    uint8_t k;

    r->clock++;
    if (!extended || id > 0x1FFFFFFFu || type == 0 || kind > TP_CAN_NEXT || dlc > 8 ||
        (kind != TP_CAN_NEXT && index != 0)) {
        r->dropped[TP_CAN_DROP_FOREIGN]++;
        return -1;
    }
    s = logcan_find(r, type, robot);
    if (kind != TP_CAN_NEXT && s != 0) {
        /* a new record while one was in progress: the old one is cut short */
        r->dropped[TP_CAN_DROP_INCOMPLETE]++;
        s->type = 0;
    }
    if (kind == TP_CAN_SINGLE) {
        rec[0] = type;
        rec[1] = (uint8_t)(robot >> 8);
        rec[2] = (uint8_t)robot;
        for (k = 0; k < dlc; k++)
            rec[TP_CAN_IN_ID + k] = data[k];
        r->records++;
        return TP_CAN_IN_ID + dlc;
    }
    if (kind == TP_CAN_FIRST) {
        const uint8_t total = dlc == 8 ? data[0] : 0;
        if (total <= 8 || total > TP_FRAME_MAX_RECORD - TP_CAN_IN_ID) {
            r->dropped[TP_CAN_DROP_LENGTH]++;
            return -1;
        }
        if (r->n_slots == 0) {
            r->dropped[TP_CAN_DROP_EVICTED]++;
            return -1;
        }
        s = logcan_take(r);
        s->type = type;
        s->robot = robot;
        s->next = 1;
        s->total = total;
        s->got = TP_CAN_FIRST_DATA;
        s->started = r->clock;
        s->rec[0] = type;
        s->rec[1] = (uint8_t)(robot >> 8);
        s->rec[2] = (uint8_t)robot;
        for (k = 0; k < TP_CAN_FIRST_DATA; k++)
            s->rec[TP_CAN_IN_ID + k] = data[1 + k];
        return -1;
    }
    /* NEXT */
    if (s == 0) {
        r->dropped[TP_CAN_DROP_ORPHAN]++;
        return -1;
    }
    if (index != s->next) {
        r->dropped[TP_CAN_DROP_SEQUENCE]++;
        s->type = 0;
        return -1;
    }
    {
        const uint8_t left = (uint8_t)(s->total - s->got);
        const uint8_t want = left < 8u ? left : 8u;
        if (dlc != want) {
            r->dropped[TP_CAN_DROP_LENGTH]++;
            s->type = 0;
            return -1;
        }
        for (k = 0; k < dlc; k++)
            s->rec[TP_CAN_IN_ID + s->got + k] = data[k];
        s->got = (uint8_t)(s->got + dlc);
        s->next++;
        if (s->got < s->total)
            return -1;
        s->type = 0;
        r->records++;
        return logcan_copy_out(s->rec, (size_t)TP_CAN_IN_ID + s->total, rec);
    }
}

int tp_can_reasm_flush(tp_can_reasm *r)
{
    uint16_t i;
    int n = 0;
    for (i = 0; i < r->n_slots; i++) {
        if (r->slot[i].type != 0) {
            r->slot[i].type = 0;
            r->dropped[TP_CAN_DROP_INCOMPLETE]++;
            n++;
        }
    }
    return n;
}
