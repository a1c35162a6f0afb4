/*
 * lm3s_regs.h - the registers of the TI Stellaris LM3S parts (LM3S8962 on
 * the r-one, LM3S6965 under QEMU) and of the Cortex-M3 core that the LM3S
 * board layer uses.  Addresses and bits from the LM3S8962 data sheet and
 * the ARMv7-M architecture reference; only what this layer touches.
 */
#ifndef TP_LM3S_REGS_H
#define TP_LM3S_REGS_H

#include <stdint.h>

#define TP_REG(addr) (*(volatile uint32_t *)(uintptr_t)(addr))

/* ---- system control (0x400FE000) ----------------------------------------- */
#define SYSCTL_BASE 0x400FE000u
#define SYSCTL_DID0 TP_REG(SYSCTL_BASE + 0x000u)
#define SYSCTL_RIS TP_REG(SYSCTL_BASE + 0x050u)
#define SYSCTL_MISC TP_REG(SYSCTL_BASE + 0x058u) /* write 1: clear */
#define SYSCTL_RESC TP_REG(SYSCTL_BASE + 0x05Cu)
#define SYSCTL_RCC TP_REG(SYSCTL_BASE + 0x060u)
#define SYSCTL_RCC2 TP_REG(SYSCTL_BASE + 0x070u)
#define SYSCTL_RCGC0 TP_REG(SYSCTL_BASE + 0x100u)
#define SYSCTL_RCGC1 TP_REG(SYSCTL_BASE + 0x104u)
#define SYSCTL_RCGC2 TP_REG(SYSCTL_BASE + 0x108u)
#define SYSCTL_USER0 TP_REG(SYSCTL_BASE + 0x1E0u) /* MAC bytes 0..2 (factory) */
#define SYSCTL_USER1 TP_REG(SYSCTL_BASE + 0x1E4u) /* MAC bytes 3..5 */

#define SYSCTL_RIS_PLLLRIS (1u << 6)

#define RCC_MOSCDIS (1u << 0)
#define RCC_IOSCDIS (1u << 1)
#define RCC_OSCSRC_MASK (3u << 4) /* 0: main oscillator */
#define RCC_XTAL_SHIFT 6
#define RCC_XTAL_MASK (0xFu << RCC_XTAL_SHIFT)
#define RCC_BYPASS (1u << 11)
#define RCC_OEN (1u << 12) /* 1: PLL output disabled (set at reset) */
#define RCC_PWRDN (1u << 13)
#define RCC_USESYSDIV (1u << 22)
#define RCC_SYSDIV_SHIFT 23
#define RCC_SYSDIV_MASK (0xFu << RCC_SYSDIV_SHIFT)
#define RCC2_USERCC2 (1u << 31)

#define RCGC0_WDT (1u << 3)
#define RCGC1_UART(n) (1u << (n))
#define RCGC1_SSI0 (1u << 4)
#define RCGC1_TIMER(n) (1u << (16 + (n)))
#define RCGC2_GPIO(port) (1u << (port)) /* 0 = A .. 6 = G */

/* ---- GPIO (port A at 0x40004000, B +0x1000 .. D; E.. at 0x40024000) ------ */
#define GPIO_BASE(port)                                    \
    ((port) < 4 ? 0x40004000u + 0x1000u * (uint32_t)(port) \
                : 0x40024000u + 0x1000u * (uint32_t)((port)-4))
#define GPIO_DATA_ALL(b) TP_REG((b) + 0x3FCu)
#define GPIO_DIR(b) TP_REG((b) + 0x400u)
#define GPIO_IS(b) TP_REG((b) + 0x404u)
#define GPIO_IBE(b) TP_REG((b) + 0x408u)
#define GPIO_IEV(b) TP_REG((b) + 0x40Cu)
#define GPIO_IM(b) TP_REG((b) + 0x410u)
#define GPIO_MIS(b) TP_REG((b) + 0x418u)
#define GPIO_ICR(b) TP_REG((b) + 0x41Cu)
#define GPIO_AFSEL(b) TP_REG((b) + 0x420u)
#define GPIO_PUR(b) TP_REG((b) + 0x510u)
#define GPIO_DEN(b) TP_REG((b) + 0x51Cu)

/* ---- UART (PL011): UART0 at 0x4000C000, UARTn at + n * 0x1000 ------------- */
#define UART_BASE(n) (0x4000C000u + 0x1000u * (uint32_t)(n))
#define UART_DR(b) TP_REG((b) + 0x000u)
#define UART_ECR(b) TP_REG((b) + 0x004u)
#define UART_FR(b) TP_REG((b) + 0x018u)
#define UART_IBRD(b) TP_REG((b) + 0x024u)
#define UART_FBRD(b) TP_REG((b) + 0x028u)
#define UART_LCRH(b) TP_REG((b) + 0x02Cu)
#define UART_CTL(b) TP_REG((b) + 0x030u)
#define UART_IFLS(b) TP_REG((b) + 0x034u)
#define UART_IM(b) TP_REG((b) + 0x038u)
#define UART_RIS(b) TP_REG((b) + 0x03Cu)
#define UART_MIS(b) TP_REG((b) + 0x040u)
#define UART_ICR(b) TP_REG((b) + 0x044u)

#define UART_FR_BUSY (1u << 3)
#define UART_FR_RXFE (1u << 4)
#define UART_FR_TXFF (1u << 5)
#define UART_FR_TXFE (1u << 7)
#define UART_LCRH_FEN (1u << 4)
#define UART_LCRH_WLEN8 (3u << 5)
#define UART_CTL_UARTEN (1u << 0)
#define UART_CTL_TXE (1u << 8)
#define UART_CTL_RXE (1u << 9)
#define UART_INT_RX (1u << 4)
#define UART_INT_TX (1u << 5)
#define UART_INT_RT (1u << 6)
#define UART_INT_ERR (0xFu << 7) /* FE, PE, BE, OE */

/* ---- watchdog WDT0 (0x40000000) ------------------------------------------ */
#define WDT_BASE 0x40000000u
#define WDT_LOAD TP_REG(WDT_BASE + 0x000u)
#define WDT_VALUE TP_REG(WDT_BASE + 0x004u)
#define WDT_CTL TP_REG(WDT_BASE + 0x008u)
#define WDT_ICR TP_REG(WDT_BASE + 0x00Cu)
#define WDT_RIS TP_REG(WDT_BASE + 0x010u)
#define WDT_TEST TP_REG(WDT_BASE + 0x418u)
#define WDT_LOCK TP_REG(WDT_BASE + 0xC00u)
#define WDT_CTL_INTEN (1u << 0)
#define WDT_CTL_RESEN (1u << 1)
#define WDT_TEST_STALL (1u << 8)
#define WDT_UNLOCK_KEY 0x1ACCE551u

/* ---- Cortex-M3 core ------------------------------------------------------ */
#define SYST_CSR TP_REG(0xE000E010u)
#define SYST_RVR TP_REG(0xE000E014u)
#define SYST_CVR TP_REG(0xE000E018u)
#define SYST_CSR_ENABLE (1u << 0)
#define SYST_CSR_TICKINT (1u << 1)
#define SYST_CSR_CLKSOURCE (1u << 2) /* the processor clock */

#define NVIC_ISER(i) TP_REG(0xE000E100u + 4u * (uint32_t)(i))
#define NVIC_ICER(i) TP_REG(0xE000E180u + 4u * (uint32_t)(i))
#define NVIC_ICPR(i) TP_REG(0xE000E280u + 4u * (uint32_t)(i))
#define NVIC_IPR_BYTE(irq) (*(volatile uint8_t *)(uintptr_t)(0xE000E400u + (uint32_t)(irq)))

#define SCB_ICSR TP_REG(0xE000ED04u)
#define SCB_VTOR TP_REG(0xE000ED08u)
#define SCB_AIRCR TP_REG(0xE000ED0Cu)
#define SCB_CCR TP_REG(0xE000ED14u)
#define SCB_SHPR3 TP_REG(0xE000ED20u)
#define SCB_SHCSR TP_REG(0xE000ED24u)
#define SCB_CFSR TP_REG(0xE000ED28u)
#define SCB_HFSR TP_REG(0xE000ED2Cu)
#define SCB_MMFAR TP_REG(0xE000ED34u)
#define SCB_BFAR TP_REG(0xE000ED38u)

#define AIRCR_VECTKEY (0x05FAu << 16)
#define AIRCR_SYSRESETREQ (1u << 2)
#define CCR_DIV_0_TRP (1u << 4)
#define SHCSR_MEMFAULTENA (1u << 16)
#define SHCSR_BUSFAULTENA (1u << 17)
#define SHCSR_USGFAULTENA (1u << 18)

/* Interrupt numbers (vector = 16 + irq) of the LM3S8962. */
enum tp_lm3s_irq {
    TP_IRQ_GPIOA = 0,
    TP_IRQ_GPIOB = 1,
    TP_IRQ_GPIOC = 2,
    TP_IRQ_GPIOD = 3,
    TP_IRQ_GPIOE = 4,
    TP_IRQ_UART0 = 5,
    TP_IRQ_UART1 = 6,
    TP_IRQ_SSI0 = 7,
    TP_IRQ_I2C0 = 8,
    TP_IRQ_PWM_GEN0 = 10,
    TP_IRQ_PWM_GEN1 = 11,
    TP_IRQ_PWM_GEN2 = 12,
    TP_IRQ_QEI0 = 13,
    TP_IRQ_WDT = 18,
    TP_IRQ_TIMER0A = 19,
    TP_IRQ_TIMER1A = 21,
    TP_IRQ_TIMER1B = 22,
    TP_IRQ_GPIOF = 30,
    TP_IRQ_GPIOG = 31,
    TP_IRQ_UART2 = 33,
    TP_IRQ_QEI1 = 38,
    TP_IRQ_CAN0 = 39,
    TP_IRQ_ETH = 42,
    TP_IRQ_HIB = 43,
    TP_LM3S_IRQ_COUNT = 44
};

/* Priorities.  Every interrupt of the board layer uses one level, the
 * board level, so no handler nests in another.  One interrupt may run
 * above it, at the fast level: a sampling timer that must not wait behind
 * another handler's SPI traffic (the r-one's IR receivers are sampled
 * every 100 us).  A fast handler shares nothing with the board level but
 * single-producer queues and flags, and may pre-empt any board handler
 * (the stack report adds its frame on top of the deepest board handler's).
 * The LM3S implements 3 priority bits: lower numbers are more urgent. */
#define TP_LM3S_IRQ_PRIO 0xA0u
#define TP_LM3S_IRQ_PRIO_FAST 0x80u

static inline void tp_lm3s_irq_enable_at(unsigned irq, uint8_t prio)
{
    NVIC_IPR_BYTE(irq) = prio;
    NVIC_ISER(irq >> 5) = 1u << (irq & 31u);
}

static inline void tp_lm3s_irq_enable(unsigned irq)
{
    tp_lm3s_irq_enable_at(irq, TP_LM3S_IRQ_PRIO);
}

/* Mask every board-level interrupt (BASEPRI), leaving the fast level
 * running; returns what to restore.  For main-loop code that shares a
 * resource (the SPI bus) with board-level handlers: they never interrupt
 * each other, so only the main loop needs it.  Nests. */
static inline uint32_t tp_lm3s_board_mask(void)
{
    uint32_t old;
    __asm__ volatile("mrs %0, basepri" : "=r"(old)::"memory");
    __asm__ volatile("msr basepri_max, %0" ::"r"((uint32_t)TP_LM3S_IRQ_PRIO) : "memory");
    return old;
}

static inline void tp_lm3s_board_unmask(uint32_t old)
{
    __asm__ volatile("msr basepri, %0" ::"r"(old) : "memory");
}

static inline void tp_lm3s_irq_disable(unsigned irq)
{
    NVIC_ICER(irq >> 5) = 1u << (irq & 31u);
    __asm__ volatile("dsb\n\tisb" ::: "memory");
}

static inline void tp_lm3s_irq_off(void)
{
    __asm__ volatile("cpsid i" ::: "memory");
}

static inline void tp_lm3s_irq_on(void)
{
    __asm__ volatile("cpsie i" ::: "memory");
}

static inline void tp_lm3s_wfi(void)
{
    __asm__ volatile("wfi" ::: "memory");
}

#endif /* TP_LM3S_REGS_H */
