/* fuzz_tape.c - libFuzzer target: what `tripatrol replay` does with a
 * log file's bytes before any Python sees them: the MCAP chunk walk
 * (host/csrc/mcapwalk.h) and a robot's tape built from raw records and
 * replayed (host/csrc/tape.h).
 *
 * Input: a mode byte, then
 *   bit 0 = 0: a decompressed chunk, walked with channels 1 taken and 2
 *     skipped (the walk's stops stepped over by their length);
 *   bit 0 = 1: records, each a length byte then its bytes, as a file
 *     holds them; the tape of the first record's robot is built, and
 *     replayed from every snapshot that decodes.
 * Everything must stay inside its buffers (ASan, UBSan): every noted
 * message inside the chunk, the tape's counts within their capacities,
 * each round's messages, events and OUTPUT inside what was built, a
 * replay stopping inside the tape with at most a round's records in got.
 *
 *   build/fuzz/fuzz_tape -runs=5000000 build/fuzz/work-tape
 */
#include <stdlib.h>
#include <string.h>

#include "mcapwalk.h"
#include "snapdec.h"
#include "tape.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

#define FZ_RECS 1024

static void walk(const uint8_t *buf, size_t size)
{
    static uint8_t kind[65536];
    static uint64_t off[FZ_RECS];
    static uint32_t len[FZ_RECS];
    static int64_t t[FZ_RECS];
    size_t n = 0, at = 0, i;
    kind[1] = TP_MCAP_TAKE;
    kind[2] = TP_MCAP_SKIP;
    while (at < size) {
        const long long got = tp_mcap_walk(buf, size, at, kind, off, len, t, FZ_RECS, &n);
        uint64_t body = 0;
        unsigned k;
        if (got < 0)
            break;
        if ((size_t)got < at || (size_t)got > size || n > FZ_RECS)
            abort();
        if ((size_t)got == size || n == FZ_RECS)
            break;
        /* a record the walk left to its caller: stepped over */
        if (size - (size_t)got < 9)
            break;
        for (k = 0; k < 8; k++)
            body |= (uint64_t)buf[got + 1 + k] << (8 * k);
        if (body > size - (size_t)got - 9)
            break;
        at = (size_t)got + 9 + (size_t)body;
    }
    for (i = 0; i < n; i++)
        if (off[i] > size || len[i] > size - off[i])
            abort();
}

static void tape(const uint8_t *in, size_t size)
{
    static uint64_t off[FZ_RECS];
    static uint32_t len[FZ_RECS];
    static int64_t t[FZ_RECS];
    static tp_tape_round rounds[FZ_RECS];
    static tp_tape_ref events[FZ_RECS];
    static tp_tape_snap snaps[FZ_RECS];
    static uint8_t msgs[FZ_RECS * 256], snap_data[FZ_RECS * 256], got[TP_TAPE_GOT_MAX];
    static tp_node node;
    static tp_logger box;
    tp_tape tp;
    size_t n = 0, at = 0, i, s;
    uint16_t ids[8];
    while (at < size && n < FZ_RECS) {
        const size_t l = in[at];
        if (size - at - 1 < l)
            break;
        off[n] = at + 1;
        len[n] = (uint32_t)l;
        t[n] = (int64_t)n;
        n++;
        at += 1 + l;
    }
    if (n == 0 || len[0] < TP_LOG_HDR_LEN)
        return;
    memset(&tp, 0, sizeof tp);
    tp.data = in;
    tp.off = off;
    tp.len = len;
    tp.t = t;
    tp.n = n;
    tp.rounds = rounds;
    tp.rounds_cap = n;
    tp.msgs = msgs;
    tp.msgs_cap = size;
    tp.events = events;
    tp.events_cap = n;
    tp.snaps = snaps;
    tp.snaps_cap = n;
    tp.snap_data = snap_data;
    tp.snap_cap = size;
    if (tp_tape_robots(&tp, ids, 8) > 8)
        abort();
    if (tp_tape_build(&tp, (tp_robot_id)((in[off[0] + 1] << 8) | in[off[0] + 2])) != 0)
        abort(); /* capacities of n and of the records' bytes always suffice */
    if (tp.n_rounds > n || tp.n_events > n || tp.n_snaps > n || tp.msgs_len > size || tp.snap_len > size ||
        tp.records > n || (tp.hello >= 0 && (size_t)tp.hello >= n))
        abort();
    for (i = 0; i < tp.n_rounds; i++) {
        const tp_tape_round *r = &rounds[i];
        if (r->msgs_off > tp.msgs_len || r->msgs_len > tp.msgs_len - r->msgs_off ||
            r->ev_first > tp.n_events || r->ev_n > tp.n_events - r->ev_first ||
            r->output.off > size || r->output.len > size - r->output.off || (r->complete && !r->output.len))
            abort();
    }
    for (s = 0; s < tp.n_snaps; s++) {
        tp_tape_run run;
        if (snaps[s].data_off > tp.snap_len || snaps[s].size > tp.snap_len - snaps[s].data_off ||
            snaps[s].index > tp.n_rounds)
            abort();
        if (tp_snap_decode(&node, snap_data + snaps[s].data_off, snaps[s].size) != 0)
            continue;
        tp_logger_init(&box, node.cfg.id, node.cfg.role, 500);
        tp_replay_attach(&node, &box);
        memset(&run, 0, sizeof run);
        run.resume = snaps[s].index;
        tp_tape_replay(&tp, &node, &box, &run, got, sizeof got);
        if (run.at > tp.n_rounds || run.got_len > sizeof got || run.counted > tp.n_rounds ||
            (run.why != TP_TAPE_END && run.at >= tp.n_rounds))
            abort();
    }
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    if (size < 1)
        return 0;
    if (data[0] & 1u)
        tape(data + 1, size - 1);
    else
        walk(data + 1, size - 1);
    return 0;
}
