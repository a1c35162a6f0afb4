/* testapp.c - a test application at 0x0 for the ronebl stand-in under
 * QEMU (rbq.h), in place of the robot's: it answers the console commands
 * bx, bh and br as roneos and the tripatrol image do, with the image's own
 * hand-over (tp_lm3s_ronebl_enter: the RAM state page written, the jump to
 * 0x3A000), and once the stand-in's XMODEM has
 * put an image into the RAM window, it sends a HELLO record every 500 ms
 * (framed as a robot's log) with the protocol hash of the identity block
 * it finds there and the length and zlib CRC-32 of what the window holds. */
#include <string.h>

#include "board.h"
#include "lm3s.h"
#include "rbq.h"
#include "tripatrol/bootimage.h"
#include "tripatrol/frame.h"
#include "tripatrol/logrec.h"
#include "tripatrol/ronebl.h"

static uint32_t rd32(uint32_t addr)
{
    return *(const volatile uint32_t *)(uintptr_t)addr;
}

static void hello(uint32_t len, uint32_t crc, uint32_t hash, uint8_t version, uint8_t seq)
{
    tp_log_rec r;
    uint8_t rec[TP_LOG_MAX_LEN], wire[TP_FRAME_MAX_WIRE + 1];
    size_t n;
    memset(&r, 0, sizeof r);
    r.type = TP_LOG_HELLO;
    r.robot = TP_RONEBL_RADIO_ID_DEFAULT;
    r.seq = seq;
    r.u.hello.version = version;
    r.u.hello.hash = hash;
    r.u.hello.round_ms = 500;
#if TP_LOG_HELLO_LEN >= 25
    r.u.hello.image_len = len;
    r.u.hello.image_crc = crc;
#else
    (void)len;
    (void)crc;
#endif
    n = tp_log_encode(&r, rec, sizeof rec);
    wire[0] = 0; /* ends whatever text came before: the frame stands alone */
    n = n ? tp_frame_encode(rec, n, wire + 1, sizeof wire - 1) : 0;
    if (n > 0)
        tpb_uart_send(wire, (uint32_t)n + 1u);
}

int main(void)
{
    const uint32_t sysclk = tp_lm3s_clock_init(TP_LM3S_XTAL_8MHZ, 8000000u, 0);
    const uint32_t end = rd32(RBQ_XMODEM_END);
    uint32_t len = 0, crc = 0, hash = 0, a, next = 0;
    uint8_t version = 0, has_id = 0, seq = 0;
    char line[TP_RONEBL_LINE_MAX + 1];
    uint32_t n = 0;
    int c;
    tpb_uart_init(sysclk, TP_RONEBL_BAUD);
    tpb_ms_init(sysclk);
    if (rd32(RBQ_STATE_WORD) == TP_RONEBL_STATE_NORMAL && end > 0 && end <= RBQ_WINDOW_SIZE) {
        len = end;
        crc = tp_crc32(0, (const uint8_t *)(uintptr_t)RBQ_WINDOW, len);
        for (a = 0; a + TP_IMAGE_ID_SIZE <= len && !has_id; a += 4u)
            if (rd32(RBQ_WINDOW + a) == TP_IMAGE_ID_MAGIC) {
                has_id = 1;
                version = *(const volatile uint8_t *)(uintptr_t)(RBQ_WINDOW + a + TP_IMAGE_ID_PROTO_VERSION_OFFSET);
                hash = rd32(RBQ_WINDOW + a + TP_IMAGE_ID_PROTO_HASH_OFFSET);
            }
    }
    tpb_uart_send((const uint8_t *)"testapp\r\n", 9);
    for (;;) {
        const uint32_t now = tpb_ms();
        if (has_id && (int32_t)(now - next) >= 0) {
            hello(len, crc, hash, version, seq++);
            next = now + 500u;
        }
        while ((c = tpb_uart_getc()) >= 0) {
            if (c != '\r' && c != '\n') {
                if (n < TP_RONEBL_LINE_MAX)
                    line[n++] = (char)c;
                continue;
            }
            if (n >= 2) {
                const uint32_t st = strncmp(line, TP_RONEBL_CMD_XMODEM, 2) == 0 ? TP_RONEBL_STATE_XMODEM
                                  : strncmp(line, TP_RONEBL_CMD_HOST, 2) == 0 ? TP_RONEBL_STATE_HOST
                                  : strncmp(line, TP_RONEBL_CMD_RECEIVE, 2) == 0 ? TP_RONEBL_STATE_RECEIVE
                                  : 0;
                if (st != 0) {
                    /* as the robot image hands over: its own code, over RAM */
                    tp_lm3s_ramflash rf;
                    tp_flash_ops ops;
                    tp_lm3s_ramflash_init(&rf, &ops, RBQ_PAGE, RBQ_PAGE + TP_RONEBL_STATE_PAGE_SIZE,
                                          TP_RONEBL_STATE_PAGE_SIZE);
                    tpb_uart_drain();
                    tp_lm3s_ronebl_enter(&ops, RBQ_PAGE, st, TP_RONEBL_APP_SUBNET_DEFAULT);
                }
            }
            n = 0;
        }
    }
}
