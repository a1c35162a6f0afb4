/* io.c - the QEMU tether board's UARTs, tick counter and exit (board.h), on
 * the shared LM3S layer (lm3s.h, lm3s_regs.h). */
#include "board.h"

#include "lm3s.h"
#include "lm3s_regs.h"

/* The UART interrupts only wake the main loop: they mask themselves and the
 * main loop reads the FIFOs. */
void tp_lm3s_isr_uart0(void)
{
    UART_IM(UART_BASE(0)) = 0;
}
void tp_lm3s_isr_uart1(void)
{
    UART_IM(UART_BASE(1)) = 0;
}

static void qb_fault(const tp_lm3s_fault *f)
{
    /* the fault as a log record on UART0, then QEMU exits with status 1,
     * which the host reports (a reset would look like a new robot) */
    tp_lm3s_fault_emit(f, UART_BASE(0), 0xFFFEu, 0, 0);
    qb_exit(0);
}

static void qb_uart_init(unsigned n)
{
    const uint32_t b = UART_BASE(n);
    SYSCTL_RCGC1 |= RCGC1_UART(n);
    SYSCTL_RCGC2 |= RCGC2_GPIO(n == 0 ? 0 : 3); /* pins on GPIO A (UART0), D (UART1) */
    UART_CTL(b) = 0;
    UART_IBRD(b) = 27; /* 115200 baud at 50 MHz (QEMU does not pace) */
    UART_FBRD(b) = 8;
    UART_LCRH(b) = UART_LCRH_WLEN8 | UART_LCRH_FEN;
    UART_IM(b) = 0;
    UART_ICR(b) = 0x7FFu;
    UART_CTL(b) = UART_CTL_RXE | UART_CTL_TXE | UART_CTL_UARTEN;
    tp_lm3s_irq_enable(n == 0 ? TP_IRQ_UART0 : TP_IRQ_UART1);
}

void qb_init(void)
{
    (void)tp_lm3s_clock_init(TP_LM3S_XTAL_8MHZ, 8000000u, NULL);
    SYST_RVR = QB_TICK_MASK;
    SYST_CVR = 0;
    SYST_CSR = SYST_CSR_CLKSOURCE | SYST_CSR_ENABLE; /* no interrupt */
    qb_uart_init(0);
    qb_uart_init(1);
    tp_lm3s_fault_hook = qb_fault;
}

uint32_t qb_ticks(void)
{
    return SYST_CVR;
}

void qb_uart_write(unsigned n, const uint8_t *data, size_t len)
{
    const uint32_t b = UART_BASE(n);
    while (len-- > 0) {
        while (UART_FR(b) & UART_FR_TXFF)
            ;
        UART_DR(b) = *data++;
    }
}

int qb_uart_getc(unsigned n)
{
    const uint32_t b = UART_BASE(n);
    if (UART_FR(b) & UART_FR_RXFE)
        return -1;
    return (int)(UART_DR(b) & 0xFFu);
}

void qb_wait_rx(void)
{
    tp_lm3s_irq_off();
    /* a receive interrupt left asserted by bytes already read must not wake
     * us: clear it, then look at the FIFOs (a byte arriving after the clear
     * either shows in them or asserts the interrupt anew) */
    UART_ICR(UART_BASE(0)) = UART_INT_RX | UART_INT_RT;
    UART_ICR(UART_BASE(1)) = UART_INT_RX | UART_INT_RT;
    if ((UART_FR(UART_BASE(0)) & UART_FR(UART_BASE(1)) & UART_FR_RXFE) != 0) {
        UART_IM(UART_BASE(0)) = UART_INT_RX;
        UART_IM(UART_BASE(1)) = UART_INT_RX;
        tp_lm3s_wfi();
    }
    tp_lm3s_irq_on(); /* the handler runs here */
    UART_IM(UART_BASE(0)) = 0;
    UART_IM(UART_BASE(1)) = 0;
}

uint32_t qb_stack_size(void)
{
    return (uint32_t)((uintptr_t)__stack_top - (uintptr_t)__stack_bottom);
}

uint32_t qb_stack_used(void)
{
    return qb_stack_size() - tp_lm3s_stack_unused();
}

void qb_exit(int ok)
{
    /* semihosting SYS_EXIT: ADP_Stopped_ApplicationExit or RunTimeErrorUnknown */
    register uint32_t r0 __asm__("r0") = 0x18;
    register uint32_t r1 __asm__("r1") = ok ? 0x20026u : 0x20023u;
    __asm__ volatile("bkpt 0xAB" : : "r"(r0), "r"(r1) : "memory");
    for (;;)
        ;
}
