/* rounds.c - the round timer and the beacon sent at a random moment of the
 * round (lm3s.h). */
#include <string.h>

#include "lm3s.h"
#include "tripatrol/robot.h"

#define BEACON_NONE 0xFFFFu

void tp_lm3s_rounds_init(tp_lm3s_rounds *r, struct tp_robot *robot, uint16_t round_ms)
{
    memset(r, 0, sizeof *r);
    r->robot = robot;
    r->round_ms = round_ms < 20 ? 20 : round_ms;
    r->guard_ms = (uint16_t)(r->round_ms / 10u);
    r->beacon_at = BEACON_NONE;
}

void tp_lm3s_rounds_tick(tp_lm3s_rounds *r)
{
    uint16_t ms = (uint16_t)(r->ms + 1u);
    if (ms >= r->round_ms) {
        ms = 0;
        if (r->beacon_at != BEACON_NONE &&
            r->beacon_at != 0) { /* the last round's was never sent */
            r->beacon_at = BEACON_NONE;
            r->late++;
        }
        if (r->robot != 0)
            tp_robot_tick(r->robot);
    }
    r->ms = ms;
    if (r->beacon_at == ms) {
        r->beacon_at = BEACON_NONE;
        if (r->transmit != 0 && r->transmit(r->transmit_ctx, r->beacon, r->beacon_len))
            r->sent++;
        else
            r->refused++;
    }
}

int tp_lm3s_beacon_send(void *ctx, const uint8_t *data, uint8_t len)
{
    tp_lm3s_rounds *r = (tp_lm3s_rounds *)ctx;
    uint32_t now, last, span, at;
    if (len > TP_IR_PAYLOAD_MAX)
        return 0;
    /* disarm, copy, arm: the tick never sees a half-copied beacon */
    r->beacon_at = BEACON_NONE;
    memcpy(r->beacon, data, len);
    r->beacon_len = len;
    now = r->ms;
    last = (uint32_t)(r->round_ms - r->guard_ms); /* send before this ms */
    if (now + 1u >= last) {
        at = (now + 1u) % r->round_ms; /* the round ran late: at the next tick */
    } else {
        span = last - (now + 1u);
        at = now + 1u + (r->random.get != 0 ? r->random.get(r->random.ctx) % span : 0u);
    }
    r->beacon_at = (uint16_t)at;
    return 1;
}
