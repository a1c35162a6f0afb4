/* bench_crypto.c - speed of SHA-256 and HMAC-SHA256 (firmware/crypto) on
 * this machine: MB/s over a 1 MB buffer hashed repeatedly, and the MACs of
 * 64-byte messages per second (where init's two pad blocks dominate).
 * A benchmark: it measures, it checks nothing.  `make bench-crypto`. */
#define _POSIX_C_SOURCE 199309L
#include <stdio.h>
#include <string.h>
#include <time.h>

#include "tripatrol/hmac.h"
#include "tripatrol/sha256.h"

static double now_s(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + (double)ts.tv_nsec * 1e-9;
}

int main(void)
{
    static uint8_t buf[1 << 20];
    uint8_t d[TP_SHA256_LEN], key[32];
    unsigned sink = 0;
    double t0, t;
    long n, reps;
    size_t i;
    for (i = 0; i < sizeof buf; i++)
        buf[i] = (uint8_t)(i * 131u + 7u);
    memset(key, 0x5A, sizeof key);

    for (reps = 0, t0 = now_s(); (t = now_s() - t0) < 1.0; reps++) {
        tp_sha256(buf, sizeof buf, d);
        sink += d[0];
    }
    printf("SHA-256:        %.1f MB/s (%ld x 1 MiB in %.2f s)\n",
           (double)reps * (double)sizeof buf / t / 1e6, reps, t);

    for (reps = 0, t0 = now_s(); (t = now_s() - t0) < 1.0; reps++) {
        tp_hmac_sha256(key, sizeof key, buf, sizeof buf, d);
        sink += d[0];
    }
    printf("HMAC-SHA256:    %.1f MB/s (%ld x 1 MiB in %.2f s)\n",
           (double)reps * (double)sizeof buf / t / 1e6, reps, t);

    for (n = 0, t0 = now_s(); (t = now_s() - t0) < 1.0; n += 1000)
        for (i = 0; i < 1000; i++) {
            tp_hmac_sha256(key, sizeof key, buf + (i & 255u), 64, d);
            sink += d[0];
        }
    printf("HMAC-SHA256 of 64 bytes: %.0f per second (%.2f us each)\n", (double)n / t,
           t / (double)n * 1e6);
    return (int)(sink & 0u);
}
