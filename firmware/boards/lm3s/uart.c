/* uart.c - the PL011 UART, interrupt driven (lm3s.h). */
#include "lm3s.h"
#include "lm3s_regs.h"

#define TXM (TP_LM3S_UART_TX_LEN - 1u)
#define RXM (TP_LM3S_UART_RX_LEN - 1u)

static const uint8_t uart_irq[3] = {TP_IRQ_UART0, TP_IRQ_UART1, TP_IRQ_UART2};

static void uart_pins(unsigned n)
{
    /* port, pin mask: UART0 PA0/PA1, UART1 PD2/PD3, UART2 PG0/PG1 */
    static const uint8_t port[3] = {0, 3, 6}, pins[3] = {0x03, 0x0C, 0x03};
    uintptr_t g = GPIO_BASE(port[n]);
    volatile uint32_t settle;
    SYSCTL_RCGC2 |= RCGC2_GPIO(port[n]);
    settle = SYSCTL_RCGC2; /* a few cycles before the port is touched */
    (void)settle;
    GPIO_AFSEL(g) |= pins[n];
    GPIO_DEN(g) |= pins[n];
}

void tp_lm3s_uart_init(tp_lm3s_uart *u, unsigned n, uint32_t sysclk_hz, uint32_t baud)
{
    uintptr_t b;
    uint32_t div64;
    volatile uint32_t settle;
    if (n > 2)
        return;
    b = UART_BASE(n);
    u->base = b;
    u->irq = uart_irq[n];
    u->tx_head = u->tx_tail = 0;
    u->rx_head = u->rx_tail = 0;
    u->rx_dropped = u->rx_errors = 0;
    SYSCTL_RCGC1 |= RCGC1_UART(n);
    settle = SYSCTL_RCGC1;
    (void)settle;
    uart_pins(n);
    UART_CTL(b) = 0;
    /* divisor in 1/64ths: sysclk / (16 * baud), rounded (230400 baud from
     * 50 MHz: 868 = IBRD 13, FBRD 36, 0.03 % off) */
    div64 = (sysclk_hz * 4u + baud / 2u) / baud;
    UART_IBRD(b) = div64 >> 6;
    UART_FBRD(b) = div64 & 63u;
    UART_LCRH(b) = UART_LCRH_WLEN8 | UART_LCRH_FEN; /* 8N1, FIFOs (writes IBRD/FBRD too) */
    UART_IFLS(b) = (2u << 3) | (2u << 0);           /* RX at 1/2, TX at 1/2 */
    UART_ICR(b) = 0x7FFu;
    UART_IM(b) = UART_INT_RX | UART_INT_RT | UART_INT_ERR;
    UART_CTL(b) = UART_CTL_UARTEN | UART_CTL_TXE | UART_CTL_RXE;
    tp_lm3s_irq_enable(u->irq);
}

/* Move ring bytes into the FIFO while it has room; the TX interrupt stays
 * enabled while the ring holds bytes.  Called by the interrupt, or by the
 * main loop with this UART's interrupt masked. */
static void uart_fill(tp_lm3s_uart *u)
{
    uintptr_t b = u->base;
    uint16_t tail = u->tx_tail;
    const uint16_t head = u->tx_head;
    while (tail != head && !(UART_FR(b) & UART_FR_TXFF)) {
        UART_DR(b) = u->tx[tail];
        tail = (uint16_t)((tail + 1u) & TXM);
    }
    u->tx_tail = tail;
    if (tail != head)
        UART_IM(b) |= UART_INT_TX;
    else
        UART_IM(b) &= ~UART_INT_TX;
}

void tp_lm3s_uart_isr(tp_lm3s_uart *u)
{
    uintptr_t b = u->base;
    uint32_t mis = UART_MIS(b);
    UART_ICR(b) = mis;
    if (mis & (UART_INT_RX | UART_INT_RT | UART_INT_ERR)) {
        uint16_t head = u->rx_head;
        while (!(UART_FR(b) & UART_FR_RXFE)) {
            uint32_t d = UART_DR(b);
            uint16_t next = (uint16_t)((head + 1u) & RXM);
            if (d & 0xF00u) { /* FE, PE, BE, OE: the byte is not kept */
                u->rx_errors++;
                UART_ECR(b) = 0;
                continue;
            }
            if (next == u->rx_tail) {
                u->rx_dropped++;
                continue;
            }
            u->rx[head] = (uint8_t)d;
            head = next;
        }
        u->rx_head = head;
    }
    uart_fill(u);
}

size_t tp_lm3s_uart_room(void *ctx)
{
    const tp_lm3s_uart *u = (const tp_lm3s_uart *)ctx;
    return (size_t)((u->tx_tail - u->tx_head - 1u) & TXM);
}

void tp_lm3s_uart_write(void *ctx, const uint8_t *data, size_t len)
{
    tp_lm3s_uart *u = (tp_lm3s_uart *)ctx;
    uint16_t head = u->tx_head;
    size_t room = tp_lm3s_uart_room(u), i;
    if (len > room)
        len = room; /* the caller asked for room first; never block */
    for (i = 0; i < len; i++) {
        u->tx[head] = data[i];
        head = (uint16_t)((head + 1u) & TXM);
    }
    u->tx_head = head;
    /* prime the FIFO: the TX interrupt comes when the FIFO drains past its
     * level, so someone must put the first bytes in */
    tp_lm3s_irq_disable(u->irq);
    uart_fill(u);
    tp_lm3s_irq_enable(u->irq);
}

void tp_lm3s_uart_rx_deliver(tp_lm3s_uart *u, void (*fn)(void *ctx, const uint8_t *d, size_t n),
                             void *ctx)
{
    const uint16_t head = u->rx_head;
    uint16_t tail = u->rx_tail;
    if (tail == head)
        return;
    if (head < tail) { /* wrapped: the run up to the end first */
        fn(ctx, u->rx + tail, (size_t)(TP_LM3S_UART_RX_LEN - tail));
        tail = 0;
    }
    if (head > tail)
        fn(ctx, u->rx + tail, (size_t)(head - tail));
    u->rx_tail = head;
}

void tp_lm3s_uart_poll_write(uintptr_t base, const uint8_t *data, size_t len)
{
    size_t i;
    for (i = 0; i < len; i++) {
        uint32_t wait = 100000u; /* > 16 bytes at 230400 baud at 50 MHz */
        while ((UART_FR(base) & UART_FR_TXFF) && --wait)
            ;
        UART_DR(base) = data[i];
    }
    for (i = 0; i < 200000u && (UART_FR(base) & UART_FR_BUSY); i++)
        ;
}

void tp_lm3s_uart_flush(tp_lm3s_uart *u)
{
    uint16_t tail = u->tx_tail;
    while (tail != u->tx_head) {
        tp_lm3s_uart_poll_write(u->base, &u->tx[tail], 1);
        tail = (uint16_t)((tail + 1u) & TXM);
    }
    u->tx_tail = tail;
}
