/* loader.c - handing the robot over to the r-one's own boot loader
 * (board.h: board_loader_init), for the images on the r-one's own flash
 * map (BOARD_RONEBL).  The robot comes here from the console (bx, bh, br),
 * the host command ENTER_LOADER and the loader's radio PROGRAM_TIME
 * (tp_robot_enter_loader); this stops the board's drivers, sends what the
 * UART still holds, writes the state page and jumps (tp_lm3s_ronebl_enter).
 * On the robot the state page is flash (the LM3S flash controller, over
 * the state page alone); under QEMU, which models no flash writes, it is
 * the last KB of SRAM, where the QEMU stand-in for the loader reads it. */
#include "board.h"
#include "lm3s.h"
#include "lm3s_regs.h"
#include "tripatrol/ronebl.h"

#if BOARD_RONEBL
#if BOARD_QEMU
#define LOADER_PAGE TP_RONEBL_QEMU_STATE_PAGE
static tp_lm3s_ramflash loader_ram;
#else
#include "lm3s_flash.h"
#define LOADER_PAGE TP_RONEBL_STATE_PAGE
static tp_lm3s_flash loader_ctl;
#endif
static tp_flash_ops loader_ops;
static tp_lm3s_uart *loader_uart;

static void board_loader_enter(void *ctx, uint8_t mode)
{
    const uint32_t state = tp_ronebl_state_of(mode);
    (void)ctx;
    if (state == 0)
        return;
    tp_lm3s_irq_off();
    board_quiet();
    tp_lm3s_uart_flush(loader_uart); /* the hand-over's record, whole */
    tp_lm3s_ronebl_enter(&loader_ops, LOADER_PAGE, state, BOARD_RONE_SUBNET);
}

int board_loader_init(tp_port *port, tp_lm3s_uart *uart, uint32_t sysclk_hz)
{
    loader_uart = uart;
#if BOARD_QEMU
    (void)sysclk_hz;
    tp_lm3s_ramflash_init(&loader_ram, &loader_ops, LOADER_PAGE,
                          LOADER_PAGE + TP_RONEBL_STATE_PAGE_SIZE, TP_RONEBL_STATE_PAGE_SIZE);
#else
    /* the driver may touch the state page and nothing else */
    if (tp_lm3s_flash_init(&loader_ctl, sysclk_hz, LOADER_PAGE,
                           LOADER_PAGE + TP_RONEBL_STATE_PAGE_SIZE) != 0)
        return -1;
    tp_lm3s_flash_ops(&loader_ctl, &loader_ops);
#endif
    port->loader.enter = board_loader_enter;
    port->loader.ctx = NULL;
    return 0;
}
#else
int board_loader_init(tp_port *port, tp_lm3s_uart *uart, uint32_t sysclk_hz)
{
    (void)port;
    (void)uart;
    (void)sysclk_hz;
    return -1; /* tripatrol's own loader (its staging slot lies where ronebl would): no hand-over */
}
#endif
