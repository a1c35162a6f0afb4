/* benchbot.c - the Kilombo bot of tripatrol's `make bench`
 * (tools/bench_kilombo.py), written for Kilombo's headless simulator.
 *
 * Every bot sends a message every kilotick (the simulator's "fast
 * communication", tx_period_ticks = 1) and, for each message it hears,
 * reads its distance and a byte, as a bot that uses its neighbours would;
 * its loop changes its message every tick.  From the 17th step on, bot 0
 * stamps the time of each of its loops (the first bot of each step whose
 * 16-bit id is 0), so that the main loop (every bot's loop, motion, the
 * neighbour search, messaging) is timed without the set-up and the end
 * state Kilombo writes; at exit one line reports the loops, the seconds
 * between the first and the last, and the messages heard. */
#include <kilombo.h>

#include <stdio.h>
#include <stdlib.h>
#include <time.h>

typedef struct {
    message_t msg;
    uint32_t heard;
    uint32_t sum;
} USERDATA;

REGISTER_USERDATA(USERDATA)

extern int tx_period_ticks; /* Kilombo's, 15 by default: twice a second */

/* Kilombo starts each bot's messages at a random tick of its first 15
 * (its tx_period_ticks when the bots are made): the count starts after */
#define BENCH_START 16

static unsigned long long bench_heard, bench_loops, bench_steps;
static double bench_t0, bench_t1;
static uint32_t bench_tick;
static int bench_registered;

static double bench_now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static void bench_report(void)
{
    printf("kilombo-bench: loops %llu seconds %.6f heard %llu\n", bench_loops,
           bench_t1 - bench_t0, bench_heard);
}

static void setup(void)
{
    tx_period_ticks = 1;
    mydata->msg.type = NORMAL;
    mydata->msg.data[0] = (uint8_t)kilo_uid;
    mydata->msg.data[1] = 0;
    mydata->msg.crc = message_crc(&mydata->msg);
    mydata->heard = 0;
    mydata->sum = 0;
}

static void loop(void)
{
    mydata->msg.data[1]++;
    mydata->msg.crc = message_crc(&mydata->msg);
    /* kilo_uid is 16 bits: bots 65536 apart share it; a step counts once */
    if (kilo_uid == 0 && (bench_steps == 0 || kilo_ticks != bench_tick)) {
        bench_tick = kilo_ticks;
        if (++bench_steps > BENCH_START) {
            const double t = bench_now();
            if (bench_loops == 0)
                bench_t0 = t;
            bench_t1 = t;
            bench_loops++;
        }
    }
}

static message_t *tx(void) { return &mydata->msg; }

static void rx(message_t *m, distance_measurement_t *d)
{
    mydata->heard++;
    mydata->sum += m->data[1] + estimate_distance(d);
    bench_heard += bench_loops > 0; /* heard in a timed step */
}

int main(void)
{
    kilo_init();
    kilo_message_tx = tx;
    kilo_message_rx = rx;
    if (!bench_registered) { /* Kilombo calls every bot's main */
        bench_registered = 1;
        atexit(bench_report);
    }
    kilo_start(setup, loop);
    return 0;
}
