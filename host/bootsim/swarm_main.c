/* swarm_main.c - swarm-host: a simulated swarm of robots (host/csrc/
 * reflash_world.c) behind a TCP port, through the gateway robot's own
 * bridge (firmware/reflash reflash_bridge.c, as lm3s8962-gateway runs it)
 * with a simulated clock and the world as its radio: the host's gateway
 * engine sends its radio messages, each framed (COBS + CRC-16,
 * firmware/log frame.h), and after each POLL gets back the reports the
 * gateway heard, each framed, then a frame of the one byte 0xF2 (the
 * window is over).  A roll call (POLL page 0xFF) is a POLL like the
 * others: every robot answers it, in the window the POLL names.  At the end of the connection it prints one
 * line per state and "verified N/M" and exits: 0 when every robot holds
 * the image (--image) byte for byte, STAGED and verifying, else 1.
 *
 *   swarm-host --image FILE --pubkeys-stdin --robots N --listen PORT
 *              [--loss P] [--seed S] [--running V] < KEYS
 *
 * --image is the signed image the robots should end with (as `tripatrol
 * image sign` wrote it: it sizes their flash, and its reflash_block is
 * the announcement's signature); --listen 0 takes a free port; prints
 * "listening on PORT".  --pubkeys-stdin: the public keys the robots'
 * loaders trust, 1..4 raw keys of 32 bytes on standard input (keyin.h;
 * whoever starts it reads the .pub files). */
#include <arpa/inet.h>
#include <errno.h>
#include <netinet/in.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/socket.h>
#include <unistd.h>

#include "keyin.h"
#include "reflash_world.h"
#include "tripatrol/frame.h"
#include "tripatrol/reflash_bridge.h"

#define IMG_MAX (256u * 1024u)
#define RW_REPORTS_MAX 4096u

/* the bridge's radio: the simulated swarm hears every message */
static int world_send(void *ctx, const uint8_t *data, uint8_t len)
{
    tp_rw_radio((tp_rw *)ctx, data, len);
    return 1;
}

static int usage(const char *why)
{
    fprintf(stderr, "swarm-host: %s\nusage: swarm-host --image FILE --pubkeys-stdin --robots N "
                    "--listen PORT [--loss P] [--seed S] [--running V] < KEYS\n", why);
    return 2;
}

/* the bridge's host link: the connection (bytes of frames) */
static int conn_out(void *ctx, const uint8_t *data, size_t len)
{
    const int fd = *(const int *)ctx;
    size_t off = 0;
    while (off < len) {
        const ssize_t k = write(fd, data + off, len - off);
        if (k <= 0)
            return 0;
        off += (size_t)k;
    }
    return 1;
}

static uint32_t le32(const uint8_t *p)
{
    return (uint32_t)p[0] | (uint32_t)p[1] << 8 | (uint32_t)p[2] << 16 | (uint32_t)p[3] << 24;
}

/* A signed image as the signer wrote it: the map's code and version (c),
 * the bytes a re-flash sends (image, trailer, signature block) and the
 * announcement's key id and signature (the signature block's id, the
 * reflash_block's signature).  0, or -1 when it is no such image. */
static int signed_image(const uint8_t *img, size_t len, tp_rw_cfg *c, uint8_t sig[TP_RF_SIG_BYTES])
{
    uint32_t n, flags;
    const uint8_t *t, *b, *r;
    if (len < 32u)
        return -1;
    n = le32(img + TP_TRAILER_LENGTH_VECTOR_OFFSET);
    if (n >= len || len - n < TP_TRAILER_SIZE + TP_SIG_SIZE + TP_RFB_SIZE)
        return -1;
    t = img + n;
    flags = le32(t + TP_TRAILER_OFF_FLAGS);
    b = t + TP_TRAILER_SIZE;
    r = b + TP_SIG_SIZE;
    if (le32(t) != TP_TRAILER_MAGIC || !(flags & TP_SIG_FLAG_SIGNED) || le32(b) != TP_SIG_MAGIC ||
        le32(r) != TP_RFB_MAGIC)
        return -1;
    c->map_code = le32(t + TP_TRAILER_OFF_TARGET);
    c->version = le32(t + TP_TRAILER_OFF_VERSION);
    c->kind = (flags & TP_SIG_FLAG_KEYS) ? TP_RF_KIND_KEYS : TP_RF_KIND_IMAGE;
    c->image_size = n + TP_TRAILER_SIZE + TP_SIG_SIZE;
    memcpy(sig, b + TP_SIG_OFF_KEY_ID, TP_SIG_KEY_ID_LEN);
    memcpy(sig + TP_SIG_KEY_ID_LEN, r + TP_RFB_OFF_SIGNATURE, TP_SIG_SIG_LEN);
    return 0;
}

int main(int argc, char **argv)
{
    static uint8_t img[IMG_MAX];
    static tp_rw w;
    static tp_reflash_bridge br;
    static uint8_t reports[RW_REPORTS_MAX * TP_RW_REC];
    const char *image = NULL;
    int keys_stdin = 0;
    uint8_t keys[TP_KEYBLOCK_SIZE], sig[TP_RF_SIG_BYTES];
    long robots = 0, port = -1, running = 0;
    double loss = 0.0;
    unsigned long long seed = 0;
    size_t img_len, need;
    tp_rw_cfg c;
    tp_reflash_bridge_cfg bc;
    uint32_t now = 0; /* the simulated clock, ms */
    struct sockaddr_in a;
    socklen_t alen = sizeof a;
    int lfd, fd, one = 1, k, counts[6] = {0}, ok = 0;
    void *mem;
    FILE *f;

    for (k = 1; k < argc; k++) {
        const char *v = k + 1 < argc ? argv[k + 1] : NULL;
        char *end = NULL;
        if (strcmp(argv[k], "--pubkeys-stdin") == 0) {
            keys_stdin = 1;
            continue;
        }
        if (strcmp(argv[k], "--key-stdin") == 0 || strcmp(argv[k], "--key-hex") == 0)
            return usage("the robots' loaders hold public keys now: give them on standard input with "
                         "--pubkeys-stdin (32 raw bytes each)");
        if (v == NULL)
            return usage("every option but --pubkeys-stdin takes a value");
        if (strcmp(argv[k], "--image") == 0)
            image = v;
        else if (strcmp(argv[k], "--robots") == 0)
            robots = strtol(v, &end, 10);
        else if (strcmp(argv[k], "--listen") == 0)
            port = strtol(v, &end, 10);
        else if (strcmp(argv[k], "--running") == 0)
            running = strtol(v, &end, 10);
        else if (strcmp(argv[k], "--loss") == 0)
            loss = strtod(v, &end);
        else if (strcmp(argv[k], "--seed") == 0)
            seed = strtoull(v, &end, 10);
        else
            return usage("unknown option");
        if (end != NULL && (*end != '\0' || end == v))
            return usage("a number is not a number");
        k++;
    }
    if (image == NULL || !keys_stdin || robots < 1 || robots > 65535 || port < 0 || port > 65535 ||
        !(loss >= 0.0 && loss < 1.0) || running < 0)
        return usage("--image, --pubkeys-stdin, --robots 1..65535 and --listen 0..65535 are needed, loss in [0, 1)");
    if (keyin_read(keys) == 0)
        return usage("--pubkeys-stdin: standard input must hold 1..4 public keys of 32 raw bytes each");
    f = fopen(image, "rb");
    if (f == NULL) {
        fprintf(stderr, "swarm-host: %s: %s\n", image, strerror(errno));
        return 2;
    }
    img_len = fread(img, 1, sizeof img, f);
    fclose(f);

    memset(&c, 0, sizeof c);
    c.robots = (int32_t)robots;
    if (signed_image(img, img_len, &c, sig) < 0) {
        fprintf(stderr, "swarm-host: %s: not an image signed for a tpboot map (with its announcement's "
                        "signature)\n", image);
        return 2;
    }
    c.loss = loss;
    c.seed = seed;
    c.keys = keys;
    c.image = img;
    c.image_sig = sig;
    c.running = (uint32_t)running;
    need = tp_rw_mem_size(&c);
    mem = need ? aligned_alloc(8, (need + 7u) / 8u * 8u) : NULL;
    if (mem == NULL || tp_rw_init(&w, &c, mem, (need + 7u) / 8u * 8u) < 0) {
        fprintf(stderr, "swarm-host: %s: the re-flash world refused it (its map, its size)\n", image);
        return 2;
    }

    lfd = socket(AF_INET, SOCK_STREAM, 0);
    memset(&a, 0, sizeof a);
    a.sin_family = AF_INET;
    a.sin_port = htons((uint16_t)port);
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    if (lfd < 0 || setsockopt(lfd, SOL_SOCKET, SO_REUSEADDR, &one, sizeof one) < 0 ||
        bind(lfd, (struct sockaddr *)&a, sizeof a) < 0 || listen(lfd, 1) < 0 ||
        getsockname(lfd, (struct sockaddr *)&a, &alen) < 0) {
        fprintf(stderr, "swarm-host: 127.0.0.1:%ld: %s\n", port, strerror(errno));
        return 2;
    }
    printf("listening on %u\n", (unsigned)ntohs(a.sin_port));
    fflush(stdout);
    fd = accept(lfd, NULL, NULL);
    if (fd < 0) {
        fprintf(stderr, "swarm-host: accept: %s\n", strerror(errno));
        return 2;
    }
    memset(&bc, 0, sizeof bc); /* the robots' slot and the bridge's margin */
    bc.send = world_send;
    bc.send_ctx = &w;
    bc.out = conn_out;
    bc.out_ctx = &fd;
    (void)tp_reflash_bridge_init(&br, &bc);
    for (;;) {
        uint8_t buf[512];
        const ssize_t n = read(fd, buf, sizeof buf);
        ssize_t j;
        if (n <= 0)
            break;
        /* a byte at a time: a window runs the moment its POLL went out */
        for (j = 0; j < n; j++) {
            size_t r, count;
            tp_reflash_bridge_host(&br, buf + j, 1, now);
            if (br.state != TP_RFB_OPEN)
                continue;
            /* the swarm's reports, heard when the window opened; the
             * clock then jumps to its end, and the bridge ends it */
            count = tp_rw_window(&w, reports, sizeof reports);
            for (r = 0; r < count; r++)
                tp_reflash_bridge_hear(&br, reports + r * TP_RW_REC + 1u, reports[r * TP_RW_REC], now);
            now += br.length;
            tp_reflash_bridge_poll(&br, now);
        }
    }
    close(fd);
    close(lfd);
    for (k = 0; k < (int)robots; k++) {
        tp_rw_info info;
        tp_rw_robot_info(&w, k, &info);
        ok += info.state == TP_RF_STATE_VERIFIED && info.staged_ok;
        counts[info.state >= 0 ? info.state & 3 : info.state == -1 ? 4 : 5]++;
    }
    printf("idle %d receiving %d verified %d refused %d absent %d dead %d\n", counts[0], counts[1], counts[2],
           counts[3], counts[4], counts[5]);
    printf("verified %d/%ld, frames dropped %u\n", ok, robots,
           (unsigned)(br.dec.dropped[0] + br.dec.dropped[1] + br.dec.dropped[2] + br.dec.dropped[3]));
    free(mem);
    return ok == robots ? 0 : 1;
}
