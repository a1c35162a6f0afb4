/* rone_motor_model.c - register-level model of the LM3S8962's PWM, QEI,
 * clock gates and pin functions (see rone_motor_model.h). */
#include "rone_motor_model.h"

#include <stdio.h>
#include <string.h>

/* ---- addresses and bits (LM3S8962 data sheet) ------------------------------ */
#define SYSCTL 0x400FE000u
#define R_RCC 0x060u
#define R_RCGC0 0x100u
#define R_RCGC1 0x104u
#define R_RCGC2 0x108u
#define GATE_PWM 20
#define GATE_QEI0 8
#define GATE_QEI1 9

#define PWM 0x40028000u
#define PWM_END 0x40029000u
#define P_CTL 0x000u
#define P_SYNC 0x004u
#define P_ENABLE 0x008u
#define P_INVERT 0x00Cu
#define P_GEN0 0x040u /* generator n at 0x40 + 0x40 n */
#define G_CTL 0x00u
#define G_LOAD 0x10u
#define G_COUNT 0x14u
#define G_CMPA 0x18u
#define G_CMPB 0x1Cu
#define G_GENA 0x20u
#define G_GENB 0x24u
#define CTL_ENABLE 0x01u
#define CTL_MODE 0x02u
#define CTL_LOADUPD 0x08u
#define CTL_CMPAUPD 0x10u
#define CTL_CMPBUPD 0x20u
/* event fields of GENA/GENB */
enum { EV_ZERO = 0, EV_LOAD = 1, EV_AUP = 2, EV_ADN = 3, EV_BUP = 4, EV_BDN = 5 };
#define ACT_NONE 0u
#define ACT_INV 1u
#define ACT_LOW 2u
#define ACT_HIGH 3u

#define QEI0 0x4002C000u
#define QEI1 0x4002D000u
#define Q_CTL 0x00u
#define Q_STAT 0x04u
#define Q_POS 0x08u
#define Q_MAXPOS 0x0Cu
#define Q_LOAD 0x10u
#define Q_TIME 0x14u
#define Q_COUNT 0x18u
#define Q_SPEED 0x1Cu
#define Q_INTEN 0x20u
#define Q_RIS 0x24u
#define Q_ISC 0x28u
#define QC_ENABLE 0x001u
#define QC_SWAP 0x002u
#define QC_SIGMODE 0x004u
#define QC_CAPMODE 0x008u
#define QC_RESMODE 0x010u
#define QC_INVA 0x200u
#define QC_INVB 0x400u
#define QS_ERROR 0x1u
#define QS_DIR 0x2u

static tp_rone_model *attached;

static const char *const mis_name[TP_RMM_COUNT] = {
    "clock gated or not yet running", "not a modelled register", "write to a read-only register",
    "compare above LOAD", "compare at 0 or LOAD in up/down mode", "LOAD 0 or above 16 bits",
    "simultaneous events, different levels", "QEI interrupts enabled",
    "QEI clock/direction or index mode"};

static void mis(tp_rone_model *m, int kind, uint32_t addr)
{
    m->misuse[kind]++;
    if (!m->quiet && m->misuse[kind] <= 3)
        fprintf(stderr, "rone_motor_model: misuse: %s (0x%08x)\n", mis_name[kind], (unsigned)addr);
}

void tp_rmm_reset(tp_rone_model *m)
{
    memset(m, 0, sizeof *m);
    m->rcc = 0x078E3AD1u;
    for (int g = 0; g < 3; g++)
        m->gen[g].dirty = 1;
}

void tp_rmm_attach(tp_rone_model *m)
{
    attached = m;
}

unsigned tp_rmm_misuse_total(const tp_rone_model *m)
{
    unsigned n = 0;
    for (int i = 0; i < TP_RMM_COUNT; i++)
        n += m->misuse[i];
    return n;
}

/* ---- the PWM generators ---------------------------------------------------- */

static uint32_t act_of(uint32_t gen_reg, int ev)
{
    return (gen_reg >> (2 * ev)) & 3u;
}

static int has_cmp_actions(uint32_t gen_reg, int up_ev)
{
    return act_of(gen_reg, up_ev) != ACT_NONE || act_of(gen_reg, up_ev + 1) != ACT_NONE;
}

typedef struct ev_slot {
    uint32_t t;
    int ev;
} ev_slot;

/* The events of one period: (clock into the period, event). */
static int gen_events(const tp_rmm_gen *g, ev_slot *s)
{
    uint32_t L = g->load, cmp[2] = {g->cmpa, g->cmpb};
    int n = 0;
    if (g->ctl & CTL_MODE) { /* 0 up to L (t = 0..L), then down to 1 (t = L+1..2L-1) */
        s[n++] = (ev_slot){0, EV_ZERO};
        s[n++] = (ev_slot){L, EV_LOAD};
        for (int k = 0; k < 2; k++) {
            int up = k ? EV_BUP : EV_AUP;
            if (cmp[k] > L)
                continue; /* never matches */
            if (cmp[k] == L)
                s[n++] = (ev_slot){L, up}; /* the turning point: taken as up */
            else if (cmp[k] == 0)
                s[n++] = (ev_slot){0, up + 1}; /* taken as down */
            else {
                s[n++] = (ev_slot){cmp[k], up};
                s[n++] = (ev_slot){2 * L - cmp[k], up + 1};
            }
        }
    } else { /* L down to 0: t = 0..L */
        s[n++] = (ev_slot){0, EV_LOAD};
        s[n++] = (ev_slot){L, EV_ZERO};
        for (int k = 0; k < 2; k++)
            if (cmp[k] <= L)
                s[n++] = (ev_slot){L - cmp[k], k ? EV_BDN : EV_ADN};
    }
    /* by time, then by event order */
    for (int i = 1; i < n; i++)
        for (int j = i; j > 0 && (s[j].t < s[j - 1].t || (s[j].t == s[j - 1].t && s[j].ev < s[j - 1].ev));
             j--) {
            ev_slot tmp = s[j];
            s[j] = s[j - 1];
            s[j - 1] = tmp;
        }
    return n;
}

static uint8_t apply(uint8_t level, uint32_t act)
{
    switch (act) {
    case ACT_INV: return (uint8_t)!level;
    case ACT_LOW: return 0;
    case ACT_HIGH: return 1;
    default: return level;
    }
}

static void gen_shape(tp_rone_model *m, int gi)
{
    tp_rmm_gen *g = &m->gen[gi];
    ev_slot s[8];
    uint8_t lv[2] = {0, 0};
    uint32_t regs[2] = {g->gena, g->genb};
    int n, pass;

    g->dirty = 0;
    memset(g->high, 0, sizeof g->high);
    memset(g->pair, 0, sizeof g->pair);
    if (!(g->ctl & CTL_ENABLE) || g->load == 0) {
        g->period = 0;
        g->pair[0] = 1;
        return;
    }
    g->period = (g->ctl & CTL_MODE) ? 2 * g->load : g->load + 1;
    if (g->ctl & CTL_MODE)
        for (int o = 0; o < 2; o++)
            for (int k = 0; k < 2; k++) {
                uint32_t c = k ? g->cmpb : g->cmpa;
                if ((c == 0 || c == g->load) && has_cmp_actions(regs[o], k ? EV_BUP : EV_AUP))
                    mis(m, TP_RMM_CMP_EDGE, PWM + P_GEN0 + 0x40u * (uint32_t)gi + (k ? G_CMPB : G_CMPA));
            }
    n = gen_events(g, s);
    /* two periods: the first settles the levels carried over, the second counts */
    for (pass = 0; pass < 2; pass++) {
        uint32_t t = 0;
        int i = 0;
        while (t < g->period) {
            uint32_t next;
            while (i < n && s[i].t == t) {
                uint32_t at = s[i].t;
                for (int o = 0; o < 2; o++) {
                    uint8_t first = 2, lvl = lv[o];
                    for (int j = i; j < n && s[j].t == at; j++) {
                        uint32_t a = act_of(regs[o], s[j].ev);
                        if (a == ACT_NONE)
                            continue;
                        lvl = apply(lvl, a);
                        if (first == 2)
                            first = lvl;
                        else if (first != lvl && pass == 1)
                            mis(m, TP_RMM_EVENTS, PWM + P_GEN0 + 0x40u * (uint32_t)gi);
                    }
                    lv[o] = lvl;
                }
                while (i < n && s[i].t == at)
                    i++;
            }
            next = i < n ? s[i].t : g->period;
            if (pass == 1) {
                uint32_t span = next - t;
                g->high[0] += lv[0] ? span : 0;
                g->high[1] += lv[1] ? span : 0;
                g->pair[(lv[0] ? 1 : 0) | (lv[1] ? 2 : 0)] += span;
            }
            t = next;
        }
    }
}

static tp_rmm_gen *gen_ready(tp_rone_model *m, int g)
{
    if (m->gen[g].dirty)
        gen_shape(m, g);
    return &m->gen[g];
}

uint32_t tp_rmm_period(tp_rone_model *m, int g)
{
    return gen_ready(m, g)->period;
}

static uint8_t pin_of(const tp_rone_model *m, int n, uint8_t level)
{
    if (!(m->pwm_enable & (1u << n)))
        return 0;
    return (uint8_t)(level ^ ((m->pwm_invert >> n) & 1u));
}

uint32_t tp_rmm_high(tp_rone_model *m, int n)
{
    tp_rmm_gen *g = gen_ready(m, n / 2);
    uint32_t hi = g->high[n & 1], per = g->period;
    if (per == 0)
        return pin_of(m, n, 0) ? 1 : 0;
    return pin_of(m, n, 1) ? (pin_of(m, n, 0) ? per : hi) : (pin_of(m, n, 0) ? per - hi : 0);
}

void tp_rmm_pair(tp_rone_model *m, int gi, uint32_t c[4])
{
    tp_rmm_gen *g = gen_ready(m, gi);
    memset(c, 0, 4 * sizeof c[0]);
    for (int s = 0; s < 4; s++) {
        uint8_t a = pin_of(m, 2 * gi, (uint8_t)(s & 1)), b = pin_of(m, 2 * gi + 1, (uint8_t)(s >> 1));
        c[a | (b << 1)] += g->pair[s];
    }
}

/* Pending writes land at a zero of the counter. */
static void gen_zero(tp_rmm_gen *g)
{
    uint32_t glob = g->ctl & (CTL_LOADUPD | CTL_CMPAUPD | CTL_CMPBUPD);
    if (g->p_load && (!(glob & CTL_LOADUPD) || g->sync_req)) {
        g->load = g->w_load;
        g->p_load = 0;
        g->dirty = 1;
    }
    if (g->p_cmpa && (!(glob & CTL_CMPAUPD) || g->sync_req)) {
        g->cmpa = g->w_cmpa;
        g->p_cmpa = 0;
        g->dirty = 1;
    }
    if (g->p_cmpb && (!(glob & CTL_CMPBUPD) || g->sync_req)) {
        g->cmpb = g->w_cmpb;
        g->p_cmpb = 0;
        g->dirty = 1;
    }
    g->sync_req = 0;
}

void tp_rmm_run(tp_rone_model *m, uint32_t clocks)
{
    for (int gi = 0; gi < 3; gi++) {
        tp_rmm_gen *g = gen_ready(m, gi);
        if (g->period == 0)
            continue;
        if ((uint64_t)g->t + clocks >= g->period) {
            gen_zero(g);
            g = gen_ready(m, gi);
            g->t = g->period ? (uint32_t)(((uint64_t)g->t + clocks) % g->period) : 0;
        } else {
            g->t += clocks;
        }
    }
}

static uint32_t gen_count(const tp_rmm_gen *g)
{
    if (!(g->ctl & CTL_ENABLE))
        return 0;
    if (g->ctl & CTL_MODE)
        return g->t <= g->load ? g->t : 2 * g->load - g->t;
    return g->load - g->t;
}

/* A write of LOAD, CMPA or CMPB: at once while disabled, else at a zero. */
static void gen_write(tp_rone_model *m, int gi, uint32_t off, uint32_t v, uint32_t addr)
{
    tp_rmm_gen *g = &m->gen[gi];
    int now = !(g->ctl & CTL_ENABLE);
    uint32_t load = g->p_load ? g->w_load : g->load;
    if (off == G_LOAD) {
        if (v == 0 || v > 0xFFFFu)
            mis(m, TP_RMM_LOAD, addr);
        v &= 0xFFFFu;
        if (now)
            g->load = v, g->dirty = 1;
        else
            g->w_load = v, g->p_load = 1;
        return;
    }
    v &= 0xFFFFu;
    if (v > load)
        mis(m, TP_RMM_CMP_ABOVE, addr);
    if (off == G_CMPA) {
        if (now)
            g->cmpa = v, g->dirty = 1;
        else
            g->w_cmpa = v, g->p_cmpa = 1;
    } else {
        if (now)
            g->cmpb = v, g->dirty = 1;
        else
            g->w_cmpb = v, g->p_cmpb = 1;
    }
}

static int pwm_access(tp_rone_model *m, int write, uint32_t addr, uint32_t *v)
{
    uint32_t off = addr - PWM;
    if (off < P_GEN0) {
        switch (off) {
        case P_CTL:
            if (write) {
                for (int g = 0; g < 3; g++)
                    if (*v & (1u << g))
                        m->gen[g].sync_req = 1;
                m->pwm_ctl = *v & 0x7u;
            } else {
                *v = (m->gen[0].sync_req ? 1u : 0) | (m->gen[1].sync_req ? 2u : 0) |
                     (m->gen[2].sync_req ? 4u : 0);
            }
            return 0;
        case P_SYNC:
            if (write) {
                for (int g = 0; g < 3; g++)
                    if (*v & (1u << g))
                        m->gen[g].t = 0;
            } else {
                *v = 0;
            }
            return 0;
        case P_ENABLE:
            if (write)
                m->pwm_enable = *v & 0x3Fu;
            else
                *v = m->pwm_enable;
            return 0;
        case P_INVERT:
            if (write)
                m->pwm_invert = *v & 0x3Fu;
            else
                *v = m->pwm_invert;
            return 0;
        default:
            return -1;
        }
    }
    {
        int gi = (int)((off - P_GEN0) / 0x40u);
        uint32_t goff = (off - P_GEN0) % 0x40u;
        tp_rmm_gen *g;
        if (gi > 2)
            return -1;
        g = &m->gen[gi];
        switch (goff) {
        case G_CTL:
            if (write) {
                if ((*v & CTL_ENABLE) && !(g->ctl & CTL_ENABLE))
                    g->t = 0;
                g->ctl = *v & 0x3Fu;
                g->dirty = 1;
            } else {
                *v = g->ctl;
            }
            return 0;
        case G_COUNT:
            if (write)
                mis(m, TP_RMM_READONLY, addr);
            else
                *v = gen_count(g);
            return 0;
        case G_LOAD:
        case G_CMPA:
        case G_CMPB:
            if (write)
                gen_write(m, gi, goff, *v, addr);
            else
                *v = goff == G_LOAD ? g->load : goff == G_CMPA ? g->cmpa : g->cmpb;
            return 0;
        case G_GENA:
        case G_GENB: {
            uint32_t *r = goff == G_GENA ? &g->gena : &g->genb;
            if (write) {
                *r = *v & 0xFFFu;
                g->dirty = 1;
            } else {
                *v = *r;
            }
            return 0;
        }
        default:
            return -1;
        }
    }
}

/* ---- the QEIs ---------------------------------------------------------------- */

static int gray(uint8_t a, uint8_t b)
{
    static const int g[4] = {0, 1, 3, 2}; /* (a, b): 00 10 11 01 -> 0 1 2 3 */
    return g[(a ? 1 : 0) | (b ? 2 : 0)];
}

static void qei_decoded(const tp_rmm_qei *q, uint8_t *a, uint8_t *b)
{
    uint8_t pa = (uint8_t)(q->a ^ ((q->ctl & QC_INVA) ? 1 : 0));
    uint8_t pb = (uint8_t)(q->b ^ ((q->ctl & QC_INVB) ? 1 : 0));
    if (q->ctl & QC_SWAP) {
        uint8_t t = pa;
        pa = pb;
        pb = t;
    }
    *a = pa;
    *b = pb;
}

static void qei_edge(tp_rmm_qei *q)
{
    uint8_t a, b;
    int step;
    qei_decoded(q, &a, &b);
    if (!(q->ctl & QC_ENABLE) || (q->ctl & QC_SIGMODE)) {
        q->da = a;
        q->db = b;
        return;
    }
    if (a != q->da && b != q->db) {
        q->stat |= QS_ERROR;
        q->errors++;
    } else if (a != q->da || b != q->db) {
        step = (gray(a, b) - gray(q->da, q->db)) & 3;
        if ((q->ctl & QC_CAPMODE) || a != q->da) {
            if (step == 1) {
                q->pos = q->pos >= q->maxpos ? 0 : q->pos + 1;
                q->stat &= ~QS_DIR;
            } else {
                q->pos = q->pos == 0 ? q->maxpos : q->pos - 1;
                q->stat |= QS_DIR;
            }
            q->edges++;
        }
    }
    q->da = a;
    q->db = b;
}

void tp_rmm_qei_pins(tp_rone_model *m, int unit, int a, int b)
{
    tp_rmm_qei *q = &m->qei[unit];
    q->a = (uint8_t)(a != 0);
    q->b = (uint8_t)(b != 0);
    qei_edge(q);
}

void tp_rmm_qei_move(tp_rone_model *m, int unit, int steps)
{
    tp_rmm_qei *q = &m->qei[unit];
    static const uint8_t pa[4] = {0, 1, 1, 0}, pb[4] = {0, 0, 1, 1};
    int k = gray(q->a, q->b), dir = steps > 0 ? 1 : 3;
    for (int n = steps > 0 ? steps : -steps; n > 0; n--) {
        k = (k + dir) & 3;
        tp_rmm_qei_pins(m, unit, pa[k], pb[k]);
    }
}

static int qei_access(tp_rone_model *m, int unit, int write, uint32_t off, uint32_t *v, uint32_t addr)
{
    tp_rmm_qei *q = &m->qei[unit];
    switch (off) {
    case Q_CTL:
        if (write) {
            if (*v & (QC_SIGMODE | QC_RESMODE))
                mis(m, TP_RMM_QEI_MODE, addr);
            q->ctl = *v & 0x3FFFu;
            qei_decoded(q, &q->da, &q->db); /* a new view of the pins is not an edge */
        } else {
            *v = q->ctl;
        }
        return 0;
    case Q_POS:
        if (write)
            q->pos = *v;
        else
            *v = q->pos;
        return 0;
    case Q_MAXPOS:
        if (write)
            q->maxpos = *v;
        else
            *v = q->maxpos;
        return 0;
    case Q_LOAD:
        if (write)
            q->load = *v;
        else
            *v = q->load;
        return 0;
    case Q_INTEN:
        if (write) {
            if (*v & 0xFu)
                mis(m, TP_RMM_QEI_IRQ, addr);
            q->inten = *v & 0xFu;
        } else {
            *v = q->inten;
        }
        return 0;
    case Q_ISC:
        if (!write)
            *v = 0;
        return 0;
    case Q_STAT:
    case Q_TIME:
    case Q_COUNT:
    case Q_SPEED:
    case Q_RIS:
        if (write)
            mis(m, TP_RMM_READONLY, addr);
        else
            *v = off == Q_STAT ? q->stat : 0;
        return 0;
    default:
        return -1;
    }
}

/* ---- system control and GPIO --------------------------------------------------- */

static uint32_t *gpio_reg(tp_rmm_gpio *p, uint32_t off)
{
    switch (off) {
    case 0x3FCu: return &p->data;
    case 0x400u: return &p->dir;
    case 0x420u: return &p->afsel;
    case 0x500u: return &p->dr2r;
    case 0x504u: return &p->dr4r;
    case 0x508u: return &p->dr8r;
    case 0x50Cu: return &p->odr;
    case 0x510u: return &p->pur;
    case 0x514u: return &p->pdr;
    case 0x518u: return &p->slr;
    case 0x51Cu: return &p->den;
    default: return NULL;
    }
}

/* The gate an address needs: (register 0 = RCGC0, 1 = RCGC2, bit), or -1
 * for system control; -2: nothing modelled there. */
static int gate_of(uint32_t addr, int *bit)
{
    if (addr >= SYSCTL && addr < SYSCTL + 0x1000u)
        return -1;
    if (addr >= 0x40004000u && addr < 0x40008000u) {
        *bit = (int)((addr - 0x40004000u) >> 12);
        return 1;
    }
    if (addr >= 0x40024000u && addr < 0x40027000u) {
        *bit = 4 + (int)((addr - 0x40024000u) >> 12);
        return 1;
    }
    if (addr >= PWM && addr < PWM_END) {
        *bit = GATE_PWM;
        return 0;
    }
    if (addr >= QEI0 && addr < QEI0 + 0x1000u) {
        *bit = GATE_QEI0;
        return 0;
    }
    if (addr >= QEI1 && addr < QEI1 + 0x1000u) {
        *bit = GATE_QEI1;
        return 0;
    }
    return -2;
}

static void gates_opened(tp_rone_model *m, int reg, uint32_t before, uint32_t after)
{
    for (int b = 0; b < 32; b++)
        if ((after & ~before) & (1u << b))
            m->gate_at[reg][b] = m->accesses;
}

static int sysctl_access(tp_rone_model *m, int write, uint32_t off, uint32_t *v)
{
    uint32_t *r;
    switch (off) {
    case R_RCC: r = &m->rcc; break;
    case R_RCGC0: r = &m->rcgc0; break;
    case R_RCGC1: r = &m->rcgc1; break;
    case R_RCGC2: r = &m->rcgc2; break;
    default: return -1;
    }
    if (!write) {
        *v = *r;
        return 0;
    }
    if (off == R_RCGC0)
        gates_opened(m, 0, *r, *v);
    else if (off == R_RCGC2)
        gates_opened(m, 1, *r, *v);
    *r = *v;
    return 0;
}

static uint32_t access(int write, uint32_t addr, uint32_t v)
{
    tp_rone_model *m = attached;
    int bit = 0, gate, bad;

    if (m->on_access && !m->in_hook) {
        m->in_hook = 1;
        m->on_access(m->access_ctx, write, addr);
        m->in_hook = 0;
    }
    m->accesses++;
    if (write)
        m->writes++;
    else
        m->reads++;
    gate = gate_of(addr, &bit);
    if (gate >= 0) {
        uint32_t on = gate == 0 ? m->rcgc0 : m->rcgc2;
        if (!(on & (1u << bit)) || m->accesses <= m->gate_at[gate][bit] + 1)
            mis(m, TP_RMM_CLOCK, addr);
    }
    if (gate == -1)
        bad = sysctl_access(m, write, addr - SYSCTL, &v);
    else if (gate == 1) {
        int port = bit;
        uint32_t base = port < 4 ? 0x40004000u + 0x1000u * (uint32_t)port : 0x40024000u + 0x1000u * (uint32_t)(port - 4);
        uint32_t *r = gpio_reg(&m->gpio[port], addr - base);
        bad = r == NULL;
        if (r != NULL) {
            if (write)
                *r = v & 0xFFu;
            else
                v = *r;
        }
    } else if (gate == 0 && bit == GATE_PWM)
        bad = pwm_access(m, write, addr, &v);
    else if (gate == 0)
        bad = qei_access(m, bit == GATE_QEI0 ? 0 : 1, write, addr & 0xFFFu, &v, addr);
    else
        bad = -1;
    if (bad) {
        mis(m, TP_RMM_OFFSET, addr);
        return 0;
    }
    return write ? 0 : v;
}

uint32_t tp_rmm_rd(uint32_t addr)
{
    return access(0, addr, 0);
}

void tp_rmm_wr(uint32_t addr, uint32_t v)
{
    (void)access(1, addr, v);
}

uint32_t tp_rmm_peek(const tp_rone_model *cm, uint32_t addr)
{
    tp_rone_model *m = (tp_rone_model *)cm;
    int bit = 0, gate = gate_of(addr, &bit);
    uint32_t v = 0;
    if (gate == -1) {
        (void)sysctl_access(m, 0, addr - SYSCTL, &v);
    } else if (gate == 1) {
        uint32_t base = bit < 4 ? 0x40004000u + 0x1000u * (uint32_t)bit : 0x40024000u + 0x1000u * (uint32_t)(bit - 4);
        uint32_t *r = gpio_reg(&m->gpio[bit], addr - base);
        v = r ? *r : 0;
    } else if (gate == 0 && bit == GATE_PWM) {
        (void)pwm_access(m, 0, addr, &v);
    } else if (gate == 0) {
        (void)qei_access(m, bit == GATE_QEI0 ? 0 : 1, 0, addr & 0xFFFu, &v, addr);
    }
    return v;
}
