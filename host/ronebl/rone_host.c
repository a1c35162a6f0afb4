/* rone_host.c - rone-host: a simulated r-one behind a serial port, for
 * testing `tripatrol flash --target rone` without a robot.
 *
 * What it stands in for: the robot's flash (a 256 KB file: the
 * application from 0, ronebl's region, the state page), its UART0 (TCP or
 * a pty, paced at a baud rate), ronebl (the stand-in of host/ronebl), the
 * bottom board's power cycle, and a running application reduced to what
 * the host meets: it answers the console commands bx, bh and br as roneos
 * and the tripatrol image do (write the state page, jump to ronebl) and
 * sends a HELLO record (framed as robots frame their log) every
 * --hello-ms, naming the protocol hash of the identity block it finds in
 * flash and the length and zlib CRC-32 of its image as it reads it there.
 * With --swarm, ronebl's radio reaches simulated robots (rb_world.h).
 * See usage() for options and the lines it prints.  POSIX; one thread. */
#define _XOPEN_SOURCE 700
#define _DEFAULT_SOURCE

#include <errno.h>
#include <poll.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "rb_world.h"
#include "ronebl.h"
#include "simwire.h"
#include "tripatrol/bootimage.h"
#include "tripatrol/frame.h"
#include "tripatrol/logrec.h"
#include "tripatrol/ronebl.h"

static void usage(FILE *to)
{
    fputs(
        "usage: rone-host --flash FILE (--listen PORT | --pty LINK) [options]\n"
        "\n"
        "A simulated r-one: its flash kept in FILE (256 KB, created erased if absent:\n"
        "0x00000 the application, 0x3A000 ronebl, 0x3FC00 the state page), its UART0\n"
        "on TCP 127.0.0.1:PORT or a pty.  Reset starts the application, a stand-in\n"
        "that answers bx, bh and br (the state page written, ronebl entered) and\n"
        "sends HELLO records when its flash holds an image with an identity block;\n"
        "ronebl is the stand-in of host/ronebl; after ronebl the robot is power-cycled.\n"
        "\n"
        "  --listen PORT | --pty LINK   the port (PORT 0: a free one)\n"
        "  --baud N            pace the wire as a UART at N baud (0: unpaced, default)\n"
        "  --id N              the robot's id (default 126, as an r-one without one)\n"
        "  --state S           start in ronebl in state S (xmodem, host, receive,\n"
        "                      limbo, normal), as if the application had jumped\n"
        "  --hello-ms N        the application's HELLO period (default 1000)\n"
        "  --power-ms N        how long a power cycle takes (default 200)\n"
        "  --nak-block K       the K-th XMODEM block to arrive is damaged once (NAKed)\n"
        "  --double-block K    ronebl writes the K-th good block twice, as it does when\n"
        "                      a block is sent again after a lost ACK\n"
        "  --drop-ack K        the ACK of the K-th good block is lost on the wire\n"
        "  --mute-after K      after the K-th good block the robot sends nothing more\n"
        "  --swarm N           N robots, ids 1..N, behind ronebl's radio (in their\n"
        "                      application until PROGRAM_TIME), their flash holding\n"
        "                      this robot's application as it was at start\n"
        "  --loss P            their radio's loss per packet and receiver (0)\n"
        "  --seed S            its seed (0)\n"
        "  --query-wait-ms N   ronebl's wait for a query's reply (boot.json's estimate)\n"
        "  --once              exit after the first power cycle that follows ronebl\n"
        "\n"
        "stdout, one line per event:\n"
        "  listening on PORT | pty LINK | connected | disconnected\n"
        "  app len=N crc=XXXXXXXX hello=yes|no   the application started\n"
        "  app blank                             nothing at 0x0: nothing runs or answers\n"
        "  command bx|bh|br                      it jumps to ronebl\n"
        "  ronebl xmodem|host|receive|limbo|normal|invalid\n"
        "  block K addr=0xADDR                   a good XMODEM block written\n"
        "  nak block K | double block K | drop ack K | mute\n"
        "  xmodem done | xmodem failed\n"
        "  host subnet=S ids=A-B                 the dialogue is over\n"
        "  robot ID finished|unfinished|limbo|app matches=0|1   (--swarm, the host done)\n"
        "  power cycle\n"
        "exit status: 0, 2 bad arguments or files.\n",
        to);
}

/* ---- options ------------------------------------------------------------------ */
typedef struct opts {
    const char *flash, *pty, *state;
    long listen, baud, id, hello_ms, power_ms, nak_block, double_block, drop_ack, mute_after;
    long swarm, seed, query_wait_ms;
    double loss;
    int once;
} opts;

static int fail(const char *what, const char *arg)
{
    return tp_simwire_fail("rone-host", what, arg);
}


static const char *STATES[] = {"xmodem", "host", "receive", "limbo", "normal"};
static const uint32_t STATE_WORDS[] = {TP_RONEBL_STATE_XMODEM, TP_RONEBL_STATE_HOST, TP_RONEBL_STATE_RECEIVE,
                                       TP_RONEBL_STATE_LIMBO, TP_RONEBL_STATE_NORMAL};

static int parse(int argc, char **argv, opts *o)
{
    int i;
    memset(o, 0, sizeof *o);
    o->listen = -1;
    o->id = TP_RONEBL_RADIO_ID_DEFAULT;
    o->hello_ms = 1000;
    o->power_ms = 200;
    for (i = 1; i < argc; i++) {
        const char *a = argv[i], *v = i + 1 < argc ? argv[i + 1] : NULL;
        long *n = NULL, lo = 0, hi = 0;
        if (strcmp(a, "--help") == 0 || strcmp(a, "-h") == 0) {
            usage(stdout);
            exit(0);
        } else if (strcmp(a, "--once") == 0) {
            o->once = 1;
            continue;
        } else if (strcmp(a, "--flash") == 0) {
            o->flash = v;
        } else if (strcmp(a, "--pty") == 0) {
            o->pty = v;
        } else if (strcmp(a, "--state") == 0) {
            o->state = v;
        } else if (strcmp(a, "--loss") == 0) {
            char *end;
            o->loss = v ? strtod(v, &end) : -1;
            if (v == NULL || *end != '\0' || !(o->loss >= 0 && o->loss < 1))
                return fail("--loss must be in [0, 1), not", v ? v : "nothing");
            i++;
            continue;
        } else if (strcmp(a, "--listen") == 0) {
            n = &o->listen, hi = 65535;
        } else if (strcmp(a, "--baud") == 0) {
            n = &o->baud, hi = 100000000;
        } else if (strcmp(a, "--id") == 0) {
            n = &o->id, hi = 255;
        } else if (strcmp(a, "--hello-ms") == 0) {
            n = &o->hello_ms, lo = 1, hi = 86400000;
        } else if (strcmp(a, "--power-ms") == 0) {
            n = &o->power_ms, hi = 86400000;
        } else if (strcmp(a, "--nak-block") == 0) {
            n = &o->nak_block, lo = 1, hi = 1000000;
        } else if (strcmp(a, "--double-block") == 0) {
            n = &o->double_block, lo = 1, hi = 1000000;
        } else if (strcmp(a, "--drop-ack") == 0) {
            n = &o->drop_ack, lo = 1, hi = 1000000;
        } else if (strcmp(a, "--mute-after") == 0) {
            n = &o->mute_after, lo = 1, hi = 1000000;
        } else if (strcmp(a, "--swarm") == 0) {
            n = &o->swarm, lo = 1, hi = 254;
        } else if (strcmp(a, "--seed") == 0) {
            n = &o->seed, hi = 2147483647;
        } else if (strcmp(a, "--query-wait-ms") == 0) {
            n = &o->query_wait_ms, lo = 1, hi = 60000;
        } else {
            return fail("unknown option (see --help)", a);
        }
        if (v == NULL)
            return fail("missing value for", a);
        if (n != NULL && tp_simwire_num(v, lo, hi, n) < 0)
            return fail("bad value for", a);
        i++;
    }
    if (o->flash == NULL)
        return fail("--flash FILE is needed", NULL);
    if ((o->listen >= 0) == (o->pty != NULL))
        return fail("give one of --listen PORT and --pty LINK", NULL);
    if (o->state != NULL) {
        size_t k;
        for (k = 0; k < sizeof STATES / sizeof STATES[0] && strcmp(o->state, STATES[k]) != 0; k++)
            ;
        if (k == sizeof STATES / sizeof STATES[0])
            return fail("--state must be xmodem, host, receive, limbo or normal, not", o->state);
    }
    return 0;
}

/* ---- the robot --------------------------------------------------------------------- */
enum { IN_APP = 0, IN_RONEBL, IN_POWER };

typedef struct robot {
    opts o;
    uint8_t *mem;
    tp_flash_ops ops;
    tp_simwire w;
    uint64_t t0_us;
    int where;                  /* IN_* */
    uint32_t power_at;          /* when the power comes back */
    /* the application */
    uint32_t image_len, image_crc, proto_hash;
    uint8_t proto_version, has_id;
    uint8_t blank;              /* nothing at 0x0: no application runs, nothing answers */
    uint32_t next_hello;
    uint8_t seq;
    char line[TP_RONEBL_LINE_MAX + 1];
    uint32_t line_len;
    /* ronebl */
    rb_loader l;
    uint8_t text[RB_OUT_TEXT_MIN * 4];
    uint8_t pkts[RB_OUT_PKTS_MIN * 2 * RB_PACKET];
    uint32_t last_written;      /* bytes the last XMODEM transfer wrote: the image's length */
    uint32_t blocks_seen;       /* block headers this transfer */
    uint32_t good_seen;
    int muted, host_said;
    /* the swarm */
    rb_world *world;
    void *world_mem;
    int ran_ronebl, exit_now;
} robot;

static uint32_t now_ms(const robot *r)
{
    return (uint32_t)((tp_simwire_now_us() - r->t0_us) / 1000u);
}

static uint32_t le32(const uint8_t *p)
{
    return (uint32_t)p[0] | (uint32_t)p[1] << 8 | (uint32_t)p[2] << 16 | (uint32_t)p[3] << 24;
}

/* The application as the flash holds it: its length (a sealed image's word
 * 7, else what the last XMODEM wrote, standing in for the length an image
 * knows from its link), its CRC over that, its identity block. */
static void app_start(robot *r)
{
    const uint32_t w7 = le32(r->mem + TP_TRAILER_LENGTH_VECTOR_OFFSET);
    uint32_t a, end;
    r->where = IN_APP;
    r->line_len = 0;
    r->image_len = (w7 != 0 && w7 != 0xFFFFFFFFu && w7 % 4u == 0 && w7 <= RB_PROGRAM_SIZE) ? w7 : r->last_written;
    r->image_crc = r->image_len ? tp_crc32(0, r->mem, r->image_len) : 0;
    end = r->image_len ? r->image_len : RB_PROGRAM_SIZE;
    r->has_id = 0;
    for (a = 0; a + TP_IMAGE_ID_SIZE <= end; a += 4u)
        if (le32(r->mem + a) == TP_IMAGE_ID_MAGIC) {
            r->has_id = 1;
            r->proto_version = r->mem[a + TP_IMAGE_ID_PROTO_VERSION_OFFSET];
            r->proto_hash = le32(r->mem + a + TP_IMAGE_ID_PROTO_HASH_OFFSET);
            break;
        }
    r->blank = le32(r->mem) == 0xFFFFFFFFu;
    if (r->blank)
        r->has_id = 0; /* a blank flash: nothing runs (only JTAG reaches ronebl then) */
    r->next_hello = now_ms(r);
    if (r->blank)
        printf("app blank\n");
    else
        printf("app len=%u crc=%08x hello=%s\n", (unsigned)r->image_len, (unsigned)r->image_crc,
               r->has_id ? "yes" : "no");
}

static void app_hello(robot *r)
{
    tp_log_rec rec;
    uint8_t buf[TP_LOG_MAX_LEN], wire[TP_FRAME_MAX_WIRE];
    size_t n;
    memset(&rec, 0, sizeof rec);
    rec.type = TP_LOG_HELLO;
    rec.robot = (tp_robot_id)r->o.id;
    rec.seq = r->seq++;
    rec.u.hello.version = r->proto_version;
    rec.u.hello.hash = r->proto_hash;
    rec.u.hello.round_ms = 500;
#if TP_LOG_HELLO_LEN >= 25
    rec.u.hello.image_len = r->image_len;
    rec.u.hello.image_crc = r->image_crc;
#endif
    n = tp_log_encode(&rec, buf, sizeof buf);
    n = n ? tp_frame_encode(buf, n, wire, sizeof wire) : 0;
    tp_simwire_put(&r->w, wire, (uint32_t)n);
}

static const char *mode_name(const rb_loader *l)
{
    switch (l->mode) {
    case RB_M_XMODEM: return "xmodem";
    case RB_M_DIALOG: return "host";
    case RB_M_REMOTE: return "receive";
    case RB_M_LIMBO: return "limbo";
    case RB_M_RESET: return "normal";
    default: return "invalid";
    }
}

static void send_out(robot *r, rb_out *out)
{
    if (!r->muted)
        tp_simwire_put(&r->w, out->text, out->text_len);
    out->text_len = 0;
}

static rb_out fresh_out(robot *r)
{
    rb_out o;
    memset(&o, 0, sizeof o);
    o.text = r->text;
    o.text_cap = sizeof r->text;
    o.pkts = r->pkts;
    o.pkt_cap = sizeof r->pkts / RB_PACKET;
    return o;
}

/* the application hands over: the state page, then ronebl from its start */
static void enter_ronebl(robot *r, uint32_t state)
{
    rb_out out = fresh_out(r);
    /* the robot's own code writes the state page (tripatrol/ronebl.h) */
    (void)tp_ronebl_write_state(&r->ops, TP_RONEBL_STATE_PAGE, state, TP_RONEBL_APP_SUBNET_DEFAULT);
    r->where = IN_RONEBL;
    r->ran_ronebl = 1;
    r->blocks_seen = r->good_seen = 0;
    r->host_said = 0;
    r->l.host.window_ms = (uint32_t)r->o.query_wait_ms;
    rb_start(&r->l, &r->ops, (uint8_t)r->o.id, now_ms(r), &out);
    printf("ronebl %s\n", mode_name(&r->l));
    send_out(r, &out);
}

static void power_cycle(robot *r)
{
    printf("power cycle\n");
    r->where = IN_POWER;
    r->muted = 0;
    r->power_at = now_ms(r) + (uint32_t)r->o.power_ms;
    r->w.rx_tail = r->w.rx_head; /* what was on the line while the power was off is gone */
    if (r->o.once && r->ran_ronebl)
        r->exit_now = 1;
}

static void app_byte(robot *r, uint8_t b)
{
    if (r->blank)
        return;
    if (b != '\r' && b != '\n') {
        if (r->line_len < TP_RONEBL_LINE_MAX)
            r->line[r->line_len++] = (char)b;
        return;
    }
    r->line[r->line_len] = '\0';
    if (r->line_len >= 2) {
        static const char *cmds[3] = {TP_RONEBL_CMD_XMODEM, TP_RONEBL_CMD_HOST, TP_RONEBL_CMD_RECEIVE};
        static const uint32_t st[3] = {TP_RONEBL_STATE_XMODEM, TP_RONEBL_STATE_HOST, TP_RONEBL_STATE_RECEIVE};
        int k;
        for (k = 0; k < 3; k++)
            if (strncmp(r->line, cmds[k], 2) == 0) {
                printf("command %s\n", cmds[k]);
                r->line_len = 0;
                enter_ronebl(r, st[k]);
                return;
            }
    }
    r->line_len = 0;
}

/* after ronebl took something: what it did, its end */
static void after_ronebl(robot *r, rb_out *out, uint32_t blocks_before, uint8_t mode_before)
{
    if (r->l.xm.blocks != blocks_before) {
        r->good_seen++;
        printf("block %u addr=0x%05x\n", (unsigned)r->good_seen, (unsigned)(r->l.xm.addr - r->l.xm.size));
        if (r->o.drop_ack == (long)r->good_seen && out->text_len > 0 &&
            out->text[out->text_len - 1] == TP_XM_ACK) {
            out->text_len--;
            printf("drop ack %u\n", (unsigned)r->good_seen);
        }
        if (r->o.double_block == (long)r->good_seen) {
            /* the block again, as if the host had sent it twice: its ACK nobody hears */
            uint8_t again[RB_XM_BLOCK_MAX + 4];
            rb_out none;
            uint32_t i, n = r->l.xm.size + 3u;
            memset(&none, 0, sizeof none);
            again[0] = r->l.xm.size == TP_XM_BLOCK_LARGE ? TP_XM_STX : TP_XM_SOH;
            memcpy(again + 1, r->l.xm.buf, n);
            for (i = 0; i <= n; i++)
                rb_xmodem_byte(&r->l.xm, &r->ops, again[i], now_ms(r), &none);
            printf("double block %u\n", (unsigned)r->good_seen);
        }
        if (r->o.mute_after == (long)r->good_seen) {
            send_out(r, out);
            r->muted = 1;
            printf("mute\n");
        }
    }
    if (mode_before == RB_M_XMODEM && r->l.mode != RB_M_XMODEM) {
        if (r->l.mode == RB_M_RESET) {
            r->last_written = r->l.xm.addr;
            printf("xmodem done\n");
        } else {
            printf("xmodem failed\n");
        }
    }
    if (mode_before == RB_M_DIALOG && r->l.mode == RB_M_HOST) {
        printf("host subnet=%u ids=%u-%u\n", (unsigned)r->l.subnet, (unsigned)r->l.host.id_min,
               (unsigned)r->l.host.id_max);
    }
    if (r->world != NULL && out->pkt_len > 0) {
        uint8_t rep[16 * RB_PACKET];
        rb_out replies;
        uint32_t k, n = out->pkt_len, j;
        memset(&replies, 0, sizeof replies);
        replies.pkts = rep;
        replies.pkt_cap = 16;
        for (k = 0; k < n; k++) {
            replies.pkt_len = 0;
            rb_world_air(r->world, out->pkts + (size_t)k * RB_PACKET, 1, now_ms(r), &replies);
            for (j = 0; j < replies.pkt_len; j++)
                rb_packet(&r->l, rep + (size_t)j * RB_PACKET, now_ms(r), out);
            n = out->pkt_len; /* an answer adds packets to send */
        }
    }
    out->pkt_len = 0;
    send_out(r, out);
    if (r->l.mode == RB_M_RESET) {
        if (r->world != NULL && mode_before != RB_M_RESET && r->l.state == TP_RONEBL_STATE_HOST) {
            int32_t i;
            for (i = 0; i < r->world->n; i++) {
                rb_world_info in;
                rb_world_robot(r->world, i, &in);
                /* matches: its program area is this robot's, byte for byte */
                printf("robot %d %s matches=%d\n", (int)in.id,
                       in.finished ? "finished" : in.where == RB_W_APP ? "app"
                       : in.mode == RB_M_LIMBO || (in.where == RB_W_REBOOTED && !in.finished) ? "limbo"
                       : "unfinished", memcmp(r->world->robot[i].mem, r->mem, RB_PROGRAM_SIZE) == 0);
            }
        }
        power_cycle(r);
    }
}

static void ronebl_byte(robot *r, uint8_t b)
{
    rb_out out = fresh_out(r);
    const uint32_t blocks = r->l.xm.blocks;
    const uint8_t mode = r->l.mode;
    if (mode == RB_M_XMODEM && r->l.xm.phase == RB_XM_WAIT && (b == TP_XM_SOH || b == TP_XM_STX))
        r->blocks_seen++;
    /* --nak-block: the block's checksum byte arrives damaged, once */
    if (mode == RB_M_XMODEM && r->l.xm.phase == RB_XM_BODY && r->o.nak_block == (long)r->blocks_seen &&
        r->l.xm.got == r->l.xm.size + 2u) {
        b ^= 0xFFu;
        printf("nak block %u\n", (unsigned)r->blocks_seen);
        r->o.nak_block = 0;
    }
    rb_byte(&r->l, b, now_ms(r), &out);
    after_ronebl(r, &out, blocks, mode);
}

static void ronebl_poll(robot *r)
{
    rb_out out = fresh_out(r);
    const uint32_t blocks = r->l.xm.blocks;
    const uint8_t mode = r->l.mode;
    if (rb_wake_in(&r->l, now_ms(r)) != 0)
        return;
    rb_poll(&r->l, now_ms(r), &out);
    after_ronebl(r, &out, blocks, mode);
}

static int swarm_setup(robot *r)
{
    rb_world_cfg c;
    memset(&c, 0, sizeof c);
    c.robots = (int32_t)r->o.swarm;
    c.first_id = 1;
    c.host_id = (int32_t)r->o.id;
    c.app_subnet = TP_RONEBL_APP_SUBNET_DEFAULT;
    c.loss = r->o.loss;
    c.seed = (uint64_t)r->o.seed;
    c.old_image = r->mem; /* the robots run what this one ran at start */
    c.old_len = RB_PROGRAM_SIZE;
    r->world = (rb_world *)calloc(1, rb_world_sizeof());
    r->world_mem = malloc(rb_world_mem_size(&c));
    if (r->world == NULL || r->world_mem == NULL ||
        rb_world_init(r->world, &c, r->world_mem, rb_world_mem_size(&c)) != 0)
        return fail("cannot set up the swarm", NULL);
    return 0;
}

int main(int argc, char **argv)
{
    static robot r;
    int rc;
    setvbuf(stdout, NULL, _IOLBF, 0);
    signal(SIGPIPE, SIG_IGN);
    rc = parse(argc, argv, &r.o);
    if (rc != 0)
        return rc;
    r.t0_us = tp_simwire_now_us();
    r.mem = tp_simwire_flash_file(r.o.flash, RB_FLASH_SIZE, "rone-host");
    if (r.mem == NULL)
        return 2;
    rb_memflash(&r.ops, r.mem);
    if (r.o.swarm > 0 && swarm_setup(&r) != 0)
        return 2;
    r.w.fd = r.w.listen_fd = -1;
    r.w.who = "rone-host";
    r.w.byte_us = r.o.baud > 0 ? (uint64_t)(10000000u / (uint64_t)r.o.baud) : 0;
    if (r.w.byte_us == 0 && r.o.baud > 0)
        r.w.byte_us = 1;
    if (r.o.pty != NULL ? tp_simwire_pty(&r.w, r.o.pty) != 0 : tp_simwire_listen(&r.w, r.o.listen) != 0)
        return 2;
    if (r.o.state != NULL) {
        size_t k;
        for (k = 0; strcmp(r.o.state, STATES[k]) != 0; k++)
            ;
        enter_ronebl(&r, STATE_WORDS[k]);
        if (r.l.mode == RB_M_RESET)
            power_cycle(&r);
    } else {
        app_start(&r);
    }

    while (!r.exit_now) {
        struct pollfd p[1];
        int np = 0, b;
        if (r.w.fd >= 0) {
            p[np].fd = r.w.fd;
            p[np].events = POLLIN;
            np++;
        } else if (r.w.listen_fd >= 0) {
            p[np].fd = r.w.listen_fd;
            p[np].events = POLLIN;
            np++;
        }
        if (poll(p, (nfds_t)np, r.w.rx_head != r.w.rx_tail || r.w.tx_head != r.w.tx_tail ? 0 : 1) > 0) {
            if (r.w.fd < 0 && r.w.listen_fd >= 0 && (p[0].revents & POLLIN))
                tp_simwire_accept(&r.w);
            else if (r.w.fd >= 0 && (p[0].revents & (POLLIN | POLLHUP | POLLERR)))
                tp_simwire_read(&r.w);
        }
        while (!r.exit_now && (b = tp_simwire_next(&r.w)) >= 0) {
            if (r.where == IN_APP)
                app_byte(&r, (uint8_t)b);
            else if (r.where == IN_RONEBL)
                ronebl_byte(&r, (uint8_t)b);
            /* with the power off, bytes are lost */
            tp_simwire_write(&r.w);
        }
        if (r.where == IN_RONEBL)
            ronebl_poll(&r);
        else if (r.where == IN_POWER && (int32_t)(now_ms(&r) - r.power_at) >= 0)
            app_start(&r);
        else if (r.where == IN_APP && r.has_id && (int32_t)(now_ms(&r) - r.next_hello) >= 0) {
            app_hello(&r);
            r.next_hello = now_ms(&r) + (uint32_t)r.o.hello_ms;
        }
        tp_simwire_write(&r.w);
    }
    {
        const uint64_t until = tp_simwire_now_us() + 2000000u;
        while (r.w.fd >= 0 && r.w.tx_tail != r.w.tx_head && tp_simwire_now_us() < until) {
            tp_simwire_write(&r.w);
            usleep(100);
        }
    }
    return 0;
}
