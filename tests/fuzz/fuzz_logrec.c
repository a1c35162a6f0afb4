/* fuzz_logrec.c - libFuzzer target: log records, host commands, the logger.
 *
 * The robot's half (tp_log_encode, tp_log_cmd_decode; the tp_logger of
 * firmware/log/src/logger.c) against the host's half (tp_log_decode,
 * tp_log_cmd_encode), both in firmware/log/src/logcodec.c.  The first input
 * byte chooses what the rest is (buffers are copied to their exact size,
 * so ASan sees any access past them):
 *
 *   0  a record: if tp_log_decode accepts it, it re-encodes to exactly the
 *      same bytes (the encoding is canonical), needs exactly that capacity,
 *      and the unused slots of the struct are zero;
 *   1  a command: the same with tp_log_cmd_decode / tp_log_cmd_encode, and
 *      the record decoder refuses it;
 *   2  field values, read in order, for a record and then a command: the
 *      encoders accept exactly what the rules of protocol/records.json
 *      allow (checked here independently), and what they write decodes to
 *      the same fields;
 *   3  a script for a logger (robot 7, a mapping robot owning two
 *      triangles, its events wired to the logger), up to 64 steps of
 *      which up to 24 rounds:
 *        op % 11: 0 command (len % 12 bytes)  1 text (level, round, length,
 *                 first byte)  2 event  3 HELLO
 *                 4 pop  5 pop as a frame  6 pop as CAN frames
 *                 7 a round of the node + tp_logger_end_round  8 put a record
 *                 9 peek  10 drop
 *      After every step: the ring holds at most TP_LOG_RING bytes, its
 *      records are intact (each decodes, from robot 7), the counters add up
 *      (seq = queued + lost, queued - popped = count), a record is lost only
 *      when it does not fit the ring; a command for another
 *      robot, or without a header, changes nothing; a command for us is
 *      applied and answered by one ACK with the right status; what pop,
 *      pop_frame, pop_can and peek return decodes (through the frame decoder
 *      and the CAN reassembler) to the oldest record, a record that does
 *      not fit the caller's buffer stays queued, peek takes nothing and
 *      drop takes the oldest.
 *
 *   build/fuzz/fuzz_logrec -runs=10000000 build/fuzz/work-logrec tests/fuzz/corpus/logrec
 */
#include <stdlib.h>
#include <string.h>

#include "logcan_reasm.h"
#include "tripatrol/logcodec.h"
#include "tripatrol/frame.h"
#include "tripatrol/logrec.h"
#include "tripatrol/node.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

/* Checks only: no coverage feedback from them (it would only slow the
 * fuzzer; the code under test keeps all of its own). */
#define FZ_CHECK __attribute__((no_sanitize("coverage")))

#define FZ_ROBOT 7u
#define FZ_ROUNDS_MAX 24
#define FZ_OPS_MAX 64

typedef struct fz_in {
    const uint8_t *p;
    size_t n, at;
} fz_in;

static uint8_t fz_u8(fz_in *in)
{
    return in->at < in->n ? in->p[in->at++] : 0;
}

static uint16_t fz_u16(fz_in *in)
{
    const uint16_t hi = fz_u8(in);
    return (uint16_t)((hi << 8) | fz_u8(in));
}

static uint32_t fz_u32(fz_in *in)
{
    const uint32_t hi = fz_u16(in);
    return (hi << 16) | fz_u16(in);
}

/* A copy of p[0..n) in a buffer of exactly n bytes. */
static uint8_t *fz_dup(const uint8_t *p, size_t n)
{
    uint8_t *b = malloc(n ? n : 1u);
    if (b == 0)
        abort();
    if (n)
        memcpy(b, p, n);
    return b;
}

/* ---- the rules of records.json, written out again ----------------------- */

FZ_CHECK static size_t fz_rule_len(const tp_log_rec *r)
{
    unsigned i;
    if (r->robot == 0xFFFFu)
        return 0;
    switch (r->type) {
    case 1:
        return 25;
    case 2:
        return r->u.event.tri <= 0xFFFFFFu && r->u.event.tri2 <= 0xFFFFFFu ? 16 : 0;
    case 3: {
        const tp_log_round *o = &r->u.round;
        if (o->role > 1 || o->pstate > 7 || o->trunc_nbr > 1 || o->trunc_owned > 1 ||
            o->reserved != 0 || o->cur > 0xFFFFFFu || o->n_nbr > 24 || o->n_owned > 12)
            return 0;
        for (i = 0; i < o->n_owned; i++)
            if (o->owned[i].tri > 0xFFFFFFu || o->owned[i].valid > 1 || o->owned[i].never > 1 ||
                o->owned[i].edge_never > 7 || o->owned[i].reserved != 0)
                return 0;
        return 13u + 2u * o->n_nbr + 14u * o->n_owned;
    }
    case 4:
        return r->u.drops.n <= 16 ? 11u + 4u * r->u.drops.n : 0;
    case 5:
        return r->u.text.text_len <= 243 ? 7u + r->u.text.text_len : 0;
    case 6:
        return 9;
    case 7: {
        const tp_log_input *x = &r->u.input;
        return x->moved <= 1 && x->more <= 1 && x->part <= 7 && x->astray <= 2 && x->reserved == 0 &&
                       x->msgs_len <= 243
                   ? 7u + x->msgs_len
                   : 0;
    }
    case 8: {
        const tp_log_output *o = &r->u.output;
        return o->has_move <= 1 && o->reserved == 0 && o->n_radio <= 8 && o->move_to <= 0xFFFFFFu
                   ? 19u + 4u * o->n_radio
                   : 0;
    }
    case 9:
        return r->u.snap.parts >= 1 && r->u.snap.data_len <= 239 ? 11u + r->u.snap.data_len : 0;
    case 10:
        return r->u.move_end.result >= 1 && r->u.move_end.result <= 3 && r->u.move_end.to <= 0xFFFFFFu ? 12
                                                                                                       : 0;
    default:
        return 0;
    }
}

FZ_CHECK static int fz_rec_eq(const tp_log_rec *a, const tp_log_rec *b)
{
    unsigned i;
    if (a->type != b->type || a->robot != b->robot || a->round != b->round || a->seq != b->seq)
        return 0;
    switch (a->type) {
    case 1:
        return a->u.hello.version == b->u.hello.version && a->u.hello.hash == b->u.hello.hash &&
               a->u.hello.role == b->u.hello.role && a->u.hello.nbr_max == b->u.hello.nbr_max &&
               a->u.hello.tri_max == b->u.hello.tri_max &&
               a->u.hello.owned_max == b->u.hello.owned_max &&
               a->u.hello.round_ms == b->u.hello.round_ms &&
               a->u.hello.image_len == b->u.hello.image_len && a->u.hello.image_crc == b->u.hello.image_crc;
    case 2:
        return a->u.event.kind == b->u.event.kind && a->u.event.arg == b->u.event.arg &&
               a->u.event.subject == b->u.event.subject && a->u.event.tri == b->u.event.tri &&
               a->u.event.tri2 == b->u.event.tri2;
    case 3: {
        const tp_log_round *x = &a->u.round, *y = &b->u.round;
        if (x->role != y->role || x->pstate != y->pstate || x->trunc_nbr != y->trunc_nbr ||
            x->trunc_owned != y->trunc_owned || x->reserved != y->reserved || x->cur != y->cur ||
            x->n_known != y->n_known || x->n_nbr != y->n_nbr || x->n_owned != y->n_owned)
            return 0;
        for (i = 0; i < x->n_nbr; i++)
            if (x->nbr[i] != y->nbr[i])
                return 0;
        for (i = 0; i < x->n_owned; i++) {
            const tp_log_owned_tri *s = &x->owned[i], *t = &y->owned[i];
            if (s->tri != t->tri || s->valid != t->valid || s->never != t->never ||
                s->edge_never != t->edge_never || s->reserved != t->reserved || s->age != t->age ||
                s->visits != t->visits || s->uses[0] != t->uses[0] || s->uses[1] != t->uses[1] ||
                s->uses[2] != t->uses[2])
                return 0;
        }
        return 1;
    }
    case 4:
        if (a->u.drops.lost != b->u.drops.lost || a->u.drops.n != b->u.drops.n)
            return 0;
        for (i = 0; i < a->u.drops.n; i++)
            if (a->u.drops.count[i] != b->u.drops.count[i])
                return 0;
        return 1;
    case 5:
        return a->u.text.level == b->u.text.level && a->u.text.text_len == b->u.text.text_len &&
               memcmp(a->u.text.text, b->u.text.text, a->u.text.text_len) == 0;
    case 6:
        return a->u.ack.cmd == b->u.ack.cmd && a->u.ack.token == b->u.ack.token &&
               a->u.ack.status == b->u.ack.status;
    case 7: {
        const tp_log_input *x = &a->u.input, *y = &b->u.input;
        return x->moved == y->moved && x->more == y->more && x->part == y->part &&
               x->astray == y->astray && x->reserved == y->reserved && x->msgs_len == y->msgs_len &&
               memcmp(x->msgs, y->msgs, x->msgs_len) == 0;
    }
    case 8: {
        const tp_log_output *x = &a->u.output, *y = &b->u.output;
        if (x->has_move != y->has_move || x->reserved != y->reserved || x->ir_len != y->ir_len ||
            x->ir_crc != y->ir_crc || x->n_radio != y->n_radio || x->move_to != y->move_to ||
            x->move_crc != y->move_crc || x->n_events != y->n_events ||
            x->events_crc != y->events_crc)
            return 0;
        for (i = 0; i < x->n_radio; i++)
            if (x->radio[i].mtype != y->radio[i].mtype || x->radio[i].len != y->radio[i].len ||
                x->radio[i].crc != y->radio[i].crc)
                return 0;
        return 1;
    }
    case 9: {
        const tp_log_snap *x = &a->u.snap, *y = &b->u.snap;
        return x->snap == y->snap && x->part == y->part && x->parts == y->parts &&
               x->size == y->size && x->data_len == y->data_len &&
               memcmp(x->data, y->data, x->data_len) == 0;
    }
    case 10:
        return a->u.move_end.result == b->u.move_end.result && a->u.move_end.to == b->u.move_end.to &&
               a->u.move_end.rounds == b->u.move_end.rounds;
    default:
        return 0;
    }
}

/* Field values in order; counts may exceed the arrays (then only the
 * array's worth of entries is read). */
static void fz_read_rec(fz_in *in, tp_log_rec *r)
{
    unsigned i, k;
    memset(r, 0, sizeof *r);
    r->type = fz_u8(in);
    r->robot = fz_u16(in);
    r->round = fz_u16(in);
    r->seq = fz_u8(in);
    switch (r->type) {
    case 1:
        r->u.hello.version = fz_u8(in);
        r->u.hello.hash = fz_u32(in);
        r->u.hello.role = fz_u8(in);
        r->u.hello.nbr_max = fz_u8(in);
        r->u.hello.tri_max = fz_u8(in);
        r->u.hello.owned_max = fz_u8(in);
        r->u.hello.round_ms = fz_u16(in);
        r->u.hello.image_len = fz_u32(in);
        r->u.hello.image_crc = fz_u32(in);
        break;
    case 2:
        r->u.event.kind = fz_u8(in);
        r->u.event.arg = fz_u8(in);
        r->u.event.subject = fz_u16(in);
        r->u.event.tri = fz_u32(in);
        r->u.event.tri2 = fz_u32(in);
        break;
    case 3: {
        tp_log_round *o = &r->u.round;
        o->role = fz_u8(in);
        o->pstate = fz_u8(in);
        o->trunc_nbr = fz_u8(in);
        o->trunc_owned = fz_u8(in);
        o->reserved = fz_u8(in);
        o->cur = fz_u32(in);
        o->n_known = fz_u8(in);
        o->n_nbr = fz_u8(in);
        for (i = 0; i < o->n_nbr && i < TP_LOG_ROUND_NBR_MAX; i++)
            o->nbr[i] = fz_u16(in);
        o->n_owned = fz_u8(in);
        for (i = 0; i < o->n_owned && i < TP_LOG_ROUND_OWNED_MAX; i++) {
            tp_log_owned_tri *t = &o->owned[i];
            t->tri = fz_u32(in);
            t->valid = fz_u8(in);
            t->never = fz_u8(in);
            t->edge_never = fz_u8(in);
            t->reserved = fz_u8(in);
            t->age = fz_u16(in);
            t->visits = fz_u16(in);
            for (k = 0; k < 3; k++)
                t->uses[k] = fz_u16(in);
        }
        break;
    }
    case 4:
        r->u.drops.lost = fz_u32(in);
        r->u.drops.n = fz_u8(in);
        for (i = 0; i < r->u.drops.n && i < TP_LOG_DROPS_COUNT_MAX; i++)
            r->u.drops.count[i] = fz_u32(in);
        break;
    case 5:
        r->u.text.level = fz_u8(in);
        r->u.text.text_len = fz_u8(in);
        for (i = 0; i < r->u.text.text_len && i < TP_LOG_TEXT_TEXT_MAX; i++)
            r->u.text.text[i] = (char)fz_u8(in);
        break;
    case 6:
        r->u.ack.cmd = fz_u8(in);
        r->u.ack.token = fz_u8(in);
        r->u.ack.status = fz_u8(in);
        break;
    case 7:
        r->u.input.moved = fz_u8(in);
        r->u.input.more = fz_u8(in);
        r->u.input.part = fz_u8(in);
        r->u.input.astray = fz_u8(in);
        r->u.input.reserved = fz_u8(in);
        r->u.input.msgs_len = fz_u8(in);
        for (i = 0; i < r->u.input.msgs_len && i < TP_LOG_INPUT_MSGS_MAX; i++)
            r->u.input.msgs[i] = fz_u8(in);
        break;
    case 8: {
        tp_log_output *o = &r->u.output;
        o->has_move = fz_u8(in);
        o->reserved = fz_u8(in);
        o->ir_len = fz_u8(in);
        o->ir_crc = fz_u16(in);
        o->n_radio = fz_u8(in);
        for (i = 0; i < o->n_radio && i < TP_LOG_OUTPUT_RADIO_MAX; i++) {
            o->radio[i].mtype = fz_u8(in);
            o->radio[i].len = fz_u8(in);
            o->radio[i].crc = fz_u16(in);
        }
        o->move_to = fz_u32(in);
        o->move_crc = fz_u16(in);
        o->n_events = fz_u8(in);
        o->events_crc = fz_u16(in);
        break;
    }
    case 9:
        r->u.snap.snap = fz_u8(in);
        r->u.snap.part = fz_u8(in);
        r->u.snap.parts = fz_u8(in);
        r->u.snap.size = fz_u16(in);
        r->u.snap.data_len = fz_u8(in);
        for (i = 0; i < r->u.snap.data_len && i < TP_LOG_SNAP_DATA_MAX; i++)
            r->u.snap.data[i] = fz_u8(in);
        break;
    case 10:
        r->u.move_end.result = fz_u8(in);
        r->u.move_end.to = fz_u32(in);
        r->u.move_end.rounds = fz_u16(in);
        break;
    default:
        break;
    }
}

/* ---- 0: records as the host receives them ------------------------------- */

FZ_CHECK static int fz_zero(const void *p, size_t n)
{
    const uint8_t *b = p;
    size_t i;
    for (i = 0; i < n; i++)
        if (b[i])
            return 0;
    return 1;
}

static void fz_record(const uint8_t *p, size_t n)
{
    uint8_t *buf = fz_dup(p, n);
    tp_log_rec r;
    const int rc = tp_log_decode(buf, n, &r);
    if ((n < TP_LOG_HDR_LEN && rc != TP_LOG_ESHORT) || (n > TP_LOG_MAX_LEN && rc != TP_LOG_ELONG))
        abort();
    if (rc != TP_LOG_OK) {
        if (rc > TP_LOG_ESHORT || rc < TP_LOG_EFIELD) /* the statuses are -1..-4 */
            abort();
    } else {
        uint8_t *out = malloc(n), *small = malloc(n - 1u);
        if (out == 0 || small == 0)
            abort();
        if (fz_rule_len(&r) != n || tp_log_len(&r) != n || tp_log_encode(&r, out, n) != n ||
            memcmp(out, buf, n) != 0 || tp_log_encode(&r, small, n - 1u) != 0)
            abort();
        /* unused slots are zero */
        if (r.type == TP_LOG_ROUND &&
            (!fz_zero(r.u.round.nbr + r.u.round.n_nbr,
                      sizeof r.u.round.nbr[0] * (TP_LOG_ROUND_NBR_MAX - r.u.round.n_nbr)) ||
             !fz_zero(r.u.round.owned + r.u.round.n_owned,
                      sizeof r.u.round.owned[0] * (TP_LOG_ROUND_OWNED_MAX - r.u.round.n_owned))))
            abort();
        if (r.type == TP_LOG_DROPS &&
            !fz_zero(r.u.drops.count + r.u.drops.n,
                     sizeof r.u.drops.count[0] * (TP_LOG_DROPS_COUNT_MAX - r.u.drops.n)))
            abort();
        if (r.type == TP_LOG_TEXT &&
            !fz_zero(r.u.text.text + r.u.text.text_len, TP_LOG_TEXT_TEXT_MAX - r.u.text.text_len))
            abort();
        if (r.type == TP_LOG_INPUT &&
            !fz_zero(r.u.input.msgs + r.u.input.msgs_len, TP_LOG_INPUT_MSGS_MAX - r.u.input.msgs_len))
            abort();
        if (r.type == TP_LOG_OUTPUT &&
            !fz_zero(r.u.output.radio + r.u.output.n_radio,
                     sizeof r.u.output.radio[0] * (TP_LOG_OUTPUT_RADIO_MAX - r.u.output.n_radio)))
            abort();
        if (r.type == TP_LOG_SNAP &&
            !fz_zero(r.u.snap.data + r.u.snap.data_len, TP_LOG_SNAP_DATA_MAX - r.u.snap.data_len))
            abort();
        free(out);
        free(small);
    }
    free(buf);
}

/* ---- 1: commands as the robot receives them ----------------------------- */

static int fz_cmd_ok(const tp_log_cmd *c)
{
    const tp_log_set_log *s = &c->u.set_log;
    if (c->type < TP_LOG_CMD_HELLO_REQ || c->type > TP_LOG_CMD_ENTER_LOADER)
        return 0;
    if (c->type == TP_LOG_CMD_ENTER_LOADER)
        return c->u.enter_loader.mode <= TP_LOG_LOADER_LIMBO;
    return c->type != TP_LOG_CMD_SET_LOG ||
           (s->event <= 1 && s->round <= 1 && s->drops <= 1 && s->text <= 1 && s->bbox <= 1 &&
            s->reserved == 0);
}

static void fz_command(const uint8_t *p, size_t n)
{
    uint8_t *buf = fz_dup(p, n);
    tp_log_cmd c;
    tp_log_rec r;
    const int rc = tp_log_cmd_decode(buf, n, &c);
    if (n < TP_LOG_CMD_HDR_LEN && rc != TP_LOG_ESHORT)
        abort();
    if (rc != TP_LOG_OK) {
        if (rc > TP_LOG_ESHORT || rc < TP_LOG_EFIELD) /* the statuses are -1..-4 */
            abort();
    } else {
        uint8_t *out = malloc(n), *small = malloc(n - 1u);
        if (out == 0 || small == 0)
            abort();
        if (!fz_cmd_ok(&c) || tp_log_cmd_len(c.type) != n || tp_log_cmd_encode(&c, out, n) != n ||
            memcmp(out, buf, n) != 0 || tp_log_cmd_encode(&c, small, n - 1u) != 0)
            abort();
        /* command codes are no record codes */
        if (tp_log_decode(buf, n, &r) == TP_LOG_OK)
            abort();
        free(out);
        free(small);
    }
    free(buf);
}

/* ---- 2: the encoders, from field values ---------------------------------- */

static void fz_encoders(const uint8_t *p, size_t n)
{
    fz_in in;
    tp_log_rec r, back;
    tp_log_cmd c, cback;
    uint8_t *buf = malloc(TP_LOG_MAX_LEN);
    size_t want, k;

    if (buf == 0)
        abort();
    in.p = p;
    in.n = n;
    in.at = 0;
    fz_read_rec(&in, &r);
    want = fz_rule_len(&r);
    k = tp_log_encode(&r, buf, TP_LOG_MAX_LEN);
    if (tp_log_len(&r) != want || k != want)
        abort();
    if (k > 0) {
        uint8_t *small = malloc(k - 1u ? k - 1u : 1u);
        if (small == 0)
            abort();
        if (tp_log_decode(buf, k, &back) != TP_LOG_OK || !fz_rec_eq(&r, &back) ||
            tp_log_encode(&r, small, k - 1u) != 0)
            abort();
        free(small);
    }

    memset(&c, 0, sizeof c);
    c.type = fz_u8(&in);
    c.robot = fz_u16(&in);
    c.token = fz_u8(&in);
    c.u.set_log.event = fz_u8(&in);
    c.u.set_log.round = fz_u8(&in);
    c.u.set_log.drops = fz_u8(&in);
    c.u.set_log.text = fz_u8(&in);
    c.u.set_log.bbox = fz_u8(&in);
    c.u.set_log.reserved = fz_u8(&in);
    c.u.set_log.round_period = fz_u8(&in);
    c.u.set_log.drops_period = fz_u8(&in);
    c.u.set_log.hello_period = fz_u8(&in);
    k = tp_log_cmd_encode(&c, buf, TP_LOG_MAX_LEN);
    if (k != (fz_cmd_ok(&c) ? tp_log_cmd_len(c.type) : 0u))
        abort();
    if (k > 0) {
        if (tp_log_cmd_decode(buf, k, &cback) != TP_LOG_OK || cback.type != c.type ||
            cback.robot != c.robot || cback.token != c.token)
            abort();
        if (c.type == TP_LOG_CMD_SET_LOG &&
            (cback.u.set_log.event != c.u.set_log.event ||
             cback.u.set_log.round != c.u.set_log.round ||
             cback.u.set_log.drops != c.u.set_log.drops ||
             cback.u.set_log.text != c.u.set_log.text || cback.u.set_log.bbox != c.u.set_log.bbox ||
             cback.u.set_log.reserved != 0 ||
             cback.u.set_log.round_period != c.u.set_log.round_period ||
             cback.u.set_log.drops_period != c.u.set_log.drops_period ||
             cback.u.set_log.hello_period != c.u.set_log.hello_period))
            abort();
        if (c.type == TP_LOG_CMD_ENTER_LOADER && cback.u.enter_loader.mode != c.u.enter_loader.mode)
            abort();
    }
    free(buf);
}

/* ---- 3: the logger --------------------------------------------------------- */

typedef struct fz_log {
    tp_logger l;
    tp_node node;
    uint32_t popped;
} fz_log;

/* The i-th queued record (0: the oldest) into rec; its length. */
FZ_CHECK static size_t fz_ring_rec(const tp_logger *l, unsigned which, uint8_t *rec)
{
    unsigned pos = l->head, i;
    size_t len = 0, k;
    for (i = 0; i <= which; i++) {
        len = l->ring[pos];
        for (k = 0; k < len; k++)
            rec[k] = l->ring[(pos + 1u + k) % TP_LOG_RING];
        pos = (pos + 1u + (unsigned)len) % TP_LOG_RING;
    }
    return len;
}

/* The ring is intact: its lengths add up to what is used; the newest
 * record (or, when full, every record) decodes, from robot 7.  The newest,
 * decoded, goes to *last (when there is one). */
FZ_CHECK static void fz_check_ring(const fz_log *f, tp_log_rec *last, int full)
{
    const tp_logger *l = &f->l;
    uint8_t rec[TP_LOG_MAX_LEN];
    unsigned pos = l->head, i, total = 0;
    tp_log_rec r;

    if (l->used > TP_LOG_RING || l->head >= TP_LOG_RING || l->count > l->queued ||
        l->queued - f->popped != l->count || l->seq != (uint8_t)(l->queued + l->lost) ||
        l->robot != FZ_ROBOT)
        abort();
    for (i = 0; i < l->count; i++) {
        const size_t len = l->ring[pos];
        if (len < TP_LOG_HDR_LEN || len > TP_LOG_MAX_LEN || total + 1u + len > l->used)
            abort();
        if (full || i + 1u == l->count) {
            size_t k;
            for (k = 0; k < len; k++)
                rec[k] = l->ring[(pos + 1u + k) % TP_LOG_RING];
            if (tp_log_decode(rec, len, &r) != TP_LOG_OK || r.robot != FZ_ROBOT)
                abort();
            if (last && i + 1u == l->count)
                *last = r;
        }
        total += 1u + (unsigned)len;
        pos = (pos + 1u + (unsigned)len) % TP_LOG_RING;
    }
    if (total != l->used)
        abort();
}

static void fz_start(fz_log *f)
{
    tp_node_cfg cfg;
    tp_logger_init(&f->l, FZ_ROBOT, TP_ROLE_MAPPING, 500);
    tp_node_cfg_default(&cfg, FZ_ROBOT, TP_ROLE_MAPPING);
    cfg.events.event = tp_logger_on_event;
    cfg.events.ctx = &f->l;
    if (tp_node_init(&f->node, &cfg) != TP_NODE_OK ||
        tp_node_add_owned_triangle(&f->node, 70, FZ_ROBOT, 8, 9) != TP_NODE_OK ||
        tp_node_add_owned_triangle(&f->node, 71, FZ_ROBOT, 9, 10) != TP_NODE_OK)
        abort();
    f->popped = 0;
}

/* One record of len bytes more was put (returns 1) or lost (0), and lost
 * only when it did not fit the ring. */
FZ_CHECK static int fz_put_one(const tp_logger *before, const tp_logger *after, size_t len)
{
    const int put = after->queued != before->queued;
    if ((uint8_t)(before->seq + 1u) != after->seq ||
        (after->queued - before->queued) + (after->lost - before->lost) != 1u ||
        put != (before->used + 1u + len <= TP_LOG_RING))
        abort();
    return put;
}

static void fz_op_command(fz_log *f, fz_in *in, tp_logger *snap)
{
    tp_logger *l = &f->l;
    const size_t len = fz_u8(in) % 12u;
    const tp_time now = fz_u16(in);
    uint8_t raw[12];
    uint8_t *buf;
    tp_log_cmd c;
    tp_log_rec last;
    size_t i;
    int rc, rc0, want;
    uint16_t to;

    memset(&last, 0, sizeof last);
    for (i = 0; i < len; i++)
        raw[i] = fz_u8(in);
    buf = fz_dup(raw, len);
    rc = tp_logger_command(l, now, buf, len);
    fz_check_ring(f, &last, 0);
    if (len < TP_LOG_CMD_HDR_LEN) {
        if (rc != TP_LOG_ESHORT || memcmp(l, snap, sizeof *l) != 0)
            abort();
        free(buf);
        return;
    }
    to = (uint16_t)((raw[1] << 8) | raw[2]);
    if (to != FZ_ROBOT && to != TP_ROBOT_NONE) {
        /* for another robot: nothing changes */
        if (rc != TP_LOG_ENOTUS || memcmp(l, snap, sizeof *l) != 0)
            abort();
        free(buf);
        return;
    }
    rc0 = tp_log_cmd_decode(buf, len, &c);
    if (rc != rc0)
        abort();
    want = 1 + (rc0 == TP_LOG_OK && raw[0] == TP_LOG_CMD_HELLO_REQ);
    if ((uint8_t)(snap->seq + want) != l->seq ||
        (l->queued - snap->queued) + (l->lost - snap->lost) != (uint32_t)want)
        abort();
    if (l->lost == snap->lost) {
        /* nothing lost: the newest record is the ACK */
        /* ENTER_LOADER: ok only for a logger whose robot has a loader */
        const uint8_t status = rc0 == TP_LOG_OK && raw[0] == TP_LOG_CMD_ENTER_LOADER && !l->loader_ok
                                   ? TP_LOG_ACK_UNSUPPORTED
                               : rc0 == TP_LOG_OK    ? TP_LOG_ACK_OK
                               : rc0 == TP_LOG_ETYPE ? TP_LOG_ACK_UNKNOWN
                                                     : TP_LOG_ACK_BAD;
        if (last.type != TP_LOG_ACK || last.u.ack.cmd != raw[0] || last.u.ack.token != raw[3] ||
            last.u.ack.status != status || last.round != now || last.seq != (uint8_t)(l->seq - 1u))
            abort();
    }
    if (rc0 == TP_LOG_OK && raw[0] == TP_LOG_CMD_ENTER_LOADER) {
        if (l->loader_req != (l->loader_ok ? 1u + raw[4] : snap->loader_req))
            abort();
        l->loader_req = 0; /* as the robot does once it acted */
    } else if (l->loader_req != snap->loader_req) {
        abort();
    }
    if (rc0 == TP_LOG_OK && raw[0] == TP_LOG_CMD_SET_LOG) {
        if (l->en_event != c.u.set_log.event || l->en_round != c.u.set_log.round ||
            l->en_drops != c.u.set_log.drops || l->en_text != c.u.set_log.text ||
            l->round_period != raw[5] || l->drops_period != raw[6] || l->hello_period != raw[7])
            abort();
    } else if (l->en_event != snap->en_event || l->en_round != snap->en_round ||
               l->en_drops != snap->en_drops || l->en_text != snap->en_text ||
               l->round_period != snap->round_period || l->drops_period != snap->drops_period ||
               l->hello_period != snap->hello_period) {
        abort();
    }
    free(buf);
}

static void fz_op_pops(fz_log *f, uint8_t op, fz_in *in, tp_logger *snap)
{
    tp_logger *l = &f->l;
    uint8_t head[TP_LOG_MAX_LEN];
    const size_t hlen = l->count ? fz_ring_rec(l, 0, head) : 0;
    size_t k;

    if (op == 9) {
        /* peek: the oldest record when it fits, nothing taken */
        const size_t cap = fz_u8(in);
        uint8_t *out = malloc(cap ? cap : 1u);
        if (out == 0)
            abort();
        k = tp_logger_peek(l, out, cap);
        if (hlen > 0 && hlen <= cap) {
            if (k != hlen || memcmp(out, head, hlen) != 0)
                abort();
        } else if (k != 0) {
            abort();
        }
        free(out);
        if (memcmp(l, snap, sizeof *l) != 0)
            abort();
        return;
    }
    if (op == 10) {
        tp_logger_drop(l);
        k = hlen;
    } else if (op == 4) {
        const size_t cap = fz_u8(in);
        uint8_t *out = malloc(cap ? cap : 1u);
        if (out == 0)
            abort();
        k = tp_logger_pop(l, out, cap);
        if (hlen > 0 && hlen <= cap) {
            if (k != hlen || memcmp(out, head, hlen) != 0)
                abort();
        } else if (k != 0) {
            abort();
        }
        free(out);
    } else if (op == 5) {
        const size_t cap = fz_u16(in) % 300u;
        uint8_t *out = malloc(cap ? cap : 1u);
        uint8_t rec[TP_FRAME_MAX_RECORD];
        tp_frame_decoder d;
        size_t i;
        if (out == 0)
            abort();
        k = tp_logger_pop_frame(l, out, cap);
        if (hlen > 0 && hlen + 4u <= cap) {
            int r = -1;
            if (k != hlen + 4u)
                abort();
            tp_frame_decoder_init(&d);
            for (i = 0; i < k; i++)
                r = tp_frame_decoder_feed(&d, out[i], rec);
            if (r != (int)hlen || memcmp(rec, head, hlen) != 0)
                abort();
        } else if (k != 0) {
            abort();
        }
        free(out);
    } else {
        const int max = fz_u8(in) % 33u;
        tp_can_frame *fr = malloc(sizeof *fr * (size_t)(max ? max : 1));
        tp_can_slot slot;
        tp_can_reasm ra;
        uint8_t rec[TP_FRAME_MAX_RECORD];
        int n, i, r = -1;
        if (fr == 0)
            abort();
        n = tp_logger_pop_can(l, fr, max);
        k = n > 0 ? hlen : 0;
        if (hlen > 0 && tp_can_frames_for(hlen) <= max) {
            if (n != tp_can_frames_for(hlen))
                abort();
            tp_can_reasm_init(&ra, &slot, 1);
            for (i = 0; i < n; i++) {
                r = tp_can_reasm_feed(&ra, fr[i].id, 1, fr[i].data, fr[i].dlc, rec);
                if ((r >= 0) != (i == n - 1))
                    abort();
            }
            if (r != (int)hlen || memcmp(rec, head, hlen) != 0)
                abort();
        } else if (n != 0) {
            abort();
        }
        free(fr);
    }
    if (k > 0) {
        f->popped++;
        if (l->count != snap->count - 1u || l->used != snap->used - 1u - hlen)
            abort();
    } else if (memcmp(l, snap, sizeof *l) != 0) {
        abort(); /* nothing taken: nothing changed */
    }
}

static void fz_logger(const uint8_t *p, size_t n)
{
    static fz_log f;
    static tp_logger snap;
    tp_log_rec r, last;
    fz_in in;
    int ops = 0, rounds = 0;

    memset(&last, 0, sizeof last);
    in.p = p;
    in.n = n;
    in.at = 0;
    fz_start(&f);
    f.l.loader_ok = (uint8_t)(n & 1u); /* a robot with a loader to hand over to, or one without */
    while (in.at < in.n && ops++ < FZ_OPS_MAX) {
        tp_logger *l = &f.l;
        const uint8_t op = (uint8_t)(fz_u8(&in) % 11u);
        memcpy(&snap, l, sizeof snap);
        switch (op) {
        case 0:
            fz_op_command(&f, &in, &snap);
            break;
        case 1: {
            const uint8_t level = fz_u8(&in);
            const tp_time now = fz_u16(&in);
            const size_t len = fz_u8(&in);
            const size_t keep = len > TP_LOG_TEXT_TEXT_MAX ? TP_LOG_TEXT_TEXT_MAX : len;
            const uint8_t fill = fz_u8(&in); /* the text: fill, fill + 1, ... */
            char raw[256];
            uint8_t *text;
            size_t i;
            for (i = 0; i < len; i++)
                raw[i] = (char)(uint8_t)(fill + i);
            text = fz_dup((const uint8_t *)raw, keep); /* the logger reads at most keep bytes */
            (void)tp_logger_text(l, now, level, (const char *)text, len);
            fz_check_ring(&f, &last, 0);
            if (!snap.en_text) {
                if (memcmp(l, &snap, sizeof snap) != 0)
                    abort();
            } else if (fz_put_one(&snap, l, TP_LOG_TEXT_LEN(keep)) &&
                       (last.type != TP_LOG_TEXT || last.u.text.level != level ||
                        last.u.text.text_len != keep || memcmp(last.u.text.text, raw, keep) != 0 ||
                        last.round != now)) {
                abort();
            }
            free(text);
            break;
        }
        case 2: {
            tp_event e;
            memset(&e, 0, sizeof e);
            e.kind = fz_u8(&in);
            e.arg = fz_u8(&in);
            e.round = fz_u16(&in);
            e.robot = fz_u16(&in);
            e.tri = fz_u32(&in);
            e.tri2 = fz_u32(&in);
            tp_logger_on_event(l, &e);
            fz_check_ring(&f, &last, 0);
            if (!snap.en_event) {
                if (memcmp(l, &snap, sizeof snap) != 0)
                    abort();
            } else if (fz_put_one(&snap, l, TP_LOG_EVENT_LEN) &&
                       (last.type != TP_LOG_EVENT || last.u.event.kind != e.kind ||
                        last.u.event.arg != e.arg || last.u.event.subject != e.robot ||
                        last.round != e.round ||
                        last.u.event.tri != (e.tri > 0xFFFFFFu ? TP_TRI_NONE : e.tri) ||
                        last.u.event.tri2 != (e.tri2 > 0xFFFFFFu ? TP_TRI_NONE : e.tri2))) {
                abort();
            }
            break;
        }
        case 3: {
            const tp_time now = fz_u16(&in);
            (void)tp_logger_hello(l, now);
            fz_check_ring(&f, &last, 0);
            if (fz_put_one(&snap, l, TP_LOG_HELLO_LEN) &&
                (last.type != TP_LOG_HELLO || last.u.hello.hash != TP_PROTO_HASH ||
                 last.u.hello.version != TP_PROTO_VERSION || last.u.hello.round_ms != 500 ||
                 last.round != now))
                abort();
            break;
        }
        case 4:
        case 5:
        case 6:
        case 9:
        case 10:
            fz_op_pops(&f, op, &in, &snap);
            fz_check_ring(&f, 0, 0);
            break;
        case 7:
            if (rounds++ < FZ_ROUNDS_MAX) {
                tp_outbox out;
                tp_node_step(&f.node, 0, &out);
                tp_logger_end_round(l, &f.node);
                fz_check_ring(&f, 0, 0);
            }
            break;
        case 8: {
            size_t want;
            int rc;
            uint8_t before_seq = l->seq;
            fz_read_rec(&in, &r);
            rc = tp_logger_put(l, &r);
            if (r.robot != FZ_ROBOT || r.seq != before_seq)
                abort();
            want = fz_rule_len(&r);
            fz_check_ring(&f, &last, 0);
            if ((uint8_t)(snap.seq + 1u) != l->seq ||
                (l->queued - snap.queued) + (l->lost - snap.lost) != 1u ||
                (l->queued != snap.queued) != (rc == 0) ||
                (rc == 0) != (want > 0 && snap.used + 1u + want <= TP_LOG_RING))
                abort();
            if (rc == 0 && !fz_rec_eq(&r, &last))
                abort();
            break;
        }
        }
    }
    fz_check_ring(&f, 0, 1);
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    if (size < 1)
        return 0;
    switch (data[0] & 3u) {
    case 0:
        fz_record(data + 1, size - 1);
        break;
    case 1:
        fz_command(data + 1, size - 1);
        break;
    case 2:
        fz_encoders(data + 1, size - 1);
        break;
    default:
        fz_logger(data + 1, size - 1);
        break;
    }
    return 0;
}
