/* ir.c - the r-one's IR on the lm3s8962 board (ir.h): the driver of
 * firmware/drivers/rone_ir on Timer1A at the fast interrupt level, each
 * beacon it hears pushed into the IR queue.  BOARD_IR=0: nothing.
 * Build options: BOARD_IR_BACKOFF_TICKS (128: the random wait after the
 * channel falls quiet, 1..128 ticks of 100 us; 0 sends at once as the
 * r-one does), BOARD_IR_DEFER_MS (250: the longest a beacon waits for
 * quiet before it goes anyway). */
#include <stddef.h>

#include "board.h"
#include "ir.h"
#include "motion.h"
#include "lm3s.h"
#include "lm3s_regs.h"
#include "tripatrol/wire.h"

#if BOARD_IR
#include "rone_ir_hw.h"

#ifndef BOARD_IR_BACKOFF_TICKS
#define BOARD_IR_BACKOFF_TICKS 128
#endif
#ifndef BOARD_IR_DEFER_MS
#define BOARD_IR_DEFER_MS 250
#endif

static tp_rone_ir_hw ir;

/* From the tick: the only producer of the IR queue, and of the
 * navigation's frames (the sender's id from the beacon). */
static void board_ir_heard(void *ctx, const tp_rone_ir_msg *m)
{
    tp_beacon b;
    (void)tp_rxq_push((tp_rxq *)ctx, TP_CHAN_IR, m->bearing, m->data, m->len);
    if (tp_wire_decode_beacon(m->data, m->len, &b) == TP_DROP_NONE)
        board_nav_heard(b.id, m->bearing, (uint8_t)(m->flags & TP_RONE_IR_F_NO_BEARING),
                        m->range_mm);
}

void tp_lm3s_isr_timer1a(void)
{
    tp_rone_ir_hw_isr(&ir);
}

void board_ir_init(tp_rxq *rx)
{
    tp_rone_ir_cfg cfg;
    tp_rone_ir_cfg_default(&cfg, 8u * TP_WIRE_BEACON_LEN);
    cfg.backoff_ticks = BOARD_IR_BACKOFF_TICKS;
    cfg.defer_max_ticks = (uint16_t)(BOARD_IR_DEFER_MS * (1000u / TP_RONE_IR_TICK_US));
    cfg.seed = tp_lm3s_random_get(NULL);
    cfg.on_msg = board_ir_heard;
    cfg.ctx = rx;
    /* refused (a clock neither the tick nor the carrier can be made
     * from): the timer never starts, and every send is refused */
    if (tp_rone_ir_hw_init(&ir, &cfg, tp_lm3s_clock_hz()) == 0)
        tp_lm3s_irq_enable_at(TP_IRQ_TIMER1A, TP_LM3S_IRQ_PRIO_FAST);
}

int board_ir_transmit(const uint8_t *data, uint8_t len)
{
    return tp_rone_ir_send(&ir.ir, data, len) == 1;
}

const tp_rone_ir_stats *board_ir_stats(void)
{
    return &ir.ir.stats;
}
#else
void board_ir_init(tp_rxq *rx)
{
    (void)rx;
}

int board_ir_transmit(const uint8_t *data, uint8_t len)
{
    (void)data;
    (void)len;
    return 1; /* taken, and nothing goes on the air */
}

const tp_rone_ir_stats *board_ir_stats(void)
{
    return NULL;
}
#endif
