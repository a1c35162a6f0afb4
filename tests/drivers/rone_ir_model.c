/* rone_ir_model.c - several r-ones' IR hardware through a geometric
 * medium (rone_ir_model.h).  Written from the LM3S8962 data sheet and
 * the r-one's facts, independently of the driver. */
#include "rone_ir_model.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

#include "rone_ir_hw.h"
#include "rone_irgeom.h"

void (*rim_preempt)(struct tp_rone_ir *ir, int where);

static rim_world *rim_w;
static unsigned rim_i;

/* the blocks (LM3S8962 memory map) */
#define M_SYSCTL 0x400FE000u
#define M_GPIOB 0x40005000u
#define M_GPIOD 0x40007000u
#define M_GPIOE 0x40024000u
#define M_PWM 0x40028000u
#define M_TIMER1 0x40031000u
/* the clock gates of those blocks */
#define G_PWM (1u << 20)     /* RCGC0 */
#define G_TIMER1 (1u << 17)  /* RCGC1 */
#define G_GPIOB (1u << 1)    /* RCGC2 */
#define G_GPIOD (1u << 3)
#define G_GPIOE (1u << 4)
/* what the IR driver may change of each shared register */
#define OWN_PB 0x18u /* PB3, PB4 */
#define OWN_PD 0xFFu
#define OWN_PE 0x01u /* PE0 */
#define OWN_PWM_OUT 0x10u
#define T_A_CTL 0x7Fu  /* TAEN .. TAPWML */
#define T_A_IMR 0x0Fu  /* TATOIM .. RTCIM (the A half) */

static const char *const rim_names[RIM_MIS_COUNT] = {
    "gated block", "address", "pin mode", "shift while lit", "pwm config", "timer A busy",
    "timer B", "foreign bits", "irq not cleared"};

static rim_robot *rim_cur(void)
{
    return &rim_w->robot[rim_i];
}

static void rim_flag(rim_regs *m, int kind, uint32_t addr)
{
    m->misuse[kind]++;
    if (rim_w == 0 || !rim_w->quiet)
        fprintf(stderr, "rone_ir model: robot %u: %s at 0x%08x\n", rim_i, rim_names[kind], (unsigned)addr);
}

void rim_regs_reset(rim_regs *m)
{
    memset(m, 0, sizeof *m);
    m->rcc = 0x078E3AD1u; /* the data sheet's reset value: no PWM divider */
    m->sr = 0x5A;
    m->latch = 0x5A;
}

void rim_world_init(rim_world *w, rim_robot *robots, unsigned n)
{
    unsigned i;
    memset(w, 0, sizeof *w);
    w->robot = robots;
    w->n = n;
    w->rx_half = 33.75;
    w->tx_half = 33.75;
    w->echo_half = 22.5;
    for (i = 0; i < n; i++) {
        memset(&robots[i], 0, sizeof robots[i]);
        rim_regs_reset(&robots[i].regs);
        robots[i].self_echo = 1;
    }
    rim_w = w;
}

void rim_select(rim_world *w, unsigned i)
{
    rim_w = w;
    rim_i = i;
}

unsigned rim_misuse_total(const rim_regs *m)
{
    unsigned t = 0, k;
    for (k = 0; k < RIM_MIS_COUNT; k++)
        t += m->misuse[k];
    return t;
}

/* ---- the emitters ------------------------------------------------------------- */
uint8_t rim_lit(const rim_regs *m, uint32_t *lit_clocks, uint32_t *period)
{
    uint32_t per = 2u * m->g2_load, high = 0, pin_high;
    const rim_gpio *e = &m->gpio[2];
    *lit_clocks = 0;
    *period = per;
    if (per == 0 || !(e->afsel & e->den & 1u)) /* PE0 is not the PWM's: never low */
        return (uint8_t)~m->latch;
    if ((m->rcgc0 & G_PWM) && (m->g2_ctl & 1u) && (m->pwm_enable & OWN_PWM_OUT) && (m->g2_ctl & 2u) &&
        m->g2_gena == 0xB0u && m->g2_cmpa < m->g2_load)
        high = 2u * (m->g2_load - m->g2_cmpa);
    pin_high = (m->pwm_invert & OWN_PWM_OUT) ? per - high : high;
    *lit_clocks = per - pin_high; /* the output enable is active low */
    return (uint8_t)~m->latch;
}

double rim_reach_mm(double duty)
{
    return tp_irgeom_reach_mm(duty);
}

#define RIM_DEG (180.0 / 3.14159265358979323846)

uint8_t rim_seen(const rim_world *w, unsigned i)
{
    const rim_robot *b = &w->robot[i];
    uint8_t seen = 0;
    unsigned j;
    for (j = 0; j < w->n; j++) {
        const rim_robot *a = &w->robot[j];
        uint32_t lit, per;
        uint8_t mask = rim_lit(&a->regs, &lit, &per);
        if (lit == 0 || mask == 0)
            continue;
        if (j == i) {
            unsigned k;
            if (!b->self_echo)
                continue;
            for (k = 0; k < 8; k++) /* each lit emitter on the receivers beside it */
                if ((mask >> k) & 1u)
                    seen |= tp_irgeom_cone(TP_IRGEOM_TX_AXIS0 + 45.0 * k, TP_IRGEOM_RX_AXIS0, w->echo_half);
            continue;
        }
        {
            double dx = a->x - b->x, dy = a->y - b->y, d = sqrt(dx * dx + dy * dy);
            double from_b = atan2(dy, dx) * RIM_DEG - b->heading * RIM_DEG; /* A in B's frame */
            double from_a = atan2(-dy, -dx) * RIM_DEG - a->heading * RIM_DEG; /* B in A's frame */
            if (d > rim_reach_mm((double)lit / per))
                continue;
            if (!(mask & tp_irgeom_cone(from_a, TP_IRGEOM_TX_AXIS0, w->tx_half)))
                continue; /* no lit emitter faces B */
            seen |= tp_irgeom_cone(from_b, TP_IRGEOM_RX_AXIS0, w->rx_half);
        }
    }
    return seen;
}

/* ---- the registers -------------------------------------------------------------- */
uint32_t rim_tick_clocks(const rim_regs *m)
{
    if (!(m->rcgc1 & G_TIMER1) || m->t_cfg != 4u || (m->t_tamr & 3u) != 2u || !(m->t_ctl & 1u))
        return 0;
    return (m->t_tailr & 0xFFFFu) + 1u;
}

static uint32_t *rim_gpio_reg(rim_gpio *g, uint32_t off)
{
    switch (off) {
    case 0x400u: return &g->dir;
    case 0x420u: return &g->afsel;
    case 0x51Cu: return &g->den;
    default: return 0;
    }
}

static int rim_pb_level(const rim_regs *m, uint32_t pin)
{
    const rim_gpio *g = &m->gpio[0];
    return (g->dir & g->den & ~g->afsel & g->data & pin) != 0;
}

/* after any change of port B: a rising edge of PB3 clocks the register */
static void rim_pb_changed(rim_regs *m, int clk_before, uint32_t addr)
{
    if (!clk_before && rim_pb_level(m, 0x08u)) {
        uint32_t lit, per;
        (void)rim_lit(m, &lit, &per);
        if (lit != 0)
            rim_flag(m, RIM_MIS_SHIFT_LIT, addr);
        m->latch = m->sr; /* tied clocks: storage takes the stage before the shift */
        m->sr = (uint8_t)((m->sr << 1) | (rim_pb_level(m, 0x10u) ? 1u : 0u));
        m->clocks++;
    }
}

static int rim_gated(rim_regs *m, uint32_t addr)
{
    uint32_t base = addr & ~0xFFFu;
    int on = base == M_GPIOB ? (m->rcgc2 & G_GPIOB) != 0
           : base == M_GPIOD ? (m->rcgc2 & G_GPIOD) != 0
           : base == M_GPIOE ? (m->rcgc2 & G_GPIOE) != 0
           : base == M_PWM ? (m->rcgc0 & G_PWM) != 0
           : base == M_TIMER1 ? (m->rcgc1 & G_TIMER1) != 0 : 1;
    if (!on)
        rim_flag(m, RIM_MIS_GATED, addr);
    return !on;
}

uint32_t rim_rd(uint32_t addr)
{
    rim_regs *m = &rim_cur()->regs;
    uint32_t base = addr & ~0xFFFu, off = addr & 0xFFFu;
    if (rim_gated(m, addr))
        return 0;
    if (base == M_SYSCTL) {
        switch (off) {
        case 0x060u: return m->rcc;
        case 0x100u: return m->rcgc0;
        case 0x104u: return m->rcgc1;
        case 0x108u: return m->rcgc2;
        }
    } else if (base == M_GPIOB || base == M_GPIOD || base == M_GPIOE) {
        rim_gpio *g = &m->gpio[base == M_GPIOB ? 0 : base == M_GPIOD ? 1 : 2];
        uint32_t *r;
        if (off < 0x400u) {
            uint32_t mask = (off >> 2) & 0xFFu, pins = 0;
            if (base == M_GPIOD) {
                if ((mask & ~(g->den & ~g->dir & ~g->afsel) & 0xFFu) != 0)
                    rim_flag(m, RIM_MIS_PIN, addr);
                pins = (uint32_t)(uint8_t)~rim_seen(rim_w, rim_i); /* active low */
            }
            return ((g->data & g->dir) | (pins & ~g->dir)) & mask;
        }
        if ((r = rim_gpio_reg(g, off)) != 0)
            return *r;
    } else if (base == M_PWM) {
        switch (off) {
        case 0x008u: return m->pwm_enable;
        case 0x00Cu: return m->pwm_invert;
        case 0x0C0u: return m->g2_ctl;
        case 0x0D0u: return m->g2_load;
        case 0x0D8u: return m->g2_cmpa;
        case 0x0E0u: return m->g2_gena;
        }
    } else if (base == M_TIMER1) {
        switch (off) {
        case 0x000u: return m->t_cfg;
        case 0x004u: return m->t_tamr;
        case 0x008u: return m->t_tbmr;
        case 0x00Cu: return m->t_ctl;
        case 0x018u: return m->t_imr;
        case 0x01Cu: return m->t_ris;
        case 0x020u: return m->t_ris & m->t_imr;
        case 0x028u: return m->t_tailr;
        case 0x02Cu: return m->t_tbilr;
        }
    }
    rim_flag(m, RIM_MIS_ADDRESS, addr);
    return 0;
}

/* a shared register written: only `own` bits may change */
static void rim_shared(rim_regs *m, uint32_t *reg, uint32_t v, uint32_t own, int kind, uint32_t addr)
{
    if ((*reg ^ v) & ~own)
        rim_flag(m, kind, addr);
    *reg = v;
}

void rim_wr(uint32_t addr, uint32_t v)
{
    rim_regs *m = &rim_cur()->regs;
    uint32_t base = addr & ~0xFFFu, off = addr & 0xFFFu;
    if (rim_gated(m, addr))
        return;
    if (base == M_SYSCTL) {
        switch (off) {
        case 0x100u: rim_shared(m, &m->rcgc0, v, G_PWM, RIM_MIS_FOREIGN, addr); return;
        case 0x104u: rim_shared(m, &m->rcgc1, v, G_TIMER1, RIM_MIS_FOREIGN, addr); return;
        case 0x108u: rim_shared(m, &m->rcgc2, v, G_GPIOB | G_GPIOD | G_GPIOE, RIM_MIS_FOREIGN, addr); return;
        }
    } else if (base == M_GPIOB || base == M_GPIOD || base == M_GPIOE) {
        int port = base == M_GPIOB ? 0 : base == M_GPIOD ? 1 : 2;
        uint32_t own = port == 0 ? OWN_PB : port == 1 ? OWN_PD : OWN_PE;
        rim_gpio *g = &m->gpio[port];
        int clk = rim_pb_level(m, 0x08u);
        uint32_t *r;
        if (off < 0x400u) {
            uint32_t mask = (off >> 2) & 0xFFu;
            if (mask & ~own)
                rim_flag(m, RIM_MIS_FOREIGN, addr);
            /* a clock edge written to a PB3 that is no output reaches nothing */
            if (port == 0 && (mask & 0x08u) && (v & 0x08u) && !(g->data & 0x08u) &&
                !(g->dir & g->den & ~g->afsel & 0x08u))
                rim_flag(m, RIM_MIS_PIN, addr);
            g->data = (g->data & ~mask) | (v & mask);
        } else if ((r = rim_gpio_reg(g, off)) != 0) {
            rim_shared(m, r, v, own, RIM_MIS_FOREIGN, addr);
        } else {
            rim_flag(m, RIM_MIS_ADDRESS, addr);
            return;
        }
        if (port == 0)
            rim_pb_changed(m, clk, addr);
        return;
    } else if (base == M_PWM) {
        switch (off) {
        case 0x008u: rim_shared(m, &m->pwm_enable, v, OWN_PWM_OUT, RIM_MIS_FOREIGN, addr); return;
        case 0x00Cu: rim_shared(m, &m->pwm_invert, v, OWN_PWM_OUT, RIM_MIS_FOREIGN, addr); return;
        case 0x0C0u:
            m->g2_ctl = v & 0x3Fu;
            if ((v & 1u) && (!(v & 2u) || m->g2_gena != 0xB0u || m->g2_load == 0))
                rim_flag(m, RIM_MIS_PWM, addr);
            return;
        case 0x0D0u:
        case 0x0E0u:
            if (m->g2_ctl & 1u)
                rim_flag(m, RIM_MIS_PWM, addr); /* period and actions set while it runs */
            if (off == 0x0D0u)
                m->g2_load = v & 0xFFFFu;
            else
                m->g2_gena = v & 0xFFFu;
            return;
        case 0x0D8u: m->g2_cmpa = v & 0xFFFFu; return;
        }
        if (off >= 0x040u && off < 0x0C0u) {
            rim_flag(m, RIM_MIS_FOREIGN, addr); /* the motors' generators */
            return;
        }
    } else if (base == M_TIMER1) {
        int a_on = (m->t_ctl & 1u) != 0, b_on = (m->t_ctl & 0x100u) != 0;
        switch (off) {
        case 0x000u:
            if (b_on) /* even the same value: the data sheet wants both halves off */
                rim_flag(m, RIM_MIS_TIMER_B, addr);
            if (a_on)
                rim_flag(m, RIM_MIS_TIMER, addr);
            m->t_cfg = v & 7u;
            return;
        case 0x004u:
            if (a_on)
                rim_flag(m, RIM_MIS_TIMER, addr);
            m->t_tamr = v & 0xFFu;
            return;
        case 0x008u: rim_flag(m, RIM_MIS_TIMER_B, addr); m->t_tbmr = v; return;
        case 0x00Cu: rim_shared(m, &m->t_ctl, v, T_A_CTL, RIM_MIS_TIMER_B, addr); return;
        case 0x018u: rim_shared(m, &m->t_imr, v, T_A_IMR, RIM_MIS_TIMER_B, addr); return;
        case 0x024u:
            if (v & ~T_A_IMR)
                rim_flag(m, RIM_MIS_TIMER_B, addr); /* B's interrupts are not ours */
            m->t_ris &= ~v;
            return;
        case 0x028u:
            if (a_on)
                rim_flag(m, RIM_MIS_TIMER, addr);
            m->t_tailr = v & 0xFFFFu;
            return;
        case 0x02Cu: rim_flag(m, RIM_MIS_TIMER_B, addr); m->t_tbilr = v; return;
        }
    }
    rim_flag(m, RIM_MIS_ADDRESS, addr);
}

/* ---- time ------------------------------------------------------------------- */
static void rim_arm(rim_world *w, unsigned i, int64_t from)
{
    rim_robot *r = &w->robot[i];
    uint32_t per = rim_tick_clocks(&r->regs);
    r->next = per != 0 ? from + (int64_t)per * RIM_SUB + r->drift : 0;
}

int rim_start(rim_world *w, unsigned i, int64_t t, struct tp_rone_ir_hw *drv,
              const struct tp_rone_ir_cfg *cfg, uint32_t sysclk_hz)
{
    int rc;
    if (t > w->now)
        w->now = t;
    rim_select(w, i);
    w->robot[i].drv = drv;
    rc = tp_rone_ir_hw_init(drv, cfg, sysclk_hz);
    rim_arm(w, i, w->now);
    return rc;
}

static void rim_tick(rim_world *w, unsigned i)
{
    rim_robot *r = &w->robot[i];
    r->regs.t_ris |= 1u; /* the time-out */
    if (r->regs.t_imr & 1u) {
        rim_select(w, i);
        tp_rone_ir_hw_isr(r->drv);
        if (r->regs.t_ris & 1u) {
            rim_flag(&r->regs, RIM_MIS_IRQ, 0x40031024u);
            r->regs.t_ris &= ~1u;
        }
    }
    r->ticks++;
    rim_arm(w, i, r->next);
    if (w->after_tick != 0)
        w->after_tick(w->ctx, w, i);
}

void rim_run_until(rim_world *w, int64_t t)
{
    for (;;) {
        unsigned i, best = w->n;
        for (i = 0; i < w->n; i++)
            if (w->robot[i].next != 0 && w->robot[i].next <= t &&
                (best == w->n || w->robot[i].next < w->robot[best].next))
                best = i;
        if (best == w->n)
            break;
        w->now = w->robot[best].next;
        rim_tick(w, best);
    }
    if (t > w->now)
        w->now = t;
}
