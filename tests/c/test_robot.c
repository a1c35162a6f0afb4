/* test_robot.c - the robot loop over a port (tripatrol/robot.h): a small
 * swarm of tp_robots whose ports deliver to each other's queues patrols, the
 * log sink receives whole frames of real records, the tick and the queues
 * behave, host commands are answered. */
#include <string.h>

#include "check.h"
#include "logcan_reasm.h" /* the host's halves: reassembling and decoding */
#include "tripatrol/logcodec.h"
#include "tripatrol/robot.h"

/* ---- a tiny world: every robot hears every other one ---------------------- */
#define N_ROBOTS 5 /* mapping robots 1..4, patroller 9 */
#define LOG_CAP 65536

typedef struct fake {
    int index;
    int ir_room, radio_room;   /* sends the port takes this round (-1: any) */
    size_t log_room;           /* bytes the UART sink takes at a time */
    size_t round_cap;          /* 0, or bytes it takes until round_used is reset (a TX ring) */
    size_t round_used;
    uint8_t log[LOG_CAP];
    size_t log_len;
    int moves;
    tp_move last_move;
    /* what it sent this round, delivered after everybody stepped */
    uint8_t ir[TP_IR_PAYLOAD_MAX];
    uint8_t ir_len;
    uint8_t radio[TP_RADIO_TX_MAX][TP_RADIO_PAYLOAD_MAX];
    uint8_t radio_len[TP_RADIO_TX_MAX];
    int n_radio;
} fake;

static tp_robot robots[N_ROBOTS];
static fake fakes[N_ROBOTS];
#define RXQ_SLOTS 32
static tp_rxq ir_q[N_ROBOTS], radio_q[N_ROBOTS];
static uint8_t ir_buf[N_ROBOTS][TP_RXQ_BYTES(RXQ_SLOTS, TP_IR_PAYLOAD_MAX)];
static uint8_t radio_buf[N_ROBOTS][TP_RXQ_BYTES(RXQ_SLOTS, TP_RADIO_PAYLOAD_MAX)];
static const tp_robot_id ids[N_ROBOTS] = {1, 2, 3, 4, 9};

static int fake_ir(void *ctx, const uint8_t *d, uint8_t len)
{
    fake *f = (fake *)ctx;
    if (f->ir_room == 0)
        return 0;
    memcpy(f->ir, d, len);
    f->ir_len = len;
    return 1;
}

static int fake_radio(void *ctx, const uint8_t *d, uint8_t len)
{
    fake *f = (fake *)ctx;
    if (f->radio_room == 0 || f->n_radio >= TP_RADIO_TX_MAX)
        return 0;
    if (f->radio_room > 0)
        f->radio_room--;
    memcpy(f->radio[f->n_radio], d, len);
    f->radio_len[f->n_radio++] = len;
    return 1;
}

static void fake_move(void *ctx, const tp_move *m)
{
    fake *f = (fake *)ctx;
    f->moves++;
    f->last_move = *m;
}

static size_t fake_room(void *ctx)
{
    fake *f = (fake *)ctx;
    size_t left = LOG_CAP - f->log_len;
    if (f->round_cap != 0 && f->round_cap - f->round_used < left)
        left = f->round_cap - f->round_used;
    return left < f->log_room ? left : f->log_room;
}

static void fake_write(void *ctx, const uint8_t *d, size_t len)
{
    fake *f = (fake *)ctx;
    CHECK(len <= fake_room(ctx)); /* the robot never writes past the room */
    memcpy(f->log + f->log_len, d, len);
    f->log_len += len;
    f->round_used += len;
}

static void world_init(void)
{
    int i;
    memset(fakes, 0, sizeof fakes);
    for (i = 0; i < N_ROBOTS; i++) {
        tp_robot_cfg cfg;
        tp_port port;
        memset(&port, 0, sizeof port);
        fakes[i].index = i;
        fakes[i].ir_room = fakes[i].radio_room = -1;
        fakes[i].log_room = 4096;
        tp_rxq_init(&ir_q[i], ir_buf[i], RXQ_SLOTS, TP_IR_PAYLOAD_MAX);
        tp_rxq_init(&radio_q[i], radio_buf[i], RXQ_SLOTS, TP_RADIO_PAYLOAD_MAX);
        port.ir_rx = &ir_q[i];
        port.radio_rx = &radio_q[i];
        port.ir.ctx = port.radio.ctx = port.motion.ctx = port.log.ctx = &fakes[i];
        port.ir.send = fake_ir;
        port.radio.send = fake_radio;
        port.motion.start = fake_move;
        port.log.room = fake_room;
        port.log.write = fake_write;
        tp_robot_cfg_default(&cfg, ids[i], i == 4 ? TP_ROLE_PATROLLER : TP_ROLE_MAPPING);
        cfg.node.policy = TP_POLICY_LRV_V;
        CHECK_EQ(tp_robot_init(&robots[i], &cfg, &port), TP_NODE_OK);
    }
    /* T10 = (1, 2, 3) owned by 1, T11 = (2, 3, 4) owned by 4 */
    CHECK_EQ(tp_node_add_owned_triangle(&robots[0].node, 10, 1, 2, 3), TP_NODE_OK);
    CHECK_EQ(tp_node_add_owned_triangle(&robots[3].node, 11, 2, 3, 4), TP_NODE_OK);
    CHECK_EQ(tp_node_add_neighbour(&robots[1].node, 1), TP_NODE_OK);
    CHECK_EQ(tp_node_add_neighbour(&robots[1].node, 3), TP_NODE_OK);
    CHECK_EQ(tp_node_add_neighbour(&robots[1].node, 4), TP_NODE_OK);
    CHECK_EQ(tp_node_add_neighbour(&robots[2].node, 1), TP_NODE_OK);
    CHECK_EQ(tp_node_add_neighbour(&robots[2].node, 2), TP_NODE_OK);
    CHECK_EQ(tp_node_add_neighbour(&robots[2].node, 4), TP_NODE_OK);
    CHECK_EQ(tp_node_place_patroller(&robots[4].node, 10, 1, 1, 2, 3), TP_NODE_OK);
}

/* One synchronous round: every robot steps, then what each sent reaches
 * every other one (IR with a bearing that depends on the sender). */
static void world_round(void)
{
    int i, j, k;
    for (i = 0; i < N_ROBOTS; i++) {
        fakes[i].ir_len = 0;
        fakes[i].n_radio = 0;
        tp_robot_tick(&robots[i]);
        CHECK_EQ(tp_robot_poll(&robots[i]), 1);
    }
    for (i = 0; i < N_ROBOTS; i++)
        for (j = 0; j < N_ROBOTS; j++) {
            if (i == j)
                continue;
            if (fakes[i].ir_len)
                tp_rxq_push(&ir_q[j], TP_CHAN_IR, (tp_bearing)(50 * i), fakes[i].ir,
                            fakes[i].ir_len);
            for (k = 0; k < fakes[i].n_radio; k++)
                tp_rxq_push(&radio_q[j], TP_CHAN_RADIO, 0, fakes[i].radio[k],
                            fakes[i].radio_len[k]);
        }
}

/* Decode a robot's log stream: counts of records by type, the rounds of its
 * ROUND records strictly increasing; returns the number of good frames. */
static int decode_log(const fake *f, int *by_type, int *move_events, int *bad)
{
    tp_frame_decoder d;
    uint8_t rec[TP_FRAME_MAX_RECORD];
    size_t i;
    int frames = 0, last_round = -1;
    tp_frame_decoder_init(&d);
    *bad = 0;
    for (i = 0; i < f->log_len; i++) {
        const int n = tp_frame_decoder_feed(&d, f->log[i], rec);
        tp_log_rec r;
        if (n < 0)
            continue;
        frames++;
        if (tp_log_decode(rec, (size_t)n, &r) != TP_LOG_OK) {
            (*bad)++;
            continue;
        }
        if (r.type < 16)
            by_type[r.type]++;
        if (r.type == TP_LOG_ROUND) {
            CHECK((int)r.round > last_round);
            last_round = r.round;
        }
        if (r.type == TP_LOG_EVENT && r.u.event.kind == TP_EV_MOVE)
            (*move_events)++;
    }
    for (i = 0; i < TP_FRAME_DROP_COUNT; i++)
        *bad += (int)d.dropped[i];
    return frames;
}

static void test_swarm_patrols_through_ports(void)
{
    int r, moves = 0, expect_to = 11, by_type[16], move_events = 0, bad = 0;
    world_init();
    for (r = 0; r < 300; r++) {
        const int before = fakes[4].moves;
        world_round();
        if (fakes[4].moves != before) {
            /* the patroller's motion driver was told where to go: the two
             * triangles in turn, each time with its owner */
            CHECK_EQ(fakes[4].last_move.to, expect_to);
            CHECK_EQ(fakes[4].last_move.owner, expect_to == 11 ? 4 : 1);
            expect_to = expect_to == 11 ? 10 : 11;
            moves++;
            tp_robot_moved(&robots[4]); /* the move ends before the next round */
        }
    }
    CHECK(moves >= 20);
    CHECK_EQ(robots[4].stats.rounds, 300);
    CHECK_EQ(robots[4].node.stats.pat_moves, (uint32_t)moves);
    CHECK_EQ(robots[0].stats.ir_unsent + robots[0].stats.radio_unsent, 0);
    /* the owners served the requests that came through the radio queues */
    CHECK(robots[0].node.stats.decisions + robots[3].node.stats.decisions >= (uint32_t)moves);
    /* every robot's log: a HELLO first, a ROUND per round, moves as events */
    memset(by_type, 0, sizeof by_type);
    CHECK(decode_log(&fakes[4], by_type, &move_events, &bad) > 300);
    CHECK_EQ(bad, 0);
    CHECK(by_type[TP_LOG_HELLO] >= 1);
    CHECK_EQ(by_type[TP_LOG_ROUND], 300);
    CHECK_EQ(move_events, moves);
}

/* The MOVE_END records of a robot's log, in order, into out[0..max). */
static int move_ends(const fake *f, tp_log_rec *out, int max)
{
    tp_frame_decoder d;
    uint8_t rec[TP_FRAME_MAX_RECORD];
    size_t i;
    int n_out = 0;
    tp_frame_decoder_init(&d);
    for (i = 0; i < f->log_len; i++) {
        const int n = tp_frame_decoder_feed(&d, f->log[i], rec);
        tp_log_rec r;
        if (n >= 0 && tp_log_decode(rec, (size_t)n, &r) == TP_LOG_OK && r.type == TP_LOG_MOVE_END
            && n_out < max)
            out[n_out++] = r;
    }
    return n_out;
}

static void test_a_move_report_is_logged(void)
{
    tp_log_rec got[8];
    int r, started = -1;
    world_init();
    for (r = 0; r < 60 && started < 0; r++) {
        world_round();
        if (fakes[4].moves > 0)
            started = r;
    }
    CHECK(started >= 0);
    CHECK_EQ(move_ends(&fakes[4], got, 8), 0); /* nothing ended yet */
    world_round();
    world_round(); /* two rounds on the way */
    tp_robot_move_ended(&robots[4], TP_MOVED_GAVE_UP);
    world_round();
    CHECK_EQ(move_ends(&fakes[4], got, 8), 1);
    CHECK_EQ(got[0].robot, ids[4]);
    CHECK_EQ(got[0].u.move_end.result, TP_MOVED_GAVE_UP);
    CHECK_EQ(got[0].u.move_end.to, fakes[4].last_move.to);
    CHECK_EQ(got[0].u.move_end.rounds, 3);
    CHECK_EQ(got[0].round, tp_node_now(&robots[4].node) - 1u); /* the round that read the report */
    /* a value past the known ones reads as THERE, as the core reads it */
    tp_robot_move_ended(&robots[4], 9);
    world_round();
    CHECK_EQ(move_ends(&fakes[4], got, 8), 2);
    CHECK_EQ(got[1].u.move_end.result, TP_MOVED_THERE);
    /* with the event records off, none */
    robots[4].log.en_event = 0;
    tp_robot_moved(&robots[4]);
    world_round();
    CHECK_EQ(move_ends(&fakes[4], got, 8), 2);
}

static void test_inbox_order_and_limit(void)
{
    uint8_t junk[4] = {0xFF, 0xFF, 0xFF, 0xFF};
    uint32_t dropped;
    int i;
    world_init();
    /* a full radio queue and one IR message: more than a round takes */
    for (i = 0; i < RXQ_SLOTS; i++)
        CHECK(tp_rxq_push(&radio_q[0], TP_CHAN_RADIO, 0, junk, sizeof junk));
    tp_rxq_push(&ir_q[0], TP_CHAN_IR, 0, junk, 1);
    tp_robot_round(&robots[0]);
    /* the IR one first, then TP_ROBOT_INBOX_MAX - 1 radio ones were taken
     * and released; the rest wait for the next round */
    CHECK_EQ(tp_rxq_count(&ir_q[0]), 0);
    CHECK_EQ(tp_rxq_count(&radio_q[0]), RXQ_SLOTS - (TP_ROBOT_INBOX_MAX - 1));
    for (i = 1, dropped = 0; i < TP_DROP_COUNT; i++)
        dropped += robots[0].node.stats.drop[i];
    CHECK_EQ(dropped, (uint32_t)TP_ROBOT_INBOX_MAX); /* all junk, every one judged */
    tp_robot_round(&robots[0]);
    CHECK_EQ(tp_rxq_count(&radio_q[0]), 0);
}

static void test_tick_runs_one_round_and_counts_late(void)
{
    world_init();
    CHECK_EQ(tp_robot_poll(&robots[0]), 0); /* no tick, no round */
    tp_robot_tick(&robots[0]);
    tp_robot_tick(&robots[0]);
    tp_robot_tick(&robots[0]);
    CHECK_EQ(tp_robot_poll(&robots[0]), 1); /* behind: one round, not a burst */
    CHECK_EQ(robots[0].stats.late, 2);
    CHECK_EQ(robots[0].stats.rounds, 1);
    CHECK_EQ(tp_robot_poll(&robots[0]), 0);
    CHECK_EQ(tp_node_now(&robots[0].node), 1);
}

static void test_unsent_counted(void)
{
    uint32_t radio_tx;
    int r, t;
    world_init();
    fakes[0].ir_room = 0;
    fakes[0].radio_room = 0;
    for (r = 0; r < 20; r++) /* it hears its corners, so it announces T10 */
        world_round();
    CHECK_EQ(robots[0].stats.ir_unsent, 20);
    CHECK(robots[0].stats.radio_unsent >= 1);
    for (t = 0, radio_tx = 0; t < TP_MSG_TYPES; t++) /* every packet the core sent */
        radio_tx += t == TP_MSG_BEACON ? 0 : robots[0].node.stats.tx[t];
    CHECK_EQ(robots[0].stats.radio_unsent, radio_tx);
}

static void test_log_room_respected(void)
{
    int by_type[16], moves = 0, bad = 0, frames, r;
    world_init();
    fakes[0].log_room = 30; /* HELLO and EVENT frames fit, an owner's ROUND does not */
    for (r = 0; r < 5; r++)
        world_round();
    memset(by_type, 0, sizeof by_type);
    frames = decode_log(&fakes[0], by_type, &moves, &bad);
    CHECK_EQ(bad, 0); /* no frame was cut */
    CHECK(frames >= 1);
    CHECK_EQ(by_type[TP_LOG_ROUND], 0);
    CHECK(robots[0].log.count > 0); /* the rest is still queued, not lost */
    fakes[0].log_room = 4096;
    tp_robot_drain_log(&robots[0]);
    memset(by_type, 0, sizeof by_type);
    decode_log(&fakes[0], by_type, &moves, &bad);
    CHECK_EQ(bad, 0);
    CHECK_EQ(by_type[TP_LOG_ROUND], 5);
}

static void test_host_command_answered(void)
{
    tp_log_cmd c;
    uint8_t rec[16], frame[TP_FRAME_MAX_WIRE], noise[3] = {0x12, 0x34, 0x00};
    size_t n, w;
    int by_type[16], moves = 0, bad = 0;
    world_init();
    memset(&c, 0, sizeof c);
    c.type = TP_LOG_CMD_PING;
    c.robot = 1;
    c.token = 77;
    n = tp_log_cmd_encode(&c, rec, sizeof rec);
    CHECK(n > 0);
    w = tp_frame_encode(rec, n, frame, sizeof frame);
    CHECK(w > 0);
    tp_robot_host_bytes(&robots[0], noise, sizeof noise); /* a broken frame first */
    tp_robot_host_bytes(&robots[0], frame, 2);            /* then one in pieces */
    tp_robot_host_bytes(&robots[0], frame + 2, w - 2);
    CHECK_EQ(robots[0].stats.host_commands, 1);
    c.robot = 2; /* another robot's: not answered */
    n = tp_log_cmd_encode(&c, rec, sizeof rec);
    w = tp_frame_encode(rec, n, frame, sizeof frame);
    tp_robot_host_bytes(&robots[0], frame, w);
    CHECK_EQ(robots[0].stats.host_commands, 1);
    CHECK_EQ(robots[0].stats.host_bad, 1);
    tp_robot_drain_log(&robots[0]);
    memset(by_type, 0, sizeof by_type);
    decode_log(&fakes[0], by_type, &moves, &bad);
    CHECK_EQ(by_type[TP_LOG_ACK], 1);
}

/* ---- the hand-over to a boot loader --------------------------------------- */
static int loader_calls, loader_mode;
static size_t loader_log_at; /* bytes the log sink had when the loader was entered */

static void fake_loader(void *ctx, uint8_t mode)
{
    loader_calls++;
    loader_mode = mode;
    loader_log_at = ((fake *)ctx)->log_len;
}

/* The TEXT and ACK records of a robot's log: the last ACK's status (-1:
 * none), and whether a TEXT starting with `text` came. */
static int last_ack(const fake *f, const char *text, int *text_seen)
{
    tp_frame_decoder d;
    uint8_t rec[TP_FRAME_MAX_RECORD];
    size_t i;
    int status = -1;
    tp_frame_decoder_init(&d);
    *text_seen = 0;
    for (i = 0; i < f->log_len; i++) {
        const int n = tp_frame_decoder_feed(&d, f->log[i], rec);
        tp_log_rec r;
        if (n < 0 || tp_log_decode(rec, (size_t)n, &r) != TP_LOG_OK)
            continue;
        if (r.type == TP_LOG_ACK)
            status = r.u.ack.status;
        if (r.type == TP_LOG_TEXT && r.u.text.text_len >= strlen(text) &&
            memcmp(r.u.text.text, text, strlen(text)) == 0)
            *text_seen = 1;
    }
    return status;
}

/* A framed command after a 0x00, as a host sends it. */
static size_t command_wire(uint8_t type, tp_robot_id robot, uint8_t arg, uint8_t *wire, size_t cap)
{
    tp_log_cmd c;
    uint8_t rec[16];
    size_t n;
    memset(&c, 0, sizeof c);
    c.type = type;
    c.robot = robot;
    c.token = 5;
    c.u.enter_loader.mode = arg;
    n = tp_log_cmd_encode(&c, rec, sizeof rec);
    CHECK(n > 0);
    wire[0] = 0x00;
    return 1 + tp_frame_encode(rec, n, wire + 1, cap - 1);
}

static void test_loader_from_console_and_command(void)
{
    uint8_t wire[64];
    size_t w;
    int text;
    static const uint8_t bx[] = {'b', 'x', '\r'};
    world_init();
    robots[0].port.loader.enter = fake_loader;
    robots[0].port.loader.ctx = &fakes[0];
    robots[0].log.loader_ok = 1; /* as tp_robot_init sets it for a port with a loader */
    loader_calls = 0;
    /* the console, typed: XMODEM, after its record went out */
    tp_robot_host_bytes(&robots[0], bx, sizeof bx);
    CHECK_EQ(loader_calls, 1);
    CHECK_EQ(loader_mode, TP_LOG_LOADER_XMODEM);
    CHECK_EQ(loader_log_at, fakes[0].log_len);
    last_ack(&fakes[0], "loader mode=xmodem by=console", &text);
    CHECK(text);
    /* ENTER_LOADER: its ACK (ok) is out before the robot leaves */
    w = command_wire(TP_LOG_CMD_ENTER_LOADER, 1, TP_LOG_LOADER_RECEIVE, wire, sizeof wire);
    tp_robot_host_bytes(&robots[0], wire, w);
    CHECK_EQ(loader_calls, 2);
    CHECK_EQ(loader_mode, TP_LOG_LOADER_RECEIVE);
    CHECK_EQ(last_ack(&fakes[0], "loader mode=receive by=command", &text), TP_LOG_ACK_OK);
    CHECK(text);
    CHECK_EQ(loader_log_at, fakes[0].log_len);
    /* a mode out of range: the host's encoder refuses it, a robot sent one
     * answers "bad" and enters nothing */
    {
        tp_log_cmd c;
        uint8_t rec[16];
        static const uint8_t bad_mode[] = {TP_LOG_CMD_ENTER_LOADER, 0, 1, 6, 4};
        memset(&c, 0, sizeof c);
        c.type = TP_LOG_CMD_ENTER_LOADER;
        c.robot = 1;
        c.u.enter_loader.mode = 4;
        CHECK_EQ(tp_log_cmd_encode(&c, rec, sizeof rec), 0);
        wire[0] = 0x00;
        w = 1 + tp_frame_encode(bad_mode, sizeof bad_mode, wire + 1, sizeof wire - 1);
        tp_robot_host_bytes(&robots[0], wire, w);
        tp_robot_drain_log(&robots[0]);
        CHECK_EQ(last_ack(&fakes[0], "loader", &text), TP_LOG_ACK_BAD);
        CHECK_EQ(loader_calls, 2);
    }
    /* a robot without a loader: ACK unsupported, the console refused and counted */
    w = command_wire(TP_LOG_CMD_ENTER_LOADER, 2, TP_LOG_LOADER_XMODEM, wire, sizeof wire);
    tp_robot_host_bytes(&robots[1], wire, w);
    tp_robot_drain_log(&robots[1]);
    CHECK_EQ(last_ack(&fakes[1], "loader", &text), TP_LOG_ACK_UNSUPPORTED);
    CHECK(!text);
    tp_robot_host_bytes(&robots[1], bx, sizeof bx);
    last_ack(&fakes[1], "loader mode=xmodem refused: no loader, by=console", &text);
    CHECK(text);
    CHECK_EQ(robots[1].stats.loader_refused, 1);
    CHECK_EQ(loader_calls, 2);
}

/* Frames and console lines on one stream: every command applied, the
 * console line seen once, in its place. */
static void test_console_and_frames_share_the_uart(void)
{
    uint8_t stream[256];
    size_t n = 0;
    int text;
    static const char bh[] = "bh\r\n";
    world_init();
    robots[0].port.loader.enter = fake_loader;
    robots[0].port.loader.ctx = &fakes[0];
    robots[0].log.loader_ok = 1;
    loader_calls = 0;
    n += command_wire(TP_LOG_CMD_PING, 1, 0, stream + n, sizeof stream - n);
    memcpy(stream + n, "bz\r", 3); /* a line that is no command */
    n += 3;
    n += command_wire(TP_LOG_CMD_PING, 1, 0, stream + n, sizeof stream - n);
    n += command_wire(TP_LOG_CMD_HELLO_REQ, 0xFFFF, 0, stream + n, sizeof stream - n);
    memcpy(stream + n, bh, sizeof bh - 1);
    n += sizeof bh - 1;
    tp_robot_host_bytes(&robots[0], stream, n);
    /* 3 commands (the console text before the second PING is dropped at its
     * 0x00 as a damaged frame, and the PING after it still decodes) */
    CHECK_EQ(robots[0].stats.host_commands, 3);
    CHECK_EQ(loader_calls, 1);
    CHECK_EQ(loader_mode, TP_LOG_LOADER_HOST);
    CHECK_EQ(last_ack(&fakes[0], "loader mode=host by=console", &text), TP_LOG_ACK_OK);
    CHECK(text);
}

/* ---- both sinks: a CAN bus beside the UART -------------------------------- */
static tp_can_frame can_log[4096];
static unsigned can_len, can_room;
static uint32_t fake_ms, fake_rand;

static unsigned fake_can_room(void *ctx)
{
    (void)ctx;
    return can_room;
}

static void fake_can_send(void *ctx, const tp_can_frame *f)
{
    (void)ctx;
    CHECK(can_room > 0);
    can_room--;
    if (can_len < sizeof can_log / sizeof can_log[0])
        can_log[can_len++] = *f;
}

static uint32_t fake_clock(void *ctx)
{
    (void)ctx;
    return fake_ms += 7; /* every reading 7 ms later */
}

static uint32_t fake_random(void *ctx)
{
    (void)ctx;
    return fake_rand += 0x01000001u;
}

#if TP_ROBOT_CAN
static void test_both_sinks_get_every_record(void)
{
    tp_can_slot slots[4];
    tp_can_reasm ra;
    uint8_t rec[TP_FRAME_MAX_RECORD], frame_rec[TP_FRAME_MAX_RECORD];
    tp_frame_decoder d;
    size_t i = 0;
    unsigned k;
    int r, records = 0;
    world_init();
    robots[0].port.can.ctx = NULL;
    robots[0].port.can.room = fake_can_room;
    robots[0].port.can.send = fake_can_send;
    can_len = 0;
    can_room = 3; /* too few for most records: they wait, for both sinks */
    for (r = 0; r < 5; r++)
        world_round();
    /* the HELLO (3 CAN frames) went to both; the next record, longer, waits
     * for the CAN bus, and the UART does not get it either */
    CHECK_EQ(can_len, 3);
    CHECK_EQ(robots[0].stats.log_frames, 1);
    CHECK(robots[0].log.count > 0);
    can_room = 100000;
    for (r = 0; r < 20; r++)
        world_round();
    /* the two streams carry the same records in the same order */
    tp_can_reasm_init(&ra, slots, 4);
    tp_frame_decoder_init(&d);
    for (k = 0; k < can_len; k++) {
        const int n = tp_can_reasm_feed(&ra, can_log[k].id, 1, can_log[k].data, can_log[k].dlc, rec);
        int m = -1;
        if (n < 0)
            continue;
        while (m < 0 && i < fakes[0].log_len)
            m = tp_frame_decoder_feed(&d, fakes[0].log[i++], frame_rec);
        CHECK_EQ(m, n);
        CHECK(m == n && memcmp(rec, frame_rec, (size_t)n) == 0);
        records++;
    }
    CHECK(records > 20);
    CHECK_EQ(robots[0].stats.can_frames, can_len);
    CHECK_EQ(ra.dropped[TP_CAN_DROP_INCOMPLETE] + ra.dropped[TP_CAN_DROP_SEQUENCE], 0);
}

#else
/* A build without a CAN sink (TP_ROBOT_CAN=0: test_robot_nocan.c, the
 * tpboot robot image's): a port's CAN sink is never used, and the robot's
 * UART gets what it gets without one, byte for byte. */
static uint8_t log_with_can[LOG_CAP];

static void test_no_can_sink_in_this_build(void)
{
    size_t with_len;
    uint32_t with_frames;
    int r;
    world_init();
    robots[0].port.can.ctx = NULL;
    robots[0].port.can.room = fake_can_room;
    robots[0].port.can.send = fake_can_send;
    can_len = 0;
    can_room = 3; /* a sink in use would hold most records back, for the UART too */
    for (r = 0; r < 25; r++)
        world_round();
    CHECK_EQ(can_len, 0);
    CHECK_EQ(robots[0].stats.can_frames, 0);
    CHECK(robots[0].stats.log_frames > 20);
    with_len = fakes[0].log_len;
    with_frames = robots[0].stats.log_frames;
    memcpy(log_with_can, fakes[0].log, with_len);
    world_init(); /* the same world, no CAN sink on the port */
    for (r = 0; r < 25; r++)
        world_round();
    CHECK_EQ(fakes[0].log_len, with_len);
    CHECK(memcmp(fakes[0].log, log_with_can, with_len) == 0);
    CHECK_EQ(robots[0].stats.log_frames, with_frames);
}
#endif

static void test_seed_and_clock_from_the_port(void)
{
    tp_robot_cfg cfg;
    tp_port port;
    static tp_robot rb;
    memset(&port, 0, sizeof port);
    port.random.get = fake_random;
    port.clock_ms.get = fake_clock;
    fake_rand = 0;
    tp_robot_cfg_default(&cfg, 5, TP_ROLE_MAPPING);
    CHECK_EQ(cfg.seed_from_port, 1);
    CHECK_EQ(tp_robot_init(&rb, &cfg, &port), TP_NODE_OK);
    CHECK(rb.node.cfg.seed == (((uint64_t)0x01000001u << 32) | 0x02000002u));
    cfg.node.seed = 42; /* drawn, unless the deployment's is to be kept */
    CHECK_EQ(tp_robot_init(&rb, &cfg, &port), TP_NODE_OK);
    CHECK(rb.node.cfg.seed != 42);
    cfg.seed_from_port = 0;
    cfg.node.seed = 0;
    CHECK_EQ(tp_robot_init(&rb, &cfg, &port), TP_NODE_OK);
    CHECK(rb.node.cfg.seed == 0);
    cfg.node.seed = 42;
    CHECK_EQ(tp_robot_init(&rb, &cfg, &port), TP_NODE_OK);
    CHECK(rb.node.cfg.seed == 42);
    tp_robot_round(&rb);
    CHECK_EQ(rb.stats.round_ms_max, 7);
    CHECK(!tp_robot_due(&rb));
    tp_robot_tick(&rb);
    CHECK(tp_robot_due(&rb));
}

/* Decode what the fake UART got: INPUT parts in order and their message
 * bytes, SNAP records. */
static void bbox_seen(const fake *f, int *parts, int *msgs_bytes, int *snaps)
{
    tp_frame_decoder d;
    uint8_t rec[TP_FRAME_MAX_RECORD];
    size_t k;
    *parts = *msgs_bytes = *snaps = 0;
    tp_frame_decoder_init(&d);
    for (k = 0; k < f->log_len; k++) {
        const int n = tp_frame_decoder_feed(&d, f->log[k], rec);
        tp_log_rec r;
        if (n < 0)
            continue;
        CHECK_EQ(tp_log_decode(rec, (size_t)n, &r), TP_LOG_OK);
        if (r.type == TP_LOG_INPUT) {
            if (r.u.input.part == 0)
                *parts = 0;
            CHECK_EQ(r.u.input.part, *parts);
            (*parts)++;
            *msgs_bytes += r.u.input.msgs_len;
        }
        *snaps += r.type == TP_LOG_SNAP;
    }
}

/* The UART sends its ring, round after round, until the logger is empty. */
static void drain_all(void)
{
    int k;
    for (k = 0; k < 16 && robots[0].log.count > 0; k++) {
        fakes[0].round_used = 0;
        tp_robot_drain_log(&robots[0]);
    }
    CHECK_EQ(robots[0].log.count, 0);
}

static void push_junk(int count)
{
    uint8_t data[TP_RADIO_PAYLOAD_MAX];
    int i;
    for (i = 0; i < count; i++) {
        memset(data, i, sizeof data);
        CHECK(tp_rxq_push(&radio_q[0], TP_CHAN_RADIO, 0, data, sizeof data));
    }
}

/* The black box through a UART sink that takes 512 bytes before the round
 * ends (the r-one's TX ring), with the logger's 1 KB ring.  A busy round
 * (10 radio packets of 30 bytes, each dropped with an event) and its
 * snapshot: nothing lost, the INPUT leaves part by part.  A full inbox
 * (1 KB of messages): the snapshot waits for a quieter round, which then
 * sends it. */
static void test_black_box_through_a_small_sink(void)
{
    int parts, bytes, snaps;
    world_init();
    robots[0].log.en_bbox = 1; /* as SET_LOG's bbox bit does */
    fakes[0].round_cap = 512;
    push_junk(10);
    tp_robot_round(&robots[0]);
    CHECK_EQ(robots[0].log.lost, 0);
    CHECK_EQ(robots[0].log.snap_cut, 0);
    drain_all();
    bbox_seen(&fakes[0], &parts, &bytes, &snaps);
    CHECK(parts > 1);
    CHECK_EQ(bytes, 10 * (2 + TP_RADIO_PAYLOAD_MAX));
    CHECK_EQ(snaps, (int)tp_logger_snap_parts(&robots[0].node));

    world_init();
    robots[0].log.en_bbox = 1;
    fakes[0].round_cap = 512;
    push_junk(TP_ROBOT_INBOX_MAX);
    tp_robot_round(&robots[0]);
    CHECK_EQ(robots[0].log.snap_cut, 1); /* put off */
    drain_all();
    bbox_seen(&fakes[0], &parts, &bytes, &snaps);
    CHECK_EQ(snaps, 0);
    CHECK_EQ(bytes, TP_ROBOT_INBOX_MAX * (2 + TP_RADIO_PAYLOAD_MAX)); /* every message recorded */
    fakes[0].round_used = 0;
    tp_robot_round(&robots[0]); /* quiet: the snapshot goes */
    CHECK_EQ(robots[0].log.snap_cut, 1);
    drain_all();
    bbox_seen(&fakes[0], &parts, &bytes, &snaps);
    CHECK_EQ(snaps, (int)tp_logger_snap_parts(&robots[0].node));
}

int main(void)
{
#if TP_ROBOT_CAN
    RUN(test_both_sinks_get_every_record);
#else
    RUN(test_no_can_sink_in_this_build);
#endif
    RUN(test_seed_and_clock_from_the_port);
    RUN(test_swarm_patrols_through_ports);
    RUN(test_a_move_report_is_logged);
    RUN(test_inbox_order_and_limit);
    RUN(test_tick_runs_one_round_and_counts_late);
    RUN(test_unsent_counted);
    RUN(test_log_room_respected);
    RUN(test_host_command_answered);
    RUN(test_loader_from_console_and_command);
    RUN(test_console_and_frames_share_the_uart);
    RUN(test_black_box_through_a_small_sink);
    return check_report(TP_ROBOT_CAN ? "test_robot" : "test_robot (TP_ROBOT_CAN=0)");
}
