/*
 * tape.h - a robot's recorded rounds, grouped from its log's raw records,
 * and their replay through the core (host only; tripatrol.replay.tape and
 * tripatrol.replay.run drive it).
 *
 * tp_tape_build reads a log file's records (undecoded, in file order; each
 * checked by the C decoder) and groups one robot's black-box records into
 * rounds: a round is its INPUT parts' messages (concatenated into
 * `msgs`), how it moved (tp_inbox.moved), the EVENT records between its INPUT and its
 * OUTPUT, and its OUTPUT; its snapshots are the SNAP records' parts put
 * together.  It is the grouping tripatrol.replay.tape.read_tape does on a
 * decoded log (tests/test_replay_speed_smoke.py holds the two to the same
 * tapes), done here because a robot's hour is 20,000 records and more.
 *
 * tp_tape_replay feeds a tape's rounds to a node rebuilt from a snapshot
 * (tp_replay_round) and compares what its logger writes with the recorded
 * OUTPUT (and EVENTs, when they were logged), byte for byte but the
 * sequence number, up to the first round that differs: the caller sums that
 * round up from the records the replay wrote (`got`).
 */
#ifndef TRIPATROL_TAPE_H
#define TRIPATROL_TAPE_H

#include <stddef.h>
#include <stdint.h>

#include "tripatrol/logcodec.h"
#include "replay.h"
#include "tripatrol/logrec.h"
#include "tripatrol/node.h"

/* A record in the tape's data: data[off .. off + len) (len 0: none). */
typedef struct tp_tape_ref {
    uint64_t off;
    uint32_t len;
} tp_tape_ref;

typedef struct tp_tape_round {
    int64_t round;     /* unwrapped round number (the INPUT's) */
    int64_t t;         /* the log time of its INPUT (part 0) */
    uint64_t msgs_off; /* its INPUT parts' messages, concatenated: msgs[msgs_off .. + msgs_len) */
    uint32_t msgs_len;
    uint32_t ev_first; /* its EVENT records: events[ev_first .. + ev_n) */
    uint32_t ev_n;
    tp_tape_ref output; /* its OUTPUT record */
    uint8_t moved;      /* tp_inbox.moved (TP_MOVED_*), from the INPUT's moved and astray flags */
    uint8_t complete;   /* every INPUT part and the OUTPUT seen, no record lost in between */
} tp_tape_round;

typedef struct tp_tape_snap {
    int64_t round;     /* taken before that round's step */
    uint32_t index;    /* the index in rounds of that round (the rounds before it: index) */
    uint64_t data_off; /* its bytes: snap_data[data_off .. + size) */
    uint32_t size;
} tp_tape_snap;

typedef struct tp_tape {
    /* the log's records (caller-owned): record i is data[off[i] .. + len[i]) */
    const uint8_t *data;
    const uint64_t *off;
    const uint32_t *len;
    const int64_t *t; /* its log time */
    size_t n;
    /* what tp_tape_build fills: caller-owned arrays of the capacities given */
    tp_tape_round *rounds;
    size_t n_rounds, rounds_cap;
    uint8_t *msgs;
    size_t msgs_len, msgs_cap;
    tp_tape_ref *events;
    size_t n_events, events_cap;
    tp_tape_snap *snaps;
    size_t n_snaps, snaps_cap;
    uint8_t *snap_data;
    size_t snap_len, snap_cap;
    int64_t hello; /* the robot's last good HELLO record (an index of the records), -1: none */
    uint8_t events_logged; /* the log holds the robot's EVENT records */
    uint32_t gaps;         /* sequence gaps inside its black box (the round then incomplete) */
    uint32_t broken;       /* snapshots missing a part, or of the wrong size */
    uint32_t records;      /* the robot's records (every one with a header, good or not) */
    uint32_t lost;         /* records its sequence numbers say are missing */
} tp_tape;

/* The robots of the good INPUT records among the log's records, ascending,
 * into ids[0..cap): their number (as many as fit). */
int tp_tape_robots(const tp_tape *tape, uint16_t *ids, int cap);

/* Group `robot`'s records (the tape's records and arrays set, counts 0)
 * into the tape.  0, or -1 when an array is too small (what was built
 * stays consistent; capacities of n rounds, events and snaps, and of the
 * records' total length in msgs and snap_data, always suffice). */
int tp_tape_build(tp_tape *tape, tp_robot_id robot);

/* Why tp_tape_replay stopped. */
#define TP_TAPE_END 0        /* the tape's end, or a round after `stop` */
#define TP_TAPE_DIFFERS 1    /* round `at` (counted) went otherwise: its records in got */
#define TP_TAPE_INCOMPLETE 2 /* round `at` lost some of its records: not fed */
#define TP_TAPE_MALFORMED 3  /* round `at`'s INPUT messages do not parse: not fed */

/* The most bytes one round's records take in `got` (each with a length byte). */
#define TP_TAPE_GOT_MAX TP_LOG_RING

typedef struct tp_tape_run {
    /* in: where to go on, and what counts */
    size_t resume; /* the round index to feed first */
    uint8_t has_start, has_stop;
    int64_t start, stop; /* rounds before start are fed, not counted; those after stop not fed */
    /* in and out: the counted rounds so far */
    uint32_t counted;
    int64_t first_round, last_round;
    /* out */
    size_t at;      /* the round index it stopped at (n_rounds at the end) */
    int why;        /* TP_TAPE_* */
    size_t got_len; /* DIFFERS: the replay's OUTPUT and EVENT records of that round in got,
                             * in the order written, each its length byte then its bytes */
} tp_tape_run;

/* Feed rounds from run->resume on to node n (its events and black box going
 * to box: tp_replay_attach) until the end, or a counted round whose
 * output differs, or a round that cannot be fed. */
void tp_tape_replay(const tp_tape *tape, tp_node *n, tp_logger *box, tp_tape_run *run, uint8_t *got,
                    size_t got_cap);

#endif /* TRIPATROL_TAPE_H */
