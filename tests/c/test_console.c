/* test_console.c - the r-one's console commands on the log UART
 * (tripatrol/console.h) and the hand-over's portable half
 * (tripatrol/ronebl.h): which lines are commands, that host command frames
 * never read as one, the PROGRAM_TIME decision, the state page's write. */
#include <stdio.h>
#include <string.h>

#include "check.h"
#include "tripatrol/logcodec.h"
#include "tripatrol/bootproto.h"
#include "tripatrol/console.h"
#include "tripatrol/frame.h"
#include "tripatrol/logrec.h"
#include "tripatrol/ronebl.h"

/* Feed a string; the last non-zero answer (or 0), and how many there were. */
static int feed(tp_console *c, const char *s, size_t n, int *count)
{
    int last = 0;
    size_t i;
    *count = 0;
    for (i = 0; i < n; i++) {
        const int m = tp_console_byte(c, (uint8_t)s[i]);
        if (m) {
            last = m;
            (*count)++;
        }
    }
    return last;
}

static void test_console_lines(void)
{
    static const struct {
        const char *text;
        int mode; /* 1 + the loader mode, 0: none */
        size_t len; /* 0: strlen(text) */
    } cases[] = {
        {"bx\r", 1 + TP_LOG_LOADER_XMODEM, 0},
        {"bh\n", 1 + TP_LOG_LOADER_HOST, 0},
        {"br\r\n", 1 + TP_LOG_LOADER_RECEIVE, 0},
        {"\n\rbx\n", 1 + TP_LOG_LOADER_XMODEM, 0}, /* empty lines first */
        {"garbage\rbh\r", 1 + TP_LOG_LOADER_HOST, 0},
        {"bx", 0, 0},        /* not ended yet */
        {"bxx\r", 0, 0},     /* longer than a command */
        {"abx\r", 0, 0},     /* not at the line's start */
        {" bx\r", 0, 0},
        {"Bx\r", 0, 0},      /* case matters, as on the r-one */
        {"bz\r", 0, 0},
        {"b\r", 0, 0},
        {"bx\x00", 0, 3}, /* a frame delimiter ends a line, it is not a line end */
    };
    unsigned k;
    for (k = 0; k < sizeof cases / sizeof cases[0]; k++) {
        tp_console c;
        int count;
        tp_console_init(&c);
        CHECK_EQ(feed(&c, cases[k].text, cases[k].len ? cases[k].len : strlen(cases[k].text), &count),
                 cases[k].mode);
        CHECK_EQ(count, cases[k].mode ? 1 : 0);
    }
    {
        /* after a frame's delimiter a line starts again */
        tp_console c;
        int count;
        static const char s[] = {0x05, 0x11, 0x22, 0x33, 0x44, 0x00, 'b', 'r', '\r'};
        tp_console_init(&c);
        CHECK_EQ(feed(&c, s, sizeof s, &count), 1 + TP_LOG_LOADER_RECEIVE);
        CHECK_EQ(count, 1);
    }
}

/* Every host command frame a host sends (each after a 0x00), over every
 * robot id a deployment uses and every token, read by the console: never
 * a command.  (COBS keeps 0x00 out of a frame, and the first byte after a
 * delimiter is a code byte far below 'b' for frames this short.) */
static void test_command_frames_never_console(void)
{
    static const uint8_t types[] = {TP_LOG_CMD_HELLO_REQ, TP_LOG_CMD_PING, TP_LOG_CMD_SET_LOG,
                                    TP_LOG_CMD_ENTER_LOADER};
    unsigned t, robot, token, frames = 0, hits = 0;
    for (t = 0; t < sizeof types; t++)
        for (robot = 0; robot <= 256; robot++)
            for (token = 0; token < 256; token++) {
                tp_log_cmd c;
                uint8_t rec[16], wire[TP_FRAME_MAX_WIRE + 1];
                size_t n, w, i;
                tp_console con;
                memset(&c, 0, sizeof c);
                c.type = types[t];
                c.robot = (uint16_t)(robot == 256 ? TP_ROBOT_NONE : robot);
                c.token = (uint8_t)token;
                if (c.type == TP_LOG_CMD_SET_LOG) { /* periods from the token's bits */
                    c.u.set_log.event = (uint8_t)(token & 1u);
                    c.u.set_log.round = (uint8_t)((token >> 1) & 1u);
                    c.u.set_log.round_period = (uint8_t)token;
                    c.u.set_log.drops_period = (uint8_t)(token ^ 0x5Au);
                    c.u.set_log.hello_period = (uint8_t)(255u - token);
                } else if (c.type == TP_LOG_CMD_ENTER_LOADER) {
                    c.u.enter_loader.mode = (uint8_t)(token & 3u);
                }
                n = tp_log_cmd_encode(&c, rec, sizeof rec);
                CHECK(n > 0);
                wire[0] = 0x00;
                w = tp_frame_encode(rec, n, wire + 1, sizeof wire - 1);
                CHECK(w > 0);
                tp_console_init(&con);
                for (i = 0; i < w + 1; i++)
                    if (tp_console_byte(&con, wire[i]))
                        hits++;
                frames++;
            }
    CHECK_EQ(hits, 0);
    CHECK(frames == 4u * 257u * 256u);
    printf("  %u host command frames read as console text: %u commands\n", frames, hits);
}

static void test_program_time(void)
{
    uint8_t p[32];
    memset(p, 0, sizeof p);
    p[0] = TP_RONEBL_TYPE_PROGRAM_TIME | (1u << TP_RONEBL_RADIO_SUBNET_SHIFT); /* subnet 1 */
    p[1] = 10;
    p[2] = 20;
    p[3] = 99; /* the host's id */
    CHECK_EQ(tp_ronebl_program_time(p, 32, 10, 1), 1 + TP_LOG_LOADER_RECEIVE);
    CHECK_EQ(tp_ronebl_program_time(p, 32, 20, 1), 1 + TP_LOG_LOADER_RECEIVE);
    CHECK_EQ(tp_ronebl_program_time(p, 32, 9, 1), 1 + TP_LOG_LOADER_LIMBO);  /* not in range */
    CHECK_EQ(tp_ronebl_program_time(p, 32, 21, 1), 1 + TP_LOG_LOADER_LIMBO);
    CHECK_EQ(tp_ronebl_program_time(p, 32, 300, 1), 1 + TP_LOG_LOADER_LIMBO); /* no 8-bit id */
    CHECK_EQ(tp_ronebl_program_time(p, 32, 15, 2), 1 + TP_LOG_LOADER_LIMBO);  /* another subnet */
    p[0] = TP_RONEBL_TYPE_PROGRAM_TIME; /* subnet 0: every robot's */
    CHECK_EQ(tp_ronebl_program_time(p, 32, 15, 2), 1 + TP_LOG_LOADER_RECEIVE);
    p[0] = TP_RONEBL_TYPE_PROGRAM_TIME_V9; /* another version's robots */
    CHECK_EQ(tp_ronebl_program_time(p, 32, 15, 0), 1 + TP_LOG_LOADER_LIMBO);
    p[0] = TP_RONEBL_TYPE_SEGMENTS; /* the loader's other packets: ignored */
    CHECK_EQ(tp_ronebl_program_time(p, 32, 15, 0), 0);
    p[0] = TP_RONEBL_TYPE_REBOOT;
    CHECK_EQ(tp_ronebl_program_time(p, 32, 15, 0), 0);
    p[0] = 12; /* a tripatrol link packet: length 12, header 0x51 */
    p[1] = 0x51;
    CHECK_EQ(tp_ronebl_program_time(p, 32, 15, 0), 0);
    p[0] = TP_RONEBL_TYPE_PROGRAM_TIME;
    CHECK_EQ(tp_ronebl_program_time(p, 31, 15, 0), 0); /* not a whole packet */
    CHECK_EQ(tp_ronebl_program_time(NULL, 32, 15, 0), 0);
}

/* A RAM flash with flash's rules, failing its n-th operation on request. */
static uint8_t fl[2048];
static int fl_ops, fl_fail_at;
static int fl_erase(void *ctx, uint32_t addr)
{
    (void)ctx;
    if (++fl_ops == fl_fail_at || addr % 1024u != 0 || addr >= sizeof fl)
        return -1;
    memset(fl + addr, 0xFF, 1024);
    return 0;
}
static int fl_program(void *ctx, uint32_t addr, uint32_t w)
{
    unsigned k;
    (void)ctx;
    if (++fl_ops == fl_fail_at || addr % 4u != 0 || addr + 4 > sizeof fl)
        return -1;
    for (k = 0; k < 4; k++)
        fl[addr + k] &= (uint8_t)(w >> (8 * k)); /* little-endian, bits only clear */
    return 0;
}
static void fl_read(void *ctx, uint32_t addr, uint8_t *dst, uint32_t n)
{
    (void)ctx;
    memcpy(dst, fl + addr, n);
}

static uint32_t le32(const uint8_t *p)
{
    return (uint32_t)p[0] | ((uint32_t)p[1] << 8) | ((uint32_t)p[2] << 16) | ((uint32_t)p[3] << 24);
}

static void test_state_page(void)
{
    tp_flash_ops ops = {fl_erase, fl_program, fl_read, NULL};
    const uint32_t page = 1024, sw = TP_RONEBL_STATE_WORD - TP_RONEBL_STATE_PAGE,
                   sn = TP_RONEBL_SUBNET_WORD - TP_RONEBL_STATE_PAGE;
    int k;
    CHECK_EQ(sw, 0x3FCu);
    CHECK_EQ(sn, 0x3F8u);
    memset(fl, 0x00, sizeof fl); /* a page with old words: erased first */
    fl_ops = 0;
    fl_fail_at = 0;
    CHECK_EQ(tp_ronebl_write_state(&ops, page, TP_RONEBL_STATE_XMODEM, 1), 0);
    CHECK_EQ(le32(fl + page + sw), TP_RONEBL_STATE_XMODEM);
    CHECK_EQ(le32(fl + page + sn), 1);
    CHECK_EQ(fl[page], 0xFF); /* the rest of the page erased */
    CHECK_EQ(fl_ops, 3);      /* one erase, two words, as the r-one does */
    for (k = 1; k <= 3; k++) { /* any operation failing: refused, never a partial state */
        memset(fl, 0x00, sizeof fl);
        fl_ops = 0;
        fl_fail_at = k;
        CHECK_EQ(tp_ronebl_write_state(&ops, page, TP_RONEBL_STATE_HOST, 1), -1);
    }
    fl_fail_at = 0;
    CHECK_EQ(tp_ronebl_state_of(TP_LOG_LOADER_XMODEM), TP_RONEBL_STATE_XMODEM);
    CHECK_EQ(tp_ronebl_state_of(TP_LOG_LOADER_HOST), TP_RONEBL_STATE_HOST);
    CHECK_EQ(tp_ronebl_state_of(TP_LOG_LOADER_RECEIVE), TP_RONEBL_STATE_RECEIVE);
    CHECK_EQ(tp_ronebl_state_of(TP_LOG_LOADER_LIMBO), TP_RONEBL_STATE_LIMBO);
    CHECK_EQ(tp_ronebl_state_of(4), 0);
    CHECK_EQ(tp_ronebl_write_state(NULL, page, 1, 1), -1);
}

int main(void)
{
    RUN(test_console_lines);
    RUN(test_command_frames_never_console);
    RUN(test_program_time);
    RUN(test_state_page);
    return check_report("test_console");
}
