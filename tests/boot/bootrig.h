/* bootrig.h - what the boot loader's tests share: a simulated flash holding
 * both slots of a tpboot map, sealed images built in the test (imgmake.h), an XMODEM
 * and a Stellaris sender, and a board's reset (decide, install).
 * Everything is static inline: each test takes what it uses. */
#ifndef TRIPATROL_BOOTRIG_H
#define TRIPATROL_BOOTRIG_H

#include <string.h>

#include "imgmake.h"
#include "simflash.h"
#include "tripatrol/bootapi.h"
#include "tripatrol/bootimage.h"
#include "tripatrol/bootkeys.h"
#include "tripatrol/bootserial.h"
#include "tripatrol/bootslot.h"

/* the flash of the largest map: its two key pages, then both slots, run
 * slot first (they are adjacent in every map) */
#define RIG_KEY_PAGES (TP_MAP_TPBOOT_LM3S8962_RUN_BASE - TP_MAP_TPBOOT_LM3S8962_KEY_PAGE0)
#define RIG_MEM (RIG_KEY_PAGES + 2u * TP_MAP_TPBOOT_LM3S8962_RUN_SIZE)
#define RIG_IMG_MAX TP_MAP_TPBOOT_LM3S8962_RUN_SIZE

/* This build's crypto with Ed25519's verdicts remembered: a verdict is a
 * function of the signature, the key and the hash of R, A and the message
 * (the context's SHA-512 state when final is called), so a repeat of those
 * gets the verdict the verifier gave them, without its point arithmetic.
 * The power-cut tests verify the same few images at every one of
 * thousands of decisions; under the sanitizers each verification costs a
 * millisecond or two.  The loader's logic sees the same answers. */
typedef struct rig_memo {
    uint8_t in[sizeof(tp_ed25519_ctx)];
    int filled, verdict;
} rig_memo;

static inline int rig_verify_final(tp_ed25519_ctx *v)
{
    static rig_memo memo[32];
    static unsigned next;
    tp_ed25519_ctx c;
    unsigned i;
    int ok;
    if (v->h.bytes > TP_SHA512_MAX_BYTES) /* refused or finished: the real answer, 0 */
        return tp_ed25519_verify_final(v);
    memset(&c, 0, sizeof c); /* the key: sig, pub and the hash state, padding zeroed */
    memcpy(c.sig, v->sig, sizeof c.sig);
    memcpy(c.pub, v->pub, sizeof c.pub);
    memcpy(c.h.h, v->h.h, sizeof c.h.h);
    c.h.bytes = v->h.bytes;
    memcpy(c.h.buf, v->h.buf, (size_t)(v->h.bytes % TP_SHA512_BLOCK));
    for (i = 0; i < sizeof memo / sizeof memo[0]; i++)
        if (memo[i].filled && memcmp(memo[i].in, &c, sizeof c) == 0) {
            v->h.bytes = UINT64_MAX; /* finished, as the real call leaves it */
            return memo[i].verdict;
        }
    ok = tp_ed25519_verify_final(v);
    memcpy(memo[next].in, &c, sizeof c);
    memo[next].filled = 1;
    memo[next].verdict = ok;
    next = (next + 1u) % (sizeof memo / sizeof memo[0]);
    return ok;
}

static inline const tp_bootapi *rig_api(void)
{
    static tp_bootapi api;
    if (api.magic == 0) {
        api = *tp_bootapi_own();
        api.ed25519_verify_final = rig_verify_final;
    }
    return &api;
}

/* A loader's flash and keys: the map with this build's crypto and the key
 * store (its own block, with no key until rig_keys; the key pages of the
 * lm3s8962 map in the simulated flash, none under QEMU's). */
typedef struct rig {
    tp_bootmap map;
    tp_keystore keys;
    uint8_t own[TP_KEYBLOCK_SIZE];
    tp_simflash f;
    uint32_t base, size;  /* the simulated flash: mem[0] stands at base */
    uint8_t mem[RIG_MEM];
} rig;

static inline void rig_init(rig *r, int lm3s)
{
    (void)tp_bootmap_of(lm3s ? TP_MAP_TPBOOT_LM3S8962_CODE : TP_MAP_TPBOOT_QEMU_CODE, &r->map);
    r->base = lm3s ? TP_MAP_TPBOOT_LM3S8962_KEY_PAGE0 : r->map.run_base;
    r->size = r->map.stage_base + r->map.slot_size - r->base;
    memset(&r->keys, 0, sizeof r->keys);
    img_keyblock(r->own, 0, 0, 0);
    r->keys.own = r->own;
    if (lm3s) {
        r->keys.page_addr[0] = TP_MAP_TPBOOT_LM3S8962_KEY_PAGE0;
        r->keys.page_addr[1] = TP_MAP_TPBOOT_LM3S8962_KEY_PAGE1;
        r->keys.page_mem[0] = r->mem;
        r->keys.page_mem[1] = r->mem + (TP_MAP_TPBOOT_LM3S8962_KEY_PAGE1 - r->base);
    }
    r->map.api = rig_api();
    r->map.keys = &r->keys;
    tp_simflash_init(&r->f, r->mem, r->base, r->size);
    tp_simflash_blank(&r->f);
    tp_keystore_load(&r->keys);
}

/* The loader's own list: n keys (0: a loader without keys). */
static inline void rig_keys(rig *r, const uint8_t (*pubs)[TP_SIG_PUB_LEN], uint32_t n)
{
    img_keyblock(r->own, pubs, n, 0);
    tp_keystore_load(&r->keys);
}

/* Power back on the flash as mem holds it (a fresh simflash: counters and
 * cuts gone) and the key pages read again, as at a reset. */
static inline void rig_power_up(rig *r)
{
    tp_simflash_init(&r->f, r->mem, r->base, r->size);
    tp_keystore_load(&r->keys);
}

static inline uint8_t *rig_run(rig *r) { return r->mem + (r->map.run_base - r->base); }
static inline uint8_t *rig_stage(rig *r) { return r->mem + (r->map.stage_base - r->base); }
static inline uint8_t *rig_seal(rig *r) { return rig_stage(r) + r->map.slot_size - 8u; }

/* The run slot holds img, installed by an earlier transfer: the staging
 * slot too, STAGED and INSTALLED (staged_too), or the staging slot blank. */
static inline void rig_install(rig *r, const uint8_t *img, uint32_t n, int staged_too)
{
    memcpy(rig_run(r), img, n);
    if (staged_too) {
        memcpy(rig_stage(r), img, n);
        put32(rig_seal(r), TP_SEAL_STAGED);
        put32(rig_seal(r) + 4, TP_SEAL_INSTALLED);
    }
}

/* A reset: decide, install when told to (a failed install ends the boot,
 * the power is gone); the last decision. */
static inline tp_boot_action rig_boot(rig *r)
{
    int i;
    tp_keystore_load(&r->keys); /* what the board does first */
    for (i = 0; i < 4; i++) {
        const tp_boot_action a = tp_boot_decide(&r->map, &r->f.ops);
        if (a != TP_BOOT_INSTALL)
            return a;
        if (tp_boot_install(&r->map, &r->f.ops) < 0)
            return TP_BOOT_INSTALL;
    }
    return TP_BOOT_INSTALL;
}

/* What would run, checked byte by byte against what was sent, not through
 * the loader's own check: 1 the old image, 2 the new one, 0 nothing (the
 * loader waits), < 0 a failure (something else, or still installing). */
static inline int rig_running(rig *r, const uint8_t *old, uint32_t old_n, const uint8_t *nw,
                              uint32_t new_n)
{
    const tp_boot_action a = tp_boot_decide(&r->map, &r->f.ops);
    if (a == TP_BOOT_WAIT)
        return 0;
    if (a != TP_BOOT_RUN)
        return -2;
    if (old != 0 && memcmp(rig_run(r), old, old_n) == 0)
        return 1;
    if (nw != 0 && memcmp(rig_run(r), nw, new_n) == 0)
        return 2;
    return -1;
}

/* ---- a serial line to an engine ------------------------------------------- */

typedef void (*rig_feed_fn)(void *engine, uint8_t b, uint32_t now_ms, tp_bootio *out);

typedef struct rig_port {
    rig_feed_fn feed;
    void *engine;
    uint32_t now;
    uint8_t buf[64];
    tp_bootio out;       /* the replies to the last port_send */
    uint8_t *rec;        /* when set, every byte sent is recorded here */
    uint32_t rec_len, rec_cap;
    uint32_t stop_after; /* when set, the line breaks after this many bytes */
    uint32_t sent;
} rig_port;

static inline void feed_xm(void *e, uint8_t b, uint32_t now, tp_bootio *o) { tp_xmodem_rx_byte(e, b, now, o); }
static inline void feed_sf(void *e, uint8_t b, uint32_t now, tp_bootio *o) { tp_sflash_rx_byte(e, b, now, o); }
static inline void feed_bs(void *e, uint8_t b, uint32_t now, tp_bootio *o) { tp_bootserial_byte(e, b, now, o); }

static inline void port_init(rig_port *p, rig_feed_fn feed, void *engine)
{
    memset(p, 0, sizeof *p);
    p->feed = feed;
    p->engine = engine;
    p->out.buf = p->buf;
    p->out.cap = sizeof p->buf;
}

static inline void port_send(rig_port *p, const uint8_t *d, uint32_t n)
{
    uint32_t i;
    p->out.len = 0;
    for (i = 0; i < n; i++) {
        if (p->stop_after != 0 && p->sent >= p->stop_after)
            return;
        if (p->rec != 0 && p->rec_len < p->rec_cap)
            p->rec[p->rec_len++] = d[i];
        p->sent++;
        p->feed(p->engine, d[i], p->now, &p->out);
    }
}

static inline int port_got(const rig_port *p, const uint8_t *want, uint16_t n)
{
    return p->out.len == n && memcmp(p->out.buf, want, n) == 0;
}

static inline int port_got1(const rig_port *p, uint8_t b) { return port_got(p, &b, 1); }

/* ---- the XMODEM sender -------------------------------------------------------- */

/* block number num of size 128 or 1024 from len bytes of data, padded with SUB */
static inline uint32_t xm_block(uint8_t *dst, uint8_t num, const uint8_t *data, uint32_t len, uint32_t size)
{
    uint8_t sum = 0;
    uint32_t i;
    dst[0] = size == TP_XM_BLOCK_SMALL ? TP_XM_SOH : TP_XM_STX;
    dst[1] = num;
    dst[2] = (uint8_t)(255u - num);
    for (i = 0; i < size; i++) {
        dst[3 + i] = i < len ? data[i] : TP_XM_PAD;
        sum = (uint8_t)(sum + dst[3 + i]);
    }
    dst[3 + size] = sum;
    return size + 4u;
}

/* Send n bytes in blocks of sizes[] (cycled), the last padded, then EOT:
 * 1 when every block and the EOT were ACKed, 0 when a reply was not ACK. */
static inline int xm_send(rig_port *p, const uint8_t *img, uint32_t n, const uint16_t *sizes, int nsizes)
{
    uint8_t blk[TP_XM_BLOCK_LARGE + 4];
    const uint8_t eot = TP_XM_EOT;
    uint32_t off = 0;
    uint8_t num = 1;
    int i = 0;
    while (off < n) {
        const uint32_t size = sizes[i++ % nsizes];
        const uint32_t len = xm_block(blk, num, img + off, n - off < size ? n - off : size, size);
        port_send(p, blk, len);
        if (!port_got1(p, TP_XM_ACK))
            return 0;
        off += size;
        num++;
    }
    port_send(p, &eot, 1);
    return port_got1(p, TP_XM_ACK);
}

/* ---- the Stellaris sender ----------------------------------------------------- */

static inline uint32_t sf_packet(uint8_t *dst, const uint8_t *data, uint32_t n)
{
    uint8_t sum = 0;
    uint32_t i;
    dst[0] = (uint8_t)(n + 2u);
    for (i = 0; i < n; i++) {
        dst[2 + i] = data[i];
        sum = (uint8_t)(sum + data[i]);
    }
    dst[1] = sum;
    return n + 2u;
}

#define sf_ack ((const uint8_t[2]){0x00, TP_SF_ACK})
#define sf_nak ((const uint8_t[2]){0x00, TP_SF_NAK})

/* one command packet: 1 when ACKed */
static inline int sf_cmd(rig_port *p, const uint8_t *data, uint32_t n)
{
    uint8_t pkt[TP_SF_MAX_PACKET + 2];
    port_send(p, pkt, sf_packet(pkt, data, n));
    return port_got(p, sf_ack, 2);
}

/* GET_STATUS, its reply ACKed: the status, or -1 */
static inline int sf_status(rig_port *p)
{
    const uint8_t cmd = TP_SF_CMD_GET_STATUS;
    uint8_t pkt[4];
    int st;
    port_send(p, pkt, sf_packet(pkt, &cmd, 1));
    if (p->out.len != 5 || memcmp(p->out.buf, sf_ack, 2) != 0 || p->out.buf[2] != 3
        || p->out.buf[3] != p->out.buf[4])
        return -1;
    st = p->out.buf[3];
    port_send(p, sf_ack, 2);
    return p->out.len == 0 ? st : -1;
}

static inline int sf_download(rig_port *p, uint32_t addr, uint32_t size)
{
    uint8_t d[9];
    d[0] = TP_SF_CMD_DOWNLOAD;
    put_be32(d + 1, addr);
    put_be32(d + 5, size);
    return sf_cmd(p, d, 9);
}

static inline int sf_run(rig_port *p, uint32_t addr)
{
    uint8_t d[5];
    d[0] = TP_SF_CMD_RUN;
    put_be32(d + 1, addr);
    return sf_cmd(p, d, 5);
}

/* What sflash does: auto-baud, PING, DOWNLOAD, SEND_DATA in chunks, each
 * checked with GET_STATUS: 1 when every status was SUCCESS. */
static inline int sf_send(rig_port *p, const tp_bootmap *m, const uint8_t *img, uint32_t n, uint32_t chunk)
{
    const uint8_t baud[2] = {TP_SF_AUTOBAUD, TP_SF_AUTOBAUD}, ping = TP_SF_CMD_PING;
    uint8_t d[1 + TP_SF_DATA_MAX];
    uint32_t off;
    port_send(p, baud, 2);
    if (!port_got(p, sf_ack, 2) || !sf_cmd(p, &ping, 1))
        return 0;
    if (!sf_download(p, m->run_base, n) || sf_status(p) != TP_SF_STATUS_SUCCESS)
        return 0;
    for (off = 0; off < n; off += chunk) {
        const uint32_t k = n - off < chunk ? n - off : chunk;
        d[0] = TP_SF_CMD_SEND_DATA;
        memcpy(d + 1, img + off, k);
        if (!sf_cmd(p, d, k + 1) || sf_status(p) != TP_SF_STATUS_SUCCESS)
            return 0;
    }
    return 1;
}

#endif /* TRIPATROL_BOOTRIG_H */
