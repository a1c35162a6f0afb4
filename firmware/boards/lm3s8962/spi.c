/* spi.c - the r-one's shared SPI bus (firmware/drivers/rone_spi) and the
 * board's rules for it (board.h): every board-level interrupt runs at
 * TP_LM3S_IRQ_PRIO and never interrupts another, so the bus lock masks
 * that level with BASEPRI (nesting) for main-loop users; the quiet hook
 * masks the radio's interrupt while the MSP430 is selected. */
#include "board.h"
#include "lm3s_regs.h"

#if BOARD_RADIO || BOARD_MSP430
#include "rone_spi.h"

static tp_rone_spi bus;
static uint8_t bus_up;

static uint32_t spi_lock(void *ctx)
{
    (void)ctx;
    return tp_lm3s_board_mask();
}

static void spi_unlock(void *ctx, uint32_t state)
{
    (void)ctx;
    tp_lm3s_board_unmask(state);
}

static void spi_quiet(void *ctx, int on)
{
    (void)ctx;
    board_radio_quiet(on);
}

tp_rone_spi *board_spi(uint32_t sysclk_hz)
{
    static const tp_rone_spi_hooks hooks = {0, spi_lock, spi_unlock, spi_quiet};
    if (!bus_up) {
        if (tp_rone_spi_init(&bus, sysclk_hz, &hooks) != 0)
            return 0;
        bus_up = 1;
    }
    return &bus;
}
#endif
