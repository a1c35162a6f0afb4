/* bootio.c - the reply buffer of the boot protocol engines (tripatrol/bootio.h). */
#include "tripatrol/bootio.h"

void tp_bootio_put(tp_bootio *o, uint8_t b)
{
    if (o == 0)
        return;
    if (o->len < o->cap)
        o->buf[o->len++] = b;
    else
        o->dropped++;
}
