/* fuzz_corediff.c - libFuzzer target: this tree's core and the base
 * commit's (corediff.h) fed the same hostile input must end every round
 * with the same bytes.  The robots and the input format are those of
 * tests/fuzz/fuzz_node.c (whose corpus seeds this target): a mapping robot
 * (id 1, sides 2..6, owning triangles 10 and 11) that hears its corners'
 * beacons every round, a patroller (id 900), each hearing what the other
 * sent, and both the fuzzer's messages:
 *
 *   input := record*      record := ctl len byte[len]
 *   ctl bit 0: channel (0 IR, 1 radio)   bit 1: to the patroller
 *       bit 2: end the round after it     bits 3..7: bearing / 8
 */
#include <stdlib.h>
#include <string.h>

#include "corediff.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

#define FZ_MSGS 48
#define FZ_DUMP 4096
#define FZ_POLICIES 6 /* TP_POLICY_COUNT, as fuzz_node.c picks one */

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    static uint8_t a[FZ_DUMP], b[FZ_DUMP];
    cd_fuzz_msg m[FZ_MSGS];
    size_t at = 0;
    int rounds = 0, k;

    cd_side_new.fz_reset((int)(size % FZ_POLICIES));
    cd_side_base.fz_reset((int)(size % FZ_POLICIES));
    while (at < size && rounds < 200) {
        int n = 0, end = 0;
        while (at < size && !end) {
            const uint8_t ctl = data[at++];
            size_t len = at < size ? data[at++] : 0;
            if (len > size - at)
                len = size - at;
            if (n < FZ_MSGS) {
                m[n].to = (uint8_t)((ctl >> 1) & 1u);
                m[n].chan = (uint8_t)(ctl & 1u);
                m[n].bearing = (uint8_t)(ctl & 0xF8u);
                m[n].len = (uint16_t)len;
                m[n].data = data + at;
                n++;
            }
            at += len;
            end = (ctl & 4u) != 0;
        }
        cd_side_new.fz_round(m, n, rounds % 5 == 4);
        cd_side_base.fz_round(m, n, rounds % 5 == 4);
        for (k = 0; k < 2; k++) {
            const size_t la = cd_side_new.fz_dump(k, a, sizeof a);
            const size_t lb = cd_side_base.fz_dump(k, b, sizeof b);
            if (la > sizeof a || la != lb || memcmp(a, b, la) != 0)
                abort(); /* the two cores parted */
        }
        rounds++;
    }
    return 0;
}
