/* test_sha512.c - SHA-512 (tripatrol/sha512.h) on the FIPS 180-4 examples
 * ("abc", the 896-bit message, a million 'a') and the empty message, every
 * way of cutting a message into updates against the one-shot digest (the
 * lengths where the padding takes a second block among them), a copied
 * context, the length limit and the unusable states. */
#include <stdint.h>
#include <string.h>

#include "check.h"
#include "tripatrol/sha512.h"

static int same_hex(const uint8_t *d, const char *h)
{
    uint8_t want[TP_SHA512_LEN];
    check_unhex(h, want, TP_SHA512_LEN);
    return memcmp(d, want, TP_SHA512_LEN) == 0;
}

static int all_zero(const uint8_t *p, size_t n)
{
    size_t i;
    for (i = 0; i < n; i++)
        if (p[i])
            return 0;
    return 1;
}

static uint8_t pattern[1200];
static void fill_pattern(void)
{
    uint32_t x = 2463534242u;
    size_t i;
    for (i = 0; i < sizeof pattern; i++) {
        x ^= x << 13;
        x ^= x >> 17;
        x ^= x << 5;
        pattern[i] = (uint8_t)(x >> 24);
    }
}

static const char *abc_digest =
    "ddaf35a193617abacc417349ae20413112e6fa4e89a97ea20a9eeee64b55d39a"
    "2192992a274fc1a836ba3c23a3feebbd454d4423643ce80e2a9ac94fa54ca49f";

static void test_fips_examples(void)
{
    static uint8_t million[1000000];
    static const char *two = "abcdefghbcdefghicdefghijdefghijkefghijklfghijklmghijklmn"
                             "hijklmnoijklmnopjklmnopqklmnopqrlmnopqrsmnopqrstnopqrstu";
    static const char *million_digest =
        "e718483d0ce769644e2e42c7bc15b4638e1f98b13b2044285632a803afa973eb"
        "de0ff244877ea60a4cb0432ce577c31beb009c5c2c49aa2e4eadb217ad8cc09b";
    uint8_t d[TP_SHA512_LEN];
    tp_sha512_ctx c;
    size_t done, step;
    CHECK_EQ(tp_sha512((const uint8_t *)"abc", 3, d), 0);
    CHECK(same_hex(d, abc_digest));
    CHECK_EQ(strlen(two), 112); /* 896 bits: the padding takes a second block */
    CHECK_EQ(tp_sha512((const uint8_t *)two, 112, d), 0);
    CHECK(same_hex(d, "8e959b75dae313da8cf4f72814fc143f8f7779c6eb9f7fa17299aeadb6889018"
                      "501d289e4900f7e4331b99dec4b5433ac7d329eeb6dd26545e96e55b874be909"));
    memset(million, 'a', sizeof million);
    CHECK_EQ(tp_sha512(million, sizeof million, d), 0);
    CHECK(same_hex(d, million_digest));
    /* the million in uneven pieces: 1, 2, ... 999 bytes, then the rest */
    tp_sha512_init(&c);
    for (done = 0, step = 1; done < sizeof million; done += step, step = step % 999 + 1) {
        if (step > sizeof million - done)
            step = sizeof million - done;
        CHECK_EQ(tp_sha512_update(&c, million + done, step), 0);
    }
    CHECK_EQ(tp_sha512_final(&c, d), 0);
    CHECK(same_hex(d, million_digest));
}

static void test_empty_message(void)
{
    const char *e = "cf83e1357eefb8bdf1542850d66d8007d620e4050b5715dc83f4a921d36ce9ce"
                    "47d0d13c5d85f2b0ff8318d2877eec2f63b931bd47417a81a538327af927da3e";
    uint8_t d[TP_SHA512_LEN];
    tp_sha512_ctx c;
    CHECK_EQ(tp_sha512(NULL, 0, d), 0);
    CHECK(same_hex(d, e));
    tp_sha512_init(&c);
    CHECK_EQ(tp_sha512_update(&c, NULL, 0), 0);
    CHECK_EQ(tp_sha512_update(&c, pattern, 0), 0);
    CHECK_EQ(tp_sha512_final(&c, d), 0);
    CHECK(same_hex(d, e));
}

/* Every cut of every message of 0..300 bytes into two updates (the block
 * is 128 bytes, the padding spills over at 112), of a 260-byte one into
 * three, and bytes one at a time, from every alignment; and a context
 * copied half way finishes to the same digest. */
static void test_every_split_gives_the_one_shot_digest(void)
{
    uint8_t one[TP_SHA512_LEN], d[TP_SHA512_LEN];
    tp_sha512_ctx c, copy;
    size_t n, i, j;
    long bad = 0, tried = 0;
    for (n = 0; n <= 300; n++) {
        size_t off = n % 8; /* unaligned starts too */
        CHECK_EQ(tp_sha512(pattern + off, n, one), 0);
        for (i = 0; i <= n; i++) {
            tp_sha512_init(&c);
            CHECK_EQ(tp_sha512_update(&c, pattern + off, i), 0);
            copy = c;
            CHECK_EQ(tp_sha512_update(&c, pattern + off + i, n - i), 0);
            CHECK_EQ(tp_sha512_final(&c, d), 0);
            bad += memcmp(d, one, sizeof d) != 0;
            CHECK_EQ(tp_sha512_update(&copy, pattern + off + i, n - i), 0);
            CHECK_EQ(tp_sha512_final(&copy, d), 0);
            bad += memcmp(d, one, sizeof d) != 0;
            tried += 2;
        }
        tp_sha512_init(&c);
        for (i = 0; i < n; i++)
            CHECK_EQ(tp_sha512_update(&c, pattern + off + i, 1), 0);
        CHECK_EQ(tp_sha512_final(&c, d), 0);
        bad += memcmp(d, one, sizeof d) != 0;
        tried++;
    }
    n = 260;
    CHECK_EQ(tp_sha512(pattern, n, one), 0);
    for (i = 0; i <= n; i += 3)
        for (j = i; j <= n; j++) {
            tp_sha512_init(&c);
            CHECK_EQ(tp_sha512_update(&c, pattern, i), 0);
            CHECK_EQ(tp_sha512_update(&c, pattern + i, j - i), 0);
            CHECK_EQ(tp_sha512_update(&c, pattern + j, n - j), 0);
            CHECK_EQ(tp_sha512_final(&c, d), 0);
            bad += memcmp(d, one, sizeof d) != 0;
            tried++;
        }
    printf("  %ld cuts of SHA-512 messages, %ld different from the one-shot digest\n", tried, bad);
    CHECK_EQ(bad, 0);
}

/* One bit of the message changes the digest (a digest that ignored some
 * input would pass the splits above). */
static void test_every_bit_counts(void)
{
    uint8_t one[TP_SHA512_LEN], d[TP_SHA512_LEN], m[200];
    size_t i;
    int same = 0;
    memcpy(m, pattern, sizeof m);
    CHECK_EQ(tp_sha512(m, sizeof m, one), 0);
    for (i = 0; i < 8 * sizeof m; i++) {
        m[i / 8] ^= (uint8_t)(1u << (i % 8));
        CHECK_EQ(tp_sha512(m, sizeof m, d), 0);
        same += memcmp(d, one, sizeof d) == 0;
        m[i / 8] ^= (uint8_t)(1u << (i % 8));
    }
    CHECK_EQ(same, 0);
    /* and the length does, with the same bytes (zeros) */
    memset(m, 0, sizeof m);
    CHECK_EQ(tp_sha512(m, 111, one), 0);
    CHECK_EQ(tp_sha512(m, 112, d), 0);
    CHECK(memcmp(d, one, sizeof d) != 0);
}

/* Final leaves the context unusable until init; a failed final writes zeros. */
static void test_a_finished_context(void)
{
    uint8_t d[TP_SHA512_LEN], e[TP_SHA512_LEN];
    tp_sha512_ctx c;
    tp_sha512_init(&c);
    CHECK_EQ(tp_sha512_update(&c, pattern, 100), 0);
    CHECK_EQ(tp_sha512_final(&c, d), 0);
    CHECK_EQ(tp_sha512_update(&c, pattern, 1), -1);
    CHECK_EQ(tp_sha512_update(&c, NULL, 0), -1);
    memset(e, 0x55, sizeof e);
    CHECK_EQ(tp_sha512_final(&c, e), -1);
    CHECK(all_zero(e, sizeof e));
    tp_sha512_init(&c);
    CHECK_EQ(tp_sha512_update(&c, pattern, 100), 0);
    CHECK_EQ(tp_sha512_final(&c, e), 0);
    CHECK(memcmp(d, e, sizeof d) == 0);
}

/* The byte count is 64 bits: a message that would pass TP_SHA512_MAX_BYTES
 * is refused, also when a single length says so, and nothing is read. */
static void test_the_length_limit(void)
{
    uint8_t d[TP_SHA512_LEN];
    tp_sha512_ctx c;
    tp_sha512_init(&c);
    CHECK_EQ(tp_sha512_update(&c, pattern, 5), 0);
    c.bytes = TP_SHA512_MAX_BYTES - 3; /* as if that much had been hashed (5 mod 128 kept) */
    CHECK_EQ(tp_sha512_update(&c, pattern, 3), 0);
    CHECK(c.bytes == TP_SHA512_MAX_BYTES);
    CHECK_EQ(tp_sha512_update(&c, NULL, 0), 0);
    CHECK_EQ(tp_sha512_final(&c, d), 0); /* the longest message still has a digest */

    tp_sha512_init(&c);
    c.bytes = TP_SHA512_MAX_BYTES - 3;
    CHECK_EQ(tp_sha512_update(&c, pattern, 4), -1);
    CHECK_EQ(tp_sha512_update(&c, pattern, 1), -1); /* and stays refused */
    memset(d, 0x55, sizeof d);
    CHECK_EQ(tp_sha512_final(&c, d), -1);
    CHECK(all_zero(d, sizeof d));

    /* where size_t reaches past the limit (a 64-bit host; never the Cortex-M3) */
    if ((uintmax_t)SIZE_MAX > (uintmax_t)TP_SHA512_MAX_BYTES) {
        memset(d, 0x55, sizeof d);
        CHECK_EQ(tp_sha512(pattern, (size_t)TP_SHA512_MAX_BYTES + 1u, d), -1);
        CHECK(all_zero(d, sizeof d));
        tp_sha512_init(&c);
        CHECK_EQ(tp_sha512_update(&c, pattern, 1), 0);
        CHECK_EQ(tp_sha512_update(&c, pattern, SIZE_MAX), -1);
    }
}

int main(void)
{
    fill_pattern();
    RUN(test_fips_examples);
    RUN(test_empty_message);
    RUN(test_every_split_gives_the_one_shot_digest);
    RUN(test_every_bit_counts);
    RUN(test_a_finished_context);
    RUN(test_the_length_limit);
    return check_report("test_sha512");
}
