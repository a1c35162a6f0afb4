/* uart_poll.c - UART0 (PL011) by polling for the boot loader (board.h).
 * The loader's protocols are stop-and-wait: the host never sends while the
 * loader writes flash, so the 16-byte FIFO is all the buffer it needs. */
#include "board.h"
#include "lm3s_regs.h"

#define U0 UART_BASE(0)
#define WAIT_POLLS 100000u /* > a FIFO's worth of bytes at 230400 baud and 50 MHz */

void tpb_uart_init(uint32_t sysclk_hz, uint32_t baud)
{
    volatile uint32_t settle;
    uint32_t div64;
    SYSCTL_RCGC1 |= RCGC1_UART(0);
    SYSCTL_RCGC2 |= RCGC2_GPIO(0);
    settle = SYSCTL_RCGC2; /* a few cycles before the blocks are touched */
    (void)settle;
    GPIO_AFSEL(GPIO_BASE(0)) |= 0x03u; /* PA0 U0Rx, PA1 U0Tx */
    GPIO_DEN(GPIO_BASE(0)) |= 0x03u;
    UART_CTL(U0) = 0;
    /* sysclk / (16 * baud) in 1/64ths, rounded: 230400 from 50 MHz is 13 + 36/64 */
    div64 = (sysclk_hz * 4u + baud / 2u) / baud;
    UART_IBRD(U0) = div64 >> 6;
    UART_FBRD(U0) = div64 & 63u;
    UART_LCRH(U0) = UART_LCRH_WLEN8 | UART_LCRH_FEN;
    UART_IM(U0) = 0;
    UART_ICR(U0) = 0x7FFu;
    UART_CTL(U0) = UART_CTL_UARTEN | UART_CTL_TXE | UART_CTL_RXE;
}

int tpb_uart_getc(void)
{
    while (!(UART_FR(U0) & UART_FR_RXFE)) {
        const uint32_t d = UART_DR(U0);
        if (d & 0xF00u) { /* FE, PE, BE, OE: not a byte the host sent */
            UART_ECR(U0) = 0;
            continue;
        }
        return (int)(d & 0xFFu);
    }
    return -1;
}

void tpb_uart_send(const uint8_t *data, uint32_t n)
{
    uint32_t i;
    for (i = 0; i < n; i++) {
        uint32_t wait = WAIT_POLLS;
        while ((UART_FR(U0) & UART_FR_TXFF) && --wait)
            ;
        UART_DR(U0) = data[i];
    }
}

void tpb_uart_drain(void)
{
    uint32_t i;
    for (i = 0; i < 20u * WAIT_POLLS && (UART_FR(U0) & UART_FR_BUSY); i++)
        ;
}
