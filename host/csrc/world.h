/*
 * world.h - the emulator's world model (host only).
 *
 * Holds a whole swarm of real firmware cores (tp_node, firmware/core) and
 * steps them: who hears whom (range, bearing quantised to the r-one's IR
 * receivers), message loss (independent, optional Gilbert-Elliott bursts),
 * synchronous or unsynchronised rounds, patroller motion between triangle
 * centres, and the log of every arrival (the ground truth the refresh
 * metrics are computed from, in tripatrol/metrics.py).
 *
 * Time runs in slots: a nominal round is `slots` slots (1 for synchronous
 * rounds).  Robot i steps every period_i slots (slots, plus a random
 * +-jitter each round when unsynchronised) at its own phase.  A message
 * sent in slot s is heard in the receiver's first step in a slot > s; each
 * sender keeps its last two outboxes, so a faster sender's earlier message
 * is not overwritten before a slower receiver steps (the periods must be
 * such that 2 (slots - jitter) > slots + jitter: the version a sender
 * overwrites is then always one every receiver has heard).
 *
 * A slot is stepped in two phases: every robot due steps (reading what
 * the others sent in earlier slots, writing the outbox version nobody
 * reads in this slot), then, on one thread, the patrollers move and who
 * hears which patroller is found for the next slot.  So a slot's result
 * does not depend on the order in which its robots step, and with
 * `threads` > 1 the first phase runs on that many threads (POSIX threads
 * started for each tp_world_run, each stepping a contiguous range of
 * robots) with no lock: each robot's random numbers come from its own
 * stream (tp_wbot.rng), counters are kept per thread and summed.  The
 * result is bit-identical for any number of threads.  Robots stepped
 * outside (external, below) make the world run on the calling thread.
 *
 * The caller (host/tripatrol/sim/world.py) owns every array; nothing here
 * allocates.  Robots 0..n_map-1 are mapping robots (in the environment's
 * spatial order, so neighbours are near each other in memory), then the
 * patroller slots.
 */
#ifndef TRIPATROL_WORLD_H
#define TRIPATROL_WORLD_H

#include <stddef.h>
#include <stdint.h>

#include "tripatrol/logrec.h"
#include "tripatrol/node.h"

/* Per-robot world state besides its node: one cache line, written by the
 * thread that steps the robot, and between the slot's steps by the one
 * that moves the patrollers (their positions, the patrollers in range). */
typedef struct tp_wbot {
    double x, y;       /* position (metres) */
    double heading;    /* radians; bearings are relative to it */
    int64_t next_slot; /* the slot of its next step */
    int64_t last_pull; /* messages sent in slots >= this are new to it */
    uint64_t rng;      /* its own random stream (loss, bursts, jitter) */
    uint8_t alive;
    uint8_t role;       /* tp_role */
    uint8_t burst_bad;  /* Gilbert-Elliott state of its receiver */
    uint8_t cur;        /* outbox version written next (unsynchronised rounds) */
    int32_t extra_head; /* first entry of the patrollers in range (pair pool) */
    int64_t extra_slot; /* the slot extra_head belongs to */
} tp_wbot;

/* What robot j put on the air in one outbox version, as its receivers
 * read it: the send slot, a copy of its IR beacon and its radio count
 * (16 bytes, four to a cache line).  Version v of robot j is sent[v *
 * n_bots + j]: in synchronous rounds every robot writes version (slot & 1)
 * and reads the other, so a round's reads touch one array of the two. */
typedef struct tp_wsent {
    int64_t stamp; /* send slot (-1: none, or dead) */
    uint8_t ir_len;
    uint8_t n_radio;
    uint8_t ir[TP_IR_PAYLOAD_MAX];
} tp_wsent;

/* The radio packets of one outbox version (radio[v * n_bots + j]); the
 * lengths and the first packet share the first cache line (the caller
 * aligns the array to 64 bytes). */
typedef struct tp_wradio {
    uint8_t len[TP_RADIO_TX_MAX];
    uint8_t data[TP_RADIO_TX_MAX][TP_RADIO_PAYLOAD_MAX];
    uint8_t pad[(128 - (TP_RADIO_TX_MAX * (1 + TP_RADIO_PAYLOAD_MAX)) % 128) % 128];
} tp_wradio; /* 128 bytes by default: in an array aligned to 64, two lines */

/* Patroller motion. */
typedef struct tp_wpat {
    int32_t robot;       /* index of its tp_wbot / tp_node */
    int32_t tri;         /* the triangle it stands in, or left */
    int32_t target;      /* the triangle it is moving to, -1 when still */
    int32_t moved;       /* report "move done" at its next step */
    int64_t arrive_slot; /* slot the move ends */
    int64_t depart_slot;
    double x0, y0, x1, y1;
} tp_wpat;

/* One arrival: patroller p entered triangle tri in slot `slot`. */
typedef struct tp_arrival {
    int64_t slot;
    int32_t patroller;
    int32_t tri;
} tp_arrival;

typedef struct tp_world_counters {
    uint64_t sent_ir, sent_radio; /* messages put on the air */
    uint64_t heard, lost;         /* deliveries that reached / missed a receiver */
    uint64_t inbox_full;          /* deliveries dropped: receiver's inbox full */
    uint64_t moves;
} tp_world_counters;

#define TP_WORLD_INBOX_MAX 160 /* messages one robot hears in one step */

typedef struct tp_world {
    int32_t n_map, n_bots; /* mapping robots; all robot slots */
    int32_t n_tri;
    int32_t n_pat, max_pat;
    tp_node *nodes;   /* n_bots */
    tp_wradio *radio; /* 2 * n_bots: version v of robot i at v * n_bots + i */
    tp_wbot *bots;    /* n_bots */
    tp_wsent *sent;   /* 2 * n_bots, as radio */
    tp_wpat *pats;    /* max_pat */
    /* static links between mapping robots (CSR, both directions), with the
     * bearing at which i hears each sender */
    const int32_t *link_off; /* n_map + 1 */
    const int32_t *link_to;
    const uint8_t *link_bearing;
    /* Synchronous rounds: what each mapping robot hears from its links,
     * as the inbox entries the core reads, kept from round to round (the
     * beacons' bytes are read in place, in sent[]): for the senders'
     * version v, robot i's entries start at tp_world_link_rx_at(w, v, i),
     * its link_rx_n[i] alive senders first, after room for
     * TP_WORLD_RX_RADIO radio entries (the core takes a round's IR and
     * radio in two passes, each in inbox order, so the radio may come
     * first); tp_world_links_rx rebuilds them, a kill its neighbours'.
     * radio_n[v * n_bots + j]: radio packets in robot j's version v, one
     * byte a robot, so that finding the links with radio touches little
     * memory. */
    tp_rx *link_rx;     /* tp_world_link_rx_size(w) */
    int16_t *link_rx_n; /* n_map */
    uint8_t *radio_n;   /* 2 * n_bots */
    int32_t irregular;  /* a mapping robot sent a beacon of another length */
    /* spatial grid of the mapping robots (cell size >= range), CSR by cell */
    int32_t grid_w, grid_h;
    double grid_x0, grid_y0, grid_cell;
    const int32_t *cell_off;   /* grid_w * grid_h + 1 */
    const int32_t *cell_items; /* n_map */
    /* geometry */
    const double *tri_cx, *tri_cy; /* n_tri centroids */
    const int32_t *tri_v;          /* 3 * n_tri corners (mapping robot indices) */
    const int32_t *tri_owner;      /* n_tri owners (mapping robot indices) */
    /* patrollers in range of each mapping robot, rebuilt every slot */
    int32_t *pair_pat, *pair_next;
    int32_t pair_cap, pair_len;
    double range;    /* IR and radio range (metres) */
    int32_t sectors; /* bearing resolution: IR receivers (0: exact) */
    /* time */
    int64_t slot;       /* slots stepped */
    int32_t slots;      /* slots per nominal round */
    int32_t jitter;     /* +- slots of period noise per round */
    int32_t move_slots; /* fixed move time, or 0: distance / speed */
    double speed;       /* metres per slot (move_slots == 0) */
    /* channel */
    uint32_t loss_good;                /* loss probability * 2^32, good state */
    uint32_t loss_bad;                 /* in the bad (burst) state */
    uint32_t p_enter_bad, p_leave_bad; /* per-step transition probabilities * 2^32 */
    uint64_t seed;                     /* each robot's random stream is drawn from (seed, robot) */
    /* threads: how many step a slot's robots, which they take `chunk`
     * contiguous mapping robots at a time (a spatial block: the robots are
     * in Hilbert order); results do not depend on either */
    int32_t threads;
    int32_t chunk;
    /* arrival log (caller drains it) */
    tp_arrival *log;
    int64_t log_cap, log_len;
    tp_world_counters c;
    /* External robots (QEMU images, host/tripatrol/sim/qemu.py): robot i
     * with external[i] != 0 is stepped by ext_step, which is handed the
     * inbox world.c built and fills the outbox the world then reads, in
     * place of tp_node_step.  With ext_shadow, the robot's own node (its
     * twin) is stepped first on the same inbox, into that outbox, so that
     * ext_step can compare.  ext_step sets ext_stop to end the run:
     * tp_world_run returns TP_WORLD_EEXT at the next slot.  external NULL
     * (the default): every robot is emulated, by the same path as ever. */
    const uint8_t *external;
    void (*ext_step)(void *ctx, int32_t i, const tp_inbox *in, tp_outbox *out);
    void *ext_ctx;
    int32_t ext_shadow;
    int32_t ext_stop;
    /* Black boxes: robot i with bbox[i] != NULL has its round's inbox and
     * outbox recorded into that logger (tp_logger_bbox_input/output around
     * its step), as a robot's own loop records them.  NULL: none. */
    struct tp_logger **bbox;
    /* The physical world (physics.h): patrollers drive, and their moves
     * end when their navigation says so.  NULL: moves take move_slots. */
    struct tp_phys *phys;
} tp_world;

enum { TP_WORLD_OK = 0, TP_WORLD_EFULL = -1, TP_WORLD_EINVAL = -2, TP_WORLD_EEXT = -3 };
/* A TP_WORLD_* code in words ("ok" for 0; NULL for a code it does not know). */
const char *tp_world_strerror(int rc);

/* Bearing (binary angle, 256 = a turn) at which a robot at (rx, ry) with
 * heading `heading` sees (sx, sy), quantised to `sectors` receivers. */
tp_bearing tp_world_bearing(double rx, double ry, double heading, double sx, double sy,
                            int32_t sectors);

/* tp_world_bearing for n links: out[k] is the bearing at which the robot
 * src[k] (at x, y with its heading) hears dst[k]. */
void tp_world_link_bearings(const double *x, const double *y, const double *heading,
                            const int32_t *src, const int32_t *dst, int64_t n, int32_t sectors,
                            uint8_t *out);

/* The longest move, in slots: a move time from distance / speed is
 * saturated here (the run must stay below 2^62 slots, so that the arrival
 * slot cannot overflow). */
#define TP_WORLD_MOVE_SLOTS_MAX ((int64_t)1 << 62)

/* Run until `slots` more slots have passed, or the arrival log is full
 * (then returns TP_WORLD_EFULL early, at a slot boundary: drain and call
 * again), or an external robot's step asked to stop (TP_WORLD_EEXT).
 * Returns TP_WORLD_OK when done.  Runs on tp_world_threads_used(w)
 * threads (the calling one and others started and joined here). */
int tp_world_run(tp_world *w, int64_t slots);

/* How many threads tp_world_run would use now: w->threads (at least 1),
 * no more than one per two chunks of mapping robots, 1 with external
 * robots. */
int tp_world_threads_used(const tp_world *w);

/* Put patroller `p` (0..max_pat-1, its node already initialised by the
 * caller) in triangle `tri` now; its start is logged as an arrival.  The
 * patroller is told where it was put (the triangle, its corners and owner),
 * as an experimenter placing a robot does, so that it need not guess its
 * first triangle from quantised bearings. */
int tp_world_place_patroller(tp_world *w, int32_t p, int32_t tri);

#define TP_WORLD_RX_RADIO 8

/* Entries link_rx needs, and where robot i's beacons from version v start. */
static inline size_t tp_world_link_rx_size(int32_t n_map, int32_t n_links)
{
    return 2 * ((size_t)n_links + (size_t)TP_WORLD_RX_RADIO * (size_t)n_map);
}
static inline tp_rx *tp_world_link_rx_at(const tp_world *w, int v, int32_t i)
{
    return w->link_rx + tp_world_link_rx_size(w->n_map, w->link_off[w->n_map]) / 2 * (size_t)v +
           (size_t)w->link_off[i] + (size_t)TP_WORLD_RX_RADIO * (size_t)(i + 1);
}

/* Build every mapping robot's link_rx from the links and who is alive
 * (after the world is set up, and after its arrays are restored). */
void tp_world_links_rx(tp_world *w);

/* Robot `robot` falls silent (mapping robots and patrollers alike).
 * Returns 1 if it was alive, 0 if it was already silent (nothing changes),
 * TP_WORLD_EINVAL if there is no such robot. */
int tp_world_kill(tp_world *w, int32_t robot);

/* Set-up through the world, so that the Python side needs no node types. */
size_t tp_world_node_size(void);
int tp_world_init_robot(tp_world *w, int32_t i, uint16_t id, uint8_t role, uint8_t policy,
                        uint64_t seed, uint16_t first_round);
int tp_world_add_side(tp_world *w, int32_t i, uint16_t nbr);
int tp_world_add_owned(tp_world *w, int32_t i, uint32_t tri, uint16_t a, uint16_t b, uint16_t c);
/* Sum of every node's drop counters by tp_drop reason. */
void tp_world_node_drops(const tp_world *w, uint64_t *drop, int ndrop);
int tp_world_patroller_state(const tp_world *w, int32_t p, uint32_t *cur);

#endif /* TRIPATROL_WORLD_H */
