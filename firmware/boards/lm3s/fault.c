/* fault.c - the fault log record (lm3s.h): one TEXT record at level ERROR,
 * framed and written to a UART by polling. */
#include <string.h>

#include "lm3s.h"
#include "tripatrol/frame.h"
#include "tripatrol/logrec.h"

static size_t put_str(char *buf, size_t at, size_t cap, const char *s)
{
    while (*s && at + 1 < cap)
        buf[at++] = *s++;
    return at;
}

static size_t put_hex(char *buf, size_t at, size_t cap, uint32_t v)
{
    static const char digits[] = "0123456789abcdef";
    int shift;
    at = put_str(buf, at, cap, "0x");
    for (shift = 28; shift >= 0; shift -= 4)
        if (at + 1 < cap)
            buf[at++] = digits[(v >> shift) & 0xFu];
    return at;
}

size_t tp_lm3s_fault_text(const tp_lm3s_fault *f, char *buf, size_t cap)
{
    static const char *const names[] = {"exc",  "pc",   "lr",    "psr", "sp",
                                        "cfsr", "hfsr", "mmfar", "bfar"};
    uint32_t v[9];
    size_t at, i;
    if (cap == 0)
        return 0;
    v[0] = f->exc;
    v[1] = f->pc;
    v[2] = f->lr;
    v[3] = f->psr;
    v[4] = f->sp;
    v[5] = f->cfsr;
    v[6] = f->hfsr;
    v[7] = f->mmfar;
    v[8] = f->bfar;
    at = put_str(buf, 0, cap, f->frame_ok ? "fault" : "fault (no frame)");
    for (i = 0; i < 9; i++) {
        if (!f->frame_ok && i >= 1 && i <= 3)
            continue;
        at = put_str(buf, at, cap, " ");
        at = put_str(buf, at, cap, names[i]);
        at = put_str(buf, at, cap, "=");
        at = put_hex(buf, at, cap, v[i]);
    }
    buf[at] = '\0';
    return at;
}

void tp_lm3s_fault_emit(const tp_lm3s_fault *f, uintptr_t uart_base, tp_robot_id robot,
                        tp_time round, uint8_t seq)
{
    tp_log_rec rec;
    uint8_t raw[TP_LOG_TEXT_LEN(160)];
    uint8_t wire[TP_LOG_TEXT_LEN(160) + 8];
    static const uint8_t flush = 0;
    size_t len, n;

    memset(&rec, 0, sizeof rec);
    rec.type = TP_LOG_TEXT;
    rec.robot = robot;
    rec.round = round;
    rec.seq = seq;
    rec.u.text.level = TP_LOG_ERROR;
    rec.u.text.text_len = (uint8_t)tp_lm3s_fault_text(f, rec.u.text.text, 160);
    len = tp_log_encode(&rec, raw, sizeof raw);
    if (len == 0)
        return;
    n = tp_frame_encode(raw, len, wire, sizeof wire);
    if (n == 0)
        return;
    tp_lm3s_uart_poll_write(uart_base, &flush, 1);
    tp_lm3s_uart_poll_write(uart_base, wire, n);
}
