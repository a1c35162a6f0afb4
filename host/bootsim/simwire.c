/* simwire.c - a simulated program's serial port (simwire.h). */
#define _XOPEN_SOURCE 700
#define _DEFAULT_SOURCE

#include <errno.h>
#include <fcntl.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/mman.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <termios.h>
#include <time.h>
#include <unistd.h>
#include <arpa/inet.h>

#include "simwire.h"

uint64_t tp_simwire_now_us(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (uint64_t)ts.tv_sec * 1000000u + (uint64_t)ts.tv_nsec / 1000u;
}

static int wire_fail(const tp_simwire *w, const char *what, const char *arg)
{
    fprintf(stderr, "%s: %s: %s\n", w->who, what, arg);
    return 2;
}


void tp_simwire_drop(tp_simwire *w)
{
    if (w->fd >= 0 && !w->is_pty) {
        close(w->fd);
        w->fd = -1;
        w->rx_head = w->rx_tail = 0;
        w->tx_head = w->tx_tail = 0;
        printf("disconnected\n");
    }
}

static int wire_nonblock(int fd)
{
    const int fl = fcntl(fd, F_GETFL);
    return fl < 0 ? -1 : fcntl(fd, F_SETFL, fl | O_NONBLOCK);
}

int tp_simwire_listen(tp_simwire *w, long port)
{
    struct sockaddr_in a;
    socklen_t len = sizeof a;
    int one = 1;
    w->listen_fd = socket(AF_INET, SOCK_STREAM, 0);
    if (w->listen_fd < 0)
        return -1;
    setsockopt(w->listen_fd, SOL_SOCKET, SO_REUSEADDR, &one, sizeof one);
    memset(&a, 0, sizeof a);
    a.sin_family = AF_INET;
    a.sin_port = htons((uint16_t)port);
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    if (bind(w->listen_fd, (struct sockaddr *)&a, sizeof a) < 0 || listen(w->listen_fd, 4) < 0 ||
        getsockname(w->listen_fd, (struct sockaddr *)&a, &len) < 0) {
        fprintf(stderr, "%s: 127.0.0.1:%ld: %s\n", w->who, port, strerror(errno));
        return -1;
    }
    printf("listening on %u\n", (unsigned)ntohs(a.sin_port));
    return 0;
}

int tp_simwire_pty(tp_simwire *w, const char *link)
{
    struct termios t;
    const char *slave;
    int sfd;
    w->fd = posix_openpt(O_RDWR | O_NOCTTY);
    if (w->fd < 0 || grantpt(w->fd) < 0 || unlockpt(w->fd) < 0 || (slave = ptsname(w->fd)) == NULL)
        return wire_fail(w, "cannot open a pty", strerror(errno));
    /* the loader keeps the slave open too, so the master never sees a
     * hang-up when a host closes it; raw, as a UART */
    sfd = open(slave, O_RDWR | O_NOCTTY);
    if (sfd < 0 || tcgetattr(sfd, &t) < 0)
        return wire_fail(w, "cannot open the pty's slave", strerror(errno));
    cfmakeraw(&t);
    tcsetattr(sfd, TCSANOW, &t);
    (void)unlink(link);
    if (symlink(slave, link) < 0)
        return wire_fail(w, "cannot link the pty", link);
    wire_nonblock(w->fd);
    w->is_pty = 1;
    printf("pty %s\n", link);
    return 0;
}

void tp_simwire_accept(tp_simwire *w)
{
    int one = 1;
    const int fd = accept(w->listen_fd, NULL, NULL);
    if (fd < 0)
        return;
    /* stop-and-wait: a reply's bytes must not wait for an earlier one's ACK */
    setsockopt(fd, IPPROTO_TCP, TCP_NODELAY, &one, sizeof one);
    wire_nonblock(fd);
    w->fd = fd;
    w->next_rx_us = w->next_tx_us = tp_simwire_now_us();
    printf("connected\n");
}

void tp_simwire_read(tp_simwire *w)
{
    uint8_t buf[4096];
    ssize_t n;
    uint32_t room = TP_SIMWIRE_RING - 1u - ((w->rx_head - w->rx_tail) & (TP_SIMWIRE_RING - 1u)), i;
    if (w->fd < 0 || room == 0)
        return;
    n = read(w->fd, buf, room < sizeof buf ? room : sizeof buf);
    if (n == 0 || (n < 0 && errno != EAGAIN && errno != EINTR && errno != EIO)) {
        tp_simwire_drop(w);
        return;
    }
    for (i = 0; n > 0 && i < (uint32_t)n; i++) {
        w->rx[w->rx_head] = buf[i];
        w->rx_head = (w->rx_head + 1u) & (TP_SIMWIRE_RING - 1u);
    }
}

void tp_simwire_put(tp_simwire *w, const uint8_t *d, uint32_t n)
{
    uint32_t i;
    if (w->fd < 0)
        return; /* nobody on the line: the bytes go nowhere, as from a UART */
    for (i = 0; i < n; i++) {
        const uint32_t next = (w->tx_head + 1u) & (TP_SIMWIRE_RING - 1u);
        if (next == w->tx_tail)
            return;
        w->tx[w->tx_head] = d[i];
        w->tx_head = next;
    }
}

/* Send what the pacing allows now. */
void tp_simwire_write(tp_simwire *w)
{
    while (w->fd >= 0 && w->tx_tail != w->tx_head) {
        uint32_t n = w->tx_head > w->tx_tail ? w->tx_head - w->tx_tail : TP_SIMWIRE_RING - w->tx_tail;
        ssize_t k;
        if (w->byte_us != 0) {
            const uint64_t t = tp_simwire_now_us();
            if (t < w->next_tx_us)
                return;
            n = 1;
            if (w->next_tx_us + w->byte_us < t)
                w->next_tx_us = t; /* idle line: no credit saved up */
            w->next_tx_us += w->byte_us;
        }
        k = send(w->fd, w->tx + w->tx_tail, n, MSG_NOSIGNAL);
        if (w->is_pty && k < 0 && errno == ENOTSOCK)
            k = write(w->fd, w->tx + w->tx_tail, n);
        if (k < 0) {
            if (errno == EAGAIN || errno == EINTR) {
                if (w->is_pty) /* nobody reads the pty: drop, as a UART would */
                    w->tx_tail = w->tx_head;
                return;
            }
            tp_simwire_drop(w);
            return;
        }
        w->tx_tail = (w->tx_tail + (uint32_t)k) & (TP_SIMWIRE_RING - 1u);
    }
}

/* The next received byte the pacing lets through now, or -1. */
int tp_simwire_next(tp_simwire *w)
{
    int b;
    if (w->rx_tail == w->rx_head)
        return -1;
    if (w->byte_us != 0) {
        const uint64_t t = tp_simwire_now_us();
        if (t < w->next_rx_us)
            return -1;
        if (w->next_rx_us + w->byte_us < t)
            w->next_rx_us = t;
        w->next_rx_us += w->byte_us;
    }
    b = w->rx[w->rx_tail];
    w->rx_tail = (w->rx_tail + 1u) & (TP_SIMWIRE_RING - 1u);
    return b;
}


uint8_t *tp_simwire_flash_file(const char *path, uint32_t size, const char *who)
{
    struct stat st;
    uint8_t *mem;
    int fd = open(path, O_RDWR | O_CREAT, 0644);
    if (fd < 0 || fstat(fd, &st) < 0) {
        fprintf(stderr, "%s: %s: %s\n", who, path, strerror(errno));
        return NULL;
    }
    if (st.st_size == 0) {
        static uint8_t ff[4096];
        uint32_t done = 0;
        memset(ff, 0xFF, sizeof ff);
        while (done < size) {
            const size_t k = size - done < sizeof ff ? size - done : sizeof ff;
            if (write(fd, ff, k) != (ssize_t)k) {
                fprintf(stderr, "%s: %s: %s\n", who, path, strerror(errno));
                close(fd);
                return NULL;
            }
            done += (uint32_t)k;
        }
    } else if ((uint64_t)st.st_size != size) {
        fprintf(stderr, "%s: %s is %lld bytes, the flash is %u\n", who, path,
                (long long)st.st_size, (unsigned)size);
        close(fd);
        return NULL;
    }
    mem = mmap(NULL, size, PROT_READ | PROT_WRITE, MAP_SHARED, fd, 0);
    close(fd);
    if (mem == MAP_FAILED) {
        fprintf(stderr, "%s: %s: mmap: %s\n", who, path, strerror(errno));
        return NULL;
    }
    return mem;
}


int tp_simwire_num(const char *s, long lo, long hi, long *out)
{
    char *end;
    long v;
    if (s == NULL || *s == '\0')
        return -1;
    errno = 0;
    v = strtol(s, &end, 10);
    if (errno != 0 || *end != '\0' || v < lo || v > hi)
        return -1;
    *out = v;
    return 0;
}

int tp_simwire_fail(const char *who, const char *what, const char *arg)
{
    fprintf(stderr, "%s: %s%s%s\n", who, what, arg ? ": " : "", arg ? arg : "");
    return 2;
}
