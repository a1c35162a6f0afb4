/* logger.c - the robot's logger: its ring of queued records, the records
 * it makes, the host's commands it applies, and the ways a platform drains
 * it (tripatrol/logrec.h). */
#include <string.h>

#include "tripatrol/logrec.h"

#include "tripatrol/node.h"

void tp_logger_init(tp_logger *l, tp_robot_id robot, uint8_t role, uint16_t round_ms)
{
    memset(l, 0, sizeof *l);
    l->robot = robot;
    l->role = role;
    l->round_ms = round_ms;
    l->en_event = l->en_round = l->en_drops = l->en_text = 1;
    l->round_period = TP_LOG_DEFAULT_ROUND_PERIOD;
    l->drops_period = TP_LOG_DEFAULT_DROPS_PERIOD;
    l->hello_period = TP_LOG_DEFAULT_HELLO_PERIOD;
    l->snap_period = TP_LOG_DEFAULT_SNAP_PERIOD;
}

static void logger_ring_put(tp_logger *l, uint8_t b)
{
    l->ring[(l->head + l->used) % TP_LOG_RING] = b;
    l->used++;
}

int tp_logger_put(tp_logger *l, tp_log_rec *r)
{
    uint8_t buf[TP_LOG_MAX_LEN];
    size_t len, i;
    r->robot = l->robot;
    r->seq = l->seq++;
    len = tp_log_encode(r, buf, sizeof buf);
    if (len == 0 || (size_t)l->used + 1u + len > TP_LOG_RING) {
        l->lost++;
        return -1;
    }
    logger_ring_put(l, (uint8_t)len);
    for (i = 0; i < len; i++)
        logger_ring_put(l, buf[i]);
    l->count++;
    l->queued++;
    return 0;
}

int tp_logger_hello(tp_logger *l, tp_time now)
{
    tp_log_rec r;
    tp_log_rec_start(&r, TP_LOG_HELLO, l->robot, now);
    r.u.hello.version = (uint8_t)TP_PROTO_VERSION;
    r.u.hello.hash = TP_PROTO_HASH;
    r.u.hello.role = l->role;
    r.u.hello.nbr_max = TP_NBR_MAX;
    r.u.hello.tri_max = TP_TRI_MAX;
    r.u.hello.owned_max = TP_OWNED_MAX;
    r.u.hello.round_ms = l->round_ms;
    r.u.hello.image_len = l->image_len;
    r.u.hello.image_crc = l->image_crc;
    return tp_logger_put(l, &r);
}

int tp_logger_text(tp_logger *l, tp_time now, uint8_t level, const char *text, size_t len)
{
    tp_log_rec r;
    if (!l->en_text)
        return 0;
    if (text == 0)
        len = 0;
    if (len > TP_LOG_TEXT_TEXT_MAX)
        len = TP_LOG_TEXT_TEXT_MAX;
    tp_log_rec_start(&r, TP_LOG_TEXT, l->robot, now);
    r.u.text.level = level;
    r.u.text.text_len = (uint8_t)len;
    if (len > 0)
        memcpy(r.u.text.text, text, len);
    return tp_logger_put(l, &r);
}

int tp_logger_move_end(tp_logger *l, tp_time now, uint8_t result, tp_tri_id to, uint16_t rounds)
{
    tp_log_rec r;
    if (!l->en_event)
        return 0;
    tp_log_rec_start(&r, TP_LOG_MOVE_END, l->robot, now);
    r.u.move_end.result = result;
    r.u.move_end.to = to;
    r.u.move_end.rounds = rounds;
    return tp_logger_put(l, &r);
}

void tp_logger_on_event(void *ctx, const tp_event *e)
{
    tp_logger *l = (tp_logger *)ctx;
    tp_log_rec r;
    if (l == 0 || (!l->en_event && !l->bb_open))
        return;
    tp_log_from_event(&r, l->robot, e);
    if (l->bb_open) {
        /* the digest covers the EVENT payload: everything the record says */
        uint8_t buf[TP_LOG_EVENT_LEN];
        if (tp_log_encode(&r, buf, sizeof buf) == TP_LOG_EVENT_LEN) {
            l->bb_ev_crc =
                tp_crc16(buf + TP_LOG_HDR_LEN, TP_LOG_EVENT_LEN - TP_LOG_HDR_LEN, l->bb_ev_crc);
            l->bb_events++;
        }
    }
    if (l->en_event)
        (void)tp_logger_put(l, &r);
}

int tp_logger_round(tp_logger *l, const struct tp_node *n)
{
    tp_log_rec r;
    tp_log_round_from_node(&r, n);
    return tp_logger_put(l, &r);
}

int tp_logger_drops(tp_logger *l, const struct tp_node *n)
{
    tp_log_rec r;
    tp_log_drops_from_node(&r, n, l->lost);
    return tp_logger_put(l, &r);
}

void tp_logger_end_round(tp_logger *l, const struct tp_node *n)
{
    const tp_time now = tp_node_now(n);
    if (l->hello_period && now % l->hello_period == 0)
        (void)tp_logger_hello(l, now);
    if (l->en_round && l->round_period && now % l->round_period == 0)
        (void)tp_logger_round(l, n);
    if (l->en_drops && l->drops_period && now % l->drops_period == 0)
        (void)tp_logger_drops(l, n);
}

size_t tp_logger_room(const tp_logger *l)
{
    return (size_t)(TP_LOG_RING - l->used);
}

static void logger_ack(tp_logger *l, tp_time now, uint8_t cmd, uint8_t token, uint8_t status)
{
    tp_log_rec r;
    tp_log_rec_start(&r, TP_LOG_ACK, l->robot, now);
    r.u.ack.cmd = cmd;
    r.u.ack.token = token;
    r.u.ack.status = status;
    (void)tp_logger_put(l, &r);
}

int tp_logger_command(tp_logger *l, tp_time now, const uint8_t *buf, size_t len)
{
    tp_log_cmd c;
    const int rc = tp_log_cmd_decode(buf, len, &c);
    if (rc == TP_LOG_ESHORT && (buf == NULL || len < TP_LOG_CMD_HDR_LEN))
        return rc; /* not even a header: nobody to answer */
    if (c.robot != l->robot && c.robot != TP_ROBOT_NONE)
        return TP_LOG_ENOTUS;
    if (rc != TP_LOG_OK) {
        logger_ack(l, now, c.type, c.token,
                   rc == TP_LOG_ETYPE ? TP_LOG_ACK_UNKNOWN : TP_LOG_ACK_BAD);
        return rc;
    }
    switch (c.type) {
    case TP_LOG_CMD_HELLO_REQ:
        (void)tp_logger_hello(l, now);
        break;
    case TP_LOG_CMD_SET_LOG:
        l->en_event = c.u.set_log.event;
        l->en_round = c.u.set_log.round;
        l->en_drops = c.u.set_log.drops;
        l->en_text = c.u.set_log.text;
        l->round_period = c.u.set_log.round_period;
        l->drops_period = c.u.set_log.drops_period;
        l->hello_period = c.u.set_log.hello_period;
        if (c.u.set_log.bbox && !l->en_bbox)
            l->bb_snapped = 0; /* a black box starts with a snapshot */
        l->en_bbox = c.u.set_log.bbox;
        break;
    case TP_LOG_CMD_ENTER_LOADER:
        if (!l->loader_ok) {
            logger_ack(l, now, c.type, c.token, TP_LOG_ACK_UNSUPPORTED);
            return TP_LOG_OK;
        }
        l->loader_req = (uint8_t)(1u + c.u.enter_loader.mode);
        break;
    default: /* PING */
        break;
    }
    logger_ack(l, now, c.type, c.token, TP_LOG_ACK_OK);
    return TP_LOG_OK;
}

/* The oldest queued record, copied into rec (capacity TP_LOG_MAX_LEN);
 * returns its length (0 when empty).  Does not remove it. */
static size_t logger_peek(const tp_logger *l, uint8_t *rec)
{
    size_t len, i;
    if (l->count == 0)
        return 0;
    len = l->ring[l->head];
    for (i = 0; i < len; i++)
        rec[i] = l->ring[(l->head + 1u + i) % TP_LOG_RING];
    return len;
}

static void logger_drop_oldest(tp_logger *l, size_t len)
{
    l->head = (uint16_t)((l->head + 1u + len) % TP_LOG_RING);
    l->used = (uint16_t)(l->used - 1u - len);
    l->count--;
}

size_t tp_logger_peek(const tp_logger *l, uint8_t *out, size_t cap)
{
    if (l->count == 0 || l->ring[l->head] > cap)
        return 0;
    return logger_peek(l, out);
}

void tp_logger_drop(tp_logger *l)
{
    if (l->count > 0)
        logger_drop_oldest(l, l->ring[l->head]);
}

size_t tp_logger_pop(tp_logger *l, uint8_t *out, size_t cap)
{
    const size_t len = tp_logger_peek(l, out, cap);
    if (len > 0)
        tp_logger_drop(l);
    return len;
}

size_t tp_logger_pop_frame(tp_logger *l, uint8_t *out, size_t cap)
{
    uint8_t rec[TP_LOG_MAX_LEN];
    const size_t len = logger_peek(l, rec);
    size_t n;
    if (len == 0)
        return 0;
    n = tp_frame_encode(rec, len, out, cap);
    if (n > 0)
        logger_drop_oldest(l, len);
    return n;
}

int tp_logger_pop_can(tp_logger *l, tp_can_frame *out, int max)
{
    uint8_t rec[TP_LOG_MAX_LEN];
    const size_t len = logger_peek(l, rec);
    int n;
    if (len == 0)
        return 0;
    n = tp_can_segment(rec, len, out, max);
    if (n > 0)
        logger_drop_oldest(l, len);
    return n;
}
