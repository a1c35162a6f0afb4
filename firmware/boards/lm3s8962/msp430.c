/* msp430.c - the r-one's bottom board (board.h): the MSP430 driver
 * (firmware/drivers/rone_msp430) on the shared SPI bus (spi.c), one byte
 * each SysTick millisecond, the buttons PF1-PF3 in every frame. */
#include "board.h"
#include "lm3s_regs.h"

#if BOARD_MSP430
#include "rone_msp430.h"

static tp_rone_msp430 msp;
static volatile uint8_t msp_up;

int board_msp430_init(uint32_t sysclk_hz)
{
    tp_rone_spi *bus = board_spi(sysclk_hz);
    if (bus == NULL || tp_rone_msp430_init(&msp, bus) != 0)
        return -1;
    msp_up = 1;
    return 0;
}

void board_msp430_tick(void)
{
    if (msp_up)
        tp_rone_msp430_tick(&msp);
}

tp_rone_msp430 *board_msp430(void)
{
    return msp_up ? &msp : 0;
}

int board_msp430_read(tp_rone_msp430_sensors *s)
{
    uint32_t mask;
    if (!msp_up || !msp.valid)
        return 0;
    mask = tp_lm3s_board_mask(); /* the tick writes what is copied */
    tp_rone_msp430_read(&msp, s);
    tp_lm3s_board_unmask(mask);
    return 1;
}

void board_msp430_power_cycle(void)
{
    if (msp_up)
        tp_rone_msp430_power_cycle(&msp);
}

uint8_t board_bumps(void)
{
    tp_rone_msp430_sensors s;
    return board_msp430_read(&s) ? s.bump : 0u;
}
#else
int board_msp430_init(uint32_t sysclk_hz)
{
    (void)sysclk_hz;
    return -1;
}

void board_msp430_tick(void)
{
}

struct tp_rone_msp430 *board_msp430(void)
{
    return 0;
}

int board_msp430_read(struct tp_rone_msp430_sensors *s)
{
    (void)s;
    return 0;
}

void board_msp430_power_cycle(void)
{
}

uint8_t board_bumps(void)
{
    return 0;
}
#endif
