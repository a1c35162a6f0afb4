/* robot.c - a running robot: the round loop over the port (tripatrol/robot.h). */
#include "tripatrol/robot.h"
#include "tripatrol/snapshot.h"

#include <string.h>

#if defined(__GNUC__)
#define TP_ROBOT_NOINLINE __attribute__((noinline))
#else
#define TP_ROBOT_NOINLINE
#endif

void tp_robot_cfg_default(tp_robot_cfg *cfg, tp_robot_id id, uint8_t role)
{
    memset(cfg, 0, sizeof *cfg);
    tp_node_cfg_default(&cfg->node, id, role);
    cfg->round_ms = 500; /* the r-one's neighbour round */
    cfg->seed_from_port = 1;
}

int tp_robot_init(tp_robot *r, const tp_robot_cfg *cfg, const tp_port *port)
{
    tp_node_cfg nc;
    int rc;
    if (r == NULL || cfg == NULL || port == NULL)
        return TP_NODE_EINVAL;
    memset(r, 0, sizeof *r);
    nc = cfg->node;
    if (cfg->seed_from_port && port->random.get != NULL) {      /* the random policy's seed */
        const uint64_t hi = port->random.get(port->random.ctx); /* in this order */
        nc.seed = (hi << 32) | port->random.get(port->random.ctx);
    }
    nc.events.event = tp_logger_on_event;
    nc.events.ctx = &r->log;
    rc = tp_node_init(&r->node, &nc);
    if (rc != TP_NODE_OK)
        return rc;
    r->port = *port;
    tp_logger_init(&r->log, nc.id, nc.role, cfg->round_ms);
    r->log.image_len = cfg->image_len;
    r->log.image_crc = cfg->image_crc;
    r->log.loader_ok = port->loader.enter != NULL;
    r->move_to = TP_TRI_NONE;
    tp_frame_decoder_init(&r->cmd);
    tp_console_init(&r->console);
    (void)tp_logger_hello(&r->log, tp_node_now(&r->node));
    return TP_NODE_OK;
}

void tp_robot_tick(tp_robot *r)
{
    r->ticks = (uint8_t)(r->ticks + 1u);
}

void tp_robot_moved(tp_robot *r)
{
    r->moved = TP_MOVED_THERE;
}

void tp_robot_move_ended(tp_robot *r, uint8_t how)
{
    if (how != TP_MOVED_NONE)
        r->moved = how;
}

/* Point the inbox at up to `room` messages of q, in place; returns how many. */
static unsigned robot_take(tp_rx *rx, unsigned room, const tp_rxq *q)
{
    unsigned k;
    const tp_rxq_msg *m;
    for (k = 0; k < room && (m = tp_rxq_peek(q, k)) != NULL; k++) {
        rx[k].data = m->data;
        rx[k].len = m->len;
        rx[k].chan = m->chan;
        rx[k].bearing = m->bearing;
    }
    return k;
}

static void robot_drain(void *ctx)
{
    tp_robot_drain_log((tp_robot *)ctx);
}

/* Bytes the round's records may take in the ring: its INPUT (each part
 * its header and length byte, each message 2 bytes and its data) and an
 * EVENT per message (one is dropped with an event, or answered). */
static size_t robot_round_bytes(const tp_inbox *in)
{
    size_t msgs = 0;
    unsigned i;
    for (i = 0; i < in->n; i++)
        msgs += 2u + (in->rx[i].len > 31u ? 31u : in->rx[i].len);
    return msgs + (msgs / TP_LOG_INPUT_MSGS_MAX + 1u) * (TP_LOG_INPUT_LEN(0u) + 1u) +
           (size_t)in->n * (TP_LOG_EVENT_LEN + 1u);
}

/* the port's CAN sink, unless the build has none (TP_ROBOT_CAN) */
#define ROBOT_CAN(r) (TP_ROBOT_CAN && (r)->port.can.send != NULL)

/* The black box's snapshot, before the step: part by part, each drained
 * to the sinks at once, so that the ring needs room for one part only.  A
 * round whose inbox would leave too little room for the rest puts the
 * snapshot off; a part that finds no room cuts it; either way the next
 * round tries again. */
static void robot_snapshot(tp_robot *r, const tp_inbox *in)
{
    const unsigned parts = tp_logger_snap_parts(&r->node);
    size_t room = tp_logger_room(&r->log);
    unsigned k;
    if (r->port.log.write != NULL && !ROBOT_CAN(r))
        room += r->port.log.room(r->port.log.ctx);
    if (room < tp_snap_size(&r->node) + robot_round_bytes(in) + TP_ROBOT_LOG_RESERVE) {
        tp_logger_snap_cut(&r->log);
        return;
    }
    for (k = 0; k < parts; k++) {
        if (tp_logger_snap_part(&r->log, &r->node, k) != 0) {
            tp_logger_snap_cut(&r->log);
            return;
        }
        tp_robot_drain_log(r);
    }
    tp_logger_snap_done(&r->log);
}

void tp_robot_round(tp_robot *r)
{
    tp_inbox in;
    tp_outbox *out = &r->out;
    unsigned n_ir = 0, n_radio = 0, i;
    const uint32_t t0 = r->port.clock_ms.get ? r->port.clock_ms.get(r->port.clock_ms.ctx) : 0;

    /* IR first, as the core judges radio data against the neighbour table */
    if (r->port.ir_rx != NULL)
        n_ir = robot_take(r->rx, TP_ROBOT_INBOX_MAX, r->port.ir_rx);
    if (r->port.radio_rx != NULL)
        n_radio = robot_take(r->rx + n_ir, TP_ROBOT_INBOX_MAX - n_ir, r->port.radio_rx);
    in.rx = r->rx;
    in.n = (uint16_t)(n_ir + n_radio);
    in.moved = r->moved;
    if (r->move_rounds < 0xFFFFu)
        r->move_rounds++;
    if (in.moved) { /* cleared only once read: a report landing now is not lost */
        r->moved = 0;
        (void)tp_logger_move_end(&r->log, tp_node_now(&r->node),
                                 in.moved > TP_MOVED_GAVE_UP ? (uint8_t)TP_MOVED_THERE : in.moved,
                                 r->move_to, r->move_rounds);
    }

    if (tp_logger_snap_due(&r->log, &r->node))
        robot_snapshot(r, &in);
    tp_logger_bbox_input_drained(&r->log, &r->node, &in, robot_drain, r);
    tp_node_step(&r->node, &in, out);
    tp_logger_bbox_output(&r->log, out);

    if (r->port.ir_rx != NULL)
        tp_rxq_release(r->port.ir_rx, n_ir);
    if (r->port.radio_rx != NULL)
        tp_rxq_release(r->port.radio_rx, n_radio);

    if (out->ir_len > 0) {
        if (r->port.ir.send == NULL || !r->port.ir.send(r->port.ir.ctx, out->ir, out->ir_len))
            r->stats.ir_unsent++;
    }
    for (i = 0; i < out->n_radio; i++) {
        if (r->port.radio.send == NULL ||
            !r->port.radio.send(r->port.radio.ctx, out->radio[i], out->radio_len[i]))
            r->stats.radio_unsent++;
    }
    if (out->has_move && r->port.motion.start != NULL) {
        r->port.motion.start(r->port.motion.ctx, &out->move);
        r->move_to = out->move.to;
        r->move_rounds = 0;
    }

    tp_logger_end_round(&r->log, &r->node);
    r->stats.rounds++;
    if (r->port.clock_ms.get != NULL) {
        const uint32_t ms = r->port.clock_ms.get(r->port.clock_ms.ctx) - t0;
        if (ms > r->stats.round_ms_max)
            r->stats.round_ms_max = ms;
    }
}

int tp_robot_due(const tp_robot *r)
{
    return r->ticks != r->ticks_run;
}

/* The longest frame of a record of len bytes (frame.h: CRC, COBS codes,
 * delimiter): the room a record needs on the byte sink. */
static size_t robot_frame_bound(size_t len)
{
    return len + 2u + 1u + (len + 2u) / 254u + 1u;
}

/* The sends have their buffers to themselves (not in the drain loop's
 * frame), so the deepest stack is the larger of the two, not their sum. */
static TP_ROBOT_NOINLINE void robot_send_frame(tp_robot *r, const uint8_t *rec, size_t len)
{
    uint8_t frame[TP_FRAME_MAX_WIRE];
    const size_t n = tp_frame_encode(rec, len, frame, sizeof frame);
    r->port.log.write(r->port.log.ctx, frame, n);
    r->stats.log_frames++;
}

static TP_ROBOT_NOINLINE void robot_send_can(tp_robot *r, const uint8_t *rec, size_t len)
{
    tp_can_frame f; /* one at a time: a record's worth would be 500 B of stack */
    int k;
    for (k = 0; tp_can_frame_at(rec, len, k, &f); k++)
        r->port.can.send(r->port.can.ctx, &f);
    r->stats.can_frames += (uint32_t)k;
}

/* A record leaves when every sink present has room for all of it (a frame
 * is never cut, a record never reaches one sink and not the other). */
void tp_robot_drain_log(tp_robot *r)
{
    const int uart = r->port.log.write != NULL, can = ROBOT_CAN(r);
    uint8_t rec[TP_LOG_MAX_LEN];
    size_t len;
    if (!uart && !can)
        return;
    while ((len = tp_logger_peek(&r->log, rec, sizeof rec)) > 0) {
        const int n_can = can ? tp_can_frames_for(len) : 0;
        if (can && n_can <= 0) {
            tp_logger_drop(&r->log); /* never for the logger's own records */
            r->stats.log_unsendable++;
            continue;
        }
        if ((uart && r->port.log.room(r->port.log.ctx) < robot_frame_bound(len)) ||
            (can && r->port.can.room(r->port.can.ctx) < (unsigned)n_can))
            break;
        tp_logger_drop(&r->log);
        if (uart)
            robot_send_frame(r, rec, len);
        if (can)
            robot_send_can(r, rec, len);
    }
}

int tp_robot_poll(tp_robot *r)
{
    const uint8_t ticks = r->ticks;
    uint8_t due = (uint8_t)(ticks - r->ticks_run);
    int ran = 0;
    if (due > 1) { /* fell behind: run one round, not a burst of stale ones */
        r->stats.late += (uint32_t)(due - 1u);
        due = 1;
    }
    r->ticks_run = ticks;
    if (due) {
        tp_robot_round(r);
        ran = 1;
    }
    tp_robot_drain_log(r);
    return ran;
}

static const char *const robot_loader_names[] = {"xmodem", "host", "receive", "limbo"};

void tp_robot_enter_loader(tp_robot *r, uint8_t mode, const char *why)
{
    char text[64];
    size_t n = 0;
    const char *parts[4];
    unsigned i;
    parts[0] = "loader mode=";
    parts[1] = mode <= TP_LOG_LOADER_LIMBO ? robot_loader_names[mode] : "?";
    parts[2] = r->port.loader.enter != NULL ? " by=" : " refused: no loader, by=";
    parts[3] = why;
    for (i = 0; i < 4; i++) {
        const char *s = parts[i];
        while (*s && n < sizeof text)
            text[n++] = *s++;
    }
    (void)tp_logger_text(&r->log, tp_node_now(&r->node),
                         r->port.loader.enter != NULL ? TP_LOG_INFO : TP_LOG_WARN, text, n);
    tp_robot_drain_log(r);
    if (r->port.loader.enter != NULL && mode <= TP_LOG_LOADER_LIMBO)
        r->port.loader.enter(r->port.loader.ctx, mode);
    r->stats.loader_refused++;
}

void tp_robot_host_record(tp_robot *r, const uint8_t *rec, size_t len)
{
    if (tp_logger_command(&r->log, tp_node_now(&r->node), rec, len) == TP_LOG_OK)
        r->stats.host_commands++;
    else
        r->stats.host_bad++;
    if (r->log.loader_req) { /* ENTER_LOADER, ACKed: leave once the ACK is out */
        const uint8_t mode = (uint8_t)(r->log.loader_req - 1u);
        r->log.loader_req = 0;
        tp_robot_enter_loader(r, mode, "command");
    }
}

void tp_robot_host_bytes(tp_robot *r, const uint8_t *data, size_t len)
{
    uint8_t rec[TP_FRAME_MAX_RECORD];
    while (len > 0) {
        size_t used = 0, i;
        int console = 0;
        int n = tp_frame_decoder_push(&r->cmd, data, len, &used, rec);
        for (i = 0; i < used; i++) { /* the same bytes, read as console lines */
            const int c = tp_console_byte(&r->console, data[i]);
            if (c && !console)
                console = c;
        }
        data += used;
        len -= used;
        if (n >= 0)
            tp_robot_host_record(r, rec, (size_t)n);
        if (console)
            tp_robot_enter_loader(r, (uint8_t)(console - 1), "console");
        if (n < 0)
            break;
    }
}
