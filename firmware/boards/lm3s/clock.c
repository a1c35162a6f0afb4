/* clock.c - the system clock from the PLL (lm3s.h). */
#include "lm3s.h"
#include "lm3s_regs.h"

static void clock_delay(volatile uint32_t n)
{
    while (n--)
        ;
}

static uint32_t clock_hz; /* what tp_lm3s_clock_init ended on */

uint32_t tp_lm3s_clock_hz(void)
{
    return clock_hz;
}

uint32_t tp_lm3s_clock_init(unsigned xtal, uint32_t xtal_hz, uint32_t *polls)
{
    uint32_t rcc = SYSCTL_RCC, n;

    /* RCC alone governs (a boot loader may have left RCC2 in charge). */
    SYSCTL_RCC2 &= ~RCC2_USERCC2;
    /* 1: run from the raw oscillator while the PLL is set up; power the PLL
     * down (a boot loader may have left it running) so that it locks anew,
     * and clear a lock flag left from before */
    rcc |= RCC_BYPASS;
    rcc &= ~RCC_USESYSDIV;
    SYSCTL_RCC = rcc;
    rcc |= RCC_PWRDN;
    SYSCTL_RCC = rcc;
    SYSCTL_MISC = SYSCTL_RIS_PLLLRIS;
    /* 2: the main oscillator on, and let it settle before it is used */
    rcc &= ~RCC_MOSCDIS;
    SYSCTL_RCC = rcc;
    clock_delay(2000);
    /* crystal value, main oscillator as the source, PLL power and output */
    rcc &= ~(RCC_OSCSRC_MASK | RCC_XTAL_MASK | RCC_PWRDN | RCC_OEN);
    rcc |= ((uint32_t)xtal << RCC_XTAL_SHIFT) & RCC_XTAL_MASK;
    SYSCTL_RCC = rcc;
    /* 3: the divider: 200 MHz / 4 = 50 MHz */
    rcc &= ~RCC_SYSDIV_MASK;
    rcc |= (3u << RCC_SYSDIV_SHIFT) | RCC_USESYSDIV;
    SYSCTL_RCC = rcc;
    /* 4: wait for the PLL to lock, boundedly */
    for (n = 0; n < TP_LM3S_PLL_POLLS && !(SYSCTL_RIS & SYSCTL_RIS_PLLLRIS); n++)
        ;
    if (polls != 0)
        *polls = n;
    if (n == TP_LM3S_PLL_POLLS) {
        /* no lock: stay on the crystal, undivided */
        rcc &= ~RCC_USESYSDIV;
        SYSCTL_RCC = rcc;
        return clock_hz = xtal_hz;
    }
    /* 5: leave bypass */
    rcc &= ~RCC_BYPASS;
    SYSCTL_RCC = rcc;
    return clock_hz = 50000000u;
}
