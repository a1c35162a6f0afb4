/* main.c - the ronebl stand-in (host/ronebl) on QEMU's lm3s6965evb, linked
 * at 0x3A000 with its own vector table, as ronebl is on an r-one (rbq.h
 * for the memory).  An application jumps here after writing a state into
 * the RAM state page; the stand-in prints its banners on UART0, runs the
 * state's mode (XMODEM into the RAM window; the HOST dialogue and a radio
 * that reaches nobody), then writes NORMAL and resets the processor (AIRCR
 * SYSRESETREQ: QEMU restarts the image at 0x0 and keeps RAM).  Polled
 * throughout, as ronebl is. */
#include <string.h>

#include "board.h"
#include "lm3s.h"
#include "rbq.h"
#include "ronebl.h"

static rb_loader loader;
static uint8_t text[RB_OUT_TEXT_MIN];
static uint8_t pkts[RB_OUT_PKTS_MIN * RB_PACKET];
static rb_out out;
static tp_flash_ops ops;

/* flash addresses -> SRAM: the program area's window, the state page */
static uint8_t *ram_of(uint32_t addr, uint32_t n)
{
    if (addr < RBQ_WINDOW_SIZE && RBQ_WINDOW_SIZE - addr >= n)
        return (uint8_t *)(uintptr_t)(RBQ_WINDOW + addr);
    if (addr >= TP_RONEBL_STATE_PAGE && addr - TP_RONEBL_STATE_PAGE + n <= TP_RONEBL_STATE_PAGE_SIZE)
        return (uint8_t *)(uintptr_t)(RBQ_PAGE + (addr - TP_RONEBL_STATE_PAGE));
    return 0;
}

static int q_erase(void *ctx, uint32_t addr)
{
    uint8_t *p = ram_of(addr, RB_PAGE);
    (void)ctx;
    if (p == 0 || addr % RB_PAGE != 0)
        return -1;
    memset(p, 0xFF, RB_PAGE);
    return 0;
}

static int q_program(void *ctx, uint32_t addr, uint32_t word)
{
    uint8_t *p = ram_of(addr, 4);
    (void)ctx;
    if (p == 0 || (addr & 3u) != 0)
        return -1;
    *(volatile uint32_t *)(void *)p &= word; /* bits only go 1 -> 0 */
    return 0;
}

static void q_read(void *ctx, uint32_t addr, uint8_t *dst, uint32_t n)
{
    const uint8_t *p = ram_of(addr, n);
    (void)ctx;
    if (p != 0)
        memcpy(dst, p, n);
    else
        memset(dst, 0xFF, n); /* outside the window: reads erased */
}

static void flush(void)
{
    tpb_uart_send(out.text, out.text_len);
    out.text_len = 0;
    out.pkt_len = 0; /* the radio reaches nobody under QEMU */
}

int main(void)
{
    const uint32_t sysclk = tp_lm3s_clock_init(TP_LM3S_XTAL_8MHZ, 8000000u, 0);
    int c;
    tpb_uart_init(sysclk, TP_RONEBL_BAUD);
    tpb_ms_init(sysclk);
    ops.erase = q_erase;
    ops.program = q_program;
    ops.read = q_read;
    out.text = text;
    out.text_cap = sizeof text;
    out.pkts = pkts;
    out.pkt_cap = RB_OUT_PKTS_MIN;
    rb_start(&loader, &ops, TP_RONEBL_RADIO_ID_DEFAULT, tpb_ms(), &out);
    flush();
    for (;;) {
        while ((c = tpb_uart_getc()) >= 0) {
            rb_byte(&loader, (uint8_t)c, tpb_ms(), &out);
            flush();
        }
        rb_poll(&loader, tpb_ms(), &out);
        flush();
        if (loader.mode == RB_M_RESET) {
            if (loader.state == TP_RONEBL_STATE_XMODEM)
                *(volatile uint32_t *)(uintptr_t)RBQ_XMODEM_END = loader.xm.addr;
            tpb_uart_drain();
            tp_lm3s_reset(); /* the bottom board's power cycle, as far as QEMU goes */
        }
    }
}
