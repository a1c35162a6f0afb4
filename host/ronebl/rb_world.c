/* rb_world.c - a swarm programmed by ronebl's radio, simulated (rb_world.h). */
#include <string.h>

#include "rb_world.h"
#include "tripatrol/ronebl.h"

/* ---- flash in RAM, with flash's rules ------------------------------------------------ */
static int rbw_erase(void *ctx, uint32_t addr)
{
    uint8_t *m = (uint8_t *)ctx;
    if (addr >= RB_FLASH_SIZE || addr % RB_PAGE != 0)
        return -1;
    memset(m + addr, 0xFF, RB_PAGE);
    return 0;
}

static int rbw_program(void *ctx, uint32_t addr, uint32_t word)
{
    uint8_t *m = (uint8_t *)ctx;
    int i;
    if (addr >= RB_FLASH_SIZE || (addr & 3u) != 0)
        return -1;
    for (i = 0; i < 4; i++)
        m[addr + (uint32_t)i] &= (uint8_t)(word >> (8 * i)); /* bits only go 1 -> 0 */
    return 0;
}

static void rbw_read(void *ctx, uint32_t addr, uint8_t *dst, uint32_t n)
{
    const uint8_t *m = (const uint8_t *)ctx;
    uint32_t in = addr < RB_FLASH_SIZE ? (RB_FLASH_SIZE - addr < n ? RB_FLASH_SIZE - addr : n) : 0;
    if (in > 0)
        memcpy(dst, m + addr, in);
    if (n > in)
        memset(dst + in, 0xFF, n - in);
}

void rb_memflash(tp_flash_ops *ops, uint8_t *mem)
{
    ops->erase = rbw_erase;
    ops->program = rbw_program;
    ops->read = rbw_read;
    ops->ctx = mem;
}

/* ---- the radio ------------------------------------------------------------------------ */
static uint32_t rbw_rand(rb_world *w)
{
    /* xorshift64*: the loss draws, one per reception */
    w->rng ^= w->rng >> 12;
    w->rng ^= w->rng << 25;
    w->rng ^= w->rng >> 27;
    return (uint32_t)((w->rng * 0x2545F4914F6CDD1Dull) >> 32);
}

static int rbw_lost(rb_world *w)
{
    const int lost = w->loss_q32 != 0 && rbw_rand(w) < w->loss_q32;
    if (lost)
        w->t.lost++;
    else
        w->t.delivered++;
    return lost;
}

static void count_sent(rb_airtime *a, const uint8_t *p)
{
    switch (p[0] & TP_RONEBL_RADIO_TYPE_MASK) {
    case TP_RONEBL_TYPE_PROGRAM_TIME:
        a->program_time++;
        break;
    case TP_RONEBL_TYPE_CRC_TABLE:
        a->crc_table++;
        break;
    case TP_RONEBL_TYPE_QUERY:
        a->query++;
        break;
    case TP_RONEBL_TYPE_SEGMENTS:
        a->segments++;
        break;
    case TP_RONEBL_TYPE_REBOOT:
        a->reboot++;
        break;
    default:
        break;
    }
}

/* the robots' application, the tripatrol image: what it does with a
 * packet, in the robot's own code (tripatrol/ronebl.h) */
static void app_hears(rb_world *w, rb_robot *r, const uint8_t *p, uint32_t now_ms)
{
    const int what = tp_ronebl_program_time(p, RB_PACKET, r->id, (uint8_t)w->cfg.app_subnet);
    rb_out none;
    if (what == 0)
        return;
    if (tp_ronebl_write_state(&r->ops, TP_RONEBL_STATE_PAGE, tp_ronebl_state_of((uint8_t)(what - 1)),
                              (uint32_t)w->cfg.app_subnet) != 0)
        return; /* the image would run on */
    memset(&none, 0, sizeof none); /* a robot's console goes nowhere */
    r->l.host.window_ms = 0;
    rb_start(&r->l, &r->ops, r->id, now_ms, &none);
    r->where = RB_W_LOADER;
    r->joined_ms = now_ms;
}

void rb_world_air(rb_world *w, const uint8_t *pkts, uint32_t n, uint32_t now_ms, rb_out *replies)
{
    uint32_t k;
    int32_t i;
    for (k = 0; k < n; k++) {
        const uint8_t *p = pkts + (size_t)k * RB_PACKET;
        count_sent(&w->t.sent, p);
        for (i = 0; i < w->n; i++) {
            rb_robot *r = &w->robot[i];
            uint8_t buf[RB_PACKET];
            rb_out out;
            uint32_t j;
            if (r->where == RB_W_REBOOTED)
                continue;
            if (rbw_lost(w)) {
                r->lost++;
                continue;
            }
            r->heard++;
            if (r->where == RB_W_APP) {
                app_hears(w, r, p, now_ms);
                continue;
            }
            memset(&out, 0, sizeof out);
            out.pkts = buf;
            out.pkt_cap = 1;
            rb_packet(&r->l, p, now_ms, &out);
            if (r->l.mode == RB_M_FINISHED)
                r->finished = 1;
            if (r->l.mode == RB_M_RESET)
                r->where = RB_W_REBOOTED; /* power-cycled: its (new) application runs */
            for (j = 0; j < out.pkt_len; j++) {
                w->t.sent.replies++;
                if (rbw_lost(w))
                    continue;
                w->t.replies_heard++;
                if (replies != 0) {
                    uint8_t *q = rb_emit(replies);
                    if (q != 0)
                        memcpy(q, buf, RB_PACKET);
                }
            }
        }
    }
}

/* ---- set-up -------------------------------------------------------------------------- */
size_t rb_world_sizeof(void)
{
    return sizeof(rb_world);
}

static size_t robots_bytes(int32_t n)
{
    return ((size_t)n * sizeof(rb_robot) + 7u) & ~(size_t)7u;
}

size_t rb_world_mem_size(const rb_world_cfg *cfg)
{
    if (cfg->robots < 0 || cfg->robots > 255)
        return 0;
    return robots_bytes(cfg->robots) + ((size_t)cfg->robots + 1u) * RB_FLASH_SIZE;
}

/* old, then (for the host) the new image over it, padded to 1 KB as XMODEM sends it */
static void lay(uint8_t *mem, const rb_world_cfg *cfg, int host)
{
    memset(mem, 0xFF, RB_FLASH_SIZE);
    if (cfg->old_len > 0)
        memcpy(mem, cfg->old_image, cfg->old_len);
    if (host && cfg->image_len > 0) {
        const uint32_t padded = (cfg->image_len + RB_PAGE - 1u) & ~(RB_PAGE - 1u);
        memset(mem, TP_XM_PAD, padded);
        memcpy(mem, cfg->image, cfg->image_len);
    }
}

int rb_world_init(rb_world *w, const rb_world_cfg *cfg, void *mem, size_t len)
{
    uint8_t *m = (uint8_t *)mem;
    int32_t i;
    uint32_t s;
    rb_out none;
    if (cfg->robots < 0 || cfg->robots > 255 || cfg->first_id < 0 || cfg->first_id + cfg->robots > 256 ||
        cfg->host_id < 0 || cfg->host_id > 255 || cfg->app_subnet < 0 || cfg->app_subnet > 3 ||
        !(cfg->loss >= 0.0 && cfg->loss < 1.0) || cfg->image_len > RB_PROGRAM_SIZE ||
        cfg->old_len > RB_PROGRAM_SIZE || (cfg->image_len > 0 && cfg->image == 0) ||
        (cfg->old_len > 0 && cfg->old_image == 0) || len < rb_world_mem_size(cfg) ||
        ((uintptr_t)mem & 7u) != 0)
        return -1;
    memset(w, 0, sizeof *w);
    w->cfg = *cfg;
    w->n = cfg->robots;
    w->rng = cfg->seed * 0x9E3779B97F4A7C15ull + 0x632BE59BD9B4E019ull;
    if (w->rng == 0)
        w->rng = 1;
    w->loss_q32 = (uint32_t)(cfg->loss * 4294967296.0);
    w->robot = (rb_robot *)(void *)m;
    m += robots_bytes(w->n);
    w->host_mem = m;
    m += RB_FLASH_SIZE;
    lay(w->host_mem, cfg, 1);
    rb_memflash(&w->host_ops, w->host_mem);
    for (i = 0; i < w->n; i++) {
        rb_robot *r = &w->robot[i];
        memset(r, 0, sizeof *r);
        r->mem = m;
        m += RB_FLASH_SIZE;
        lay(r->mem, cfg, 0);
        rb_memflash(&r->ops, r->mem);
        r->id = (uint8_t)(cfg->first_id + i);
        r->where = RB_W_APP;
    }
    for (s = 0; s < RB_SEGMENTS; s++) {
        uint8_t a[256], b[256];
        uint32_t off;
        for (off = 0; off < RB_SEG_SIZE; off += sizeof a) {
            rbw_read(w->host_mem, s * RB_SEG_SIZE + off, a, sizeof a);
            memset(b, 0xFF, sizeof b);
            if (s * RB_SEG_SIZE + off < cfg->old_len) {
                const uint32_t k = cfg->old_len - (s * RB_SEG_SIZE + off);
                memcpy(b, cfg->old_image + s * RB_SEG_SIZE + off, k < sizeof b ? k : sizeof b);
            }
            if (memcmp(a, b, sizeof a) != 0) {
                w->t.segments_differ++;
                break;
            }
        }
    }
    w->t.image_packets = w->t.segments_differ * RB_SUBS;
    /* the host, as the application left it: HOST, its subnet */
    (void)rb_write_state(&w->host_ops, TP_RONEBL_STATE_HOST, (uint32_t)cfg->app_subnet);
    memset(&none, 0, sizeof none);
    w->host.host.window_ms = cfg->query_wait_ms;
    rb_start(&w->host, &w->host_ops, (uint8_t)cfg->host_id, 0, &none);
    return 0;
}

/* ---- the world's own host ------------------------------------------------------------- */
static uint32_t now_ms(const rb_world *w)
{
    return (uint32_t)(w->now_us / 1000u);
}

int rb_world_run(rb_world *w, uint32_t until_ms, uint8_t *text, uint32_t cap, uint32_t *len)
{
    const uint32_t air = w->cfg.packet_air_us != 0 ? w->cfg.packet_air_us : TP_RONEBL_RADIO_PACKET_AIR_US;
    rb_out out, rep;
    memset(&out, 0, sizeof out);
    out.text = text;
    out.text_cap = cap;
    out.pkts = w->pkts;
    out.pkt_cap = sizeof w->pkts / RB_PACKET;
    memset(&rep, 0, sizeof rep);
    rep.pkts = w->replies;
    rep.pkt_cap = sizeof w->replies / RB_PACKET;
    if (w->host.mode == RB_M_DIALOG) {
        const char *d = w->cfg.dialogue != 0 ? w->cfg.dialogue : "\r\r\r";
        for (; *d != '\0' && w->host.mode == RB_M_DIALOG; d++)
            rb_byte(&w->host, (uint8_t)*d, now_ms(w), &out);
        if (w->host.mode == RB_M_DIALOG)
            return -1; /* the dialogue did not end */
        if (w->cfg.query_wait_ms != 0)
            w->host.host.window_ms = w->cfg.query_wait_ms;
    }
    while (w->host.mode == RB_M_HOST && now_ms(w) < until_ms) {
        const uint32_t wait = rb_wake_in(&w->host, now_ms(w));
        uint32_t k;
        if (wait == UINT32_MAX)
            break;
        w->now_us += (uint64_t)wait * 1000u;
        out.pkt_len = 0;
        rb_poll(&w->host, now_ms(w), &out);
        for (k = 0; k < out.pkt_len; k++) {
            uint32_t j;
            w->now_us += air;
            rep.pkt_len = 0;
            rb_world_air(w, out.pkts + (size_t)k * RB_PACKET, 1, now_ms(w), &rep);
            for (j = 0; j < rep.pkt_len; j++)
                rb_packet(&w->host, rep.pkts + (size_t)j * RB_PACKET, now_ms(w), &out);
        }
        if (w->host.mode == RB_M_RESET)
            w->t.done = 1;
    }
    w->t.now_ms = now_ms(w);
    w->t.text_dropped += out.text_dropped;
    w->t.pkt_dropped += out.pkt_dropped;
    if (len != 0)
        *len = out.text_len;
    return w->t.done;
}

/* ---- what happened ------------------------------------------------------------------------ */
int rb_world_robot(const rb_world *w, int32_t i, rb_world_info *o)
{
    const rb_robot *r;
    int32_t s, needed = 0;
    if (i < 0 || i >= w->n)
        return -1;
    r = &w->robot[i];
    memset(o, 0, sizeof *o);
    o->id = r->id;
    o->where = r->where;
    o->mode = r->where == RB_W_LOADER ? r->l.mode : -1;
    o->finished = r->finished;
    o->matches = memcmp(r->mem, w->host_mem, RB_PROGRAM_SIZE) == 0;
    o->table = r->where != RB_W_APP && r->l.remote.table_done;
    for (s = 0; s < (int32_t)RB_SEGMENTS; s++)
        needed += !o->table || r->l.remote.needed[s];
    o->needed = needed;
    o->joined_ms = r->joined_ms;
    o->heard = r->heard;
    o->lost = r->lost;
    o->replies = r->where != RB_W_APP ? r->l.remote.replies : 0;
    return 0;
}

void rb_world_totals_of(const rb_world *w, rb_world_totals *out)
{
    *out = w->t;
    out->now_ms = now_ms(w);
}
