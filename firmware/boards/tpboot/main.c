/* main.c - tripatrol's boot loader "tpboot" on an LM3S board (tpboot.h for
 * what it does, board.h for the pieces).  Everything is polled: no
 * interrupt is ever enabled, and UART0 carries only protocol bytes. */
#include "board.h"
#include "lm3s.h"
#include "tripatrol/tpboot.h"
#include "tripatrol/bootproto.h"
#if !TPBOOT_QEMU
#include "lm3s_flash.h"
#endif

static tpboot loader;
static tp_bootmap map;
static tp_keystore keys;
static tp_flash_ops flash;
#if TPBOOT_QEMU
static tp_lm3s_ramflash ramflash;
#else
static tp_lm3s_flash flashctl;
#endif

static void flush(void)
{
    if (loader.out.len > 0) {
        tpb_uart_send(loader.out.buf, loader.out.len);
        loader.out.len = 0;
    }
}

/* Run or reset when the loader says so, after its last reply went out. */
static void act(void)
{
    const tpboot_do d = tpboot_next(&loader);
    if (d == TPBOOT_DO_NOTHING)
        return;
    flush();
    tpb_uart_drain(); /* the image re-initialises UART0 */
    if (d == TPBOOT_DO_RUN)
        tp_lm3s_jump(map.run_base);
    tp_lm3s_reset();
}

int main(void)
{
    const uint32_t sysclk = tp_lm3s_clock_init(TP_LM3S_XTAL_8MHZ, 8000000u, 0);
    int c;

    tpb_uart_init(sysclk, TPBOOT_BAUD);
    tpb_ms_init(sysclk);
#if TPBOOT_QEMU
    (void)tp_bootmap_of(TP_MAP_TPBOOT_QEMU_CODE, &map);
    tp_lm3s_ramflash_init(&ramflash, &flash, map.run_base, map.stage_base + map.slot_size,
                          map.page);
#else
    (void)tp_bootmap_of(TP_MAP_TPBOOT_LM3S8962_CODE, &map);
    /* the loader's code and its own key block stay out of the driver's
     * reach: it may write its key pages and the slots (they follow them) */
    if (tp_lm3s_flash_init(&flashctl, sysclk, TP_MAP_TPBOOT_LM3S8962_KEY_PAGE0,
                           map.stage_base + map.slot_size) == 0)
        tp_lm3s_flash_ops(&flashctl, &flash);
    else
        tp_lm3s_reset();
#endif
    tpboot_keystore(&keys); /* no key in the list: unsigned images run */
    map.api = &tpboot_api;
    map.keys = &keys;
    tpboot_start(&loader, &map, &flash, TPBOOT_WAIT_MS, TP_SF_DATA_MAX, 0, 0, tpb_ms());
    act();
    for (;;) {
        while ((c = tpb_uart_getc()) >= 0) {
            tpboot_byte(&loader, (uint8_t)c, tpb_ms());
            flush();
            act();
        }
        tpboot_poll(&loader, tpb_ms());
        flush();
        act();
    }
}
