/* radio.c - the r-one's nRF24L01 (board.h): on the shared SPI bus at
 * decoder code 2 (spi.c, firmware/drivers/rone_spi), CE on PB2, the IRQ
 * line on PC5 (falling edge, GPIO port C's interrupt), the r-one's own
 * radio settings (tp_nrf_cfg_rone), so tripatrol robots hear robots
 * running the r-one's firmware and the other way round
 * (protocol/radio-link.md).  With BOARD_REFLASH the interrupt sorts what
 * the driver heard: the patrol's messages to its queue, the re-flash
 * messages (type >= 0xE0) to the re-flash queue.
 *
 * Why an edge and a poll, not a level: the IRQ line stays low while any of
 * the chip's flags is up.  Level-sensitive, a handler that cannot clear the
 * flag (the chip not answering, a flag it does not handle) would be
 * entered again at once, forever, and starve the main loop.  On the edge a
 * packet landing just as the handler clears RX_DR may leave the line low
 * with no new edge; board_radio_poll, once a round, serves that. */
#include "board.h"
#include "lm3s.h"
#include "lm3s_regs.h"

#if BOARD_RADIO
#include "nrf24l01.h"
#include "rone_spi.h"

static tp_rone_nrf nrf_bus; /* the radio's device on the bus */
static tp_nrf nrf;
static volatile uint8_t radio_up;

#if BOARD_REFLASH
/* The driver hands each message straight to its queue (tp_nrf_on_message):
 * no queue in between.  patrol_rx NULL: the patrol has stopped. */
static tp_rxq *patrol_rx, *reflash_rx;

/* The patrol never sees a re-flash message; the re-flash queue holds the
 * millisecond each came in its bearing byte. */
static int radio_sort(void *ctx, const uint8_t *msg, uint8_t len)
{
    (void)ctx;
    if (msg[0] >= 0xE0u)
        return tp_rxq_push(reflash_rx, TP_CHAN_RADIO, (tp_bearing)tp_lm3s_millis(), msg, len);
    return patrol_rx != NULL && tp_rxq_push(patrol_rx, TP_CHAN_RADIO, 0, msg, len);
}

void board_radio_patrol_off(void)
{
    patrol_rx = NULL;
}
#else
void board_radio_patrol_off(void)
{
}
#endif

/* The handler's work: the chip served (and its packets sorted). */
static void radio_serve(void)
{
    tp_lm3s_random_stir(tp_lm3s_cycles());
    tp_nrf_irq(&nrf);
}

void tp_lm3s_isr_gpioc(void)
{
    tp_rone_nrf_irq_clear();
    radio_serve();
}

void board_radio_poll(void)
{
    uint32_t s;
    if (!radio_up)
        return;
    s = tp_lm3s_board_mask(); /* the handler's level: it cannot cut in */
    radio_serve();
    tp_lm3s_board_unmask(s);
}

void board_radio_quiet(int on)
{
    if (!radio_up)
        return;
    if (on)
        tp_lm3s_irq_disable(TP_IRQ_GPIOC);
    else
        tp_lm3s_irq_enable(TP_IRQ_GPIOC);
}

void board_radio_on_foreign(tp_nrf_foreign_fn fn, void *ctx)
{
    const uint32_t s = tp_lm3s_board_mask();
    tp_nrf_on_foreign(&nrf, fn, ctx);
    tp_lm3s_board_unmask(s);
}

int board_radio_init(tp_port *port, tp_rxq *rx, tp_rxq *rf_rx, uint32_t sysclk_hz)
{
    tp_rone_spi *bus = board_spi(sysclk_hz);
    tp_nrf_cfg nc;
    tp_nrf_bus b;
    int rc;

    if (bus == NULL || tp_rone_nrf_init(&nrf_bus, bus, &b) != 0)
        return -1;
    tp_nrf_cfg_rone(&nc);
#if BOARD_REFLASH
    if (rf_rx == NULL)
        return -1;
    patrol_rx = rx;
    reflash_rx = rf_rx;
    rx = rf_rx; /* the driver's, unused once radio_sort takes every message */
#else
    (void)rf_rx;
#endif
    rc = tp_nrf_init(&nrf, &b, &nc, rx);
    if (rc != 0)
        return rc;
#if BOARD_REFLASH
    tp_nrf_on_message(&nrf, radio_sort, NULL);
#endif
    tp_rone_nrf_irq_clear(); /* an edge from the start-up */
    radio_up = 1;
    tp_lm3s_irq_enable(TP_IRQ_GPIOC);
    port->radio.send = tp_nrf_send;
    port->radio.ctx = &nrf;
    return 0;
}
#else
int board_radio_init(tp_port *port, tp_rxq *rx, tp_rxq *rf_rx, uint32_t sysclk_hz)
{
    (void)port;
    (void)rx;
    (void)rf_rx;
    (void)sysclk_hz;
    return -1;
}

void board_radio_patrol_off(void)
{
}

void board_radio_poll(void)
{
}

void board_radio_quiet(int on)
{
    (void)on;
}

void board_radio_on_foreign(void (*fn)(void *ctx, const uint8_t *pkt), void *ctx)
{
    (void)fn;
    (void)ctx;
}
#endif
