/* wdt.c - the watchdog WDT0 (lm3s.h). */
#include "lm3s.h"
#include "lm3s_regs.h"

void tp_lm3s_wdt_init(uint32_t load_cycles)
{
    volatile uint32_t settle;
    SYSCTL_RCGC0 |= RCGC0_WDT;
    settle = SYSCTL_RCGC0;
    (void)settle;
    WDT_LOCK = WDT_UNLOCK_KEY;
    WDT_LOAD = load_cycles;
    WDT_TEST |= WDT_TEST_STALL;
    WDT_CTL = WDT_CTL_INTEN | WDT_CTL_RESEN; /* INTEN starts the counter */
    WDT_LOCK = 0;                            /* any other value locks */
}

void tp_lm3s_wdt_feed(void)
{
    WDT_LOCK = WDT_UNLOCK_KEY;
    WDT_ICR = 1u;        /* clear a first time-out */
    WDT_LOAD = WDT_LOAD; /* reload the counter */
    WDT_LOCK = 0;
}
