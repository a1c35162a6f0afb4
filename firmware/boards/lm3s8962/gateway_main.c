/* gateway_main.c - the lm3s8962-gateway image: the robot on the host's
 * USB serial that `tripatrol flash IMAGE --swarm --port` talks to.  It
 * does not patrol: UART0 (BOARD_BAUD) carries the host's framed re-flash
 * messages to the bridge (tripatrol/reflash_bridge.h), which puts them on
 * the nRF24L01 (radio.c) and frames back the REPORTs heard in each POLL's
 * report window, then the end-of-window frame.  The host signs and runs
 * the gateway engine; this image only relays, so it holds no key.  The
 * radio interrupt (radio.c with BOARD_REFLASH: mk/boards.mk) queues every
 * message of type >= 0xE0 with the millisecond it came; SysTick counts
 * the milliseconds and wakes the loop; the watchdog resets a hung loop.
 * Like every image on the r-one's own map it answers the console's bx, bh
 * and br (tripatrol/console.h) by handing over to the r-one's loader
 * (loader.c), so a gateway robot can always be flashed again. */
#include <string.h>

#include "board.h"
#include "lm3s.h"
#include "lm3s_regs.h"
#include "tripatrol/console.h"
#include "tripatrol/reflash_bridge.h"
#include "tripatrol/rxq.h"

static tp_lm3s_uart uart0;
static tp_rxq rf_rx; /* what the radio heard (types >= 0xE0), stamped */
static uint8_t rf_buf[TP_RXQ_BYTES(BOARD_RF_SLOTS, TP_RF_MSG_MAX)];
static tp_reflash_bridge bridge;
static tp_console console;
static tp_port port; /* its loader piece (loader.c) and its radio */

void board_quiet(void)
{
    /* nothing moves here; the radio is set up again by the loader */
}

void tp_lm3s_isr_uart0(void)
{
    tp_lm3s_uart_isr(&uart0);
}

/* The fault hook: one TEXT record at ERROR on UART0 (the host counts it
 * as a frame that is not a report), then the reset. */
static void gw_fault(const tp_lm3s_fault *f)
{
    tp_lm3s_fault_emit(f, UART_BASE(0), 0, 0, 0);
}

/* The bridge's host link: a whole frame or nothing, never blocking. */
static int gw_out(void *ctx, const uint8_t *data, size_t len)
{
    if (tp_lm3s_uart_room(ctx) < len)
        return 0;
    tp_lm3s_uart_write(ctx, data, len);
    return 1;
}

/* No radio (its set-up failed): every message is taken and lost, so each
 * window ends silent and the host says that no robot answered. */
static int gw_no_radio(void *ctx, const uint8_t *data, uint8_t len)
{
    (void)ctx;
    (void)data;
    (void)len;
    return 1;
}

static void gw_host_bytes(void *ctx, const uint8_t *data, size_t len)
{
    size_t i;
    for (i = 0; i < len; i++) { /* the same bytes, read as console lines */
        const int mode = tp_console_byte(&console, data[i]);
        if (mode && port.loader.enter != NULL)
            port.loader.enter(port.loader.ctx, (uint8_t)(mode - 1));
    }
    tp_reflash_bridge_host((tp_reflash_bridge *)ctx, data, len, tp_lm3s_millis());
}

int main(void)
{
    tp_reflash_bridge_cfg bc;
    uint32_t sysclk;

    SYSCTL_RESC = 0;
    sysclk = tp_lm3s_clock_init(TP_LM3S_XTAL_8MHZ, 8000000u, NULL);
    tp_lm3s_uart_init(&uart0, 0, sysclk, BOARD_BAUD);
    tp_lm3s_fault_hook = gw_fault;
    tp_lm3s_random_seed(tp_lm3s_cycles()); /* radio.c stirs it; nothing here draws */

    memset(&port, 0, sizeof port);
    tp_console_init(&console);
    (void)board_loader_init(&port, &uart0, sysclk);
    bc.slot_ms = BOARD_RF_SLOT_MS; /* the robots' slot: one value (reflash_node.h) */
    bc.margin_ms = 0;              /* TP_REFLASH_BRIDGE_MARGIN_MS */
    bc.out = gw_out;
    bc.out_ctx = &uart0;
    (void)tp_rxq_init(&rf_rx, rf_buf, BOARD_RF_SLOTS, TP_RF_MSG_MAX);
    /* no patrol queue: the interrupt drops messages below 0xE0 */
    if (board_radio_init(&port, NULL, &rf_rx, sysclk) == 0) {
        bc.send = port.radio.send;
        bc.send_ctx = port.radio.ctx;
    } else {
        bc.send = gw_no_radio;
        bc.send_ctx = NULL;
    }
    if (tp_reflash_bridge_init(&bridge, &bc) != 0)
        tp_lm3s_reset();

    tp_lm3s_wdt_init(sysclk); /* reset after 2 s without a feed */
    tp_lm3s_tick_init(sysclk, NULL, NULL);
    tp_lm3s_irq_on();

    for (;;) {
        const tp_rxq_msg *m;
        tp_lm3s_wdt_feed();
        tp_lm3s_uart_rx_deliver(&uart0, gw_host_bytes, &bridge);
        /* what was heard first, then the window's end: a report heard in
         * time is never counted outside */
        while ((m = tp_rxq_peek(&rf_rx, 0)) != NULL) {
            const uint32_t now = tp_lm3s_millis();
            /* when it came: the bearing byte holds that millisecond's low bits */
            const uint32_t at = now - (uint8_t)((uint8_t)now - m->bearing);
            tp_reflash_bridge_hear(&bridge, m->data, m->len, at);
            tp_rxq_release(&rf_rx, 1);
        }
        tp_reflash_bridge_poll(&bridge, tp_lm3s_millis());
        /* SysTick wakes it every millisecond: the window's clock (an
         * interrupt between the test and the wfi still wakes it) */
        tp_lm3s_irq_off();
        if (uart0.rx_head == uart0.rx_tail && tp_rxq_count(&rf_rx) == 0)
            tp_lm3s_wfi();
        tp_lm3s_irq_on();
    }
}
