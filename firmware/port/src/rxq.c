/* rxq.c - the single-producer, single-consumer queue of messages heard
 * (tripatrol/rxq.h). */
#include "tripatrol/rxq.h"

#include <string.h>

static tp_rxq_msg *rxq_slot(const tp_rxq *q, uint8_t index)
{
    return (tp_rxq_msg *)(void *)(q->buf +
                                  (size_t)(index & q->mask) * (TP_RXQ_HDR + (size_t)q->data_max));
}

int tp_rxq_init(tp_rxq *q, uint8_t *buf, unsigned slots, unsigned data_max)
{
    memset(q, 0, sizeof *q);
    if (buf == NULL || slots < 2 || slots > TP_RXQ_SLOTS_MAX || (slots & (slots - 1)) != 0 ||
        data_max < 1 || data_max > TP_RXQ_DATA_MAX)
        return -1; /* buf stays NULL: every push is refused and counted */
    q->buf = buf;
    q->mask = (uint8_t)(slots - 1u);
    q->data_max = (uint8_t)data_max;
    return 0;
}

int tp_rxq_push(tp_rxq *q, uint8_t chan, tp_bearing bearing, const uint8_t *data, size_t len)
{
    const uint8_t head = q->head;
    tp_rxq_msg *m;
    if (q->buf == NULL) {
        q->overflow++;
        return 0;
    }
    if (len > q->data_max) {
        q->too_long++;
        return 0;
    }
    if ((uint8_t)(head - q->tail) > q->mask) {
        q->overflow++;
        return 0;
    }
    m = rxq_slot(q, head);
    m->len = (uint8_t)len;
    m->chan = chan;
    m->bearing = bearing;
    if (len)
        memcpy(m->data, data, len);
    /* the slot is complete before the consumer may see it */
    __asm__ volatile("" ::: "memory");
    q->head = (uint8_t)(head + 1u);
    return 1;
}

const tp_rxq_msg *tp_rxq_peek(const tp_rxq *q, unsigned k)
{
    const uint8_t tail = q->tail;
    if (k >= (uint8_t)(q->head - tail))
        return NULL;
    __asm__ volatile("" ::: "memory"); /* read the slot after head */
    return rxq_slot(q, (uint8_t)(tail + k));
}

void tp_rxq_release(tp_rxq *q, unsigned n)
{
    const uint8_t queued = (uint8_t)(q->head - q->tail);
    if (n > queued)
        n = queued;
    __asm__ volatile("" ::: "memory"); /* done with the slots first */
    q->tail = (uint8_t)(q->tail + n);
}

unsigned tp_rxq_count(const tp_rxq *q)
{
    return (uint8_t)(q->head - q->tail);
}

unsigned tp_rxq_capacity(const tp_rxq *q)
{
    return q->buf != NULL ? q->mask + 1u : 0u;
}
