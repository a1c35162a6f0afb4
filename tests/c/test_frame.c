/* Unit tests of the COBS + CRC-16 framing (firmware/log/src/frame.c). */
#include <string.h>

#include "check.h"
#include "tripatrol/frame.h"

static int decode_all(tp_frame_decoder *d, const uint8_t *wire, size_t n,
                      uint8_t out[][TP_FRAME_MAX_RECORD], int *lens, int max)
{
    int got = 0;
    size_t i;
    for (i = 0; i < n; i++) {
        int len = tp_frame_decoder_feed(d, wire[i], out[got < max ? got : max - 1]);
        if (len >= 0 && got < max)
            lens[got++] = len;
    }
    return got;
}

static void test_crc_check_value(void)
{
    /* CRC-16/CCITT-FALSE of "123456789" is 0x29B1, CRC-16/GENIBUS 0xD64E */
    CHECK_EQ(tp_crc16((const uint8_t *)"123456789", 9, 0xFFFF), 0x29B1);
    CHECK_EQ(tp_frame_crc((const uint8_t *)"123456789", 9), 0xD64E);
}

static void test_round_trip_and_no_zero_inside(void)
{
    uint8_t rec[TP_FRAME_MAX_RECORD], wire[TP_FRAME_MAX_WIRE], out[2][TP_FRAME_MAX_RECORD];
    int lens[2];
    size_t len, n, i;
    tp_frame_decoder d;
    for (len = 0; len <= TP_FRAME_MAX_RECORD; len += 7) {
        for (i = 0; i < len; i++)
            rec[i] = (uint8_t)(i % 3 == 0 ? 0 : i * 37);
        n = tp_frame_encode(rec, len, wire, sizeof wire);
        CHECK(n > 0 && n <= TP_FRAME_MAX_WIRE);
        CHECK_EQ(wire[n - 1], 0);
        for (i = 0; i + 1 < n; i++)
            CHECK(wire[i] != 0);
        tp_frame_decoder_init(&d);
        CHECK_EQ(decode_all(&d, wire, n, out, lens, 2), 1);
        CHECK_EQ(lens[0], (int)len);
        CHECK(memcmp(out[0], rec, len) == 0);
    }
}

static void test_too_long_or_too_small_buffer_is_refused(void)
{
    uint8_t rec[TP_FRAME_MAX_RECORD + 1] = {0}, wire[TP_FRAME_MAX_WIRE + 4];
    CHECK_EQ(tp_frame_encode(rec, TP_FRAME_MAX_RECORD + 1, wire, sizeof wire), 0);
    CHECK_EQ(tp_frame_encode(rec, 10, wire, 12), 0);
    CHECK(tp_frame_encode(rec, 10, wire, 14) > 0);
}

static void test_resync_after_damage(void)
{
    static const uint8_t a[] = {1, 2, 3, 0, 5}, b[] = {9, 0, 0, 8};
    uint8_t wire[64], out[4][TP_FRAME_MAX_RECORD];
    int lens[4];
    size_t na, nb, n = 0;
    tp_frame_decoder d;
    na = tp_frame_encode(a, sizeof a, wire, sizeof wire);
    memcpy(wire + na, wire, na); /* a twice */
    wire[na + 2] ^= 0x40;        /* flip a bit in the second copy */
    n = 2 * na;
    nb = tp_frame_encode(b, sizeof b, wire + n, sizeof wire - n);
    n += nb;
    tp_frame_decoder_init(&d);
    CHECK_EQ(decode_all(&d, wire, n, out, lens, 4), 2);
    CHECK_EQ(lens[0], (int)sizeof a);
    CHECK_EQ(lens[1], (int)sizeof b);
    CHECK(memcmp(out[1], b, sizeof b) == 0);
    CHECK_EQ(d.frames, 2);
    CHECK_EQ(d.dropped[TP_FRAME_DROP_CRC] + d.dropped[TP_FRAME_DROP_COBS], 1);
}

static void test_overlong_garbage_is_skipped_to_the_next_delimiter(void)
{
    static const uint8_t a[] = {7, 7, 7};
    uint8_t wire[600], out[2][TP_FRAME_MAX_RECORD];
    int lens[2];
    size_t n;
    tp_frame_decoder d;
    memset(wire, 0x55, 400);
    wire[400] = 0;
    n = 401 + tp_frame_encode(a, sizeof a, wire + 401, sizeof wire - 401);
    tp_frame_decoder_init(&d);
    CHECK_EQ(decode_all(&d, wire, n, out, lens, 2), 1);
    CHECK_EQ(lens[0], 3);
    CHECK_EQ(d.dropped[TP_FRAME_DROP_TOO_LONG], 1);
}

static void test_short_frame(void)
{
    static const uint8_t wire[] = {0x02, 0x11, 0x00}; /* one byte: no room for a CRC */
    uint8_t out[1][TP_FRAME_MAX_RECORD];
    int lens[1];
    tp_frame_decoder d;
    tp_frame_decoder_init(&d);
    CHECK_EQ(decode_all(&d, wire, sizeof wire, out, lens, 1), 0);
    CHECK_EQ(d.dropped[TP_FRAME_DROP_SHORT], 1);
}

int main(void)
{
    RUN(test_crc_check_value);
    RUN(test_round_trip_and_no_zero_inside);
    RUN(test_too_long_or_too_small_buffer_is_refused);
    RUN(test_resync_after_damage);
    RUN(test_overlong_garbage_is_skipped_to_the_next_delimiter);
    RUN(test_short_frame);
    return check_report("test_frame");
}
