/* console.c - the r-one's console commands on the log UART (tripatrol/console.h). */
#include "tripatrol/console.h"

#include "tripatrol/bootproto.h"
#include "tripatrol/logrec.h"

void tp_console_init(tp_console *c)
{
    c->n = 0; /* the start of the stream starts a line */
}

static int console_is(const tp_console *c, const char *cmd)
{
    return c->c[0] == (uint8_t)cmd[0] && c->c[1] == (uint8_t)cmd[1];
}

int tp_console_byte(tp_console *c, uint8_t b)
{
    int mode = 0;
    if (b == '\r' || b == '\n' || b == 0x00u) {
        if (b != 0x00u && c->n == 2) {
            if (console_is(c, TP_RONEBL_CMD_XMODEM))
                mode = 1 + TP_LOG_LOADER_XMODEM;
            else if (console_is(c, TP_RONEBL_CMD_HOST))
                mode = 1 + TP_LOG_LOADER_HOST;
            else if (console_is(c, TP_RONEBL_CMD_RECEIVE))
                mode = 1 + TP_LOG_LOADER_RECEIVE;
        }
        c->n = 0;
        return mode;
    }
    if (c->n < 2 && b >= 0x21u && b <= 0x7Eu)
        c->c[c->n++] = b;
    else
        c->n = 3; /* longer than a command, or not text: not one */
    return 0;
}
