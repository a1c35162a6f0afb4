/* test_reflash_node.c - the robot's re-flash engine with a radio's timing
 * (tripatrol/reflash_node.h), under a fake clock and a fake radio: a
 * report leaves in its slot of the window and only then, says what the
 * engine holds, a late one is not sent; the robot is done only once a
 * CONFIRM named it; a forged, old or malformed announcement is not worth
 * a patrol, and a robot verifies at most one signature a second, while it
 * patrols and while it re-flashes; every length is checked. */
#include <string.h>

#include "check.h"
#include "imgmake.h"
#include "reflash_world.h"
#include "tripatrol/bootle.h"
#include "tripatrol/reflash_node.h"

/* the robot's loader trusts key A */
static uint8_t KEYS[TP_KEYBLOCK_SIZE];

#define ROBOT 3u
#define RUNNING 4u

/* ---- a signed image and a flash of RAM (the qemu map's slots) ----------- */
static tp_bootmap map;
static uint8_t mem[2u * TP_MAP_TPBOOT_QEMU_STAGE_SIZE];
static tp_flash_ops ops;
static uint32_t erases, programs;

static uint8_t *at(uint32_t addr)
{
    return mem + (addr - map.run_base);
}

static int in_mem(uint32_t addr, uint32_t n)
{
    return addr >= map.run_base && addr - map.run_base <= sizeof mem && n <= sizeof mem - (addr - map.run_base);
}

static int f_erase(void *ctx, uint32_t addr)
{
    (void)ctx;
    if (!in_mem(addr, map.page) || addr % map.page != 0)
        return -1;
    memset(at(addr), 0xFF, map.page);
    erases++;
    return 0;
}

static int f_program(void *ctx, uint32_t addr, uint32_t word)
{
    uint8_t *p;
    (void)ctx;
    if (!in_mem(addr, 4) || (addr & 3u) != 0)
        return -1;
    p = at(addr);
    tp_put_le32(p, tp_le32(p) & word);
    programs++;
    return 0;
}

static void f_read(void *ctx, uint32_t addr, uint8_t *dst, uint32_t n)
{
    (void)ctx;
    if (in_mem(addr, n))
        memcpy(dst, at(addr), n);
    else
        memset(dst, 0xFF, n);
}

static uint8_t img[6000];
static uint32_t img_n;

static uint8_t img_ann[TP_RF_SIG_BYTES]; /* its announcement's key id and signature */

static uint32_t img_signed(uint32_t image_len, uint32_t version)
{
    uint8_t statement[TP_RF_STATEMENT_SIZE], pub[TP_SIG_PUB_LEN];
    uint32_t n;
    (void)img_make(img, &map, image_len, 1);
    img_seal(img, image_len, map.run_base, map.code, version);
    n = img_sign(img, image_len, img_seed_a);
    CHECK_EQ(tp_rw_statement(img, n, version, TP_RF_KIND_IMAGE, map.code, statement), 0);
    img_pub(pub, img_seed_a);
    img_key_id(img_ann, pub);
    tpt_ed25519_sign(img_ann + TP_SIG_KEY_ID_LEN, statement, sizeof statement, img_seed_a);
    return n;
}

/* ---- the gateway ------------------------------------------------------------ */
static tp_reflash_tx tx;
static uint8_t confirmed[32];

static int img_read(void *ctx, uint32_t off, uint8_t *dst, uint32_t n)
{
    (void)ctx;
    if (off > img_n || n > img_n - off)
        return -1;
    memcpy(dst, img + off, n);
    return 0;
}

/* swarm 2: the gateway still runs after it confirmed our robot, so the
 * CONFIRM goes out (a gateway done sends nothing more) */
static void gateway(uint32_t version, uint16_t swarm)
{
    tp_reflash_tx_cfg c;
    (void)tp_bootmap_of(TP_MAP_TPBOOT_QEMU_CODE, &map);
    img_n = img_signed(3000, version);
    memset(&c, 0, sizeof c);
    c.read = img_read;
    c.size = img_n;
    c.version = version;
    c.announce_sig = img_ann;
    c.api = tp_bootapi_own();
    c.session = 7;
    c.window = 16;
    c.swarm = swarm;
    c.confirmed = confirmed;
    c.confirmed_len = sizeof confirmed;
    CHECK_EQ(tp_reflash_tx_init(&tx, &c), 0);
}

/* ---- the robot, the clock and the radio ------------------------------------ */
static tp_reflash_node node;
static tp_rf_ann ann;
static uint32_t now;
static uint8_t sent[64][TP_RF_MSG_MAX];
static uint8_t sent_len[64];
static unsigned n_sent;
static int radio_full;

static int radio_send(void *ctx, const uint8_t *data, uint8_t len)
{
    CHECK(ctx == &n_sent);
    if (radio_full || n_sent >= 64 || len > TP_RF_MSG_MAX)
        return 0;
    memcpy(sent[n_sent], data, len);
    sent_len[n_sent++] = len;
    return 1;
}

static tp_reflash_rx_cfg robot_cfg(void)
{
    tp_reflash_rx_cfg c;
    c.map = &map;
    c.flash = &ops;
    c.api = tp_bootapi_own();
    c.keys = KEYS;
    c.ann = &ann;
    c.running = RUNNING;
    c.robot = ROBOT;
    return c;
}

static void setup(uint32_t t0)
{
    tp_reflash_rx_cfg c;
    (void)tp_bootmap_of(TP_MAP_TPBOOT_QEMU_CODE, &map);
    memset(mem, 0xFF, sizeof mem);
    ops.erase = f_erase;
    ops.program = f_program;
    ops.read = f_read;
    ops.ctx = NULL;
    erases = programs = 0;
    c = robot_cfg();
    now = t0;
    n_sent = 0;
    radio_full = 0;
    CHECK_EQ(tp_reflash_node_init(&node, &c, 0, 0, now), 0);
}

static void poll_msg(uint8_t *m, uint8_t session, uint8_t page, uint8_t window)
{
    m[0] = TP_RF_MSG_POLL;
    m[1] = session;
    m[2] = page;
    m[3] = window;
}

/* ms by ms from now to `until`; the first ms a report went out (or 0) */
static uint32_t run_until(uint32_t until)
{
    uint32_t first = 0;
    unsigned before = n_sent;
    for (; now != until; now++) {
        (void)tp_reflash_node_poll(&node, now, radio_send, &n_sent);
        if (n_sent != before && first == 0)
            first = now;
        before = n_sent;
    }
    return first;
}

/* ---- tests -------------------------------------------------------------------- */
static void test_defaults_and_init(void)
{
    tp_reflash_rx_cfg c;
    setup(100);
    CHECK_EQ(node.slot_ms, TP_REFLASH_NODE_SLOT_MS);
    CHECK_EQ(node.quiet_ms, TP_REFLASH_NODE_QUIET_MS);
    CHECK_EQ(node.rx.state, TP_RF_STATE_IDLE);
    CHECK_EQ(tp_reflash_node_init(NULL, NULL, 0, 0, 0), -1);
    c = robot_cfg();
    c.api = NULL; /* no verifier */
    CHECK_EQ(tp_reflash_node_init(&node, &c, 3, 9, 0), -1);
    c = robot_cfg();
    c.keys = NULL; /* no key list */
    CHECK_EQ(tp_reflash_node_init(&node, &c, 3, 9, 0), -1);
    c = robot_cfg();
    c.ann = NULL; /* nowhere to gather announcements */
    CHECK_EQ(tp_reflash_node_init(&node, &c, 3, 9, 0), -1);
    c = robot_cfg();
    CHECK_EQ(tp_reflash_node_init(&node, &c, 3, 9, 0), 0);
    CHECK_EQ(node.slot_ms, 3);
    CHECK_EQ(node.quiet_ms, 9);
}

/* a roll call: slot ROBOT % window, exactly at start + slot * slot_ms */
static void test_roll_call_slot(void)
{
    uint8_t m[TP_RF_POLL_LEN];
    const uint32_t t0 = 1000;
    uint32_t t1;
    setup(t0);
    poll_msg(m, 7, TP_RF_POLL_ROLL_CALL, 8);
    tp_reflash_node_hear(&node, m, sizeof m, t0);
    CHECK_EQ(tp_reflash_rx_report_slot(&node.rx), ROBOT % 8);
    CHECK_EQ(run_until(t0 + 100), t0 + ROBOT * TP_REFLASH_NODE_SLOT_MS);
    CHECK_EQ(n_sent, 1); /* once */
    CHECK_EQ(node.sent, 1);
    CHECK_EQ(node.late, 0);
    /* the report: an idle robot, the version it runs */
    CHECK_EQ(sent_len[0], TP_RF_REPORT_LEN);
    CHECK_EQ(sent[0][0], TP_RF_MSG_REPORT);
    CHECK_EQ(tp_le16(sent[0] + 1), ROBOT);
    CHECK_EQ(sent[0][4], TP_RF_STATE_IDLE);
    CHECK_EQ(tp_le32(sent[0] + 7), RUNNING);
    /* a window of 2: slot ROBOT % 2 = 1 */
    t1 = now;
    poll_msg(m, 7, TP_RF_POLL_ROLL_CALL, 2);
    tp_reflash_node_hear(&node, m, sizeof m, t1);
    CHECK_EQ(run_until(t1 + 50), t1 + 1 * TP_REFLASH_NODE_SLOT_MS);
    CHECK_EQ(n_sent, 2);
}

/* a robot busy past its slot does not send into the next one */
static void test_late_report_not_sent(void)
{
    uint8_t m[TP_RF_POLL_LEN];
    const uint32_t t0 = 50;
    setup(t0);
    poll_msg(m, 7, TP_RF_POLL_ROLL_CALL, 8);
    tp_reflash_node_hear(&node, m, sizeof m, t0);
    /* its slot is [t0 + 15, t0 + 20): the first poll comes at t0 + 20 */
    CHECK_EQ(tp_reflash_node_poll(&node, t0 + 20, radio_send, &n_sent), TP_RFN_BUSY);
    CHECK_EQ(n_sent, 0);
    CHECK_EQ(node.late, 1);
    CHECK_EQ(tp_reflash_rx_report_slot(&node.rx), -1); /* not sent later either */
    CHECK_EQ(run_until(t0 + 200), 0);
    /* the last millisecond of the slot still counts */
    poll_msg(m, 7, TP_RF_POLL_ROLL_CALL, 8);
    tp_reflash_node_hear(&node, m, sizeof m, now);
    CHECK_EQ(tp_reflash_node_poll(&node, now + 19, radio_send, &n_sent), TP_RFN_BUSY);
    CHECK_EQ(n_sent, 1);
    /* a radio that does not take it: counted, not sent again */
    poll_msg(m, 7, TP_RF_POLL_ROLL_CALL, 8);
    tp_reflash_node_hear(&node, m, sizeof m, now);
    radio_full = 1;
    CHECK_EQ(run_until(now + 100), 0);
    CHECK_EQ(node.unsent, 1);
    CHECK_EQ(tp_reflash_rx_report_slot(&node.rx), -1);
}

/* the window is timed right across the millisecond clock's wrap */
static void test_clock_wrap(void)
{
    uint8_t m[TP_RF_POLL_LEN];
    const uint32_t t0 = 0xFFFFFFF5u;
    setup(t0);
    poll_msg(m, 7, TP_RF_POLL_ROLL_CALL, 8);
    tp_reflash_node_hear(&node, m, sizeof m, t0);
    CHECK_EQ(run_until(t0 + 40), (uint32_t)(t0 + ROBOT * TP_REFLASH_NODE_SLOT_MS));
    CHECK_EQ(n_sent, 1);
}

/* the report during a transfer: its page and rank, in the engine's slot */
static void test_report_while_receiving(void)
{
    uint8_t m[TP_RF_MSG_MAX], p[TP_RF_POLL_LEN];
    size_t n;
    unsigned data = 0;
    int slot;
    uint32_t t0;
    gateway(5, 2);
    setup(0);
    /* the first batch, cut short: the ANNOUNCE and 10 packets of page 0 */
    while ((n = tp_reflash_tx_next(&tx, m, sizeof m)) > 0 && data < 10) {
        if ((m[0] & 0xF0u) == TP_RF_MSG_DATA)
            data++;
        tp_reflash_node_hear(&node, m, n, now++);
    }
    CHECK_EQ(node.rx.state, TP_RF_STATE_RECEIVING);
    CHECK_EQ(tp_reflash_rx_rank(&node.rx), 10);
    CHECK_EQ(n_sent, 0); /* nothing without a POLL */
    poll_msg(p, node.rx.session, 0, 16);
    t0 = now;
    tp_reflash_node_hear(&node, p, sizeof p, t0);
    slot = tp_reflash_rx_report_slot(&node.rx);
    CHECK(slot >= 0 && slot < 15);
    CHECK_EQ(run_until(t0 + (uint32_t)(slot + 1) * TP_REFLASH_NODE_SLOT_MS),
             t0 + (uint32_t)slot * TP_REFLASH_NODE_SLOT_MS);
    CHECK_EQ(n_sent, 1);
    /* and once more, halfway from its slot to the window's end */
    CHECK_EQ(tp_reflash_rx_report_slot(&node.rx), slot + (16 - slot) / 2);
    CHECK_EQ(run_until(t0 + 16 * TP_REFLASH_NODE_SLOT_MS),
             t0 + (uint32_t)(slot + (16 - slot) / 2) * TP_REFLASH_NODE_SLOT_MS);
    CHECK_EQ(n_sent, 2);
    CHECK(memcmp(sent[0], sent[1], TP_RF_REPORT_LEN) == 0);
    CHECK_EQ(tp_reflash_rx_report_slot(&node.rx), -1); /* twice, not more */
    CHECK_EQ(sent[0][0], TP_RF_MSG_REPORT);
    CHECK_EQ(tp_le16(sent[0] + 1), ROBOT);
    CHECK_EQ(sent[0][3], node.rx.session);
    CHECK_EQ(sent[0][4], TP_RF_STATE_RECEIVING);
    CHECK_EQ(sent[0][5], 0);  /* page */
    CHECK_EQ(sent[0][6], 10); /* rank */
    /* a report overheard that is as bad as ours keeps us quiet */
    poll_msg(p, node.rx.session, 0, 16);
    tp_reflash_node_hear(&node, p, sizeof p, now);
    memcpy(m, sent[0], TP_RF_REPORT_LEN);
    m[1] = 9; /* another robot, rank 10 too */
    tp_reflash_node_hear(&node, m, TP_RF_REPORT_LEN, now);
    CHECK_EQ(run_until(now + 16 * TP_REFLASH_NODE_SLOT_MS), 0);
    CHECK_EQ(n_sent, 2);
    /* one overheard after its first report keeps it from the second */
    poll_msg(p, node.rx.session, 0, 16);
    t0 = now;
    tp_reflash_node_hear(&node, p, sizeof p, t0);
    slot = tp_reflash_rx_report_slot(&node.rx);
    CHECK_EQ(run_until(t0 + (uint32_t)(slot + 1) * TP_REFLASH_NODE_SLOT_MS),
             t0 + (uint32_t)slot * TP_REFLASH_NODE_SLOT_MS);
    CHECK_EQ(n_sent, 3);
    CHECK(tp_reflash_rx_report_slot(&node.rx) > slot);
    tp_reflash_node_hear(&node, m, TP_RF_REPORT_LEN, now);
    CHECK_EQ(tp_reflash_rx_report_slot(&node.rx), -1);
    CHECK_EQ(run_until(t0 + 16 * TP_REFLASH_NODE_SLOT_MS), 0);
    CHECK_EQ(n_sent, 3);
}

/* a whole transfer, lossless: VERIFIED is not done; the CONFIRM is */
static void test_done_only_after_confirm(void)
{
    uint8_t m[TP_RF_MSG_MAX];
    size_t n;
    int r = TP_RFN_BUSY, rounds = 0, busy_verified = 0, confirm_heard = 0, confirm_first = 0;
    gateway(5, 2);
    setup(0);
    memset(mem, 0x5A, TP_MAP_TPBOOT_QEMU_STAGE_SIZE); /* a run slot that does not verify */
    while (r == TP_RFN_BUSY && tx.status == TP_RF_TX_RUNNING && rounds++ < 400) {
        unsigned i;
        n_sent = 0;
        while ((n = tp_reflash_tx_next(&tx, m, sizeof m)) > 0) {
            if (m[0] == TP_RF_MSG_CONFIRM)
                confirm_heard = 1;
            tp_reflash_node_hear(&node, m, n, now++);
            r = tp_reflash_node_poll(&node, now, radio_send, &n_sent);
            if (r == TP_RFN_DONE && !confirm_first)
                confirm_first = confirm_heard;
        }
        for (i = 0; i < 18u * TP_REFLASH_NODE_SLOT_MS && r == TP_RFN_BUSY; i++, now++) {
            r = tp_reflash_node_poll(&node, now, radio_send, &n_sent);
            if (r == TP_RFN_BUSY && node.rx.state == TP_RF_STATE_VERIFIED)
                busy_verified = 1;
        }
        for (i = 0; i < n_sent; i++)
            tp_reflash_tx_report(&tx, sent[i], sent_len[i]);
        (void)tp_reflash_tx_end_window(&tx);
    }
    CHECK_EQ(r, TP_RFN_DONE);
    CHECK(busy_verified);  /* VERIFIED and answering roll calls before the CONFIRM */
    CHECK(confirm_first);  /* done came with a CONFIRM */
    CHECK_EQ(node.rx.state, TP_RF_STATE_VERIFIED);
    CHECK((confirmed[ROBOT / 8] >> (ROBOT % 8)) & 1u);
    /* the staging slot holds the image, staged: the loader installs it */
    CHECK(memcmp(at(map.stage_base), img, img_n) == 0);
    CHECK_EQ(tp_boot_decide(&map, &ops), TP_BOOT_INSTALL);
    CHECK(erases > 0 && programs > 0);
    /* and it stays done */
    CHECK_EQ(tp_reflash_node_poll(&node, now + 1, radio_send, &n_sent), TP_RFN_DONE);
}

/* no re-flash message for quiet_ms: give up (patrol messages do not count) */
static void test_quiet(void)
{
    uint8_t m[TP_RF_POLL_LEN], patrol[8] = {0x10, 1, 2, 3, 4, 5, 6, 7};
    setup(500);
    CHECK_EQ(tp_reflash_node_poll(&node, 500 + TP_REFLASH_NODE_QUIET_MS - 1, radio_send, &n_sent), TP_RFN_BUSY);
    tp_reflash_node_hear(&node, patrol, sizeof patrol, 500 + 9000);
    CHECK_EQ(tp_reflash_node_poll(&node, 500 + TP_REFLASH_NODE_QUIET_MS, radio_send, &n_sent), TP_RFN_QUIET);
    poll_msg(m, 1, 0, 4); /* any re-flash message, even one refused */
    tp_reflash_node_hear(&node, m, sizeof m, 20000);
    CHECK_EQ(tp_reflash_node_poll(&node, 20000 + TP_REFLASH_NODE_QUIET_MS - 1, NULL, NULL), TP_RFN_BUSY);
    CHECK_EQ(tp_reflash_node_poll(&node, 20000 + TP_REFLASH_NODE_QUIET_MS, NULL, NULL), TP_RFN_QUIET);
    CHECK_EQ(tp_reflash_node_poll(NULL, 0, NULL, NULL), TP_RFN_QUIET);
}

/* wrong lengths: dropped and counted by the engine, no window opened */
static void test_lengths_refused(void)
{
    uint8_t m[TP_RF_MSG_MAX + 4];
    setup(10);
    memset(m, 0, sizeof m);
    poll_msg(m, 7, TP_RF_POLL_ROLL_CALL, 8);
    tp_reflash_node_hear(&node, m, TP_RF_POLL_LEN - 1, 10);
    tp_reflash_node_hear(&node, m, TP_RF_POLL_LEN + 1, 10);
    CHECK_EQ(node.polled, 0);
    CHECK_EQ(node.rx.count.malformed, 2);
    CHECK_EQ(tp_reflash_rx_report_slot(&node.rx), -1);
    tp_reflash_node_hear(&node, m, 0, 11);
    tp_reflash_node_hear(&node, NULL, 4, 11);
    tp_reflash_node_hear(NULL, m, 4, 11);
    CHECK_EQ(node.heard_at, 10);
    m[0] = TP_RF_MSG_ANNOUNCE;
    tp_reflash_node_hear(&node, m, TP_RF_ANNOUNCE_LEN + 1, 12);
    CHECK_EQ(node.rx.count.malformed, 3);
    CHECK_EQ(node.rx.state, TP_RF_STATE_IDLE);
    CHECK_EQ(run_until(100), 0);
}

/* the gateway's announcement, message i, its version changed when asked */
static size_t announce_msg(uint8_t *a, unsigned i, uint32_t version)
{
    const size_t n = tp_reflash_tx_announce(&tx, i, a, TP_RF_MSG_MAX);
    CHECK(n > 0);
    if (i == 0 && version != 0)
        tp_put_le32(a + TP_RF_ANNOUNCE_OFF_VERSION, version);
    return n;
}

/* the whole announcement offered to a patrolling robot at t: what the
 * last message made of it */
static int offered(tp_reflash_offer *o, uint32_t running, uint32_t version, int flip, uint32_t t)
{
    uint8_t a[TP_RF_MSG_MAX];
    unsigned i;
    int r = 0;
    for (i = 0; i <= TP_RF_SIG_PARTS; i++) {
        const size_t n = announce_msg(a, i, version);
        if (flip >= 0 && i == (unsigned)flip) /* the head's last byte, a part's first */
            a[i == 0 ? n - 1 : TP_RF_ANNOUNCE_SIG_OFF_BYTES] ^= 1u;
        r = tp_reflash_offer_hear(o, &map, tp_bootapi_own(), KEYS, running, a, n, t, 0);
        if (i < TP_RF_SIG_PARTS)
            CHECK_EQ(r, 0); /* not whole yet */
    }
    return r;
}

static void test_offer(void)
{
    static tp_reflash_offer o;
    uint8_t a[TP_RF_MSG_MAX + 1];
    uint32_t t = 5000;
    gateway(5, 1);
    tp_reflash_offer_init(&o);
    CHECK_EQ(offered(&o, 4, 0, -1, t), 1);
    CHECK_EQ(o.checks, 1);
    tp_reflash_offer_init(&o);
    CHECK_EQ(offered(&o, 0, 0, -1, t), 1);
    /* not newer: refused before any verification */
    tp_reflash_offer_init(&o);
    CHECK_EQ(offered(&o, 5, 0, -1, t), 0);
    CHECK_EQ(offered(&o, 9, 0, -1, t), 0);
    CHECK_EQ(offered(&o, 4, 3, -1, t), 0);
    CHECK_EQ(o.checks, 0);
    CHECK_EQ(o.refused, 3);
    /* forged: a changed version under the old signature, a changed byte of
     * the signature, of the key id (no such key: no verification) */
    CHECK_EQ(offered(&o, 4, 0x7F000005u, -1, t), 0);
    CHECK_EQ(o.checks, 1);
    CHECK_EQ(offered(&o, 4, 0, 3, t + 1000), 0);
    CHECK_EQ(o.checks, 2);
    CHECK_EQ(offered(&o, 4, 0, 1, t + 2000), 0);
    CHECK_EQ(o.checks, 2);
    CHECK_EQ(o.refused, 6);
    /* one verification a second at most: the next whole one waits, whole,
     * for a message after the second is over */
    CHECK_EQ(offered(&o, 4, 0x7F000005u, -1, t + 3000), 0);
    CHECK_EQ(offered(&o, 4, 0, -1, t + 3500), 0);
    CHECK_EQ(o.checks, 3);
    CHECK(o.deferred >= 1);
    CHECK_EQ(tp_reflash_offer_hear(&o, &map, tp_bootapi_own(), KEYS, 4, a, announce_msg(a, 2, 0), t + 4000, 0), 1);
    CHECK_EQ(o.checks, 4);
    /* lengths, types */
    tp_reflash_offer_init(&o);
    CHECK_EQ(tp_reflash_offer_hear(&o, &map, tp_bootapi_own(), KEYS, 4, a, TP_RF_ANNOUNCE_LEN + 1, t, 0), 0);
    CHECK_EQ(tp_reflash_offer_hear(&o, &map, tp_bootapi_own(), KEYS, 4, NULL, TP_RF_ANNOUNCE_LEN, t, 0), 0);
    a[0] = TP_RF_MSG_POLL;
    CHECK_EQ(tp_reflash_offer_hear(&o, &map, tp_bootapi_own(), KEYS, 4, a, TP_RF_POLL_LEN, t, 0), 0);
    CHECK_EQ(o.checks, 0);
    /* what is worth it, the node takes with no second verification */
    CHECK_EQ(offered(&o, RUNNING, 0, -1, t), 1);
    setup(t);
    node.rx.cfg.ann = &o.ann;
    tp_reflash_node_begin(&node, t);
    CHECK_EQ(node.rx.state, TP_RF_STATE_RECEIVING);
    CHECK_EQ(node.rx.count.started, 1);
    CHECK_EQ(node.rx.count.checks, 0);
}

/* Re-flashing: a forged announcement of a newer image costs one
 * verification, not within a second of the last, and the transfer goes
 * on either way. */
static void test_node_checks_once_a_second(void)
{
    uint8_t a[TP_RF_MSG_MAX];
    unsigned i;
    gateway(5, 1);
    setup(100);
    for (i = 0; i <= TP_RF_SIG_PARTS; i++)
        tp_reflash_node_hear(&node, a, announce_msg(a, i, 0), 100);
    CHECK_EQ(node.rx.state, TP_RF_STATE_RECEIVING);
    CHECK_EQ(node.rx.count.checks, 1);
    for (i = 0; i <= TP_RF_SIG_PARTS; i++)
        tp_reflash_node_hear(&node, a, announce_msg(a, i, 9), 600);
    CHECK_EQ(node.rx.count.checks, 1); /* within the second: not looked at */
    CHECK(node.rx.count.deferred >= 1);
    tp_reflash_node_hear(&node, a, announce_msg(a, 1, 9), 1100);
    CHECK_EQ(node.rx.count.checks, 2);
    CHECK_EQ(node.rx.count.forged, 1);
    CHECK_EQ(node.rx.state, TP_RF_STATE_RECEIVING);
    CHECK_EQ(node.rx.version, 5);
}

int main(void)
{
    uint8_t pub[TP_SIG_PUB_LEN];
    img_pub(pub, img_seed_a);
    img_keyblock(KEYS, (const uint8_t(*)[TP_SIG_PUB_LEN])pub, 1, 0);
    RUN(test_defaults_and_init);
    RUN(test_roll_call_slot);
    RUN(test_late_report_not_sent);
    RUN(test_clock_wrap);
    RUN(test_report_while_receiving);
    RUN(test_done_only_after_confirm);
    RUN(test_quiet);
    RUN(test_lengths_refused);
    RUN(test_offer);
    RUN(test_node_checks_once_a_second);
    return check_report("test_reflash_node");
}
