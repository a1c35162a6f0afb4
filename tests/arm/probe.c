/* probe.c - the firmware core on a Cortex-M3, alone: a bare-metal image for
 * the LM3S8962 memory map (QEMU: -M lm3s6965evb) holding one mapping robot
 * and one patroller as static tp_nodes, fed by a scripted neighbourhood.
 *
 * `make firmware-size` links it to report the flash and RAM a robot needs
 * (the node is in .bss).  `make firmware-qemu` runs it: it paints its stack,
 * runs PROBE_ROUNDS rounds in which the patroller is served by the owner
 * (two triangles, the patroller moving back and forth), then prints over
 * UART0 the deepest stack tp_node_step used and the moves made, and exits
 * through semihosting with status 0 when the moves are as expected.
 */
#include <stdint.h>
#include <string.h>

#include "m3rig.h"
#include "tripatrol/node.h"

#define PROBE_ROUNDS 400
#define PROBE_PAINT 0xA5A5A5A5u
#define PROBE_PAINT_WORDS 1024 /* 4 KB of stack painted */

static tp_node probe_owner, probe_pat; /* a robot's whole state */
static tp_outbox probe_oo, probe_po;

/* ---- the scripted neighbourhood -------------------------------------------- */
typedef struct probe_box {
    tp_rx rx[12];
    uint8_t buf[12][TP_RADIO_PAYLOAD_MAX];
    uint16_t n;
} probe_box;

static void probe_add(probe_box *b, uint8_t chan, tp_bearing bearing, const uint8_t *p, uint8_t len)
{
    if (b->n >= 12)
        return;
    memcpy(b->buf[b->n], p, len);
    b->rx[b->n].data = b->buf[b->n];
    b->rx[b->n].len = len;
    b->rx[b->n].chan = chan;
    b->rx[b->n].bearing = bearing;
    b->n++;
}

static void probe_beacon(probe_box *b, tp_robot_id id, tp_bearing bearing)
{
    tp_msg m;
    uint8_t buf[8];
    m.type = TP_MSG_BEACON;
    m.u.beacon.id = id;
    m.u.beacon.role = TP_ROLE_MAPPING;
    m.u.beacon.ver = 0;
    probe_add(b, TP_CHAN_IR, bearing, buf, (uint8_t)tp_wire_encode(&m, buf, sizeof buf));
}

static void probe_outbox_into(probe_box *b, const tp_outbox *o, tp_bearing bearing, int ir)
{
    int i;
    if (ir && o->ir_len)
        probe_add(b, TP_CHAN_IR, bearing, o->ir, o->ir_len);
    for (i = 0; i < o->n_radio; i++)
        probe_add(b, TP_CHAN_RADIO, 0, o->radio[i], o->radio_len[i]);
}

static uint32_t probe_stack_used(const uint32_t *low)
{
    int i = 0;
    while (i < PROBE_PAINT_WORDS && low[i] == PROBE_PAINT)
        i++;
    return (uint32_t)(PROBE_PAINT_WORDS - i) * 4u;
}

static void probe_paint(uint32_t *low)
{
    int i;
    for (i = 0; i < PROBE_PAINT_WORDS; i++)
        low[i] = PROBE_PAINT;
}

int main(void)
{
    /* The owner (robot 1) owns both triangles of the square 1-2-4-3:
     * 10 = (1, 2, 4) and 11 = (1, 4, 3).  The patroller (900) starts in 10. */
    tp_node_cfg c;
    probe_box ob, pb;
    uint32_t here, *low, used_owner = 0, used_pat = 0, used;
    int r, moving = 0, in_tri = 10;

    tp_node_cfg_default(&c, 1, TP_ROLE_MAPPING);
    c.policy = TP_POLICY_LRV_V;
    tp_node_init(&probe_owner, &c);
    tp_node_add_owned_triangle(&probe_owner, 10, 1, 2, 4);
    tp_node_add_owned_triangle(&probe_owner, 11, 1, 4, 3);
    tp_node_cfg_default(&c, 900, TP_ROLE_PATROLLER);
    tp_node_init(&probe_pat, &c);

    low = (uint32_t *)((uintptr_t)&here - 64u - 4u * PROBE_PAINT_WORDS);
    for (r = 0; r < PROBE_ROUNDS; r++) {
        ob.n = pb.n = 0;
        probe_beacon(&ob, 2, 0);
        probe_beacon(&ob, 3, 64);
        probe_beacon(&ob, 4, 32);
        probe_outbox_into(&ob, &probe_po, 0, 1);
        /* the patroller hears the corners of its triangle */
        probe_outbox_into(&pb, &probe_oo, 0, 1);
        probe_beacon(&pb, 4, 80);
        probe_beacon(&pb, in_tri == 10 ? 2 : 3, 200);
        {
            tp_inbox in;
            in.rx = ob.rx;
            in.n = ob.n;
            in.moved = 0;
            probe_paint(low);
            tp_node_step(&probe_owner, &in, &probe_oo);
            used = probe_stack_used(low);
            used_owner = used > used_owner ? used : used_owner;
            in.rx = pb.rx;
            in.n = pb.n;
            in.moved = (uint8_t)(moving == 1);
            probe_paint(low);
            tp_node_step(&probe_pat, &in, &probe_po);
            used = probe_stack_used(low);
            used_pat = used > used_pat ? used : used_pat;
        }
        if (moving > 0)
            moving--;
        if (probe_po.has_move) {
            in_tri = (int)probe_po.move.to;
            moving = 3;
        }
    }
    m3_puts("tripatrol probe: sizeof(tp_node)=");
    m3_putu((uint32_t)sizeof(tp_node));
    m3_puts(" stack(owner step)=");
    m3_putu(used_owner);
    m3_puts(" stack(patroller step)=");
    m3_putu(used_pat);
    m3_puts(" moves=");
    m3_putu(probe_pat.stats.pat_moves);
    m3_puts(" visits=");
    m3_putu((uint32_t)probe_owner.tris.e[0].visits + probe_owner.tris.e[1].visits);
    m3_puts(" drops=");
    m3_putu(probe_owner.stats.drop[TP_DROP_BAD_FIELD] + probe_pat.stats.drop[TP_DROP_BAD_FIELD]);
    m3_puts("\n");
    m3_exit(probe_pat.stats.pat_moves > 50 &&
               probe_owner.tris.e[0].visits + probe_owner.tris.e[1].visits >= probe_pat.stats.pat_moves);
    return 0;
}
