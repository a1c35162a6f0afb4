/* rb_out.c - what the ronebl stand-in prints and sends (ronebl.h). */
#include <string.h>

#include "ronebl.h"

void rb_put(rb_out *o, uint8_t c)
{
    if (o == 0)
        return;
    if (o->text_len < o->text_cap)
        o->text[o->text_len++] = c;
    else
        o->text_dropped++;
}

void rb_text(rb_out *o, const char *s)
{
    for (; *s != '\0'; s++) {
        rb_put(o, (uint8_t)*s);
        if (*s == '\n')
            rb_put(o, '\r');
    }
}

void rb_dec(rb_out *o, uint32_t v)
{
    char d[11];
    int n = 0;
    do {
        d[n++] = (char)('0' + v % 10u);
        v /= 10u;
    } while (v != 0);
    while (n > 0)
        rb_put(o, (uint8_t)d[--n]);
}

uint8_t *rb_emit(rb_out *o)
{
    uint8_t *p;
    if (o == 0)
        return 0;
    if (o->pkt_len >= o->pkt_cap) {
        o->pkt_dropped++;
        return 0;
    }
    p = o->pkts + (size_t)o->pkt_len * RB_PACKET;
    o->pkt_len++;
    return p;
}

void rb_pack(uint8_t *pkt, uint8_t type, uint8_t subnet, uint8_t b1, uint8_t b2, uint8_t b3)
{
    memset(pkt, 0, RB_PACKET);
    pkt[0] = (uint8_t)((uint8_t)(subnet << TP_RONEBL_RADIO_SUBNET_SHIFT) | (type & TP_RONEBL_RADIO_TYPE_MASK));
    pkt[1] = b1;
    pkt[2] = b2;
    pkt[3] = b3;
}
