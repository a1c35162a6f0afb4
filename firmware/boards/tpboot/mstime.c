/* mstime.c - milliseconds from SysTick's free-running counter (board.h). */
#include "board.h"
#include "lm3s_regs.h"

#define SYST_MAX 0xFFFFFFu

static uint32_t ms_now, ms_cycles_left, ms_last, ms_per;

void tpb_ms_init(uint32_t sysclk_hz)
{
    ms_per = sysclk_hz / 1000u;
    ms_now = 0;
    ms_cycles_left = 0;
    SYST_CSR = 0;
    SYST_RVR = SYST_MAX;
    SYST_CVR = 0;                                    /* reloads at the next count */
    SYST_CSR = SYST_CSR_ENABLE | SYST_CSR_CLKSOURCE; /* no TICKINT: polled */
    ms_last = SYST_CVR;
}

uint32_t tpb_ms(void)
{
    const uint32_t v = SYST_CVR;
    ms_cycles_left += (ms_last - v) & SYST_MAX; /* it counts down */
    ms_last = v;
    ms_now += ms_cycles_left / ms_per;
    ms_cycles_left %= ms_per;
    return ms_now;
}
