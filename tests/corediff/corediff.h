/* corediff.h - two builds of the firmware core side by side.
 *
 * cd_world.c is compiled twice: against the core of this tree (cd_side_new)
 * and against the core of a base commit (cd_side_base; mk/corediff.mk
 * exports it from git, renames its symbols base_tp_* and compiles the
 * second copy of cd_world.c against its headers).  corediff.c runs the
 * same scenario on both and compares every robot's bytes every tick;
 * fuzz_corediff.c feeds both the same hostile inbox.  Nothing here knows
 * either core's types: a robot is dumped to bytes by its own side.
 */
#ifndef CD_COREDIFF_H
#define CD_COREDIFF_H

#include <stddef.h>
#include <stdint.h>

/* One scenario: a tpworld grid (tests/c/tpworld.h) and what goes wrong in it. */
typedef struct cd_scenario {
    const char *name;
    int gw, gh;           /* grid of gw x gh squares (at most 64 points) */
    unsigned salt;        /* which diagonals */
    int policy;           /* tp_policy */
    int patrollers;       /* 0..4 */
    int ticks;
    uint16_t first_round; /* clocks start here (near 65535: they wrap) */
    int clock_spread;     /* ... plus 0..spread-1 each */
    double loss, skip, twice;
    double corrupt;       /* per queued message: one byte, bit, length or channel changed */
    double forge;         /* forged OWNER messages (or garbage) a robot hears a tick, on average */
    int kill_tick;        /* a mapping robot dies then (0: none) */
    uint64_t seed;
} cd_scenario;

struct cd_world;

typedef struct cd_side {
    const char *name;
    struct cd_world *(*make)(const cd_scenario *sc);
    void (*tick)(struct cd_world *w);
    int (*robots)(const struct cd_world *w);
    /* robot r's node (every byte) and what its last step sent (the used
     * parts of its outbox) into buf; returns the length */
    size_t (*dump)(const struct cd_world *w, int r, uint8_t *buf, size_t cap);
    void (*destroy)(struct cd_world *w);
    size_t (*node_size)(void);
    /* the fuzz target's two robots (fuzz_corediff.c): reset, then a round
     * of each with the given inbox (cd_fuzz_msg[], n), then dump robot k */
    void (*fz_reset)(int policy);
    void (*fz_round)(const void *msgs, int n, int moved);
    size_t (*fz_dump)(int k, uint8_t *buf, size_t cap);
} cd_side;

/* A message of the fuzz target's inbox. */
typedef struct cd_fuzz_msg {
    uint8_t to;   /* 0: the mapping robot, 1: the patroller */
    uint8_t chan;
    uint8_t bearing;
    uint16_t len;
    const uint8_t *data;
} cd_fuzz_msg;

extern const cd_side cd_side_new;
extern const cd_side cd_side_base;

#endif /* CD_COREDIFF_H */
