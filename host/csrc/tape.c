/* tape.c - a robot's recorded rounds from its log's raw records, and their replay (tape.h). */
#include "tape.h"

#include <string.h>

#include "tripatrol/bytes.h"

#define TAPE_SEQ_FAR 200u /* a sequence gap larger than this is a repeat or a reboot, not losses */

int tp_tape_robots(const tp_tape *tape, uint16_t *ids, int cap)
{
    uint8_t seen[8192]; /* one bit per robot id */
    tp_log_rec rec;
    size_t i;
    int n = 0, k;
    memset(seen, 0, sizeof seen);
    for (i = 0; i < tape->n; i++) {
        const uint8_t *raw = tape->data + tape->off[i];
        uint16_t robot;
        if (tape->len[i] < TP_LOG_HDR_LEN || raw[0] != TP_LOG_INPUT)
            continue;
        robot = tp_get16(raw + 1);
        if (seen[robot >> 3] & (1u << (robot & 7u)))
            continue;
        if (tp_log_decode(raw, tape->len[i], &rec) == TP_LOG_OK)
            seen[robot >> 3] |= (uint8_t)(1u << (robot & 7u));
    }
    for (k = 0; k < 65536 && n < cap; k++)
        if (seen[k >> 3] & (1u << (k & 7u)))
            ids[n++] = (uint16_t)k;
    return n;
}

static int tape_append(uint8_t *buf, size_t *len, size_t cap, const uint8_t *src, size_t n)
{
    if (*len > cap || cap - *len < n)
        return -1;
    memcpy(buf + *len, src, n);
    *len += n;
    return 0;
}

int tp_tape_build(tp_tape *tape, tp_robot_id robot)
{
    tp_log_rec rec;
    tp_tape_round *cur = NULL;
    int64_t rnd = 0, snap_round = 0;
    unsigned last16 = 0, book_seq = 0, next_seq = 0;
    int have16 = 0, have_book = 0, have_next = 0, cur_more = 0;
    /* the snapshot being put together */
    int snap_open = 0;
    unsigned snap_number = 0, snap_parts = 0, snap_got = 0, snap_size = 0;
    size_t snap_start = 0, i;

    tape->hello = -1;
    for (i = 0; i < tape->n; i++) {
        const uint8_t *raw = tape->data + tape->off[i];
        const size_t len = tape->len[i];
        unsigned r16, seq;
        if (len < TP_LOG_HDR_LEN || tp_get16(raw + 1) != robot)
            continue; /* another robot's, good or not */
        r16 = tp_get16(raw + 3);
        seq = raw[5];
        /* counted as the host's capture counts them: every record with a header */
        if (have_book && seq != book_seq) {
            const unsigned gap = (seq - book_seq) & 0xFFu;
            tape->lost += gap <= TAPE_SEQ_FAR ? gap : 0u;
        }
        book_seq = (seq + 1u) & 0xFFu;
        have_book = 1;
        tape->records++;
        /* the round, unwrapped over every record with a header */
        if (!have16) {
            rnd = r16;
            have16 = 1;
        } else if (r16 != last16) {
            const unsigned d = (r16 - last16) & 0xFFFFu;
            rnd += d >= 0x8000u ? (int64_t)d - 0x10000 : (int64_t)d;
        }
        last16 = r16;
        if (tp_log_decode(raw, len, &rec) != TP_LOG_OK)
            continue;
        if (have_next && seq != next_seq && cur != NULL) {
            tape->gaps++;
            cur->complete = 0; /* something of this round may be missing */
        }
        next_seq = (seq + 1u) & 0xFFu;
        have_next = 1;
        switch (rec.type) {
        case TP_LOG_INPUT: {
            const uint8_t *msgs = raw + len - rec.u.input.msgs_len;
            if (rec.u.input.part == 0) {
                if (tape->n_rounds >= tape->rounds_cap)
                    return -1;
                cur = &tape->rounds[tape->n_rounds++];
                memset(cur, 0, sizeof *cur);
                cur->round = rnd;
                cur->t = tape->t[i];
                cur->msgs_off = tape->msgs_len;
                cur->ev_first = (uint32_t)tape->n_events;
                /* tp_inbox.moved (TP_MOVED_*): 0 none, 1 there, 2 elsewhere, 3 given up */
                cur->moved = rec.u.input.moved ? (uint8_t)(1u + rec.u.input.astray) : 0u;
                cur->complete = 1;
            } else if (cur == NULL || cur->round != rnd) {
                continue; /* a later part of a round whose start was lost */
            }
            if (tape_append(tape->msgs, &tape->msgs_len, tape->msgs_cap, msgs,
                            rec.u.input.msgs_len) != 0)
                return -1;
            cur->msgs_len += rec.u.input.msgs_len;
            cur_more = rec.u.input.more;
            break;
        }
        case TP_LOG_OUTPUT:
            if (cur != NULL && cur->output.len == 0 && rnd == cur->round) {
                cur->output.off = tape->off[i];
                cur->output.len = (uint32_t)len;
                if (cur_more)
                    cur->complete = 0;
            }
            break;
        case TP_LOG_EVENT:
            tape->events_logged = 1;
            if (cur != NULL && cur->output.len == 0) {
                if (tape->n_events >= tape->events_cap)
                    return -1;
                tape->events[tape->n_events].off = tape->off[i];
                tape->events[tape->n_events].len = (uint32_t)len;
                tape->n_events++;
                cur->ev_n++;
            }
            break;
        case TP_LOG_SNAP: {
            const tp_log_snap *s = &rec.u.snap;
            if (s->part == 0) {
                if (snap_open)
                    tape->snap_len = snap_start; /* an unfinished one: its parts dropped */
                snap_open = 1;
                snap_number = s->snap;
                snap_round = rnd;
                snap_parts = s->parts;
                snap_size = s->size;
                snap_got = 0;
                snap_start = tape->snap_len;
            }
            if (!snap_open || s->snap != snap_number || s->part != snap_got) {
                if (snap_open && s->part != 0)
                    tape->broken++;
                if (snap_open)
                    tape->snap_len = snap_start;
                snap_open = 0;
                continue;
            }
            snap_got++;
            if (tape_append(tape->snap_data, &tape->snap_len, tape->snap_cap,
                            raw + len - s->data_len, s->data_len) != 0)
                return -1;
            if (snap_got == snap_parts) {
                if (tape->snap_len - snap_start == snap_size) {
                    tp_tape_snap *out;
                    if (tape->n_snaps >= tape->snaps_cap)
                        return -1;
                    out = &tape->snaps[tape->n_snaps++];
                    out->round = snap_round;
                    out->index = (uint32_t)tape->n_rounds;
                    out->data_off = snap_start;
                    out->size = snap_size;
                } else {
                    tape->broken++;
                    tape->snap_len = snap_start;
                }
                snap_open = 0;
            }
            break;
        }
        case TP_LOG_HELLO:
            tape->hello = (int64_t)i;
            break;
        default:
            break;
        }
    }
    if (snap_open)
        tape->snap_len = snap_start;
    for (i = 0; i < tape->n_rounds; i++)
        if (tape->rounds[i].output.len == 0)
            tape->rounds[i].complete = 0;
    return 0;
}

/* Two records equal but for their sequence numbers. */
static int tape_same(const uint8_t *a, size_t alen, const uint8_t *b, size_t blen)
{
    return alen == blen && alen >= TP_LOG_HDR_LEN && memcmp(a, b, TP_LOG_HDR_LEN - 1u) == 0 &&
           memcmp(a + TP_LOG_HDR_LEN, b + TP_LOG_HDR_LEN, alen - TP_LOG_HDR_LEN) == 0;
}

void tp_tape_replay(const tp_tape *tape, tp_node *n, tp_logger *box, tp_tape_run *run, uint8_t *got,
                    size_t got_cap)
{
    uint8_t rec[TP_LOG_MAX_LEN];
    tp_outbox out;
    size_t i;
    run->why = TP_TAPE_END;
    run->got_len = 0;
    for (i = run->resume; i < tape->n_rounds; i++) {
        const tp_tape_round *r = &tape->rounds[i];
        const uint8_t *got_out = NULL, *ev = NULL;
        size_t got_out_len = 0, used = 0, len;
        uint32_t got_ev = 0, k;
        int counted, same;
        if (run->has_stop && r->round > run->stop)
            break;
        if (!r->complete) {
            run->why = TP_TAPE_INCOMPLETE;
            break;
        }
        if (tp_replay_round(n, box, tape->msgs + r->msgs_off, r->msgs_len, r->moved, &out) != 0) {
            run->why = TP_TAPE_MALFORMED;
            break;
        }
        /* what the logger wrote for the round, the OUTPUT (the last) and EVENTs kept */
        while ((len = tp_logger_pop(box, rec, sizeof rec)) > 0) {
            if (rec[0] != TP_LOG_OUTPUT && rec[0] != TP_LOG_EVENT)
                continue;
            if (used > got_cap || got_cap - used < 1u + len)
                continue; /* (got_cap >= TP_TAPE_GOT_MAX holds a round) */
            got[used] = (uint8_t)len;
            memcpy(got + used + 1, rec, len);
            if (rec[0] == TP_LOG_OUTPUT) {
                got_out = got + used + 1;
                got_out_len = len;
            } else if (got_ev++ == 0) {
                ev = got + used; /* the first EVENT's length byte */
            }
            used += 1u + len;
        }
        counted = !run->has_start || r->round >= run->start;
        if (counted) {
            if (run->counted == 0)
                run->first_round = r->round;
            run->last_round = r->round;
            run->counted++;
        }
        same = got_out != NULL &&
               tape_same(tape->data + r->output.off, r->output.len, got_out, got_out_len);
        if (same && tape->events_logged) {
            same = got_ev == r->ev_n;
            for (k = 0; same && k < r->ev_n; k++) {
                const tp_tape_ref *e = &tape->events[r->ev_first + k];
                while (ev[1] != TP_LOG_EVENT) /* (an OUTPUT between the EVENTs: not one of them) */
                    ev += 1u + ev[0];
                same = tape_same(tape->data + e->off, e->len, ev + 1, ev[0]);
                ev += 1u + ev[0];
            }
        }
        if (!same && counted) {
            run->why = TP_TAPE_DIFFERS;
            run->got_len = used;
            break;
        }
    }
    run->at = i;
}
