/* test_reflash.c - the swarm re-flash engines (tripatrol/reflash.h) in the
 * simulated world (host/csrc/reflash_world.h): every robot ends with the
 * image byte for byte and verified, at any loss, through every fault; a
 * forged or changed packet never reaches a staged image; a forged
 * announcement costs a robot one verification and nothing else; a robot
 * whose loader trusts another key, or running the version, refuses.  The
 * end is a roll call: done only when every robot confirmed VERIFIED, else
 * incomplete. */
#include <stdlib.h>
#include <string.h>

#include "check.h"
#include "imgmake.h"
#include "reflash_world.h"
#include "tripatrol/bootle.h"

/* the robots' loaders trust key A; the images are signed with it */
static uint8_t KEYS[TP_KEYBLOCK_SIZE];

/* The announcement's signature of a signed image (what `tripatrol image
 * sign` writes in its reflash_block), with the key id before it. */
static void ann_sign(uint8_t sig[TP_RF_SIG_BYTES], const uint8_t *img, uint32_t n, uint32_t version,
                     uint8_t kind, const uint8_t *seed)
{
    uint8_t statement[TP_RF_STATEMENT_SIZE], pub[TP_SIG_PUB_LEN];
    CHECK_EQ(tp_rw_statement(img, n, version, kind, TP_MAP_TPBOOT_QEMU_CODE, statement), 0);
    img_pub(pub, seed);
    img_key_id(sig, pub);
    tpt_ed25519_sign(sig + TP_SIG_KEY_ID_LEN, statement, sizeof statement, seed);
}

/* A signed image for the qemu map: image_len bytes, trailer, signature. */
static uint32_t img_signed(uint8_t *img, uint32_t image_len, uint32_t version, uint32_t seed,
                           const uint8_t *key_seed)
{
    tp_bootmap m;
    (void)tp_bootmap_of(TP_MAP_TPBOOT_QEMU_CODE, &m);
    (void)img_make(img, &m, image_len, seed);
    img_seal(img, image_len, m.run_base, m.code, version);
    return img_sign(img, image_len, key_seed);
}

#define IMG_LEN 4000u
#define IMG_MAX (IMG_LEN + 1024u)
static uint8_t img1[IMG_MAX], img2[IMG_MAX + 2048u];
static uint8_t sig1[TP_RF_SIG_BYTES], sig2[TP_RF_SIG_BYTES];
static uint32_t n1, n2;
static uint64_t arena[(16u * 8192u) / 8u + 16u * 1024u];
static tp_rw world;

/* the gateway's whole announcement, heard by rx (session changed when asked) */
static void hear_announcement(tp_reflash_rx *rx, int session)
{
    uint8_t m[TP_RF_MSG_MAX];
    unsigned i;
    for (i = 0; i <= TP_RF_SIG_PARTS; i++) {
        const size_t n = tp_reflash_tx_announce(&world.gw.tx, i, m, sizeof m);
        CHECK(n > 0);
        if (session >= 0)
            m[1] = (uint8_t)session;
        tp_reflash_rx_hear(rx, m, n);
    }
}

static void cfg_default(tp_rw_cfg *c, int robots, double loss, uint64_t seed)
{
    memset(c, 0, sizeof *c);
    c->robots = robots;
    c->map_code = TP_MAP_TPBOOT_QEMU_CODE;
    c->loss = loss;
    c->seed = seed;
    c->keys = KEYS;
    c->image = img1;
    c->image_size = n1;
    c->version = 5;
    c->image_sig = sig1;
    c->image2 = img2;
    c->image2_size = n2;
    c->version2 = 6;
    c->image2_sig = sig2;
    c->running = 4;
}

static int run(const tp_rw_cfg *c)
{
    const size_t need = tp_rw_mem_size(c);
    CHECK(need > 0 && need <= sizeof arena);
    if (need == 0 || need > sizeof arena || tp_rw_init(&world, c, arena, sizeof arena) < 0)
        return -1;
    while (tp_rw_round(&world))
        ;
    return world.done;
}

static int robot_ok(int i)
{
    tp_rw_info info;
    return tp_rw_robot_info(&world, i, &info) == 0 && info.state == TP_RF_STATE_VERIFIED && info.staged_ok;
}

static tp_reflash_counts counts(int i)
{
    tp_rw_info info;
    memset(&info, 0, sizeof info);
    (void)tp_rw_robot_info(&world, i, &info);
    return info.count;
}

static uint32_t total(size_t field)
{
    uint32_t sum = 0;
    int i;
    for (i = 0; i < world.cfg.robots; i++) {
        tp_reflash_counts c = counts(i);
        uint32_t v;
        memcpy(&v, (const uint8_t *)&c + field, sizeof v);
        sum += v;
    }
    return sum;
}
#define TOTAL(f) total(offsetof(tp_reflash_counts, f))

static int robot_confirmed(int i)
{
    tp_rw_info info;
    return tp_rw_robot_info(&world, i, &info) == 0 && info.confirmed;
}

/* the radio's count is every message the gateway sent and every report */
static void packets_honest(void)
{
    CHECK_EQ(world.t.radio_packets, world.t.gateway_packets + world.t.reports);
}

static void all_ok(const char *what)
{
    int i, bad = 0;
    for (i = 0; i < world.cfg.robots; i++)
        if (!robot_ok(i))
            bad++;
    if (bad) {
        fprintf(stderr, "%s: %d robots not verified (robots %d, loss %.2f, done %d, rounds %d)\n", what, bad,
                world.cfg.robots, world.cfg.loss, world.done, world.round);
        for (i = 0; i < world.cfg.robots; i++) {
            tp_rw_info info;
            (void)tp_rw_robot_info(&world, i, &info);
            if (!robot_ok(i))
                fprintf(stderr, "  robot %d: state %d page %d/%d rank %d staged %d bad_page %u\n", i,
                        (int)info.state, (int)info.page, (int)info.pages, (int)info.rank, (int)info.staged_ok,
                        (unsigned)info.count.bad_page);
        }
    }
    CHECK_EQ(bad, 0);
}

static void test_losses(void)
{
    static const double loss[] = {0.0, 0.3, 0.5};
    static const int robots[] = {1, 5, 16};
    tp_rw_cfg c;
    unsigned a, b;
    for (a = 0; a < 3; a++)
        for (b = 0; b < 3; b++) {
            cfg_default(&c, robots[b], loss[a], 11 + a * 3 + b);
            CHECK_EQ(run(&c), 1);
            all_ok("losses");
            CHECK_EQ(world.gw.tx.n_confirmed, (uint32_t)robots[b]);
            CHECK(world.t.reports >= (uint64_t)robots[b]); /* every robot answered the roll call */
            packets_honest();
            CHECK(world.t.data_packets >= world.t.image_packets);
            if (loss[a] == 0.0) { /* each page's uncoded packets once (the chain's hashes in them) */
                uint64_t want = 0;
                unsigned p;
                for (p = 0; p < world.gw.tx.pages; p++)
                    want += tp_reflash_page_k(n1, p);
                CHECK_EQ(world.t.data_packets, want);
                CHECK(want < (uint64_t)world.gw.tx.pages * TP_RF_K); /* the last page is short */
            }
        }
}

static void test_bursts(void)
{
    tp_rw_cfg c;
    cfg_default(&c, 16, 0.05, 3);
    c.burst = 1;
    c.p_enter = 0.03;
    c.p_leave = 0.1;
    c.loss_bad = 0.9;
    CHECK_EQ(run(&c), 1);
    all_ok("bursts");
}

static void test_die_reboot_join(void)
{
    tp_rw_fault f[3] = {{3, TP_RW_DIE, 2, 0}, {4, TP_RW_REBOOT, 5, 0}, {9, TP_RW_JOIN, 7, 0}};
    tp_rw_cfg c;
    tp_rw_info info;
    int i;
    cfg_default(&c, 10, 0.3, 5);
    c.faults = f;
    c.n_faults = 3;
    /* robot 2 never confirms: incomplete, after a bounded number of roll calls */
    CHECK_EQ(run(&c), 4);
    CHECK(world.round < 2000);
    CHECK_EQ(world.gw.tx.status, TP_RF_TX_INCOMPLETE);
    CHECK_EQ(world.gw.tx.n_confirmed, 9);
    CHECK(world.gw.tx.stale >= 8 && world.gw.tx.stale <= 64);
    CHECK(world.gw.tx.roll_calls >= world.gw.tx.stale);
    for (i = 0; i < 10; i++)
        if (i != 2)
            CHECK(robot_ok(i) && robot_confirmed(i));
    CHECK(!robot_confirmed(2));
    packets_honest();
    CHECK(tp_rw_robot_info(&world, 2, &info) == 0 && info.state == -2 && !info.staged_ok);
    CHECK(counts(5).started >= 1); /* RAM lost: the count restarted with it */
}

static void test_forged_and_junk(void)
{
    tp_rw_fault f[3] = {{1, TP_RW_FORGE, 0, 0}, {2, TP_RW_JUNK, 0, 20}, {5, TP_RW_FORGE, 0, 0}};
    tp_rw_cfg c;
    cfg_default(&c, 12, 0.2, 7);
    c.faults = f;
    c.n_faults = 3;
    CHECK_EQ(run(&c), 1);
    all_ok("forged and junk");
    CHECK(TOTAL(forged) > 0);
    /* each robot verified the genuine announcement once, and each forged
     * one it heard whole once: nothing else */
    CHECK(TOTAL(checks) <= TOTAL(forged) + TOTAL(started));
    CHECK(TOTAL(bad_page) > 0);
    CHECK_EQ(TOTAL(bad_image), 0);
}

static void test_changed_byte(void)
{
    /* a payload byte: the page decodes wrong, fails its hash, is served again */
    tp_rw_fault f[1] = {{0, TP_RW_CORRUPT, 0, 10}};
    tp_rw_cfg c;
    cfg_default(&c, 8, 0.0, 9);
    c.faults = f;
    c.n_faults = 1;
    CHECK_EQ(run(&c), 1);
    all_ok("changed byte");
    CHECK_EQ(TOTAL(bad_page), 8);
    CHECK(world.t.data_packets > world.t.image_packets);
}

static void test_wrong_key_and_old(void)
{
    tp_rw_fault f[2] = {{0, TP_RW_WRONG_KEY, 1, 0}, {0, TP_RW_RUNNING, 3, 5}};
    tp_rw_cfg c;
    tp_rw_info info;
    int i;
    cfg_default(&c, 6, 0.1, 13);
    c.faults = f;
    c.n_faults = 2;
    CHECK_EQ(run(&c), 4); /* two robots never confirm */
    CHECK_EQ(world.gw.tx.n_confirmed, 4);
    CHECK(world.gw.tx.refused_reports > 0);
    for (i = 0; i < 6; i++)
        if (i != 1 && i != 3)
            CHECK(robot_ok(i) && robot_confirmed(i));
    CHECK(tp_rw_robot_info(&world, 1, &info) == 0 && info.state == TP_RF_STATE_IDLE && !info.staged_ok);
    CHECK(info.count.forged > 0);
    CHECK(tp_rw_robot_info(&world, 3, &info) == 0 && info.state == TP_RF_STATE_REFUSED && !info.staged_ok);
    CHECK_EQ(info.count.old_version, 1);
}

static void test_second_image(void)
{
    tp_rw_fault f[1] = {{4, TP_RW_IMAGE2, 0, 0}};
    tp_rw_cfg c;
    cfg_default(&c, 10, 0.3, 17);
    c.faults = f;
    c.n_faults = 1;
    CHECK_EQ(run(&c), 1);
    CHECK(world.img == img2);
    all_ok("second image");
    CHECK(TOTAL(abandoned) >= 5); /* those that had begun the first (or finished it) */
}

static void test_bad_signature(void)
{
    /* the announcement verifies (key A signed it), but the image's own
     * signature block names key B: every page matches the chain, the
     * robots refuse the whole image at its end */
    static uint8_t bad[IMG_MAX];
    static uint8_t bad_sig[TP_RF_SIG_BYTES];
    tp_rw_cfg c;
    int i;
    memcpy(bad, img1, n1);
    CHECK_EQ(img_sign(bad, IMG_LEN, img_seed_b), n1);
    ann_sign(bad_sig, bad, n1, 5, TP_RF_KIND_IMAGE, img_seed_a);
    cfg_default(&c, 4, 0.1, 19);
    c.image = bad;
    c.image_sig = bad_sig;
    CHECK_EQ(run(&c), 4);
    CHECK_EQ(world.gw.tx.n_confirmed, 0);
    for (i = 0; i < 4; i++) {
        tp_rw_info info;
        CHECK(tp_rw_robot_info(&world, i, &info) == 0 && info.state == TP_RF_STATE_REFUSED);
        CHECK_EQ(info.count.bad_image, 1);
        CHECK(!info.staged_ok);
        CHECK(world.bots[i].mem[(world.slot_pages - 1u) * 1024u + 1016u] == 0xFFu); /* not STAGED */
    }
    /* what a robot cannot see: a signer that announced an image whose own
     * signature is broken.  The robots stage it, their loaders refuse it
     * (staged_ok: the loader's check) */
    memcpy(bad, img1, n1);
    bad[n1 - 1] ^= 1u;
    ann_sign(bad_sig, bad, n1, 5, TP_RF_KIND_IMAGE, img_seed_a);
    CHECK_EQ(run(&c), 1);
    for (i = 0; i < 4; i++) {
        tp_rw_info info;
        CHECK(tp_rw_robot_info(&world, i, &info) == 0 && info.state == TP_RF_STATE_VERIFIED);
        CHECK(!info.staged_ok);
    }
    /* and an announcement signed by a key no loader trusts starts nothing */
    ann_sign(bad_sig, img1, n1, 5, TP_RF_KIND_IMAGE, img_seed_b);
    c.image = img1;
    CHECK_EQ(run(&c), 4);
    CHECK_EQ(TOTAL(started), 0);
    CHECK(TOTAL(forged) > 0);
    CHECK_EQ(TOTAL(checks), 0); /* no key of that id: nothing to verify */
}

/* A forged announcement costs a robot one verification, and leaves what it
 * does as it was; a shut gate defers it; repeats of the genuine one, in
 * another session too, cost none. */
static void test_forged_costs_one_check(void)
{
    tp_rw_cfg c;
    tp_reflash_rx *rx;
    uint8_t m[TP_RF_MSG_MAX];
    unsigned i;
    cfg_default(&c, 1, 0.0, 47);
    CHECK(tp_rw_init(&world, &c, arena, sizeof arena) == 0);
    rx = &world.bots[0].rx;
    /* forged: a higher version, the real key id, the real signature (of another statement) */
    for (i = 0; i <= TP_RF_SIG_PARTS; i++) {
        const size_t n = tp_reflash_tx_announce(&world.gw.tx, i, m, sizeof m);
        if (i == 0)
            tp_put_le32(m + TP_RF_ANNOUNCE_OFF_VERSION, 9);
        tp_reflash_rx_hear(rx, m, n);
    }
    CHECK_EQ(rx->count.checks, 1);
    CHECK_EQ(rx->count.forged, 1);
    CHECK_EQ(rx->state, TP_RF_STATE_IDLE);
    /* the gate shut: the genuine one waits, whole, for its next message */
    rx->gate = 0;
    hear_announcement(rx, -1);
    CHECK_EQ(rx->count.checks, 1);
    CHECK_EQ(rx->state, TP_RF_STATE_IDLE);
    CHECK(rx->count.deferred >= 1);
    rx->gate = 1;
    CHECK_EQ(tp_reflash_tx_announce(&world.gw.tx, 1, m, sizeof m), TP_RF_ANNOUNCE_SIG_LEN);
    tp_reflash_rx_hear(rx, m, TP_RF_ANNOUNCE_SIG_LEN);
    CHECK_EQ(rx->count.checks, 2);
    CHECK_EQ(rx->state, TP_RF_STATE_RECEIVING);
    /* repeats, and the same image in a new session: no verification */
    hear_announcement(rx, -1);
    hear_announcement(rx, (int)world.gw.tx.cfg.session + 3);
    CHECK_EQ(rx->count.checks, 2);
    CHECK_EQ(rx->session, (uint8_t)(world.gw.tx.cfg.session + 3u));
    CHECK_EQ(rx->count.started, 1);
    /* a forged announcement of a newer image mid-transfer: one check, and
     * the transfer goes on */
    for (i = 0; i <= TP_RF_SIG_PARTS; i++) {
        const size_t n = tp_reflash_tx_announce(&world.gw.tx, i, m, sizeof m);
        if (i == 0)
            tp_put_le32(m + TP_RF_ANNOUNCE_OFF_VERSION, 7);
        if (i == TP_RF_SIG_PARTS)
            m[TP_RF_ANNOUNCE_SIG_OFF_BYTES + 5] ^= 1;
        tp_reflash_rx_hear(rx, m, n);
    }
    CHECK_EQ(rx->count.checks, 3);
    CHECK_EQ(rx->count.forged, 2);
    CHECK_EQ(rx->state, TP_RF_STATE_RECEIVING);
    CHECK_EQ(rx->version, 5);
}

static void test_resend_costs_more(void)
{
    tp_rw_cfg c;
    uint64_t rlnc;
    cfg_default(&c, 16, 0.3, 21);
    CHECK_EQ(run(&c), 1);
    rlnc = world.t.data_packets;
    c.scheme = TP_RW_RESEND;
    CHECK_EQ(run(&c), 1);
    all_ok("resend");
    CHECK(world.t.data_packets > rlnc); /* on 5 pages: the control messages are the 32 KB test's (pytest) */
}

static void test_messages_refused(void)
{
    /* lengths and fields out of range, straight at one robot */
    tp_rw_cfg c;
    tp_reflash_rx *rx;
    uint8_t m[TP_RF_MSG_MAX + 2];
    unsigned i;
    cfg_default(&c, 1, 0.0, 23);
    CHECK(tp_rw_init(&world, &c, arena, sizeof arena) == 0);
    rx = &world.bots[0].rx;
    CHECK_EQ(tp_reflash_tx_announce(&world.gw.tx, 0, m, sizeof m), TP_RF_ANNOUNCE_LEN);
    tp_reflash_rx_hear(rx, m, TP_RF_ANNOUNCE_LEN - 1);
    CHECK_EQ(rx->count.malformed, 1);
    CHECK_EQ(tp_reflash_tx_announce(&world.gw.tx, 1, m, sizeof m), TP_RF_ANNOUNCE_SIG_LEN);
    tp_reflash_rx_hear(rx, m, TP_RF_ANNOUNCE_SIG_LEN + 1);
    m[TP_RF_ANNOUNCE_SIG_OFF_PART] = TP_RF_SIG_PARTS; /* no such part */
    tp_reflash_rx_hear(rx, m, TP_RF_ANNOUNCE_SIG_LEN);
    CHECK_EQ(rx->count.malformed, 3);
    /* k = 0: refused on its fields, before any verification */
    for (i = 0; i <= TP_RF_SIG_PARTS; i++) {
        const size_t n = tp_reflash_tx_announce(&world.gw.tx, i, m, sizeof m);
        if (i == 0)
            m[TP_RF_ANNOUNCE_OFF_K] = 0;
        tp_reflash_rx_hear(rx, m, n);
    }
    CHECK_EQ(rx->count.malformed, 4);
    CHECK_EQ(rx->count.checks, 0);
    CHECK_EQ(rx->state, TP_RF_STATE_IDLE);
    hear_announcement(rx, -1);
    CHECK_EQ(rx->state, TP_RF_STATE_RECEIVING);
    m[0] = TP_RF_MSG_DATA | 1u;
    tp_reflash_rx_hear(rx, m, TP_RF_DATA_LEN + 1);
    CHECK_EQ(rx->count.malformed, 5);
    m[0] = TP_RF_MSG_DATA | 2u;
    tp_reflash_rx_hear(rx, m, TP_RF_DATA_LEN);
    CHECK_EQ(rx->count.wrong_session, 1);
    m[0] = 0xF5u; /* a type of no message (page hashes travel in the pages) */
    tp_reflash_rx_hear(rx, m, 28);
    CHECK_EQ(rx->count.malformed, 6);
    m[0] = TP_RF_MSG_POLL;
    tp_reflash_rx_hear(rx, m, 5);
    CHECK_EQ(rx->count.malformed, 7);
    CHECK_EQ(tp_reflash_rx_rank(rx), 0);
}

/* What a robot checks of an ANNOUNCE before it spends a verification on
 * it (the board asks before it leaves its patrol): sane fields for its map. */
static void test_announce_fits(void)
{
    tp_rw_cfg c;
    uint8_t m[TP_RF_MSG_MAX], bad[TP_RF_MSG_MAX];
    const tp_bootmap *map;
    cfg_default(&c, 1, 0.0, 37);
    CHECK(tp_rw_init(&world, &c, arena, sizeof arena) == 0);
    map = &world.bots[0].map;
    CHECK_EQ(tp_reflash_tx_announce(&world.gw.tx, 0, m, sizeof m), TP_RF_ANNOUNCE_LEN);
    CHECK_EQ(tp_reflash_announce_fits(map, m, TP_RF_ANNOUNCE_LEN), 1);
    CHECK_EQ(tp_reflash_announce_fits(map, m, TP_RF_ANNOUNCE_LEN - 1), 0);
    CHECK_EQ(tp_reflash_announce_fits(NULL, m, TP_RF_ANNOUNCE_LEN), 0);
    memcpy(bad, m, sizeof bad);
    tp_put_le32(bad + TP_RF_ANNOUNCE_OFF_SIZE, tp_bootmap_image_max(map) + 4u); /* too big for the slot */
    CHECK_EQ(tp_reflash_announce_fits(map, bad, TP_RF_ANNOUNCE_LEN), 0);
    tp_put_le32(bad + TP_RF_ANNOUNCE_OFF_SIZE, n1 + 2u); /* not whole words */
    CHECK_EQ(tp_reflash_announce_fits(map, bad, TP_RF_ANNOUNCE_LEN), 0);
    tp_put_le32(bad + TP_RF_ANNOUNCE_OFF_SIZE, 32u + TP_TRAILER_SIZE); /* no room for a signature */
    CHECK_EQ(tp_reflash_announce_fits(map, bad, TP_RF_ANNOUNCE_LEN), 0);
    memcpy(bad, m, sizeof bad);
    bad[TP_RF_ANNOUNCE_OFF_K] = TP_RF_K - 1u; /* another geometry than the one signed */
    CHECK_EQ(tp_reflash_announce_fits(map, bad, TP_RF_ANNOUNCE_LEN), 0);
    memcpy(bad, m, sizeof bad);
    bad[TP_RF_ANNOUNCE_OFF_PAYLOAD] = TP_RF_PAYLOAD + 1u;
    CHECK_EQ(tp_reflash_announce_fits(map, bad, TP_RF_ANNOUNCE_LEN), 0);
    memcpy(bad, m, sizeof bad);
    bad[TP_RF_ANNOUNCE_OFF_KIND] = TP_RF_KIND_KEYS + 1u; /* a kind it does not know */
    CHECK_EQ(tp_reflash_announce_fits(map, bad, TP_RF_ANNOUNCE_LEN), 0);
    memcpy(bad, m, sizeof bad);
    bad[TP_RF_ANNOUNCE_OFF_RESERVED] = 1;
    CHECK_EQ(tp_reflash_announce_fits(map, bad, TP_RF_ANNOUNCE_LEN), 0);
}

/* The page chain, recomputed here from the image with SHA-256: every page
 * but the last is its image bytes and then page p + 1's hash, the last
 * only the packets its bytes need (0xFF after them); the gateway's hashes,
 * the ANNOUNCE's hash0 and the statement the world signs agree. */
static void test_page_chain(void)
{
    tp_rw_cfg c;
    uint8_t page[TP_RF_PAGE_BYTES], d[TP_SHA256_LEN], m[TP_RF_MSG_MAX], st[TP_RF_STATEMENT_SIZE];
    uint8_t want[TP_RF_STATEMENT_SIZE];
    unsigned p, pages;
    cfg_default(&c, 1, 0.0, 31);
    CHECK(tp_rw_init(&world, &c, arena, sizeof arena) == 0);
    pages = (unsigned)((n1 + TP_RF_PAGE_IMAGE - 1u) / TP_RF_PAGE_IMAGE);
    CHECK_EQ(world.gw.tx.pages, pages);
    CHECK_EQ(tp_reflash_pages(n1), pages);
    for (p = pages; p-- > 0;) {
        const uint32_t off = p * TP_RF_PAGE_IMAGE;
        const uint32_t have = n1 - off < TP_RF_PAGE_IMAGE ? n1 - off : TP_RF_PAGE_IMAGE;
        const uint32_t len = p + 1u < pages ? TP_RF_PAGE_BYTES
                                            : (have + TP_RF_PAYLOAD - 1u) / TP_RF_PAYLOAD * TP_RF_PAYLOAD;
        CHECK_EQ(tp_reflash_page_k(n1, p) * TP_RF_PAYLOAD, len);
        memset(page, 0xFF, sizeof page);
        memcpy(page, img1 + off, have);
        if (p + 1u < pages)
            memcpy(page + TP_RF_PAGE_IMAGE, world.gw.tx.hash[p + 1u], TP_RF_HASH_LEN);
        CHECK_EQ(tp_sha256(page, len, d), 0);
        CHECK(memcmp(d, world.gw.tx.hash[p], TP_RF_HASH_LEN) == 0);
    }
    CHECK_EQ(tp_reflash_tx_announce(&world.gw.tx, 0, m, sizeof m), TP_RF_ANNOUNCE_LEN);
    CHECK(memcmp(m + TP_RF_ANNOUNCE_OFF_HASH0, world.gw.tx.hash[0], TP_RF_HASH_LEN) == 0);
    tp_reflash_statement(st, TP_MAP_TPBOOT_QEMU_CODE, m);
    CHECK_EQ(tp_rw_statement(img1, n1, 5, TP_RF_KIND_IMAGE, TP_MAP_TPBOOT_QEMU_CODE, want), 0);
    CHECK(memcmp(st, want, sizeof st) == 0);
    CHECK_EQ(get32(st), TP_RF_STATEMENT_MAGIC);
    CHECK_EQ(get32(st + 4), TP_MAP_TPBOOT_QEMU_CODE);
    CHECK(memcmp(st + 8, m + 2, TP_RF_ANNOUNCE_LEN - 2u) == 0);
    /* the parts carry the key id and the signature */
    CHECK_EQ(tp_reflash_tx_announce(&world.gw.tx, 1, m, sizeof m), TP_RF_ANNOUNCE_SIG_LEN);
    CHECK(memcmp(m + TP_RF_ANNOUNCE_SIG_OFF_BYTES, sig1, TP_RF_SIG_PART) == 0);
    CHECK_EQ(tp_reflash_tx_announce(&world.gw.tx, TP_RF_SIG_PARTS, m, sizeof m), TP_RF_ANNOUNCE_SIG_LEN);
    CHECK(memcmp(m + TP_RF_ANNOUNCE_SIG_OFF_BYTES, sig1 + TP_RF_SIG_BYTES - TP_RF_SIG_PART, TP_RF_SIG_PART) == 0);
    CHECK_EQ(tp_reflash_tx_announce(&world.gw.tx, TP_RF_SIG_PARTS + 1u, m, sizeof m), 0);
}

/* A key update over the air: the robots compare its version with the seq
 * of the list in force (not with the image they run), stage it, and their
 * loaders (staged_ok) take it. */
static void test_key_update_over_the_air(void)
{
    static uint8_t upd[TP_KEYUPD_SIZE + TP_TRAILER_SIZE + TP_SIG_SIZE], usig[TP_RF_SIG_BYTES];
    uint8_t pubs[2][TP_SIG_PUB_LEN];
    tp_bootmap m;
    tp_rw_cfg c;
    uint32_t n;
    int i;
    (void)tp_bootmap_of(TP_MAP_TPBOOT_QEMU_CODE, &m);
    img_pub(pubs[0], img_seed_a);
    img_pub(pubs[1], img_seed_b);
    n = img_keys(upd, &m, (const uint8_t(*)[TP_SIG_PUB_LEN])pubs, 2, 1, img_seed_a);
    ann_sign(usig, upd, n, 1, TP_RF_KIND_KEYS, img_seed_a);
    cfg_default(&c, 6, 0.2, 53);
    c.image = upd;
    c.image_size = n;
    c.version = 1;
    c.kind = TP_RF_KIND_KEYS;
    c.image_sig = usig;
    c.running = 40; /* the image they run: no matter */
    CHECK_EQ(run(&c), 1);
    all_ok("key update");
    /* a list not newer than the one in force (seq 0 is the loader's own) */
    n = img_keys(upd, &m, (const uint8_t(*)[TP_SIG_PUB_LEN])pubs, 2, 0, img_seed_a);
    ann_sign(usig, upd, n, 0, TP_RF_KIND_KEYS, img_seed_a);
    c.version = 0;
    CHECK_EQ(run(&c), 4);
    for (i = 0; i < 6; i++) {
        tp_rw_info info;
        CHECK(tp_rw_robot_info(&world, i, &info) == 0 && info.state == TP_RF_STATE_REFUSED);
        CHECK_EQ(info.count.old_version, 1);
    }
}

/* A changed packet in a page: the decoded page fails the hash the robot
 * holds, nothing of it reaches the slot, and the good packets then
 * complete it (and bring the next page's hash). */
static void test_changed_page_dropped(void)
{
    tp_rw_cfg c;
    tp_reflash_rx *rx;
    uint8_t m[TP_RF_MSG_MAX];
    size_t n;
    int pass, changed = 0;
    unsigned i;
    cfg_default(&c, 1, 0.0, 29);
    CHECK(tp_rw_init(&world, &c, arena, sizeof arena) == 0);
    rx = &world.bots[0].rx;
    for (pass = 0; pass < 2; pass++) {
        /* the gateway's first batch: k uncoded packets, one changed on the first pass */
        CHECK(tp_reflash_tx_init(&world.gw.tx, &world.gw.tx.cfg) == 0);
        while ((n = tp_reflash_tx_next(&world.gw.tx, m, sizeof m)) > 0) {
            if (pass == 0 && (m[0] & 0xF0u) == TP_RF_MSG_DATA && m[2] == 3 && !changed) {
                m[TP_RF_DATA_HEAD + 5] ^= 0x20u;
                changed = 1;
            }
            tp_reflash_rx_hear(rx, m, n);
        }
        if (pass == 0) {
            CHECK_EQ(rx->count.bad_page, 1);
            CHECK_EQ(rx->page, 0);
            CHECK_EQ(rx->state, TP_RF_STATE_RECEIVING);
            for (i = 0; i < TP_RF_PAGE_IMAGE; i++)
                CHECK(world.bots[0].mem[i] == 0xFFu); /* nothing written */
        }
    }
    CHECK_EQ(rx->page, 1);
    CHECK_EQ(rx->count.bad_page, 1);
    CHECK(memcmp(world.bots[0].mem, img1, TP_RF_PAGE_IMAGE) == 0);
    CHECK(memcmp(rx->hash, world.gw.tx.hash[1], TP_RF_HASH_LEN) == 0);
}

/* Lossy runs end only when every robot is verified and confirmed (a quiet
 * period alone once ended with a robot a page short). */
static void test_roll_call_at_half_loss(void)
{
    tp_rw_cfg c;
    uint64_t seed;
    int i;
    for (seed = 1; seed <= 8; seed++) {
        cfg_default(&c, 16, 0.5, seed);
        CHECK_EQ(run(&c), 1);
        all_ok("half loss");
        CHECK_EQ(world.gw.tx.n_confirmed, 16);
        for (i = 0; i < 16; i++)
            CHECK(robot_confirmed(i));
        CHECK(world.gw.tx.roll_calls >= 1);
        packets_honest();
    }
}

/* A robot's REPORT for the gateway, by hand. */
static void report_of(uint8_t *m, unsigned robot, unsigned session, unsigned state, unsigned page,
                      unsigned rank, uint32_t version)
{
    m[0] = TP_RF_MSG_REPORT;
    m[1] = (uint8_t)robot;
    m[2] = (uint8_t)(robot >> 8);
    m[3] = (uint8_t)session;
    m[4] = (uint8_t)state;
    m[5] = (uint8_t)page;
    m[6] = (uint8_t)rank;
    tp_put_le32(m + 7, version);
}

/* A normal POLL's report is suppressed by one at least as bad; a roll
 * call's never is, and every robot answers it in slot id mod window,
 * verified or idle; a verified one with a TALLY that carries the words of
 * the verified robots of its block it overheard.  The gateway confirms a
 * robot once, and only from a VERIFIED report or a TALLY of its version
 * from an id its bitmap holds. */
static void test_roll_call_not_suppressed(void)
{
    tp_rw_cfg c;
    tp_reflash_rx *a, *b, *idle;
    uint8_t rep[TP_RF_REPORT_LEN], poll[TP_RF_POLL_LEN], tal[TP_RF_TALLY_LEN];
    cfg_default(&c, 3, 0.0, 31);
    CHECK(tp_rw_init(&world, &c, arena, sizeof arena) == 0);
    a = &world.bots[0].rx;
    b = &world.bots[1].rx;
    idle = &world.bots[2].rx;
    hear_announcement(a, -1);
    hear_announcement(b, -1);
    CHECK(a->state == TP_RF_STATE_RECEIVING && b->state == TP_RF_STATE_RECEIVING);
    poll[0] = TP_RF_MSG_POLL;
    poll[1] = world.gw.tx.cfg.session;
    poll[2] = 0;
    poll[3] = 16;
    tp_reflash_rx_hear(a, poll, sizeof poll);
    tp_reflash_rx_hear(b, poll, sizeof poll);
    CHECK(tp_reflash_rx_report_slot(b) >= 0);
    CHECK_EQ(tp_reflash_rx_report(a, rep, sizeof rep), TP_RF_REPORT_LEN);
    tp_reflash_rx_hear(b, rep, sizeof rep); /* as bad as its own: quiet */
    CHECK_EQ(tp_reflash_rx_report_slot(b), -1);
    /* the roll call: all three, in their own slots, heard reports or not */
    poll[2] = TP_RF_POLL_ROLL_CALL;
    poll[3] = 2;
    tp_reflash_rx_hear(a, poll, sizeof poll);
    tp_reflash_rx_hear(b, poll, sizeof poll);
    tp_reflash_rx_hear(idle, poll, sizeof poll);
    CHECK_EQ(tp_reflash_rx_report_slot(a), 0);
    CHECK_EQ(tp_reflash_rx_report_slot(b), 1);
    CHECK_EQ(tp_reflash_rx_report_slot(idle), 0);
    CHECK_EQ(tp_reflash_rx_report(a, rep, sizeof rep), TP_RF_REPORT_LEN);
    tp_reflash_rx_hear(b, rep, sizeof rep);
    tp_reflash_rx_hear(idle, rep, sizeof rep);
    CHECK_EQ(tp_reflash_rx_report_slot(b), 1);
    CHECK_EQ(tp_reflash_rx_report_slot(idle), 0);
    CHECK_EQ(tp_reflash_rx_report(idle, rep, sizeof rep), TP_RF_REPORT_LEN);
    CHECK_EQ(rep[4], TP_RF_STATE_IDLE);
    /* a verified robot answers too, with a TALLY: its own word; one that
     * overheard it carries both (and a short one is refused, not relayed) */
    a->state = b->state = TP_RF_STATE_VERIFIED;
    a->version = b->version = 5;
    tp_reflash_rx_hear(b, poll, sizeof poll);
    tp_reflash_rx_hear(a, poll, sizeof poll);
    CHECK_EQ(tp_reflash_rx_report_slot(b), 1);
    CHECK_EQ(tp_reflash_rx_report(b, tal, TP_RF_TALLY_LEN - 1), 0); /* no room */
    CHECK_EQ(tp_reflash_rx_report(b, tal, sizeof tal), TP_RF_TALLY_LEN);
    CHECK(tal[0] == TP_RF_MSG_TALLY && tal[1] == 1 && tal[2] == 0 && tal[3] == world.gw.tx.cfg.session &&
          tp_le32(tal + TP_RF_TALLY_OFF_VERSION) == 5 && tal[TP_RF_TALLY_OFF_BITMAP] == 0x02);
    tp_reflash_rx_hear(a, tal, sizeof tal - 1);
    CHECK_EQ(a->count.malformed, 1);
    tp_reflash_rx_hear(a, tal, sizeof tal);
    CHECK_EQ(tp_reflash_rx_report(a, tal, sizeof tal), TP_RF_TALLY_LEN);
    CHECK(tal[1] == 0 && tal[TP_RF_TALLY_OFF_BITMAP] == 0x03);
    /* the gateway: both confirmed by a's TALLY alone, once */
    tp_reflash_tx_report(&world.gw.tx, tal, sizeof tal);
    tp_reflash_tx_report(&world.gw.tx, tal, sizeof tal);
    CHECK_EQ(world.gw.tx.n_confirmed, 2);
    CHECK_EQ(world.gw.confirmed[0], 0x03);
    /* not confirmed: another version, a TALLY without its sender's bit, an
     * id beyond the bitmap */
    tal[TP_RF_TALLY_OFF_BITMAP] = 0x06;
    tp_reflash_tx_report(&world.gw.tx, tal, sizeof tal);
    report_of(rep, 2, world.gw.tx.cfg.session, TP_RF_STATE_VERIFIED, b->pages, 0, 4);
    tp_reflash_tx_report(&world.gw.tx, rep, sizeof rep);
    report_of(rep, 64, world.gw.tx.cfg.session, TP_RF_STATE_VERIFIED, b->pages, 0, 5);
    tp_reflash_tx_report(&world.gw.tx, rep, sizeof rep);
    CHECK_EQ(world.gw.tx.n_confirmed, 2);
    CHECK_EQ(world.gw.tx.bad_reports, 3);
    /* a VERIFIED REPORT confirms its robot too */
    report_of(rep, 2, world.gw.tx.cfg.session, TP_RF_STATE_VERIFIED, b->pages, 0, 5);
    tp_reflash_tx_report(&world.gw.tx, rep, sizeof rep);
    CHECK_EQ(world.gw.tx.n_confirmed, 3);
}

/* A CONFIRM by hand: session, first id, count, and the ids set. */
static void confirm_of(uint8_t *m, unsigned session, unsigned first, unsigned count, const unsigned *ids,
                       unsigned n)
{
    unsigned i;
    memset(m, 0, TP_RF_CONFIRM_LEN);
    m[0] = TP_RF_MSG_CONFIRM;
    m[1] = (uint8_t)session;
    m[2] = (uint8_t)first;
    m[3] = (uint8_t)(first >> 8);
    m[4] = (uint8_t)count;
    for (i = 0; i < n; i++)
        m[TP_RF_CONFIRM_OFF_BITMAP + (ids[i] - first) / 8u] |= (uint8_t)(1u << ((ids[i] - first) % 8u));
}

/* A VERIFIED robot whose bit a CONFIRM of its session set is silent at
 * the next roll call; one without its bit, one still receiving (bit set
 * or not), and one told in another session answer; a CONFIRM of the
 * wrong length or count is counted and changes nothing. */
static void test_confirm_silences_the_confirmed(void)
{
    tp_rw_cfg c;
    tp_reflash_rx *rx[4];
    uint8_t m[TP_RF_MSG_MAX + 1], poll[TP_RF_POLL_LEN];
    static const unsigned set[] = {0, 2};
    int i;
    cfg_default(&c, 4, 0.0, 41);
    CHECK(tp_rw_init(&world, &c, arena, sizeof arena) == 0);
    for (i = 0; i < 4; i++) {
        rx[i] = &world.bots[i].rx;
        hear_announcement(rx[i], -1);
        CHECK_EQ(rx[i]->state, TP_RF_STATE_RECEIVING);
    }
    rx[0]->state = rx[1]->state = rx[3]->state = TP_RF_STATE_VERIFIED; /* robot 2 still receives */
    /* malformed: short, count 0, count 201 */
    confirm_of(m, world.gw.tx.cfg.session, 0, 4, set, 2);
    tp_reflash_rx_hear(rx[0], m, TP_RF_CONFIRM_LEN - 1);
    m[4] = 0;
    tp_reflash_rx_hear(rx[0], m, TP_RF_CONFIRM_LEN);
    m[4] = TP_RF_CONFIRM_IDS + 1u;
    tp_reflash_rx_hear(rx[0], m, TP_RF_CONFIRM_LEN);
    CHECK_EQ(rx[0]->count.malformed, 3);
    CHECK_EQ(rx[0]->confirmed, 0);
    /* robots 0 and 2 confirmed, robot 3's bit told in another session */
    confirm_of(m, world.gw.tx.cfg.session, 0, 4, set, 2);
    for (i = 0; i < 3; i++)
        tp_reflash_rx_hear(rx[i], m, TP_RF_CONFIRM_LEN);
    m[1] = (uint8_t)(world.gw.tx.cfg.session + 1u);
    m[TP_RF_CONFIRM_OFF_BITMAP] = 0x08u;
    tp_reflash_rx_hear(rx[3], m, TP_RF_CONFIRM_LEN);
    CHECK_EQ(rx[3]->count.wrong_session, 1);
    /* a range that does not hold robot 1: nothing */
    confirm_of(m, world.gw.tx.cfg.session, 2, 1, set + 1, 1);
    tp_reflash_rx_hear(rx[1], m, TP_RF_CONFIRM_LEN);
    CHECK(rx[0]->confirmed && !rx[1]->confirmed && !rx[2]->confirmed && !rx[3]->confirmed);
    poll[0] = TP_RF_MSG_POLL;
    poll[1] = world.gw.tx.cfg.session;
    poll[2] = TP_RF_POLL_ROLL_CALL;
    poll[3] = 3;
    for (i = 0; i < 4; i++)
        tp_reflash_rx_hear(rx[i], poll, sizeof poll);
    CHECK_EQ(tp_reflash_rx_report_slot(rx[0]), -1);
    CHECK_EQ(tp_reflash_rx_report(rx[0], m, sizeof m), 0);
    CHECK_EQ(tp_reflash_rx_report_slot(rx[1]), 1);
    CHECK_EQ(tp_reflash_rx_report_slot(rx[2]), 2); /* receiving: its bit does not quiet it */
    CHECK_EQ(tp_reflash_rx_report_slot(rx[3]), 0);
    /* a roll call of another session is answered, and a new session clears it */
    poll[1] = (uint8_t)(world.gw.tx.cfg.session + 1u);
    tp_reflash_rx_hear(rx[0], poll, sizeof poll);
    CHECK_EQ(tp_reflash_rx_report_slot(rx[0]), 0);
    hear_announcement(rx[0], (int)world.gw.tx.cfg.session + 1);
    CHECK_EQ(rx[0]->confirmed, 0);
}

/* The gateway alone, 200 robots expected: after the roll call confirmed
 * robots 1, 3 and 250, the next batch opens with CONFIRMs covering exactly
 * those ids, one per range of 200 in which a word was heard, and its roll
 * call's window is for the 197 others; a window that heard no robot's word
 * sends none, one that heard robot 1 again only range 0's; with loss, a
 * range's CONFIRM goes out in more copies the more words it heard. */
static tp_rw_gw gw;
static unsigned gw_batch(uint8_t msgs[][TP_RF_MSG_MAX], size_t *lens, unsigned cap)
{
    unsigned n = 0;
    size_t len;
    uint8_t m[TP_RF_MSG_MAX];
    while ((len = tp_rw_gw_next(&gw, m, sizeof m)) > 0)
        if (n < cap) {
            memcpy(msgs[n], m, len);
            lens[n++] = len;
        }
    return n;
}

static void test_gateway_sends_confirm(void)
{
    static uint8_t msgs[512][TP_RF_MSG_MAX];
    static size_t lens[512];
    static const unsigned ids[] = {1, 3, 250};
    uint8_t rep[TP_RF_REPORT_LEN], want[TP_RF_CONFIRM_LEN];
    unsigned n = 0, i, rounds, pass, conf;
    CHECK(tp_rw_gw_init(&gw, img1, n1, 5, TP_RF_KIND_IMAGE, sig1, 1, 200, 0) == 0);
    /* nobody reports: page after page, the quiet period, the roll call */
    for (rounds = 0; rounds < 200; rounds++) {
        n = gw_batch(msgs, lens, 512);
        CHECK(n >= 1);
        for (i = 0; i < n; i++)
            CHECK(msgs[i][0] != TP_RF_MSG_CONFIRM); /* nobody confirmed yet */
        if (msgs[n - 1][0] == TP_RF_MSG_POLL && msgs[n - 1][2] == TP_RF_POLL_ROLL_CALL)
            break;
        CHECK_EQ(tp_rw_gw_end_window(&gw), TP_RF_TX_RUNNING);
    }
    CHECK(rounds < 200);
    CHECK_EQ(msgs[n - 1][3], 200);
    for (i = 0; i < 3; i++) {
        report_of(rep, ids[i], 1, TP_RF_STATE_VERIFIED, gw.tx.pages, 0, 5);
        tp_rw_gw_report(&gw, rep, sizeof rep);
    }
    for (pass = 0; pass < 3; pass++) {
        CHECK_EQ(tp_rw_gw_end_window(&gw), TP_RF_TX_RUNNING);
        n = gw_batch(msgs, lens, 512);
        for (conf = 0; conf < n && msgs[conf][0] == TP_RF_MSG_CONFIRM; conf++)
            CHECK_EQ(lens[conf], TP_RF_CONFIRM_LEN);
        CHECK_EQ(conf, pass == 1 ? 0u : pass == 0 ? 2u : 1u);
        confirm_of(want, 1, 0, 4, ids, 2);
        CHECK(pass == 1 || memcmp(msgs[0], want, TP_RF_CONFIRM_LEN) == 0);
        confirm_of(want, 1, 200, 51, ids + 2, 1);
        CHECK(pass != 0 || memcmp(msgs[1], want, TP_RF_CONFIRM_LEN) == 0);
        for (i = conf; i < n; i++)
            CHECK(msgs[i][0] != TP_RF_MSG_CONFIRM);
        CHECK(msgs[n - 1][0] == TP_RF_MSG_POLL && msgs[n - 1][2] == TP_RF_POLL_ROLL_CALL);
        CHECK_EQ(msgs[n - 1][3], 197 + pass); /* the others, one wider without progress */
        if (pass == 1) {
            /* robot 1 missed its CONFIRM and answers again */
            report_of(rep, 1, 1, TP_RF_STATE_VERIFIED, gw.tx.pages, 0, 5);
            tp_rw_gw_report(&gw, rep, sizeof rep);
        }
    }
    CHECK_EQ(gw.tx.confirms, 3);
    CHECK_EQ(gw.tx.n_confirmed, 3);
    /* a robot answers the roll call lacking page 2: back to it (no word
     * heard: no CONFIRM) */
    report_of(rep, 7, 1, TP_RF_STATE_RECEIVING, 2, 5, 4);
    tp_rw_gw_report(&gw, rep, sizeof rep);
    CHECK_EQ(tp_rw_gw_end_window(&gw), TP_RF_TX_RUNNING);
    CHECK_EQ(gw.tx.page, 2);
    n = gw_batch(msgs, lens, 512);
    CHECK(n > 2 && msgs[n - 1][0] == TP_RF_MSG_POLL && msgs[n - 1][2] == 2);
    for (i = 0; i < n; i++)
        CHECK(msgs[i][0] != TP_RF_MSG_CONFIRM);
    CHECK_EQ(gw.tx.confirms, 3);
    /* at 30 % loss, a roll call that heard 150 robots of range 0 and one of
     * range 1 (75.5 words a range, 0.3 x 0.49 of them spared by a second
     * copy: 11.1, by a third 3.3, by a fourth 1.0 - just short): 3 copies
     * of each, each a pass over the ranges due */
    CHECK(tp_rw_gw_init(&gw, img1, n1, 5, TP_RF_KIND_IMAGE, sig1, 1, 400, 300) == 0);
    for (i = 0; i < 150; i++) {
        report_of(rep, i, 1, TP_RF_STATE_VERIFIED, gw.tx.pages, 0, 5);
        tp_rw_gw_report(&gw, rep, sizeof rep);
    }
    report_of(rep, 300, 1, TP_RF_STATE_VERIFIED, gw.tx.pages, 0, 5);
    tp_rw_gw_report(&gw, rep, sizeof rep);
    (void)gw_batch(msgs, lens, 512);
    CHECK_EQ(tp_rw_gw_end_window(&gw), TP_RF_TX_RUNNING);
    n = gw_batch(msgs, lens, 512);
    for (conf = 0; conf < n && msgs[conf][0] == TP_RF_MSG_CONFIRM; conf++)
        CHECK_EQ(tp_le16(msgs[conf] + TP_RF_CONFIRM_OFF_FIRST), conf % 2u == 0 ? 0u : 200u);
    CHECK_EQ(conf, 6);
}

/* DATA of the batch: systematic (seed < k) and coded, and its POLL's page */
static void batch_kinds(uint8_t msgs[][TP_RF_MSG_MAX], unsigned n, unsigned *sys, unsigned *coded, int *polled)
{
    unsigned i;
    *sys = *coded = 0;
    *polled = -1;
    for (i = 0; i < n; i++) {
        if ((msgs[i][0] & 0xF0u) == TP_RF_MSG_DATA) {
            if (tp_le16(msgs[i] + 2) < tp_reflash_page_k(n1, msgs[i][1]))
                (*sys)++;
            else
                (*coded)++;
        } else if (msgs[i][0] == TP_RF_MSG_POLL) {
            *polled = msgs[i][2];
        }
    }
}

/* On a clean channel, a page's one silent window moves the gateway on,
 * and the last page's leads straight to the roll call.  A robot found
 * lacking page 0 at page 2: back to page 0 (a repair), then pages 1 and
 * 2 again whole without asking (it dropped them), then page 3 as usual. */
static void test_gateway_goes_back(void)
{
    static uint8_t msgs[512][TP_RF_MSG_MAX];
    static size_t lens[512];
    uint8_t rep[TP_RF_REPORT_LEN];
    unsigned n, p, sys, coded, pages;
    int polled;
    CHECK(tp_rw_gw_init(&gw, img1, n1, 5, TP_RF_KIND_IMAGE, sig1, 1, 200, 0) == 0);
    pages = gw.tx.pages;
    CHECK(pages >= 4);
    for (p = 0; p < pages; p++) {
        n = gw_batch(msgs, lens, 512);
        batch_kinds(msgs, n, &sys, &coded, &polled);
        CHECK_EQ(sys, tp_reflash_page_k(n1, p));
        CHECK_EQ(coded, 0);
        CHECK_EQ(polled, (int)p);
        CHECK_EQ(tp_rw_gw_end_window(&gw), TP_RF_TX_RUNNING);
    }
    n = gw_batch(msgs, lens, 512);
    CHECK_EQ(msgs[n - 1][0], TP_RF_MSG_POLL);
    CHECK_EQ(msgs[n - 1][2], TP_RF_POLL_ROLL_CALL);

    CHECK(tp_rw_gw_init(&gw, img1, n1, 5, TP_RF_KIND_IMAGE, sig1, 1, 200, 0) == 0);
    for (p = 0; p < 3; p++) {
        (void)gw_batch(msgs, lens, 512);
        if (p == 2) {
            report_of(rep, 7, 1, TP_RF_STATE_RECEIVING, 0, 40, 4);
            tp_rw_gw_report(&gw, rep, sizeof rep);
        }
        CHECK_EQ(tp_rw_gw_end_window(&gw), TP_RF_TX_RUNNING);
    }
    CHECK_EQ(gw.tx.page, 0);
    CHECK_EQ(gw.tx.backs, 1);
    n = gw_batch(msgs, lens, 512);
    batch_kinds(msgs, n, &sys, &coded, &polled);
    CHECK(sys == 0 && coded >= 4 && polled == 0); /* the repair: its 4 packets and more */
    for (p = 1; p <= 3; p++) {
        CHECK_EQ(tp_rw_gw_end_window(&gw), TP_RF_TX_RUNNING);
        n = gw_batch(msgs, lens, 512);
        batch_kinds(msgs, n, &sys, &coded, &polled);
        CHECK_EQ(polled, (int)p);
        CHECK_EQ(sys, tp_reflash_page_k(n1, p)); /* whole: no POLL-only round to ask */
    }
    CHECK_EQ(gw.tx.behind, 0); /* page 3 is new: the swarm's first batch */
}

/* In the world, at 30 % loss: the gateway's CONFIRMs are in its packets,
 * and the confirmed robots stop answering the roll calls: the reports
 * of the roll calls come to fewer than every robot at each. */
static void test_confirm_in_the_world(void)
{
    tp_rw_cfg c;
    int i, quiet = 0;
    cfg_default(&c, 16, 0.3, 43);
    CHECK_EQ(run(&c), 1);
    all_ok("confirm");
    CHECK(world.gw.tx.roll_calls >= 2);
    CHECK(world.gw.tx.confirms >= 1);
    CHECK_EQ(world.t.gateway_packets, world.gw.tx.sent);
    packets_honest();
    for (i = 0; i < 16; i++)
        quiet += world.bots[i].rx.confirmed;
    CHECK(quiet > 0);
}

/* The gateway needs its bitmap: none, or one short of the swarm, is refused. */
static void test_gateway_needs_a_bitmap(void)
{
    tp_rw_cfg c;
    tp_reflash_tx_cfg tc;
    cfg_default(&c, 1, 0.0, 37);
    CHECK(tp_rw_init(&world, &c, arena, sizeof arena) == 0);
    tc = world.gw.tx.cfg;
    tc.swarm = 9;
    tc.confirmed_len = 1;
    CHECK(tp_reflash_tx_init(&world.gw.tx, &tc) < 0);
    tc.confirmed = NULL;
    tc.confirmed_len = 8;
    CHECK(tp_reflash_tx_init(&world.gw.tx, &tc) < 0);
}

int main(void)
{
    uint8_t pub[TP_SIG_PUB_LEN];
    img_pub(pub, img_seed_a);
    img_keyblock(KEYS, (const uint8_t(*)[TP_SIG_PUB_LEN])pub, 1, 0);
    n1 = img_signed(img1, IMG_LEN, 5, 1, img_seed_a);
    n2 = img_signed(img2, IMG_LEN + 1200u, 6, 2, img_seed_a);
    ann_sign(sig1, img1, n1, 5, TP_RF_KIND_IMAGE, img_seed_a);
    ann_sign(sig2, img2, n2, 6, TP_RF_KIND_IMAGE, img_seed_a);
    RUN(test_losses);
    RUN(test_bursts);
    RUN(test_die_reboot_join);
    RUN(test_forged_and_junk);
    RUN(test_changed_byte);
    RUN(test_wrong_key_and_old);
    RUN(test_second_image);
    RUN(test_bad_signature);
    RUN(test_forged_costs_one_check);
    RUN(test_resend_costs_more);
    RUN(test_messages_refused);
    RUN(test_announce_fits);
    RUN(test_page_chain);
    RUN(test_key_update_over_the_air);
    RUN(test_changed_page_dropped);
    RUN(test_roll_call_at_half_loss);
    RUN(test_roll_call_not_suppressed);
    RUN(test_gateway_needs_a_bitmap);
    RUN(test_confirm_silences_the_confirmed);
    RUN(test_gateway_sends_confirm);
    RUN(test_gateway_goes_back);
    RUN(test_confirm_in_the_world);
    return check_report("test_reflash");
}
