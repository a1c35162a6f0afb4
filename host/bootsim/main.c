/* main.c - tpboot-host: tripatrol's boot loader as a host program.
 *
 * It runs the boards' own logic (firmware/boot/src/tpboot.c: decide,
 * install, the wait window, the serial port's two protocols, RUN and
 * RESET) over the simulated flash (simflash.c) kept in a file, and serves
 * the port over TCP or a pty instead of UART0.  See usage() for the
 * options and what it prints.  POSIX; one thread, one poll() loop. */
#define _XOPEN_SOURCE 700
#define _DEFAULT_SOURCE

#include <errno.h>
#include <poll.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "simflash.h"
#include "keyin.h"
#include "simwire.h"
#include "tripatrol/tpboot.h"
#include "tripatrol/bootapi.h"
#include "tripatrol/bootimage.h"
#include "tripatrol/bootkeys.h"
#include "tripatrol/bootproto.h"
#include "tripatrol/sha256.h"

static void usage(FILE *to)
{
    fputs(
        "usage: tpboot-host --flash FILE (--listen PORT | --pty LINK) [options]\n"
        "       tpboot-host --check IMAGE.bin [--map MAP] [--pubkeys-stdin < KEYS]\n"
        "\n"
        "tripatrol's boot loader (the boards' logic) over a simulated flash kept in\n"
        "FILE, its serial port on TCP 127.0.0.1:PORT or a pty.\n"
        "\n"
        "  --flash FILE           the flash, created erased (0xFF) if absent; byte k of\n"
        "                         the file is address base + k (lm3s8962: base 0, 256 KB;\n"
        "                         qemu: base 0x20000000, 64 KB, the slots at their SRAM\n"
        "                         addresses).  Mapped shared: a kill -9 at any moment\n"
        "                         leaves it as flash would be\n"
        "  --map lm3s8962|qemu    the flash map (default lm3s8962)\n"
        "  --pubkeys-stdin        the loader's own public keys, 1..4 of 32 raw bytes\n"
        "                         each on standard input (the host reads the .pub\n"
        "                         files): only images one of the keys in force signed\n"
        "                         verify, none older than the run slot's is staged;\n"
        "                         a signed key update puts a newer list into the\n"
        "                         key pages (lm3s8962 only) (default: no key)\n"
        "  --listen PORT          TCP on 127.0.0.1 (0: a free port); prints\n"
        "                         \"listening on PORT\"; one connection at a time, a\n"
        "                         closed connection leaves the port idle again\n"
        "  --pty LINK             a pty whose slave LINK points to; prints \"pty LINK\"\n"
        "  --baud N               pace the wire as a UART at N baud would (10 bits a\n"
        "                         byte, each direction); 0: unpaced (default)\n"
        "  --sf-buffer N          the Stellaris engine's data limit (default 252)\n"
        "  --wait-ms N            the wait window before a runnable image runs (500)\n"
        "  --cut-after-ops N      power loss at the N-th flash erase/program: prints\n"
        "                         \"power cut\" and exits 3\n"
        "  --cut-mode low|high    which half of the cut operation is done (low)\n"
        "  --reset-after-bytes N  the loader resets after N received bytes (once)\n"
        "  --once                 exit after the first run, reset or end of a\n"
        "                         transfer: 0 after a run or reset, 1 otherwise\n"
        "  --check IMAGE.bin      no serving: IMAGE placed at the run slot of an erased\n"
        "                         flash, prints tp_image_check's verdict (\"ok\",\n"
        "                         \"unsigned\", \"bad signature\", ...; with keys the\n"
        "                         signature is checked); exit 0 if ok, 1 if not\n"
        "\n"
        "stdout, one line per event:\n"
        "  listening on PORT | pty LINK | connected | disconnected\n"
        "  keys seq=S ID,...      the key list in force (each key's id: the first 8\n"
        "                         bytes of its SHA-256), after the first line and\n"
        "                         after an install that changed it\n"
        "  window                 a runnable image: the wait window opened\n"
        "  heard                  a host spoke in the window: the loader stays\n"
        "  wait                   nothing runnable: the loader serves\n"
        "  staged                 a transfer verified and is STAGED\n"
        "  install | install failed\n"
        "  run version=V len=N crc=XXXXXXXX   the run slot's image would run now;\n"
        "                         the program then goes on serving as the loader\n"
        "                         (so a host may flash again) without running anything\n"
        "  failed xmodem error=E verdict=V | failed stellaris status=S verdict=V\n"
        "  reset | reset after N bytes        fresh engines, decide again\n"
        "  power cut\n"
        "  ops N                  flash erases + programs so far (after staged, at exit)\n"
        "exit status: 0, 1 (--once without a run, --check not ok), 2 bad arguments or\n"
        "files, 3 power cut.\n",
        to);
}

/* ---- options ------------------------------------------------------------ */
typedef struct opts {
    const char *flash, *map, *pty, *check, *cut_mode;
    long listen, baud, sf_buffer, wait_ms, cut_after, reset_after;
    int once, keys_stdin;
} opts;

static int fail(const char *what, const char *arg)
{
    return tp_simwire_fail("tpboot-host", what, arg);
}

static int map_of(const char *name, tp_bootmap *m, uint32_t *base, uint32_t *size);

static int parse(int argc, char **argv, opts *o)
{
    int i;
    tp_bootmap m;
    uint32_t base, size;
    memset(o, 0, sizeof *o);
    o->map = "lm3s8962";
    o->listen = -1;
    o->sf_buffer = TP_SF_DATA_MAX;
    o->wait_ms = TPBOOT_WAIT_MS;
    o->cut_mode = "low";
    for (i = 1; i < argc; i++) {
        const char *a = argv[i], *v = i + 1 < argc ? argv[i + 1] : NULL;
        long *n = NULL, lo = 0, hi = 0;
        if (strcmp(a, "--help") == 0 || strcmp(a, "-h") == 0) {
            usage(stdout);
            exit(0);
        } else if (strcmp(a, "--once") == 0) {
            o->once = 1;
            continue;
        } else if (strcmp(a, "--pubkeys-stdin") == 0) {
            o->keys_stdin = 1;
            continue;
        } else if (strcmp(a, "--key-stdin") == 0) {
            fprintf(stderr, "tpboot-host: --key-stdin is gone: a loader holds public keys now, "
                            "--pubkeys-stdin takes them (32 raw bytes each)\n");
            exit(2);
        } else if (strcmp(a, "--flash") == 0) {
            o->flash = v;
        } else if (strcmp(a, "--map") == 0) {
            o->map = v;
        } else if (strcmp(a, "--pty") == 0) {
            o->pty = v;
        } else if (strcmp(a, "--check") == 0) {
            o->check = v;
        } else if (strcmp(a, "--key") == 0) {
            fprintf(stderr, "tpboot-host: --key KEYFILE is gone: give the public keys' raw bytes on "
                            "standard input with --pubkeys-stdin (key files have one reader, the host's)\n");
            exit(2);
        } else if (strcmp(a, "--cut-mode") == 0) {
            o->cut_mode = v;
        } else if (strcmp(a, "--listen") == 0) {
            n = &o->listen, hi = 65535;
        } else if (strcmp(a, "--baud") == 0) {
            n = &o->baud, hi = 100000000;
        } else if (strcmp(a, "--sf-buffer") == 0) {
            n = &o->sf_buffer, lo = 4, hi = TP_SF_DATA_MAX;
        } else if (strcmp(a, "--wait-ms") == 0) {
            n = &o->wait_ms, hi = 86400000;
        } else if (strcmp(a, "--cut-after-ops") == 0) {
            n = &o->cut_after, lo = 1, hi = 2000000000;
        } else if (strcmp(a, "--reset-after-bytes") == 0) {
            n = &o->reset_after, lo = 1, hi = 2000000000;
        } else {
            return fail("unknown option (see --help)", a);
        }
        if (v == NULL)
            return fail("missing value for", a);
        if (n != NULL && tp_simwire_num(v, lo, hi, n) < 0)
            return fail("bad value for", a);
        i++;
    }
    if (map_of(o->map, &m, &base, &size) < 0)
        return fail("--map must be lm3s8962 or qemu, not", o->map);
    if (strcmp(o->cut_mode, "low") != 0 && strcmp(o->cut_mode, "high") != 0)
        return fail("--cut-mode must be low or high, not", o->cut_mode);
    if (o->check != NULL)
        return 0;
    if (o->flash == NULL)
        return fail("--flash FILE is needed", NULL);
    if ((o->listen >= 0) == (o->pty != NULL))
        return fail("give one of --listen PORT and --pty LINK", NULL);
    return 0;
}

/* ---- the keys -------------------------------------------------------------- */
/* The loader's own key block from standard input with --pubkeys-stdin (no
 * key without it): 0, or 2 (not whole keys).  Read once: the loader may be
 * asked again. */
static int own_keys(const opts *o, uint8_t *block)
{
    static uint8_t keys[TP_KEYBLOCK_SIZE];
    static size_t n;
    if (!o->keys_stdin) {
        keyin_none(block);
        return 0;
    }
    if (n == 0 && (n = keyin_read(keys)) == 0) {
        fprintf(stderr, "tpboot-host: --pubkeys-stdin: standard input must hold 1..%u public keys "
                        "of %u raw bytes each\n", (unsigned)TP_KEYBLOCK_KEYS_MAX, (unsigned)TP_SIG_PUB_LEN);
        return 2;
    }
    memcpy(block, keys, TP_KEYBLOCK_SIZE);
    return 0;
}

/* The map's keys: the own block, and the key pages of the lm3s8962 map in
 * the flash at mem (standing at base); then the list in force. */
static void map_keys(tp_bootmap *m, tp_keystore *ks, const uint8_t *own, const uint8_t *mem, uint32_t base)
{
    memset(ks, 0, sizeof *ks);
    ks->own = own;
    if (m->code == TP_MAP_TPBOOT_LM3S8962_CODE) {
        ks->page_addr[0] = TP_MAP_TPBOOT_LM3S8962_KEY_PAGE0;
        ks->page_addr[1] = TP_MAP_TPBOOT_LM3S8962_KEY_PAGE1;
        ks->page_mem[0] = mem + (TP_MAP_TPBOOT_LM3S8962_KEY_PAGE0 - base);
        ks->page_mem[1] = mem + (TP_MAP_TPBOOT_LM3S8962_KEY_PAGE1 - base);
    }
    tp_keystore_load(ks);
    m->api = tp_bootapi_own();
    m->keys = ks;
}

/* "keys seq=S ID,ID": the list in force, each key by its id */
static void say_keys(const tp_keystore *ks)
{
    const int n = tp_keyblock_count(ks->current);
    int i;
    if (n < 1)
        return;
    printf("keys seq=%u ", (unsigned)tp_keyblock_seq(ks->current));
    for (i = 0; i < n; i++) {
        uint8_t d[TP_SHA256_LEN];
        unsigned j;
        tp_sha256(ks->current + TP_KEYBLOCK_OFF_KEYS + (uint32_t)i * TP_SIG_PUB_LEN, TP_SIG_PUB_LEN, d);
        for (j = 0; j < TP_SIG_KEY_ID_LEN; j++)
            printf("%02x", d[j]);
        printf(i + 1 < n ? "," : "\n");
    }
}

/* ---- time ---------------------------------------------------------------- */
static uint64_t t0_us;

static uint32_t now_ms(void)
{
    return (uint32_t)((tp_simwire_now_us() - t0_us) / 1000u);
}

/* ---- the flash ------------------------------------------------------------ */
/* --map NAME is boot.json's map "tpboot-NAME"; the simulated flash runs
 * from the map's first byte to the staging slot's end: 0, or -1 for no map */
static int map_of(const char *name, tp_bootmap *m, uint32_t *base, uint32_t *size)
{
    char full[40];
    if (strlen(name) >= sizeof full - 7u)
        return -1;
    snprintf(full, sizeof full, "tpboot-%s", name);
    if (tp_bootmap_named(full, m, base) != TP_BOOTMAP_OK)
        return -1;
    *size = m->stage_base + m->slot_size - *base;
    return 0;
}

static int check_image(const opts *o)
{
    static uint8_t mem[0x40000];
    static uint8_t own[TP_KEYBLOCK_SIZE];
    tp_bootmap m;
    tp_keystore ks;
    tp_simflash sf;
    tp_image_info info;
    tp_image_verdict v;
    uint32_t base, size;
    size_t n;
    FILE *f;
    (void)map_of(o->map, &m, &base, &size); /* checked with the options */
    if (own_keys(o, own) != 0)
        return 2;
    tp_simflash_init(&sf, mem, base, size);
    tp_simflash_blank(&sf);
    map_keys(&m, &ks, own, mem, base);
    f = fopen(o->check, "rb");
    if (f == NULL) {
        fprintf(stderr, "tpboot-host: %s: %s\n", o->check, strerror(errno));
        return 2;
    }
    n = fread(mem + (m.run_base - base), 1, m.slot_size + 1u, f);
    fclose(f);
    if (n > m.slot_size) {
        fprintf(stderr, "tpboot-host: %s is larger than the run slot (%u bytes)\n", o->check,
                (unsigned)m.slot_size);
        return 2;
    }
    v = tp_image_check(&m, &sf.ops, m.run_base, &info);
    printf("%s\n", tp_image_verdict_name(v));
    return v == TP_IMAGE_OK ? 0 : 1;
}

/* ---- the loader ----------------------------------------------------------- */
typedef struct host {
    opts o;
    tp_bootmap map;
    tp_keystore keys;
    uint8_t own[TP_KEYBLOCK_SIZE];
    const uint8_t *keys_said; /* the list in force last printed */
    tp_simflash sf;
    tpboot t;
    tp_simwire w;
    uint64_t bytes;         /* received bytes delivered to the loader */
    int reset_done;         /* --reset-after-bytes happened */
    int ran, ended;         /* --once: a run happened; the program should end */
    uint8_t sf_downloading; /* the Stellaris engine's flag, last seen */
    int exit_code;
} host;

static void note(void *ctx, tpboot_event ev, const tp_image_info *info)
{
    host *h = (host *)ctx;
    switch (ev) {
    case TPBOOT_EV_INSTALL:
        printf("install\n");
        break;
    case TPBOOT_EV_INSTALL_FAILED:
        printf("install failed\n");
        break;
    case TPBOOT_EV_WAIT:
        printf("wait\n");
        break;
    case TPBOOT_EV_WINDOW:
        printf("window\n");
        break;
    case TPBOOT_EV_HEARD:
        printf("heard\n");
        break;
    case TPBOOT_EV_STAGED:
        printf("staged\nops %u\n", (unsigned)h->sf.ops_done);
        break;
    case TPBOOT_EV_RUN:
        printf("run version=%u len=%u crc=%08x\n", (unsigned)info->version,
               (unsigned)info->image_len, (unsigned)info->image_crc);
        break;
    case TPBOOT_EV_RESET:
        printf("reset\n");
        break;
    }
}

/* the key list in force, when it changed (a key update installed) */
static void keys_check(host *h)
{
    if (h->keys.current != h->keys_said) {
        h->keys_said = h->keys.current;
        say_keys(&h->keys);
    }
}

static void power_check(host *h)
{
    if (h->sf.dead) {
        printf("power cut\n");
        fflush(stdout);
        exit(3);
    }
}

/* A new host, or none: the port is idle again, whatever the last left. */
static void port_idle(host *h)
{
    tp_bootserial_init(&h->t.bs, &h->map, &h->sf.ops, (uint16_t)h->o.sf_buffer, now_ms());
    h->sf_downloading = 0;
}

static void boot(host *h)
{
    h->sf_downloading = 0;
    tp_keystore_load(&h->keys); /* a reset reads the key pages again */
    tpboot_start(&h->t, &h->map, &h->sf.ops, (uint32_t)h->o.wait_ms, (uint16_t)h->o.sf_buffer, note,
                 h, now_ms());
    power_check(h);
    keys_check(h);
}

/* After a loader call: the power, what it sent, what it asks for. */
static void after(host *h, uint8_t mode_before)
{
    tpboot_do d;
    power_check(h);
    keys_check(h);
    tp_simwire_put(&h->w, h->t.out.buf, h->t.out.len);
    h->t.out.len = 0;
    d = tpboot_next(&h->t);
    if (d == TPBOOT_DO_RUN) {
        h->ran = 1;
        if (h->o.once) {
            h->ended = 1;
            h->exit_code = 0;
        }
        /* the image would run now; the program goes on as the loader */
        return;
    }
    if (d == TPBOOT_DO_RESET) {
        /* the board drains UART0 before it resets: the last reply goes out */
        if (h->o.once) {
            h->ended = 1;
            h->exit_code = 0;
            return;
        }
        boot(h);
        return;
    }
    /* a transfer that ended without asking to run (not one that verified:
     * a key update may leave nothing runnable) */
    if (mode_before == TP_BSM_XMODEM && h->t.bs.mode == TP_BSM_IDLE &&
        !(h->t.bs.xm.error == 0 && h->t.bs.stage.verdict == TP_IMAGE_OK)) {
        printf("failed xmodem error=%u verdict=%s\n", (unsigned)h->t.bs.xm.error,
               tp_image_verdict_name(h->t.bs.stage.verdict));
        if (h->o.once) {
            h->ended = 1;
            h->exit_code = 1;
        }
    }
    /* a Stellaris DOWNLOAD that ended (all its bytes in, or refused) unstaged */
    if (h->sf_downloading && !h->t.bs.sf.downloading && !h->t.bs.sf.staged) {
        printf("failed stellaris status=0x%02x verdict=%s\n", (unsigned)h->t.bs.sf.status,
               tp_image_verdict_name(h->t.bs.stage.verdict));
        if (h->o.once) {
            h->ended = 1;
            h->exit_code = 1;
        }
    }
    h->sf_downloading = h->t.bs.sf.downloading;
}

int main(int argc, char **argv)
{
    static host h;
    uint32_t base, size;
    uint8_t *mem;
    int rc;

    setvbuf(stdout, NULL, _IOLBF, 0);
    signal(SIGPIPE, SIG_IGN);
    rc = parse(argc, argv, &h.o);
    if (rc != 0)
        return rc;
    if (h.o.check != NULL)
        return check_image(&h.o);
    t0_us = tp_simwire_now_us();
    (void)map_of(h.o.map, &h.map, &base, &size);
    if (own_keys(&h.o, h.own) != 0)
        return 2;
    mem = tp_simwire_flash_file(h.o.flash, size, "tpboot-host");
    if (mem == NULL)
        return 2;
    tp_simflash_init(&h.sf, mem, base, size);
    map_keys(&h.map, &h.keys, h.own, mem, base);
    h.keys_said = h.keys.current;
    if (h.o.cut_after > 0)
        tp_simflash_cut(&h.sf, (uint32_t)h.o.cut_after,
                        strcmp(h.o.cut_mode, "high") == 0 ? TP_SIMFLASH_CUT_HIGH : TP_SIMFLASH_CUT_LOW);
    h.w.fd = h.w.listen_fd = -1;
    h.w.who = "tpboot-host";
    h.w.byte_us = h.o.baud > 0 ? (uint64_t)(10000000u / (uint64_t)h.o.baud) : 0;
    if (h.w.byte_us == 0 && h.o.baud > 0)
        h.w.byte_us = 1;
    if (h.o.pty != NULL ? tp_simwire_pty(&h.w, h.o.pty) != 0 : tp_simwire_listen(&h.w, h.o.listen) != 0)
        return 2;
    say_keys(&h.keys);
    boot(&h);
    after(&h, TP_BSM_IDLE);

    while (!h.ended) {
        struct pollfd p[2];
        int np = 0, b, timeout = 2;
        if (h.w.fd >= 0) {
            p[np].fd = h.w.fd;
            p[np].events = POLLIN;
            np++;
        } else if (h.w.listen_fd >= 0) {
            p[np].fd = h.w.listen_fd;
            p[np].events = POLLIN;
            np++;
        }
        if (h.w.rx_head != h.w.rx_tail || h.w.tx_head != h.w.tx_tail)
            timeout = 0;
        if (poll(p, (nfds_t)np, timeout) > 0) {
            if (h.w.fd < 0 && h.w.listen_fd >= 0 && (p[0].revents & POLLIN)) {
                tp_simwire_accept(&h.w);
                port_idle(&h);
            } else if (h.w.fd >= 0 && (p[0].revents & (POLLIN | POLLHUP | POLLERR))) {
                const int had = h.w.fd;
                tp_simwire_read(&h.w);
                if (h.w.fd < 0 && had >= 0)
                    port_idle(&h);
            }
        }
        while (!h.ended && (b = tp_simwire_next(&h.w)) >= 0) {
            const uint8_t mode = h.t.bs.mode;
            tpboot_byte(&h.t, (uint8_t)b, now_ms());
            h.bytes++;
            after(&h, mode);
            if (h.o.reset_after > 0 && !h.reset_done && h.bytes >= (uint64_t)h.o.reset_after) {
                h.reset_done = 1;
                printf("reset after %llu bytes\n", (unsigned long long)h.bytes);
                h.w.tx_head = h.w.tx_tail;
                boot(&h);
                after(&h, TP_BSM_IDLE);
            }
            tp_simwire_write(&h.w);
        }
        if (!h.ended) {
            const uint8_t mode = h.t.bs.mode;
            tpboot_poll(&h.t, now_ms());
            after(&h, mode);
        }
        tp_simwire_write(&h.w);
    }
    /* the last reply goes out before the program ends (paced, as a UART
     * drains; bounded) */
    {
        const uint64_t until = tp_simwire_now_us() + 2000000u;
        while (h.w.fd >= 0 && h.w.tx_tail != h.w.tx_head && tp_simwire_now_us() < until) {
            tp_simwire_write(&h.w);
            usleep(100);
        }
    }
    printf("ops %u\n", (unsigned)h.sf.ops_done);
    return h.exit_code;
}
