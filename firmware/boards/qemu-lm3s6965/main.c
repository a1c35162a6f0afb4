/*
 * main.c - a robot under QEMU (-M lm3s6965evb) with the world on a tether.
 *
 * One static tp_robot runs the firmware's own round loop (robot.c) over a
 * port whose IR, radio, motion and round tick come from the tether on UART1
 * (tether.h, protocol/tether.md) and whose log sink is UART0, the ordinary
 * log stream of a robot.  Host commands arriving on UART0 go to the logger
 * as on a robot.  The emulator (host/tripatrol/sim/qemu.py) deploys the
 * robot over the tether, then per round sends what the world delivers to
 * it and the round tick; the board runs tp_robot_round, sends its log
 * records on UART0 and answers with what the round put out.
 *
 * Motion in the world (the emulator's physics): the robot's navigation
 * (firmware/nav) runs here, on what the tether brings: each IR frame its
 * navigation hears (heard), each motor period of its body in the world
 * (drive: the heading, the odometer, the bump bits; answered by the
 * navigation's command, wheels).  Once driven, a move the core decides
 * starts the navigation, and the navigation's verdict is how the move
 * ended at each round; undriven (no physics), the round's moved says so,
 * as before.
 */
#include <string.h>

#include "board.h"
#include "lm3s.h"
#include "tripatrol/bootimage.h"
#include "tripatrol/frame.h"
#include "tripatrol/protohash.h"
#include "tripatrol/robot.h"
#include "tripatrol/ronebl.h"
#include "tripatrol/nav.h"
#include "tripatrol/tether.h"

static tp_robot qb_robot;
static int qb_ready; /* setup accepted: qb_robot is initialised */
static tp_rxq qb_ir_q, qb_radio_q;
/* As many slots as the world delivers in a round (TP_ROBOT_INBOX_MAX, the
 * host checks it at boot), each a whole slot wide: a message too long for
 * its channel must reach the core, which drops and counts it as the twin
 * does. */
#define QB_RXQ_SLOTS TP_RXQ_SLOTS_MAX
static uint8_t qb_ir_buf[TP_RXQ_BYTES(QB_RXQ_SLOTS, TP_RXQ_DATA_MAX)];
static uint8_t qb_radio_buf[TP_RXQ_BYTES(QB_RXQ_SLOTS, TP_RXQ_DATA_MAX)];
static tp_tether_sent qb_sent; /* this round's output, filled by the port */
static tp_tether_stats qb_stats;
static uint32_t qb_dropped_round; /* rx refused since the last round */
static uint32_t qb_rng = 0x9E3779B9u;
static tp_frame_decoder qb_tether; /* frames arriving on UART1 */
static tp_nav qb_nav;
static tp_rone_pose qb_pose; /* the body's, at the last drive */
static uint8_t qb_driven;    /* the world drives the navigation (physics) */

/* ---- the port ---------------------------------------------------------------- */
static int qb_ir_send(void *ctx, const uint8_t *data, uint8_t len)
{
    tp_outbox *o = &qb_sent.out;
    (void)ctx;
    if (len > TP_IR_PAYLOAD_MAX)
        return 0;
    memcpy(o->ir, data, len);
    o->ir_len = len;
    return 1;
}

static int qb_radio_send(void *ctx, const uint8_t *data, uint8_t len)
{
    tp_outbox *o = &qb_sent.out;
    (void)ctx;
    if (o->n_radio >= TP_RADIO_TX_MAX || len > TP_RADIO_PAYLOAD_MAX || len == 0)
        return 0;
    memcpy(o->radio[o->n_radio], data, len);
    o->radio_len[o->n_radio++] = len;
    return 1;
}

static void qb_motion_start(void *ctx, const tp_move *m)
{
    (void)ctx;
    qb_sent.out.has_move = 1;
    qb_sent.out.move = *m;
    if (qb_driven)
        tp_nav_start(&qb_nav, m, &qb_pose);
}

static size_t qb_log_room(void *ctx)
{
    (void)ctx;
    return TP_FRAME_MAX_WIRE; /* the UART is written by polling: always room */
}

static void qb_log_write(void *ctx, const uint8_t *data, size_t len)
{
    (void)ctx;
    qb_uart_write(0, data, len);
}

static uint32_t qb_random(void *ctx)
{
    (void)ctx;
    qb_rng ^= qb_rng << 13;
    qb_rng ^= qb_rng >> 17;
    qb_rng ^= qb_rng << 5;
    return qb_rng;
}

/* Milliseconds of core clock counted by the free-running SysTick (read far
 * more often than it wraps while the board works; time asleep between
 * rounds is not counted, and a lockstep robot has no other time). */
static uint32_t qb_clock(void *ctx)
{
    static uint64_t ticks;
    static uint32_t last;
    const uint32_t now = qb_ticks();
    (void)ctx;
    ticks += (last - now) & QB_TICK_MASK; /* SysTick counts down */
    last = now;
    return (uint32_t)(ticks / (QB_CORE_HZ / 1000u));
}

/* The hand-over to the r-one's own loader (a stand-in for it is loaded at
 * its address beside this image: tests/test_ronebl_handoff.py): the state
 * page is the last KB of SRAM, QEMU modelling no flash writes. */
static tp_lm3s_ramflash qb_state_ram;
static tp_flash_ops qb_state_ops;
#define QB_RONE_SUBNET TP_RONEBL_APP_SUBNET_DEFAULT

static void qb_loader_enter(void *ctx, uint8_t mode)
{
    const uint32_t state = tp_ronebl_state_of(mode);
    (void)ctx;
    if (state == 0)
        return;
    tp_lm3s_ronebl_enter(&qb_state_ops, TP_RONEBL_QEMU_STATE_PAGE, state, QB_RONE_SUBNET);
}

static const tp_port qb_port = {
    &qb_ir_q,
    &qb_radio_q,
    {NULL, qb_ir_send},
    {NULL, qb_radio_send},
    {NULL, qb_motion_start},
    {NULL, qb_log_room, qb_log_write},
    {NULL, NULL, NULL},
    {NULL, qb_random},
    {NULL, qb_clock},
    {NULL, qb_loader_enter},
};

/* The image as it is in flash (HELLO's image_len, image_crc). */
extern const uint8_t __flash_start[], __flash_used[];

/* ---- the tether --------------------------------------------------------------- */
static void qb_send(const tp_tether_msg *m)
{
    uint8_t wire[TP_FRAME_MAX_WIRE];
    const size_t n = tp_tether_frame(m, wire, sizeof wire);
    if (n > 0)
        qb_uart_write(1, wire, n);
}

static void qb_ack(uint8_t code, int rc)
{
    tp_tether_msg m;
    m.type = TP_TETHER_ACK;
    m.u.ack.code = code;
    m.u.ack.rc = (int8_t)rc;
    qb_send(&m);
}

static void qb_boot(void)
{
    tp_tether_msg m;
    m.type = TP_TETHER_BOOT;
    m.u.boot.version = TP_TETHER_VERSION;
    m.u.boot.hash = TP_PROTO_HASH;
    m.u.boot.node_size = (uint16_t)sizeof(tp_node);
    m.u.boot.inbox_max = TP_ROBOT_INBOX_MAX;
    m.u.boot.rxq_len = (uint8_t)tp_rxq_capacity(&qb_ir_q);
    m.u.boot.nbr_max = TP_NBR_MAX;
    m.u.boot.tri_max = TP_TRI_MAX;
    m.u.boot.owned_max = TP_OWNED_MAX;
    m.u.boot.radio_tx_max = TP_RADIO_TX_MAX;
    m.u.boot.tick_hz = QB_CORE_HZ;
    qb_send(&m);
}

static int qb_setup(const tp_tether_setup *s)
{
    tp_robot_cfg cfg;
    int rc;
    if (qb_ready)
        return TP_NODE_ESTARTED;
    tp_robot_cfg_default(&cfg, s->id, s->role);
    cfg.node.policy = s->policy;
    cfg.node.nbr_timeout = s->nbr_timeout;
    cfg.node.announce_period = s->announce_period;
    cfg.node.publish_repeat = s->publish_repeat;
    cfg.node.reply_timeout = s->reply_timeout;
    cfg.node.max_retries = s->max_retries;
    cfg.node.cache_ttl = s->cache_ttl;
    cfg.node.cache_hold = s->cache_hold;
    cfg.node.backoff = s->backoff;
    cfg.node.locate_wait = s->locate_wait;
    cfg.node.first_round = s->first_round;
    cfg.node.seed = s->seed;
    cfg.round_ms = s->round_ms;
    cfg.seed_from_port = 0; /* the world's seed, exactly, even 0 */
    cfg.image_len = (uint32_t)(uintptr_t)__flash_used;
    cfg.image_crc = tp_crc32(0, __flash_start, cfg.image_len);
    rc = tp_robot_init(&qb_robot, &cfg, &qb_port);
    qb_ready = rc == TP_NODE_OK;
    qb_rng ^= s->id;
    return rc;
}

static void qb_round(uint8_t moved)
{
    tp_tether_msg m;
    uint32_t t0, t1, dt;
    if (!qb_ready) {
        qb_ack(TP_TETHER_ROUND, TP_NODE_EINVAL);
        return;
    }
    qb_sent.out.ir_len = 0;
    qb_sent.out.n_radio = 0;
    qb_sent.out.has_move = 0;
    if (qb_driven) /* the navigation's verdict, of this round's frames */
        moved = tp_nav_round(&qb_nav);
    tp_robot_move_ended(&qb_robot, moved);
    t0 = qb_ticks();
    tp_robot_round(&qb_robot);
    t1 = qb_ticks();
    dt = (t0 - t1) & QB_TICK_MASK; /* SysTick counts down */
    tp_robot_drain_log(&qb_robot); /* the round's records, before the answer */
    qb_stats.rounds++;
    qb_stats.ticks_total += dt;
    if (dt > qb_stats.ticks_max)
        qb_stats.ticks_max = dt;
    qb_sent.now = tp_node_now(&qb_robot.node);
    qb_sent.ticks = dt;
    qb_sent.rx_dropped = (uint8_t)(qb_dropped_round > 255u ? 255u : qb_dropped_round);
    qb_dropped_round = 0;
    m.type = TP_TETHER_SENT;
    m.u.sent = qb_sent;
    qb_send(&m);
}

static void qb_query(void)
{
    tp_tether_msg m;
    qb_stats.stack_used = qb_stack_used();
    qb_stats.stack_size = qb_stack_size();
    qb_stats.ir_unsent = qb_robot.stats.ir_unsent;
    qb_stats.radio_unsent = qb_robot.stats.radio_unsent;
    qb_stats.log_frames = qb_robot.stats.log_frames;
    m.type = TP_TETHER_STATS;
    m.u.stats = qb_stats;
    {
        unsigned k;
        for (k = 0; k < TP_FRAME_DROP_COUNT; k++)
            m.u.stats.bad_frames += qb_tether.dropped[k];
    }
    qb_send(&m);
}

static void qb_handle(const uint8_t *rec, size_t len)
{
    static tp_tether_msg m; /* static: a message is as large as an outbox */
    if (tp_tether_decode(rec, len, &m) != 0) {
        qb_stats.bad_frames++;
        return;
    }
    switch (m.type) {
    case TP_TETHER_SETUP:
        qb_ack(m.type, qb_setup(&m.u.setup));
        break;
    case TP_TETHER_SIDE:
        qb_ack(m.type,
               qb_ready ? tp_node_add_neighbour(&qb_robot.node, m.u.side.nbr) : TP_NODE_EINVAL);
        break;
    case TP_TETHER_OWNED:
        qb_ack(m.type, qb_ready ? tp_node_add_owned_triangle(&qb_robot.node, m.u.owned.tri,
                                                             m.u.owned.a, m.u.owned.b, m.u.owned.c)
                                : TP_NODE_EINVAL);
        break;
    case TP_TETHER_PLACE:
        qb_ack(m.type, qb_ready
                           ? tp_node_place_patroller(&qb_robot.node, m.u.place.tri, m.u.place.owner,
                                                     m.u.place.a, m.u.place.b, m.u.place.c)
                           : TP_NODE_EINVAL);
        break;
    case TP_TETHER_RX:
        if (!tp_rxq_push(m.u.rx.chan == TP_CHAN_IR ? &qb_ir_q : &qb_radio_q, m.u.rx.chan,
                         m.u.rx.bearing, m.u.rx.data, m.u.rx.len)) {
            qb_dropped_round++;
            qb_stats.rx_dropped++;
        }
        break;
    case TP_TETHER_ROUND:
        qb_round(m.u.round.moved);
        break;
    case TP_TETHER_NAV: {
        tp_nav_cfg cfg; /* the world's copy's configuration */
        cfg.cruise_mms = m.u.nav.cruise_mms;
        cfg.back_mms = m.u.nav.back_mms;
        cfg.back_mm = m.u.nav.back_mm;
        cfg.turn_gain = m.u.nav.turn_gain;
        cfg.rv_max = m.u.nav.rv_max;
        cfg.arrive_gap = m.u.nav.arrive_gap;
        cfg.max_rounds = m.u.nav.max_rounds;
        cfg.lost_rounds = m.u.nav.lost_rounds;
        cfg.max_bumps = m.u.nav.max_bumps;
        cfg.reaim_deg = m.u.nav.reaim_deg;
        tp_nav_init(&qb_nav, &cfg);
        qb_ack(TP_TETHER_NAV, 0);
        break;
    }
    case TP_TETHER_HEARD:
        qb_driven = 1;
        tp_nav_hear(&qb_nav, m.u.heard.id, m.u.heard.bearing, m.u.heard.flags, m.u.heard.range_mm,
                    m.u.heard.heading_mrad);
        break;
    case TP_TETHER_DRIVE: {
        int32_t tv, rv;
        qb_driven = 1;
        qb_pose.theta_mrad = m.u.drive.theta_mrad;
        qb_pose.odometer_mm = m.u.drive.odometer_mm;
        tp_nav_control(&qb_nav, &qb_pose, m.u.drive.bumps, &tv, &rv);
        m.type = TP_TETHER_WHEELS;
        m.u.wheels.tv = (int16_t)tv;
        m.u.wheels.rv = (int16_t)rv;
        m.u.wheels.state = qb_nav.state;
        qb_send(&m);
        break;
    }
    case TP_TETHER_QUERY:
        qb_query();
        break;
    case TP_TETHER_PACKET: {
        /* what the r-one's radio would hear below the tripatrol link: only
         * the loader's PROGRAM_TIME means anything here */
        const int mode = qb_ready
                             ? tp_ronebl_program_time(m.u.packet.data, TP_TETHER_PACKET_DATA_LEN,
                                                      qb_robot.log.robot, QB_RONE_SUBNET)
                             : 0;
        if (mode)
            tp_robot_enter_loader(&qb_robot, (uint8_t)(mode - 1), "radio");
        else
            qb_stats.foreign++;
        break;
    }
    default:
        qb_stats.bad_frames++; /* a message for the host */
        break;
    }
    if (qb_ready)
        tp_robot_drain_log(&qb_robot);
}

int main(void)
{
    static uint8_t rec[TP_FRAME_MAX_RECORD];
    qb_init();
    tp_lm3s_ramflash_init(&qb_state_ram, &qb_state_ops, TP_RONEBL_QEMU_STATE_PAGE,
                          TP_RONEBL_QEMU_STATE_PAGE + TP_RONEBL_STATE_PAGE_SIZE,
                          TP_RONEBL_STATE_PAGE_SIZE);
    (void)tp_rxq_init(&qb_ir_q, qb_ir_buf, QB_RXQ_SLOTS, TP_RXQ_DATA_MAX);
    (void)tp_rxq_init(&qb_radio_q, qb_radio_buf, QB_RXQ_SLOTS, TP_RXQ_DATA_MAX);
    tp_frame_decoder_init(&qb_tether);
    {
        tp_nav_cfg cfg;
        tp_nav_cfg_default(&cfg);
        tp_nav_init(&qb_nav, &cfg);
    }
    qb_boot();
    for (;;) {
        int c, busy = 0;
        while ((c = qb_uart_getc(1)) >= 0) {
            const int n = tp_frame_decoder_feed(&qb_tether, (uint8_t)c, rec);
            busy = 1;
            if (n >= 0)
                qb_handle(rec, (size_t)n);
        }
        while ((c = qb_uart_getc(0)) >= 0) {
            const uint8_t b = (uint8_t)c;
            busy = 1;
            if (qb_ready)
                tp_robot_host_bytes(&qb_robot, &b, 1);
        }
        if (busy && qb_ready)
            tp_robot_drain_log(&qb_robot); /* a command's ACK goes out at once, as on a robot */
        if (!busy)
            qb_wait_rx();
    }
}
