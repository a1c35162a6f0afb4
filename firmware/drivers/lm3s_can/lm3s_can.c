/* lm3s_can.c - the LM3S8962 CAN controller as a log sink (see lm3s_can.h). */
#include "lm3s_can.h"

#include <string.h>

/* ---- register access ------------------------------------------------------
 * A build (the host test) may supply all four macros; otherwise these are
 * the Cortex-M3 ones.  The dummy read and the pauses follow TI's
 * peripheral library for the CAN block of this class of Stellaris part,
 * whose register reads need a first access to settle. */
#ifndef TP_LM3S_CAN_RD
static inline uint32_t lm3s_can_rd(uintptr_t base, uint32_t off)
{
    volatile uint32_t *r = (volatile uint32_t *)(base + off);
    volatile unsigned pause;
    (void)*r;
    for (pause = 0; pause < 5u; pause++) {
    }
    return *r;
}
#define TP_LM3S_CAN_RD(base, off) lm3s_can_rd((base), (off))
#endif

#ifndef TP_LM3S_CAN_WR
static inline void lm3s_can_wr(uintptr_t base, uint32_t off, uint32_t v)
{
    volatile unsigned pause;
    *(volatile uint32_t *)(base + off) = v;
    for (pause = 0; pause < 5u; pause++) {
    }
}
#define TP_LM3S_CAN_WR(base, off, v) lm3s_can_wr((base), (off), (v))
#endif

#ifndef TP_LM3S_CAN_LOCK
#if defined(__arm__)
static inline uint32_t lm3s_can_lock(void)
{
    uint32_t primask;
    __asm__ volatile("mrs %0, primask\n\tcpsid i" : "=r"(primask) : : "memory");
    return primask;
}
static inline void lm3s_can_unlock(uint32_t primask)
{
    __asm__ volatile("msr primask, %0" : : "r"(primask) : "memory");
}
#define TP_LM3S_CAN_LOCK() lm3s_can_lock()
#define TP_LM3S_CAN_UNLOCK(s) lm3s_can_unlock(s)
#else
/* one context only (a host build without an interrupt) */
#define TP_LM3S_CAN_LOCK() 0u
#define TP_LM3S_CAN_UNLOCK(s) ((void)(s))
#endif
#endif

#define RD(c, off) TP_LM3S_CAN_RD((c)->base, (off))
#define WR(c, off, v) TP_LM3S_CAN_WR((c)->base, (off), (uint32_t)(v))

#if (TP_LM3S_CAN_RING & (TP_LM3S_CAN_RING - 1u)) != 0 || TP_LM3S_CAN_RING < TP_CAN_MAX_FRAMES
#error "TP_LM3S_CAN_RING must be a power of two of at least TP_CAN_MAX_FRAMES"
#endif
#if TP_LM3S_CAN_TX_OBJS < 1 || TP_LM3S_CAN_TX_OBJS > 16
#error "TP_LM3S_CAN_TX_OBJS must be 1..16 (objects covered by CANTXRQ1)"
#endif

#define TX_MASK ((uint32_t)((1ul << TP_LM3S_CAN_TX_OBJS) - 1u))
#define CAN_ID_MAX 0x1FFFFFFFu

/* ---- bit timing ------------------------------------------------------------ */

int tp_lm3s_can_timing(uint32_t clk_hz, uint32_t bitrate, uint32_t *canbit, uint32_t *brpe)
{
    uint32_t n, best_err = 0xFFFFFFFFu, best_brp = 0, best_t1 = 0, best_t2 = 0, sjw;

    if (bitrate == 0 || bitrate > 1000000u || clk_hz == 0)
        return -1;
    /* n time quanta per bit, larger first (ties keep the finer one) */
    for (n = 25; n >= 8; n--) {
        uint32_t brp, t1, t2, at, err;
        if (clk_hz % (bitrate * n) != 0) /* bitrate * n <= 25e6: no overflow */
            continue;
        brp = clk_hz / (bitrate * n);
        if (brp < 1 || brp > 1024)
            continue;
        at = (7u * n + 4u) / 8u; /* quanta up to the sample point: 87.5 % */
        t2 = n - at;
        if (t2 < 2)
            t2 = 2;
        if (t2 > 8)
            t2 = 8;
        t1 = n - 1u - t2;
        if (t1 > 16) {
            t1 = 16;
            t2 = n - 1u - t1;
        }
        if (t2 > 8 || t1 < 2)
            continue;
        at = (1u + t1) * 1000u / n; /* sample point in 1/1000 of the bit */
        err = at > 875u ? at - 875u : 875u - at;
        if (err < best_err) {
            best_err = err;
            best_brp = brp;
            best_t1 = t1;
            best_t2 = t2;
        }
    }
    if (best_brp == 0)
        return -1;
    sjw = best_t2 < 4 ? best_t2 : 4;
    *canbit = ((best_t2 - 1u) << 12) | ((best_t1 - 1u) << 8) | ((sjw - 1u) << 6) |
              ((best_brp - 1u) & 0x3Fu);
    *brpe = ((best_brp - 1u) >> 6) & 0x0Fu;
    return 0;
}

/* ---- the interfaces -------------------------------------------------------- */

/* Wait (bounded) until interface `ifs` (TP_LM3S_CAN_IF1/IF2) is idle. */
static int lm3s_can_idle(tp_lm3s_can *c, uint32_t ifs)
{
    unsigned n;
    for (n = 0; n < TP_LM3S_CAN_BUSY_SPINS; n++)
        if ((RD(c, ifs + TP_LM3S_CAN_IF_CRQ) & TP_LM3S_CAN_CRQ_BUSY) == 0)
            return 0;
    c->stats.if_timeouts++;
    return -1;
}

static uint32_t lm3s_can_le16(const uint8_t *d)
{
    return (uint32_t)d[0] | ((uint32_t)d[1] << 8);
}

/* One frame into transmit object `obj` with TXRQST set (IF1). */
static int lm3s_can_load(tp_lm3s_can *c, unsigned obj, const tp_can_frame *f)
{
    const uint32_t i = TP_LM3S_CAN_IF1;
    if (lm3s_can_idle(c, i) != 0)
        return -1;
    WR(c, i + TP_LM3S_CAN_IF_CMSK,
       TP_LM3S_CAN_CMSK_WRNRD | TP_LM3S_CAN_CMSK_ARB | TP_LM3S_CAN_CMSK_CONTROL |
           TP_LM3S_CAN_CMSK_DATAA | TP_LM3S_CAN_CMSK_DATAB);
    WR(c, i + TP_LM3S_CAN_IF_ARB1, f->id & 0xFFFFu);
    WR(c, i + TP_LM3S_CAN_IF_ARB2,
       TP_LM3S_CAN_ARB2_MSGVAL | TP_LM3S_CAN_ARB2_XTD | TP_LM3S_CAN_ARB2_DIR |
           ((f->id >> 16) & 0x1FFFu));
    WR(c, i + TP_LM3S_CAN_IF_MCTL,
       TP_LM3S_CAN_MCTL_TXRQST | TP_LM3S_CAN_MCTL_TXIE | TP_LM3S_CAN_MCTL_EOB |
           (f->dlc & TP_LM3S_CAN_MCTL_DLC_M));
    WR(c, i + TP_LM3S_CAN_IF_DA1, lm3s_can_le16(&f->data[0]));
    WR(c, i + TP_LM3S_CAN_IF_DA2, lm3s_can_le16(&f->data[2]));
    WR(c, i + TP_LM3S_CAN_IF_DB1, lm3s_can_le16(&f->data[4]));
    WR(c, i + TP_LM3S_CAN_IF_DB2, lm3s_can_le16(&f->data[6]));
    WR(c, i + TP_LM3S_CAN_IF_CRQ, obj);
    return 0;
}

/* Move queued frames into transmit objects, one frame per locked step.
 * A frame goes into object next_obj only above every pending object; once
 * none is pending the window starts again at object 1. */
static void lm3s_can_pump(tp_lm3s_can *c)
{
    unsigned k;
    for (k = 0; k < TP_LM3S_CAN_TX_OBJS; k++) {
        const uint32_t s = TP_LM3S_CAN_LOCK();
        if (c->head == c->tail) {
            TP_LM3S_CAN_UNLOCK(s);
            return;
        }
        if (c->next_obj > 1) {
            if ((RD(c, TP_LM3S_CAN_TXRQ1) & TX_MASK) == 0)
                c->next_obj = 1;
            else if (c->next_obj > TP_LM3S_CAN_TX_OBJS) {
                TP_LM3S_CAN_UNLOCK(s);
                return; /* the window is used up: the last completion refills */
            }
        }
        if (lm3s_can_load(c, c->next_obj, &c->ring[c->tail & (TP_LM3S_CAN_RING - 1u)]) != 0) {
            TP_LM3S_CAN_UNLOCK(s);
            return; /* stays queued; the next send or interrupt retries */
        }
        c->tail++;
        c->next_obj++;
        c->stats.loaded++;
        TP_LM3S_CAN_UNLOCK(s);
    }
}

/* ---- status ---------------------------------------------------------------- */

static void lm3s_can_status(tp_lm3s_can *c, uint32_t sts)
{
    if (sts & TP_LM3S_CAN_STS_BOFF) {
        uint32_t ctl;
        if (!(c->state & TP_LM3S_CAN_S_BOFF)) {
            c->state |= TP_LM3S_CAN_S_BOFF;
            c->stats.bus_off++;
        }
        /* the controller set INIT when it went bus-off; clearing it starts
         * the recovery (BOFF stays set until it is over) */
        ctl = RD(c, TP_LM3S_CAN_CTL);
        if (ctl & TP_LM3S_CAN_CTL_INIT) {
            WR(c, TP_LM3S_CAN_CTL, ctl & ~(uint32_t)(TP_LM3S_CAN_CTL_INIT | TP_LM3S_CAN_CTL_CCE));
            c->stats.recoveries++;
        }
    } else
        c->state &= (uint8_t)~TP_LM3S_CAN_S_BOFF;
    if (sts & TP_LM3S_CAN_STS_EPASS) {
        if (!(c->state & TP_LM3S_CAN_S_EPASS)) {
            c->state |= TP_LM3S_CAN_S_EPASS;
            c->stats.error_passive++;
        }
    } else
        c->state &= (uint8_t)~TP_LM3S_CAN_S_EPASS;
}

/* ---- init ------------------------------------------------------------------ */

int tp_lm3s_can_init(tp_lm3s_can *c, uintptr_t base, uint32_t sysclk_hz, uint32_t bitrate)
{
    uint32_t bit, brpe;
    unsigned obj;

    if (tp_lm3s_can_timing(sysclk_hz, bitrate, &bit, &brpe) != 0)
        return -1;
    memset(c, 0, sizeof *c);
    c->base = base;
    c->next_obj = 1;
    c->canbit = bit;
    c->canbrpe = brpe;

    WR(c, TP_LM3S_CAN_CTL, TP_LM3S_CAN_CTL_INIT);
    /* every object invalid, its control bits (INTPND, NEWDAT, TXRQST) clear */
    for (obj = 1; obj <= 32; obj++) {
        if (lm3s_can_idle(c, TP_LM3S_CAN_IF1) != 0)
            return -2;
        WR(c, TP_LM3S_CAN_IF1 + TP_LM3S_CAN_IF_CMSK,
           TP_LM3S_CAN_CMSK_WRNRD | TP_LM3S_CAN_CMSK_ARB | TP_LM3S_CAN_CMSK_CONTROL);
        WR(c, TP_LM3S_CAN_IF1 + TP_LM3S_CAN_IF_ARB1, 0);
        WR(c, TP_LM3S_CAN_IF1 + TP_LM3S_CAN_IF_ARB2, 0);
        WR(c, TP_LM3S_CAN_IF1 + TP_LM3S_CAN_IF_MCTL, 0);
        WR(c, TP_LM3S_CAN_IF1 + TP_LM3S_CAN_IF_CRQ, obj);
    }
    if (lm3s_can_idle(c, TP_LM3S_CAN_IF1) != 0)
        return -2;
    /* CANBIT and CANBRPE are writable only with INIT and CCE set */
    WR(c, TP_LM3S_CAN_CTL, TP_LM3S_CAN_CTL_INIT | TP_LM3S_CAN_CTL_CCE);
    WR(c, TP_LM3S_CAN_BIT, bit);
    WR(c, TP_LM3S_CAN_BRPE, brpe);
    (void)RD(c, TP_LM3S_CAN_STS);                  /* acknowledges a pending status interrupt */
    WR(c, TP_LM3S_CAN_STS, TP_LM3S_CAN_STS_LEC_M); /* TXOK, RXOK 0; LEC "no event" */
    /* leave init mode: object interrupts and error (bus-off, warning)
     * interrupts; no status interrupt per frame */
    WR(c, TP_LM3S_CAN_CTL, TP_LM3S_CAN_CTL_IE | TP_LM3S_CAN_CTL_EIE);
    return 0;
}

/* ---- the port -------------------------------------------------------------- */

unsigned tp_lm3s_can_room(void *ctx)
{
    tp_lm3s_can *c = (tp_lm3s_can *)ctx;
    const uint32_t s = TP_LM3S_CAN_LOCK();
    const unsigned used = (unsigned)(c->head - c->tail);
    TP_LM3S_CAN_UNLOCK(s);
    return TP_LM3S_CAN_RING - used;
}

void tp_lm3s_can_send(void *ctx, const tp_can_frame *f)
{
    tp_lm3s_can *c = (tp_lm3s_can *)ctx;
    uint32_t s;
    if (f->dlc > 8 || f->id > CAN_ID_MAX) {
        c->stats.rejected++;
        return;
    }
    s = TP_LM3S_CAN_LOCK();
    if (c->head - c->tail >= TP_LM3S_CAN_RING) {
        c->stats.dropped++;
        TP_LM3S_CAN_UNLOCK(s);
        return;
    }
    c->ring[c->head & (TP_LM3S_CAN_RING - 1u)] = *f;
    c->head++;
    c->stats.queued++;
    TP_LM3S_CAN_UNLOCK(s);
    lm3s_can_pump(c);
}

unsigned tp_lm3s_can_queued(const tp_lm3s_can *c)
{
    return (unsigned)(c->head - c->tail);
}

/* ---- receiving ------------------------------------------------------------- */

static int lm3s_can_rx_object(tp_lm3s_can *c, unsigned obj, tp_robot_id robot)
{
    const uint32_t i = TP_LM3S_CAN_IF2;
    const uint32_t cmd_bit = 1u << (TP_CAN_TYPE_SHIFT + TP_CAN_TYPE_BITS - 1u); /* types 32..63 */
    if (lm3s_can_idle(c, i) != 0)
        return -1;
    WR(c, i + TP_LM3S_CAN_IF_CMSK,
       TP_LM3S_CAN_CMSK_WRNRD | TP_LM3S_CAN_CMSK_MASK | TP_LM3S_CAN_CMSK_ARB |
           TP_LM3S_CAN_CMSK_CONTROL);
    /* compare the robot (bits 15:0), bit 28, IDE and the direction */
    WR(c, i + TP_LM3S_CAN_IF_MSK1, 0xFFFFu);
    WR(c, i + TP_LM3S_CAN_IF_MSK2, TP_LM3S_CAN_MSK2_MXTD | TP_LM3S_CAN_MSK2_MDIR | (cmd_bit >> 16));
    WR(c, i + TP_LM3S_CAN_IF_ARB1, robot);
    WR(c, i + TP_LM3S_CAN_IF_ARB2,
       TP_LM3S_CAN_ARB2_MSGVAL | TP_LM3S_CAN_ARB2_XTD | (cmd_bit >> 16));
    WR(c, i + TP_LM3S_CAN_IF_MCTL,
       TP_LM3S_CAN_MCTL_UMASK | TP_LM3S_CAN_MCTL_RXIE | TP_LM3S_CAN_MCTL_EOB | 8u);
    WR(c, i + TP_LM3S_CAN_IF_CRQ, obj);
    return 0;
}

int tp_lm3s_can_listen(tp_lm3s_can *c, tp_robot_id robot, tp_lm3s_can_rx_fn fn, void *ctx)
{
    uint32_t s;
    int rc;
    s = TP_LM3S_CAN_LOCK();
    c->robot = robot;
    c->on_rx = fn;
    c->rx_ctx = ctx;
    rc = lm3s_can_rx_object(c, TP_LM3S_CAN_RX_OBJ_OWN, robot);
    if (rc == 0)
        rc = lm3s_can_rx_object(c, TP_LM3S_CAN_RX_OBJ_ALL, 0xFFFFu);
    TP_LM3S_CAN_UNLOCK(s);
    return rc;
}

/* Read receive object `obj` (clearing NEWDAT and INTPND) into rec.
 * Returns the record length, 0 for nothing usable. */
static size_t lm3s_can_rx_read(tp_lm3s_can *c, unsigned obj, uint8_t *rec)
{
    const uint32_t i = TP_LM3S_CAN_IF2;
    uint32_t arb1, arb2, mctl, id, d[4];
    unsigned k, dlc;

    if (lm3s_can_idle(c, i) != 0)
        return 0;
    WR(c, i + TP_LM3S_CAN_IF_CMSK,
       TP_LM3S_CAN_CMSK_ARB | TP_LM3S_CAN_CMSK_CONTROL | TP_LM3S_CAN_CMSK_CLRINTPND |
           TP_LM3S_CAN_CMSK_NEWDAT | TP_LM3S_CAN_CMSK_DATAA | TP_LM3S_CAN_CMSK_DATAB);
    WR(c, i + TP_LM3S_CAN_IF_CRQ, obj);
    if (lm3s_can_idle(c, i) != 0)
        return 0;
    arb1 = RD(c, i + TP_LM3S_CAN_IF_ARB1);
    arb2 = RD(c, i + TP_LM3S_CAN_IF_ARB2);
    mctl = RD(c, i + TP_LM3S_CAN_IF_MCTL);
    d[0] = RD(c, i + TP_LM3S_CAN_IF_DA1);
    d[1] = RD(c, i + TP_LM3S_CAN_IF_DA2);
    d[2] = RD(c, i + TP_LM3S_CAN_IF_DB1);
    d[3] = RD(c, i + TP_LM3S_CAN_IF_DB2);
    if (mctl & TP_LM3S_CAN_MCTL_MSGLST) {
        /* a frame was overwritten before it was read: count it and write
         * the control bits back without MSGLST */
        c->stats.rx_lost++;
        WR(c, i + TP_LM3S_CAN_IF_CMSK, TP_LM3S_CAN_CMSK_WRNRD | TP_LM3S_CAN_CMSK_CONTROL);
        WR(c, i + TP_LM3S_CAN_IF_MCTL,
           TP_LM3S_CAN_MCTL_UMASK | TP_LM3S_CAN_MCTL_RXIE | TP_LM3S_CAN_MCTL_EOB | 8u);
        WR(c, i + TP_LM3S_CAN_IF_CRQ, obj);
    }
    if (!(mctl & TP_LM3S_CAN_MCTL_NEWDAT))
        return 0;
    id = ((arb2 & 0x1FFFu) << 16) | (arb1 & 0xFFFFu);
    dlc = mctl & TP_LM3S_CAN_MCTL_DLC_M;
    if (dlc > 8)
        dlc = 8;
    if (((id >> TP_CAN_KIND_SHIFT) & 0x3u) != TP_CAN_SINGLE ||
        ((id >> TP_CAN_INDEX_SHIFT) & 0x1Fu) != 0) {
        c->stats.rx_dropped++; /* commands are single frames */
        return 0;
    }
    rec[0] = (uint8_t)((id >> TP_CAN_TYPE_SHIFT) & 0x3Fu);
    rec[1] = (uint8_t)(id >> 8);
    rec[2] = (uint8_t)id;
    for (k = 0; k < dlc; k++)
        rec[TP_CAN_IN_ID + k] = (uint8_t)(d[k / 2] >> (8 * (k & 1u)));
    return TP_CAN_IN_ID + dlc;
}

/* ---- the interrupt --------------------------------------------------------- */

void tp_lm3s_can_isr(tp_lm3s_can *c)
{
    unsigned guard;
    uint32_t s = TP_LM3S_CAN_LOCK();
    /* reading CANSTS acknowledges the status interrupt; sampled on every
     * call, so error passive (which raises no interrupt) is seen too */
    lm3s_can_status(c, RD(c, TP_LM3S_CAN_STS));
    TP_LM3S_CAN_UNLOCK(s);

    /* each source once at most: a status interrupt and 32 objects */
    for (guard = 0; guard < 33; guard++) {
        uint8_t rec[TP_CAN_IN_ID + 8];
        size_t len = 0;
        uint32_t id;
        s = TP_LM3S_CAN_LOCK();
        id = RD(c, TP_LM3S_CAN_INT) & 0xFFFFu;
        if (id == 0) {
            TP_LM3S_CAN_UNLOCK(s);
            break;
        }
        if (id == TP_LM3S_CAN_INT_STATUS)
            lm3s_can_status(c, RD(c, TP_LM3S_CAN_STS));
        else if (id == TP_LM3S_CAN_RX_OBJ_OWN || id == TP_LM3S_CAN_RX_OBJ_ALL)
            len = lm3s_can_rx_read(c, id, rec);
        else if (id >= 1 && id <= 32) {
            /* a transmission done (or a stray object): clear its INTPND */
            if (lm3s_can_idle(c, TP_LM3S_CAN_IF2) == 0) {
                WR(c, TP_LM3S_CAN_IF2 + TP_LM3S_CAN_IF_CMSK, TP_LM3S_CAN_CMSK_CLRINTPND);
                WR(c, TP_LM3S_CAN_IF2 + TP_LM3S_CAN_IF_CRQ, id);
                if (id <= TP_LM3S_CAN_TX_OBJS)
                    c->stats.tx_done++;
            }
        }
        TP_LM3S_CAN_UNLOCK(s);
        if (len != 0) {
            c->stats.rx_records++;
            if (c->on_rx != NULL)
                c->on_rx(c->rx_ctx, rec, len);
        }
    }
    lm3s_can_pump(c);
}
