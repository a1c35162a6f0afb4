/* rone_ir_hw.c - the r-one's IR registers on the LM3S8962 (rone_ir_hw.h). */
#include "rone_ir_hw.h"

#define RD(a) TP_RONE_IR_RD(a)
#define WR(a, v) TP_RONE_IR_WR((a), (v))
#define SETB(a, m) WR((a), RD(a) | (m))
#define CLRB(a, m) WR((a), RD(a) & ~(uint32_t)(m))

uint16_t tp_rone_ir_hw_cmp(uint16_t load, uint16_t period, uint8_t power)
{
    uint32_t width = power != 0 ? ((uint32_t)period * (power + 1u)) >> 9 : 0;
    return (uint16_t)(load - width / 2u);
}

/* Load the shift register with `reg`, the carrier off meanwhile. */
static void rir_shift(tp_rone_ir_hw *h, uint8_t reg)
{
    uint32_t on = RD(TP_RIR_PWM + TP_RIR_PWM_ENABLE) & TP_RIR_PWM_OUT4;
    unsigned i;
    CLRB(TP_RIR_PWM + TP_RIR_PWM_ENABLE, TP_RIR_PWM_OUT4);
    for (i = 0; i < 9u; i++) {
        /* bits 7..0, then a 9th clock with data low (it moves the 8 bits
         * into the storage stage) */
        uint32_t bit = i < 8u && ((reg >> (7u - i)) & 1u) ? TP_RIR_PIN_DATA : 0;
        WR(TP_RIR_GPIO_DATA(TP_RIR_GPIOB, TP_RIR_PIN_DATA), bit);
        WR(TP_RIR_GPIO_DATA(TP_RIR_GPIOB, TP_RIR_PIN_CLK), TP_RIR_PIN_CLK);
        WR(TP_RIR_GPIO_DATA(TP_RIR_GPIOB, TP_RIR_PIN_CLK), 0);
    }
    /* as found: set again only if it was set */
    WR(TP_RIR_PWM + TP_RIR_PWM_ENABLE,
       (RD(TP_RIR_PWM + TP_RIR_PWM_ENABLE) & ~TP_RIR_PWM_OUT4) | on);
    h->reg = reg;
    h->shifts++;
}

static void rir_put(tp_rone_ir_hw *h, tp_rone_ir_emit e)
{
    uint8_t reg = (uint8_t)~e.mask; /* a 0 lights its emitter */
    if (reg != h->reg)
        rir_shift(h, reg);
    WR(TP_RIR_PWM + TP_RIR_PWM2 + TP_RIR_PWMG_CMPA, tp_rone_ir_hw_cmp(h->load, h->period, e.power));
}

int tp_rone_ir_hw_init(tp_rone_ir_hw *h, const tp_rone_ir_cfg *cfg, uint32_t sysclk_hz)
{
    uint32_t rcc, pwmclk, period, reload;
    volatile uint32_t settle;

    rcc = RD(TP_RIR_SYSCTL_RCC);
    pwmclk = sysclk_hz;
    if (rcc & TP_RIR_RCC_USEPWMDIV) {
        uint32_t n = (rcc >> TP_RIR_RCC_PWMDIV_SHIFT) & 7u;
        pwmclk = sysclk_hz / (2u << (n < 5u ? n : 5u));
    }
    period = pwmclk / TP_RIR_CARRIER_HZ;
    reload = sysclk_hz / TP_RIR_TICK_HZ;
    if (period < 16u || period > 0xFFFFu || reload < 2u || reload > 0x10000u)
        return -1;
    if (tp_rone_ir_init(&h->ir, cfg) != 0)
        return -1;
    h->period = (uint16_t)period;
    h->load = (uint16_t)(period / 2u);
    h->ticks = 0;
    h->shifts = 0;
    h->next.mask = TP_RONE_IR_ALL;
    h->next.power = 0;

    SETB(TP_RIR_SYSCTL_RCGC0, TP_RIR_RCGC0_PWM);
    SETB(TP_RIR_SYSCTL_RCGC1, TP_RIR_RCGC1_TIMER1);
    SETB(TP_RIR_SYSCTL_RCGC2, TP_RIR_RCGC2_GPIO(1) | TP_RIR_RCGC2_GPIO(3) | TP_RIR_RCGC2_GPIO(4));
    settle = RD(TP_RIR_SYSCTL_RCGC2); /* a few clocks before the blocks answer */
    (void)settle;

    /* the receivers: PD0..7 digital inputs (not CAN0's PD0/PD1) */
    CLRB(TP_RIR_GPIOD + TP_RIR_GPIO_DIR, 0xFFu);
    CLRB(TP_RIR_GPIOD + TP_RIR_GPIO_AFSEL, 0xFFu);
    SETB(TP_RIR_GPIOD + TP_RIR_GPIO_DEN, 0xFFu);
    /* the shift register: PB3 clock and PB4 data, outputs, low */
    WR(TP_RIR_GPIO_DATA(TP_RIR_GPIOB, TP_RIR_PIN_CLK | TP_RIR_PIN_DATA), 0);
    SETB(TP_RIR_GPIOB + TP_RIR_GPIO_DIR, TP_RIR_PIN_CLK | TP_RIR_PIN_DATA);
    CLRB(TP_RIR_GPIOB + TP_RIR_GPIO_AFSEL, TP_RIR_PIN_CLK | TP_RIR_PIN_DATA);
    SETB(TP_RIR_GPIOB + TP_RIR_GPIO_DEN, TP_RIR_PIN_CLK | TP_RIR_PIN_DATA);
    /* the carrier: generator 2 stopped while set up, no pulse, inverted */
    WR(TP_RIR_PWM + TP_RIR_PWM2 + TP_RIR_PWMG_CTL, 0);
    WR(TP_RIR_PWM + TP_RIR_PWM2 + TP_RIR_PWMG_GENA, TP_RIR_PWMG_GENA_UPDOWN);
    WR(TP_RIR_PWM + TP_RIR_PWM2 + TP_RIR_PWMG_LOAD, h->load);
    WR(TP_RIR_PWM + TP_RIR_PWM2 + TP_RIR_PWMG_CMPA, tp_rone_ir_hw_cmp(h->load, h->period, 0));
    WR(TP_RIR_PWM + TP_RIR_PWM2 + TP_RIR_PWMG_CTL, TP_RIR_PWMG_CTL_UPDOWN | TP_RIR_PWMG_CTL_ENABLE);
    SETB(TP_RIR_PWM + TP_RIR_PWM_INVERT, TP_RIR_PWM_OUT4);
    SETB(TP_RIR_PWM + TP_RIR_PWM_ENABLE, TP_RIR_PWM_OUT4);
    SETB(TP_RIR_GPIOE + TP_RIR_GPIO_AFSEL, TP_RIR_PIN_PWM4);
    SETB(TP_RIR_GPIOE + TP_RIR_GPIO_DEN, TP_RIR_PIN_PWM4);
    /* every emitter enabled (what the register holds at power-up is not
     * known, so it is loaded whatever h->reg says) */
    rir_shift(h, (uint8_t)~TP_RONE_IR_ALL);
    /* the tick: Timer1A only */
    CLRB(TP_RIR_TIMER1 + TP_RIR_GPTM_CTL, TP_RIR_GPTM_CTL_TAEN);
    if (RD(TP_RIR_TIMER1 + TP_RIR_GPTM_CFG) != TP_RIR_GPTM_CFG_16BIT)
        WR(TP_RIR_TIMER1 + TP_RIR_GPTM_CFG, TP_RIR_GPTM_CFG_16BIT);
    WR(TP_RIR_TIMER1 + TP_RIR_GPTM_TAMR, TP_RIR_GPTM_TAMR_PERIODIC);
    WR(TP_RIR_TIMER1 + TP_RIR_GPTM_TAILR, reload - 1u);
    WR(TP_RIR_TIMER1 + TP_RIR_GPTM_ICR, TP_RIR_GPTM_TATO);
    SETB(TP_RIR_TIMER1 + TP_RIR_GPTM_IMR, TP_RIR_GPTM_TATO);
    SETB(TP_RIR_TIMER1 + TP_RIR_GPTM_CTL, TP_RIR_GPTM_CTL_TAEN);
    return 0;
}

void tp_rone_ir_hw_isr(tp_rone_ir_hw *h)
{
    uint8_t heard;
    /* cleared first: a clear at the end can reach the NVIC too late and
     * run the handler twice */
    WR(TP_RIR_TIMER1 + TP_RIR_GPTM_ICR, TP_RIR_GPTM_TATO);
    rir_put(h, h->next);
    heard = (uint8_t)~RD(TP_RIR_GPIO_DATA(TP_RIR_GPIOD, 0xFFu));
    h->next = tp_rone_ir_step(&h->ir, heard);
    h->ticks++;
}
