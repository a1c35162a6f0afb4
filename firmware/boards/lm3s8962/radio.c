/* radio.c - the nRF24L01 on SSI0 with its IRQ pin on a GPIO interrupt
 * (board.h).  The pins are build options: BOARD_NRF_CSN_*, BOARD_NRF_CE_*
 * and BOARD_NRF_IRQ_* (a GPIO port number, 0 = A .. 6 = G, and a pin).
 * The defaults (CSN PA3, CE PA6, IRQ PA7) follow the EK-LM3S8962's SSI0
 * header; check them against the r-one's schematic.  With BOARD_REFLASH
 * the interrupt sorts what the driver heard (board.h, board_radio_init):
 * the patrol's messages to its queue, the re-flash messages (type >= 0xE0)
 * to the re-flash queue. */
#include "board.h"
#include "lm3s.h"
#include "lm3s_regs.h"
#include "nrf24l01.h"
#include "ssi.h"

#ifndef BOARD_NRF_CSN_PORT
#define BOARD_NRF_CSN_PORT 0
#define BOARD_NRF_CSN_PIN 3
#endif
#ifndef BOARD_NRF_CE_PORT
#define BOARD_NRF_CE_PORT 0
#define BOARD_NRF_CE_PIN 6
#endif
#ifndef BOARD_NRF_IRQ_PORT
#define BOARD_NRF_IRQ_PORT 0
#define BOARD_NRF_IRQ_PIN 7
#endif
#ifndef BOARD_NRF_CHANNEL
#define BOARD_NRF_CHANNEL 76
#endif
#ifndef BOARD_NRF_SPI_HZ
#define BOARD_NRF_SPI_HZ 6250000u
#endif

#define IRQ_BASE GPIO_BASE(BOARD_NRF_IRQ_PORT)
#define IRQ_MASK (1u << BOARD_NRF_IRQ_PIN)
/* GPIO ports A..E are interrupts 0..4, F and G 30 and 31 */
#define IRQ_NUM (BOARD_NRF_IRQ_PORT < 5 ? BOARD_NRF_IRQ_PORT : 25 + BOARD_NRF_IRQ_PORT)

#if BOARD_RADIO
static tp_ssi ssi;
static tp_nrf nrf;

#if BOARD_REFLASH
/* The driver's queue, emptied by the same interrupt that fills it: the
 * chip holds 3 packets, and one more may land while the handler drains. */
#define RADIO_IN_SLOTS 4
static tp_rxq radio_in;
static uint8_t radio_in_buf[TP_RXQ_BYTES(RADIO_IN_SLOTS, TP_NRF_MSG_MAX)];
static tp_rxq *patrol_rx, *reflash_rx; /* patrol_rx NULL: the patrol has stopped */

/* The patrol never sees a re-flash message; the re-flash queue holds the
 * millisecond each came in its bearing byte. */
static void radio_sort(void)
{
    const tp_rxq_msg *m;
    while ((m = tp_rxq_peek(&radio_in, 0)) != NULL) {
        if (m->len > 0 && m->data[0] >= 0xE0u)
            (void)tp_rxq_push(reflash_rx, m->chan, (tp_bearing)tp_lm3s_millis(), m->data, m->len);
        else if (patrol_rx != NULL)
            (void)tp_rxq_push(patrol_rx, m->chan, m->bearing, m->data, m->len);
        tp_rxq_release(&radio_in, 1);
    }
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

/* The bus lock: tp_nrf_send masks the IRQ pin's interrupt around its SPI
 * traffic so tp_nrf_irq never cuts into it. */
static void radio_lock(void *ctx, int on)
{
    (void)ctx;
    if (on)
        tp_lm3s_irq_disable(IRQ_NUM);
    else
        tp_lm3s_irq_enable(IRQ_NUM);
}

static void radio_isr(void)
{
    GPIO_ICR(IRQ_BASE) = IRQ_MASK;
    tp_lm3s_random_stir(tp_lm3s_cycles());
    tp_nrf_irq(&nrf);
#if BOARD_REFLASH
    radio_sort();
#endif
}

#if BOARD_NRF_IRQ_PORT == 0
void tp_lm3s_isr_gpioa(void) { radio_isr(); }
#elif BOARD_NRF_IRQ_PORT == 1
void tp_lm3s_isr_gpiob(void) { radio_isr(); }
#elif BOARD_NRF_IRQ_PORT == 2
void tp_lm3s_isr_gpioc(void) { radio_isr(); }
#elif BOARD_NRF_IRQ_PORT == 3
void tp_lm3s_isr_gpiod(void) { radio_isr(); }
#elif BOARD_NRF_IRQ_PORT == 4
void tp_lm3s_isr_gpioe(void) { radio_isr(); }
#else
#error "BOARD_NRF_IRQ_PORT: ports A..E only"
#endif

int board_radio_init(tp_port *port, tp_rxq *rx, tp_rxq *rf_rx, uint32_t sysclk_hz)
{
    static const uint8_t addr[TP_NRF_ADDR_LEN] = {0xA7, 0x5C, 0x3B, 0x96, 0xE1};
    tp_ssi_cfg sc;
    tp_nrf_cfg nc;
    tp_nrf_bus bus;
    volatile uint32_t settle;
    int rc;

    SYSCTL_RCGC2 |= RCGC2_GPIO(BOARD_NRF_CSN_PORT) | RCGC2_GPIO(BOARD_NRF_CE_PORT) |
                    RCGC2_GPIO(BOARD_NRF_IRQ_PORT);
    settle = SYSCTL_RCGC2;
    (void)settle;
    sc.sysclk_hz = sysclk_hz;
    sc.bit_rate = BOARD_NRF_SPI_HZ;
    sc.csn_port = GPIO_BASE(BOARD_NRF_CSN_PORT);
    sc.csn_pin = (uint8_t)(1u << BOARD_NRF_CSN_PIN);
    sc.ce_port = GPIO_BASE(BOARD_NRF_CE_PORT);
    sc.ce_pin = (uint8_t)(1u << BOARD_NRF_CE_PIN);
    if (tp_ssi_init(&ssi, &sc) != 0)
        return -1;
    tp_ssi_nrf_bus(&ssi, &bus);
    bus.lock = radio_lock;

    /* the IRQ pin: input, pull-up, falling edge (active low) */
    GPIO_DIR(IRQ_BASE) &= ~IRQ_MASK;
    GPIO_AFSEL(IRQ_BASE) &= ~IRQ_MASK;
    GPIO_PUR(IRQ_BASE) |= IRQ_MASK;
    GPIO_DEN(IRQ_BASE) |= IRQ_MASK;
    GPIO_IM(IRQ_BASE) &= ~IRQ_MASK;
    GPIO_IS(IRQ_BASE) &= ~IRQ_MASK;
    GPIO_IBE(IRQ_BASE) &= ~IRQ_MASK;
    GPIO_IEV(IRQ_BASE) &= ~IRQ_MASK;
    GPIO_ICR(IRQ_BASE) = IRQ_MASK;

    nc.channel = BOARD_NRF_CHANNEL;
    for (rc = 0; rc < (int)TP_NRF_ADDR_LEN; rc++)
        nc.addr[rc] = addr[rc];
    nc.rf_setup = TP_NRF_RF_SETUP_DEFAULT;
#if BOARD_REFLASH
    if (rf_rx == NULL || tp_rxq_init(&radio_in, radio_in_buf, RADIO_IN_SLOTS, TP_NRF_MSG_MAX) != 0)
        return -1;
    patrol_rx = rx;
    reflash_rx = rf_rx;
    rx = &radio_in;
#else
    (void)rf_rx;
#endif
    rc = tp_nrf_init(&nrf, &bus, &nc, rx);
    if (rc != 0)
        return rc;
    GPIO_IM(IRQ_BASE) |= IRQ_MASK;
    tp_lm3s_irq_enable(IRQ_NUM);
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
#endif
