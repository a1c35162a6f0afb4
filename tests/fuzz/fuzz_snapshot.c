/* fuzz_snapshot.c - libFuzzer target: the snapshot decoder (host/csrc/snapdec.h).
 *
 * Input: one byte (bit 0: 0 puts the layout hash in front of the rest, so
 * the fuzzer need not find it; 1 takes the rest as it is), then the
 * snapshot bytes.  Decoding must stay inside them (ASan) and leave the
 * node alone when it refuses; a snapshot it accepts must re-encode to
 * exactly the same bytes (the encoding is canonical), decode again, and be
 * a state the core can step from (ASan, UBSan).
 *
 *   build/fuzz/fuzz_snapshot -runs=5000000 build/fuzz/work-snapshot
 */
#include <stdlib.h>
#include <string.h>

#include "snapdec.h"
#include "tripatrol/node.h"
#include "tripatrol/snapshot.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    static uint8_t buf[TP_SNAP_MAX + 64], again[TP_SNAP_MAX];
    static tp_node n, m, before;
    tp_outbox out;
    size_t len;
    int rc, i;
    if (size < 1 || size - 1 > sizeof buf - TP_SNAP_HEAD_LEN)
        return 0;
    if (data[0] & 1u) {
        len = size - 1;
        memcpy(buf, data + 1, len);
    } else {
        const uint32_t h = tp_snap_layout();
        buf[0] = (uint8_t)(h >> 24);
        buf[1] = (uint8_t)(h >> 16);
        buf[2] = (uint8_t)(h >> 8);
        buf[3] = (uint8_t)h;
        memcpy(buf + TP_SNAP_HEAD_LEN, data + 1, size - 1);
        len = size - 1 + TP_SNAP_HEAD_LEN;
    }
    memset(&n, 0x5A, sizeof n);
    before = n;
    rc = tp_snap_decode(&n, buf, len);
    if (rc != 0) {
        if (rc != TP_SNAP_ELEN && rc != TP_SNAP_ELAYOUT && rc != TP_SNAP_ERANGE)
            abort();
        if (memcmp(&n, &before, sizeof n) != 0)
            abort();
        return 0;
    }
    if (tp_snap_size(&n) != len || tp_snap_encode(&n, again, sizeof again) != len ||
        memcmp(again, buf, len) != 0)
        abort();
    if (tp_snap_decode(&m, again, len) != 0)
        abort();
    for (i = 0; i < 4; i++)
        tp_node_step(&n, NULL, &out);
    return 0;
}
