/* fuzz_node.c - libFuzzer target: a whole robot fed hostile input.
 *
 * A mapping robot M (id 1, sides 2..6, owning triangles 10 = (1, 2, 3) and
 * 11 = (1, 3, 4)) and a patroller P (id 900) exchange their own messages
 * round after round, and both also hear the fuzzer's messages.  Every round
 * M hears well-formed beacons of 2, 3 and 4 (so its triangles are alive and
 * the patrol machinery is reachable); everything else comes from the input:
 *
 *   input := record*      record := ctl len byte[len]
 *   ctl bit 0: channel (0 IR, 1 radio)   bit 1: to P (else to M)
 *       bit 2: end the round after it     bits 3..7: bearing / 8
 *   len: the message length (0..255; cut at the end of the input)
 *
 * After every round the invariants of the state hold: tables within their
 * capacities, the deployment (sides, owned triangles) intact, every message
 * sent well formed and within its channel, counters that only grow.
 * ASan and UBSan watch every access.
 */
#include <stdlib.h>
#include <string.h>

#include "tripatrol/node.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

#define FZ_BATCH 48

typedef struct fz_box {
    tp_rx rx[FZ_BATCH];
    uint8_t buf[FZ_BATCH][256];
    int n;
} fz_box;

static void fz_add(fz_box *b, uint8_t chan, tp_bearing bearing, const uint8_t *p, size_t len)
{
    if (b->n >= FZ_BATCH)
        return;
    memcpy(b->buf[b->n], p, len);
    b->rx[b->n].data = b->buf[b->n];
    b->rx[b->n].len = (uint16_t)len;
    b->rx[b->n].chan = chan;
    b->rx[b->n].bearing = bearing;
    b->n++;
}

static void fz_outbox_into(fz_box *b, const tp_outbox *o)
{
    int i;
    if (o->ir_len)
        fz_add(b, TP_CHAN_IR, 64, o->ir, o->ir_len);
    for (i = 0; i < o->n_radio; i++)
        fz_add(b, TP_CHAN_RADIO, 0, o->radio[i], o->radio_len[i]);
}

static void fz_check_out(const tp_outbox *o)
{
    tp_msg m;
    int i;
    if (o->ir_len > TP_IR_PAYLOAD_MAX || o->n_radio > TP_RADIO_TX_MAX)
        abort();
    if (o->ir_len && tp_wire_decode(TP_CHAN_IR, o->ir, o->ir_len, &m) != TP_DROP_NONE)
        abort();
    for (i = 0; i < o->n_radio; i++)
        if (o->radio_len[i] > TP_RADIO_PAYLOAD_MAX ||
            tp_wire_decode(TP_CHAN_RADIO, o->radio[i], o->radio_len[i], &m) != TP_DROP_NONE)
            abort();
}

static uint32_t fz_sum(const tp_stats *s)
{
    uint32_t t = 0;
    int i;
    for (i = 0; i < TP_DROP_COUNT; i++)
        t += s->drop[i];
    for (i = 0; i < TP_MSG_TYPES; i++)
        t += s->rx[i];
    return t;
}

static void fz_check_mapping(const tp_node *n)
{
    int i;
    if (n->nbrs.n > TP_NBR_MAX || n->tris.n > TP_TRI_MAX || n->tris.n_owned != 2 ||
        n->nbrs.sides != 5)
        abort();
    if (n->tris.id[0] != 10 || n->tris.id[1] != 11 || n->tris.e[0].v[0] != 1 ||
        n->tris.e[1].v[0] != 1 || !(n->tris.e[0].flags & TP_TRI_OWNED))
        abort();
    for (i = 0; i < n->nbrs.n; i++)
        if (n->nbrs.id[i] == 1 || n->nbrs.id[i] == TP_ROBOT_NONE)
            abort();
    for (i = n->tris.n_owned; i < n->tris.n; i++)
        if (n->tris.e[i].flags & TP_TRI_OWNED)
            abort();
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    static tp_node m, p; /* static: keeps the 2 KB off the fuzzer's stack; reset below */
    tp_node_cfg c;
    tp_outbox mo, po;
    fz_box mb, pb;
    size_t at = 0;
    int rounds = 0;
    uint32_t msum = 0, psum = 0;

    tp_node_cfg_default(&c, 1, TP_ROLE_MAPPING);
    c.policy = (uint8_t)(size % TP_POLICY_COUNT);
    tp_node_init(&m, &c);
    tp_node_add_neighbour(&m, 5);
    tp_node_add_neighbour(&m, 6);
    tp_node_add_owned_triangle(&m, 10, 1, 2, 3);
    tp_node_add_owned_triangle(&m, 11, 4, 3, 1);
    tp_node_cfg_default(&c, 900, TP_ROLE_PATROLLER);
    tp_node_init(&p, &c);
    memset(&mo, 0, sizeof mo);
    memset(&po, 0, sizeof po);

    while (at < size && rounds < 200) {
        int end = 0;
        mb.n = pb.n = 0;
        {   /* M's corners */
            tp_msg b;
            uint8_t buf[8];
            tp_robot_id id;
            b.type = TP_MSG_BEACON;
            b.u.beacon.role = 0;
            b.u.beacon.ver = 0;
            for (id = 2; id <= 4; id++) {
                b.u.beacon.id = id;
                fz_add(&mb, TP_CHAN_IR, (tp_bearing)(id * 60),
                       buf, tp_wire_encode(&b, buf, sizeof buf));
            }
        }
        fz_outbox_into(&mb, &po);
        fz_outbox_into(&pb, &mo);
        while (at < size && !end) {
            const uint8_t ctl = data[at++];
            size_t len = at < size ? data[at++] : 0;
            if (len > size - at)
                len = size - at;
            fz_add((ctl & 2u) ? &pb : &mb, (uint8_t)(ctl & 1u), (tp_bearing)(ctl & 0xF8u),
                   data + at, len);
            at += len;
            end = (ctl & 4u) != 0;
        }
        {
            tp_inbox in;
            in.rx = mb.rx;
            in.n = (uint16_t)mb.n;
            in.moved = 0;
            tp_node_step(&m, &in, &mo);
            in.rx = pb.rx;
            in.n = (uint16_t)pb.n;
            in.moved = (uint8_t)(rounds % 5 == 4);
            tp_node_step(&p, &in, &po);
        }
        fz_check_out(&mo);
        fz_check_out(&po);
        fz_check_mapping(&m);
        if (p.nbrs.n > TP_NBR_MAX || p.tris.n > TP_TRI_MAX || p.tris.n_owned != 0 ||
            p.pat.state > TP_PAT_BACKOFF)
            abort();
        if (fz_sum(&m.stats) < msum || fz_sum(&p.stats) < psum)
            abort();
        msum = fz_sum(&m.stats);
        psum = fz_sum(&p.stats);
        rounds++;
    }
    return 0;
}
