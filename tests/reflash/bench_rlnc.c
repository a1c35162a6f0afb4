/* bench_rlnc.c - the re-flash codec's speed on this host (-O2): time per
 * packet received to decode pages of k packets of 26 bytes, with every
 * packet uncoded (no loss), 30 % of the uncoded ones lost and made up by
 * coded repairs, and every packet coded; and per coded packet to encode
 * (the gateway).  A measurement, not a test: `make bench-reflash`. */
#define _POSIX_C_SOURCE 199309L
#include <stdio.h>
#include <string.h>
#include <time.h>

#include "tripatrol/rlnc.h"

#define P 26

static tp_rlnc_dec dec;
static uint8_t page[TP_RLNC_K_MAX * P];
static uint32_t rng = 5u;

static uint32_t rnd(void)
{
    rng = rng * 1664525u + 1013904223u;
    return rng >> 8;
}

static double now(void)
{
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (double)t.tv_sec + (double)t.tv_nsec * 1e-9;
}

/* seconds spent in tp_rlnc_dec_add over `pages` pages; packets counted */
static double run(unsigned k, unsigned loss, int systematic, unsigned pages, unsigned long *packets,
                  int *ok)
{
    static uint8_t pkts[4 * TP_RLNC_K_MAX + 64][P];
    static uint16_t seeds[4 * TP_RLNC_K_MAX + 64];
    double spent = 0;
    unsigned pg, i, n;
    for (pg = 0; pg < pages; pg++) {
        unsigned seed = systematic ? 0 : k + pg % 1000;
        double t0;
        /* the packets a robot hears, made first: only decoding is timed */
        for (n = 0; n < 3 * k + 64 && n < sizeof seeds / sizeof seeds[0]; seed++) {
            if (seed < k && rnd() % 100 < loss)
                continue;
            seeds[n] = (uint16_t)seed;
            tp_rlnc_encode(page, (size_t)k * P, k, P, (uint16_t)seed, pkts[n], P);
            n++;
        }
        tp_rlnc_dec_init(&dec, k, P);
        t0 = now();
        for (i = 0; i < n && !tp_rlnc_dec_complete(&dec); i++)
            tp_rlnc_dec_add(&dec, seeds[i], pkts[i], P);
        spent += now() - t0;
        *packets += i;
        *ok &= tp_rlnc_dec_complete(&dec) && memcmp(dec.data[0], page, P) == 0;
    }
    return spent;
}

int main(void)
{
    static const unsigned ks[] = {16, 32};
    static const struct { const char *what; unsigned loss; int sys; } cases[] = {
        {"uncoded, no loss", 0, 1},
        {"30 % lost, coded repairs", 30, 1},
        {"every packet coded", 0, 0},
    };
    unsigned ki, c, i;
    int ok = 1;
    uint8_t out[P];
    for (i = 0; i < sizeof page; i++)
        page[i] = (uint8_t)rnd();
    printf("re-flash codec on this host (-O2), payload %d bytes:\n", P);
    for (ki = 0; ki < 2; ki++) {
        unsigned k = ks[ki];
        double t0, dt;
        if (k > TP_RLNC_K_MAX)
            continue;
        for (c = 0; c < 3; c++) {
            unsigned long packets = 0;
            dt = run(k, cases[c].loss, cases[c].sys, 4000, &packets, &ok);
            printf("  k = %2u decode, %-26s %7.0f ns per packet received\n", k, cases[c].what,
                   dt * 1e9 / (double)packets);
        }
        t0 = now();
        for (i = 0; i < 100000; i++)
            tp_rlnc_encode(page, (size_t)k * P, k, P, (uint16_t)(k + i % 60000), out, P);
        dt = now() - t0;
        printf("  k = %2u encode one coded packet             %7.0f ns\n", k, dt * 1e9 / 100000.0);
    }
    if (!ok) {
        printf("bench_rlnc: a page decoded WRONG\n");
        return 1;
    }
    return 0;
}
