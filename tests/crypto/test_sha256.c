/* test_sha256.c - SHA-256 (tripatrol/sha256.h) on the FIPS 180-4 examples
 * and the empty message, HMAC-SHA256 (tripatrol/hmac.h) on RFC 4231's test
 * cases 1-7, every way of cutting a message into updates against the
 * one-shot digest, the 2^64-bit length limit and the unusable states, and
 * tp_ct_equal. */
#include <stdint.h>
#include <string.h>

#include "check.h"
#include "tripatrol/hmac.h"
#include "tripatrol/sha256.h"

/* n bytes of hex into out */
/* whether the first n bytes of d are those of hex h */
static int same_hex(const uint8_t *d, const char *h, size_t n)
{
    uint8_t want[TP_SHA256_LEN];
    check_unhex(h, want, n);
    return memcmp(d, want, n) == 0;
}

static uint8_t pattern[1000];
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


static void test_fips_examples(void)
{
    static uint8_t million[1000000];
    uint8_t d[TP_SHA256_LEN];
    tp_sha256_ctx c;
    const char *two = "abcdbcdecdefdefgefghfghighijhijkijkljklmklmnlmnomnopnopq";
    size_t done, step;
    CHECK_EQ(tp_sha256((const uint8_t *)"abc", 3, d), 0);
    CHECK(same_hex(d, "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad", 32));
    CHECK_EQ(strlen(two), 56); /* 448 bits: the padding takes a second block */
    CHECK_EQ(tp_sha256((const uint8_t *)two, 56, d), 0);
    CHECK(same_hex(d, "248d6a61d20638b8e5c026930c3e6039a33ce45964ff2167f6ecedd419db06c1", 32));
    memset(million, 'a', sizeof million);
    CHECK_EQ(tp_sha256(million, sizeof million, d), 0);
    CHECK(same_hex(d, "cdc76e5c9914fb9281a1c7e284d73e67f1809a48a497200e046d39ccc7112cd0", 32));
    /* the million in uneven pieces: 1, 2, ... 999 bytes, then the rest */
    tp_sha256_init(&c);
    for (done = 0, step = 1; done < sizeof million; done += step, step = step % 999 + 1) {
        if (step > sizeof million - done)
            step = sizeof million - done;
        CHECK_EQ(tp_sha256_update(&c, million + done, step), 0);
    }
    CHECK_EQ(tp_sha256_final(&c, d), 0);
    CHECK(same_hex(d, "cdc76e5c9914fb9281a1c7e284d73e67f1809a48a497200e046d39ccc7112cd0", 32));
}

static void test_empty_message(void)
{
    const char *e = "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855";
    uint8_t d[TP_SHA256_LEN];
    tp_sha256_ctx c;
    CHECK_EQ(tp_sha256(NULL, 0, d), 0);
    CHECK(same_hex(d, e, 32));
    tp_sha256_init(&c);
    CHECK_EQ(tp_sha256_update(&c, NULL, 0), 0);
    CHECK_EQ(tp_sha256_update(&c, pattern, 0), 0);
    CHECK_EQ(tp_sha256_final(&c, d), 0);
    CHECK(same_hex(d, e, 32));
    /* HMAC with an empty key over an empty message (checked with hashlib) */
    CHECK_EQ(tp_hmac_sha256(NULL, 0, NULL, 0, d), 0);
    CHECK(same_hex(d, "b613679a0814d9ec772f95d778c35fc5ff1697c493715653c6c712144292c5ad", 32));
}

typedef struct rfc_case {
    uint8_t key_byte; /* 0: the key is 0x01, 0x02, ... */
    size_t key_len;
    const char *text; /* NULL: data_len bytes of data_byte */
    uint8_t data_byte;
    size_t data_len;
    size_t mac_len;   /* case 5 gives 128 bits */
    const char *mac;
} rfc_case;

static void test_rfc4231_cases(void)
{
    static const rfc_case cases[7] = {
        {0x0b, 20, "Hi There", 0, 0, 32,
         "b0344c61d8db38535ca8afceaf0bf12b881dc200c9833da726e9376c2e32cff7"},
        {'J', 4, "what do ya want for nothing?", 0, 0, 32,
         "5bdcc146bf60754e6a042426089575c75a003f089d2739839dec58b964ec3843"},
        {0xaa, 20, NULL, 0xdd, 50, 32,
         "773ea91e36800e46854db8ebd09181a72959098b3ef8c122d9635514ced565fe"},
        {0, 25, NULL, 0xcd, 50, 32,
         "82558a389a443c0ea4cc819899f2083a85f0faa3e578f8077a2e3ff46729665b"},
        {0x0c, 20, "Test With Truncation", 0, 0, 16, "a3b6167473100ee06e0c796c2955552b"},
        {0xaa, 131, "Test Using Larger Than Block-Size Key - Hash Key First", 0, 0, 32,
         "60e431591ee0b67f0d8a26aacbf5b77f8e0bc6213728c5140546040f0ee37f54"},
        {0xaa, 131,
         "This is a test using a larger than block-size key and a larger than block-size "
         "data. The key needs to be hashed before being used by the HMAC algorithm.",
         0, 0, 32, "9b09ffa71b942fcb27635fbcd5b0e944bfdc63644f0713938a7f51535c3a35e2"},
    };
    int k;
    for (k = 0; k < 7; k++) {
        const rfc_case *t = &cases[k];
        uint8_t key[131], data[200], mac[TP_SHA256_LEN];
        size_t n, i;
        tp_hmac_sha256_ctx m;
        for (i = 0; i < t->key_len; i++)
            key[i] = t->key_byte ? t->key_byte : (uint8_t)(i + 1);
        if (k == 1)
            memcpy(key, "Jefe", 4);
        if (t->text) {
            n = strlen(t->text);
            memcpy(data, t->text, n);
        } else {
            n = t->data_len;
            memset(data, t->data_byte, n);
        }
        CHECK_EQ(tp_hmac_sha256(key, t->key_len, data, n, mac), 0);
        if (!same_hex(mac, t->mac, t->mac_len))
            fprintf(stderr, "RFC 4231 test case %d\n", k + 1);
        CHECK(same_hex(mac, t->mac, t->mac_len));
        /* the same a byte at a time */
        CHECK_EQ(tp_hmac_sha256_init(&m, key, t->key_len), 0);
        for (i = 0; i < n; i++)
            CHECK_EQ(tp_hmac_sha256_update(&m, data + i, 1), 0);
        CHECK_EQ(tp_hmac_sha256_final(&m, mac), 0);
        CHECK(same_hex(mac, t->mac, t->mac_len));
    }
}

/* Every cut of every message of 0..200 bytes into two updates, of a
 * 150-byte one into three, and bytes one at a time, from every alignment:
 * the one-shot digest each time. */
static void test_every_split_gives_the_one_shot_digest(void)
{
    uint8_t one[TP_SHA256_LEN], d[TP_SHA256_LEN];
    tp_sha256_ctx c;
    size_t n, i, j;
    long bad = 0, tried = 0;
    for (n = 0; n <= 200; n++) {
        size_t off = n % 4; /* unaligned starts too */
        CHECK_EQ(tp_sha256(pattern + off, n, one), 0);
        for (i = 0; i <= n; i++) {
            tp_sha256_init(&c);
            CHECK_EQ(tp_sha256_update(&c, pattern + off, i), 0);
            CHECK_EQ(tp_sha256_update(&c, pattern + off + i, n - i), 0);
            CHECK_EQ(tp_sha256_final(&c, d), 0);
            bad += memcmp(d, one, sizeof d) != 0;
            tried++;
        }
        tp_sha256_init(&c);
        for (i = 0; i < n; i++)
            CHECK_EQ(tp_sha256_update(&c, pattern + off + i, 1), 0);
        CHECK_EQ(tp_sha256_final(&c, d), 0);
        bad += memcmp(d, one, sizeof d) != 0;
        tried++;
    }
    n = 150;
    CHECK_EQ(tp_sha256(pattern, n, one), 0);
    for (i = 0; i <= n; i++)
        for (j = i; j <= n; j++) {
            tp_sha256_init(&c);
            CHECK_EQ(tp_sha256_update(&c, pattern, i), 0);
            CHECK_EQ(tp_sha256_update(&c, pattern + i, j - i), 0);
            CHECK_EQ(tp_sha256_update(&c, pattern + j, n - j), 0);
            CHECK_EQ(tp_sha256_final(&c, d), 0);
            bad += memcmp(d, one, sizeof d) != 0;
            tried++;
        }
    printf("  %ld cuts of SHA-256 messages, %ld different from the one-shot digest\n", tried, bad);
    CHECK_EQ(bad, 0);
}

static void test_every_split_gives_the_one_shot_hmac(void)
{
    static const size_t keys[] = {0, 1, 20, 63, 64, 65, 131, 300};
    uint8_t one[TP_SHA256_LEN], d[TP_SHA256_LEN];
    tp_hmac_sha256_ctx m;
    size_t k, n, i;
    long bad = 0, tried = 0;
    for (k = 0; k < sizeof keys / sizeof keys[0]; k++)
        for (n = 0; n <= 140; n++) {
            const uint8_t *key = pattern + 500, *msg = pattern + k;
            CHECK_EQ(tp_hmac_sha256(key, keys[k], msg, n, one), 0);
            for (i = 0; i <= n; i++) {
                CHECK_EQ(tp_hmac_sha256_init(&m, key, keys[k]), 0);
                CHECK_EQ(tp_hmac_sha256_update(&m, msg, i), 0);
                CHECK_EQ(tp_hmac_sha256_update(&m, msg + i, n - i), 0);
                CHECK_EQ(tp_hmac_sha256_final(&m, d), 0);
                bad += memcmp(d, one, sizeof d) != 0;
                tried++;
            }
        }
    printf("  %ld cuts of HMAC messages, %ld different from the one-shot MAC\n", tried, bad);
    CHECK_EQ(bad, 0);
}

/* RFC 2104's K0: a key over 64 bytes is its digest, shorter ones are
 * padded with zeros, a 64-byte key is taken as it is. */
static void test_how_keys_become_a_block(void)
{
    uint8_t a[TP_SHA256_LEN], b[TP_SHA256_LEN], kd[TP_SHA256_LEN], key[100];
    const uint8_t *msg = pattern + 7;
    size_t len;
    for (len = 65; len <= 100; len += 35) {
        CHECK_EQ(tp_sha256(pattern, len, kd), 0);
        CHECK_EQ(tp_hmac_sha256(pattern, len, msg, 77, a), 0);
        CHECK_EQ(tp_hmac_sha256(kd, sizeof kd, msg, 77, b), 0);
        CHECK(memcmp(a, b, sizeof a) == 0);
    }
    CHECK_EQ(tp_sha256(pattern, 64, kd), 0);
    CHECK_EQ(tp_hmac_sha256(pattern, 64, msg, 77, a), 0);
    CHECK_EQ(tp_hmac_sha256(kd, sizeof kd, msg, 77, b), 0);
    CHECK(memcmp(a, b, sizeof a) != 0);
    memcpy(key, pattern, 40);
    memset(key + 40, 0, 24);
    CHECK_EQ(tp_hmac_sha256(key, 40, msg, 77, a), 0);
    CHECK_EQ(tp_hmac_sha256(key, 64, msg, 77, b), 0);
    CHECK(memcmp(a, b, sizeof a) == 0);
    CHECK_EQ(tp_hmac_sha256(key, 41, msg, 77, b), 0); /* a zero byte more: the same K0 */
    CHECK(memcmp(a, b, sizeof a) == 0);
    key[63] = 1;
    CHECK_EQ(tp_hmac_sha256(key, 64, msg, 77, b), 0);
    CHECK(memcmp(a, b, sizeof a) != 0);
}

static int all_zero(const uint8_t *p, size_t n)
{
    size_t i;
    for (i = 0; i < n; i++)
        if (p[i])
            return 0;
    return 1;
}

/* Final wipes the context and leaves it unusable until init. */
static void test_a_finished_context(void)
{
    uint8_t d[TP_SHA256_LEN], e[TP_SHA256_LEN];
    tp_sha256_ctx c;
    tp_hmac_sha256_ctx m;
    size_t i;
    int zero = 1;
    tp_sha256_init(&c);
    CHECK_EQ(tp_sha256_update(&c, pattern, 100), 0);
    CHECK_EQ(tp_sha256_final(&c, d), 0);
    for (i = 0; i < 8; i++)
        zero &= c.h[i] == 0;
    CHECK(zero);
    CHECK(all_zero(c.buf, sizeof c.buf));
    CHECK_EQ(tp_sha256_update(&c, pattern, 1), -1);
    CHECK_EQ(tp_sha256_update(&c, NULL, 0), -1);
    memset(e, 0x55, sizeof e);
    CHECK_EQ(tp_sha256_final(&c, e), -1);
    CHECK(all_zero(e, sizeof e));
    tp_sha256_init(&c); /* init makes it whole again */
    CHECK_EQ(tp_sha256_update(&c, pattern, 100), 0);
    CHECK_EQ(tp_sha256_final(&c, e), 0);
    CHECK(memcmp(d, e, sizeof d) == 0);

    CHECK_EQ(tp_hmac_sha256_init(&m, pattern, 131), 0);
    CHECK_EQ(tp_hmac_sha256_update(&m, pattern, 10), 0);
    CHECK_EQ(tp_hmac_sha256_final(&m, d), 0);
    CHECK(all_zero(m.inner.buf, sizeof m.inner.buf) && all_zero(m.outer.buf, sizeof m.outer.buf));
    CHECK(all_zero((const uint8_t *)m.inner.h, sizeof m.inner.h));
    CHECK(all_zero((const uint8_t *)m.outer.h, sizeof m.outer.h));
    CHECK_EQ(tp_hmac_sha256_update(&m, pattern, 1), -1);
    memset(e, 0x55, sizeof e);
    CHECK_EQ(tp_hmac_sha256_final(&m, e), -1);
    CHECK(all_zero(e, sizeof e));
}

/* Messages of 2^61 bytes or more (2^64 bits) are refused, also when a
 * single length says so; nothing past the limit is read. */
static void test_the_length_limit(void)
{
    uint8_t d[TP_SHA256_LEN];
    tp_sha256_ctx c;
    tp_hmac_sha256_ctx m;
    tp_sha256_init(&c);
    CHECK_EQ(tp_sha256_update(&c, pattern, 5), 0);
    c.bytes = TP_SHA256_MAX_BYTES - 3; /* as if that much had been hashed */
    CHECK_EQ(tp_sha256_update(&c, pattern, 3), 0);
    CHECK(c.bytes == TP_SHA256_MAX_BYTES);
    CHECK_EQ(tp_sha256_update(&c, NULL, 0), 0);
    CHECK_EQ(tp_sha256_final(&c, d), 0); /* the longest message still has a digest */

    tp_sha256_init(&c);
    c.bytes = TP_SHA256_MAX_BYTES - 3;
    CHECK_EQ(tp_sha256_update(&c, pattern, 4), -1);
    CHECK_EQ(tp_sha256_update(&c, pattern, 1), -1); /* and stays refused */
    memset(d, 0x55, sizeof d);
    CHECK_EQ(tp_sha256_final(&c, d), -1);
    CHECK(all_zero(d, sizeof d));

    /* the inner hash takes a block before the message */
    CHECK_EQ(tp_hmac_sha256_init(&m, pattern, 16), 0);
    CHECK_EQ(tp_hmac_sha256_update(&m, pattern, 1), 0);
    m.inner.bytes = TP_SHA256_MAX_BYTES - 2;
    CHECK_EQ(tp_hmac_sha256_update(&m, pattern, 3), -1);
    memset(d, 0x55, sizeof d);
    CHECK_EQ(tp_hmac_sha256_final(&m, d), -1);
    CHECK(all_zero(d, sizeof d));

    /* where size_t reaches past the limit (not on the Cortex-M3) */
    if ((uintmax_t)SIZE_MAX > (uintmax_t)TP_SHA256_MAX_BYTES) {
        size_t huge = (size_t)TP_SHA256_MAX_BYTES + 1u;
        memset(d, 0x55, sizeof d);
        CHECK_EQ(tp_sha256(pattern, huge, d), -1);
        CHECK(all_zero(d, sizeof d));
        tp_sha256_init(&c);
        CHECK_EQ(tp_sha256_update(&c, pattern, SIZE_MAX), -1);
        CHECK_EQ(tp_hmac_sha256_init(&m, pattern, huge), -1); /* a key too long to hash */
        CHECK_EQ(tp_hmac_sha256_update(&m, pattern, 1), -1);
        memset(d, 0x55, sizeof d);
        CHECK_EQ(tp_hmac_sha256_final(&m, d), -1);
        CHECK(all_zero(d, sizeof d));
        memset(d, 0x55, sizeof d);
        CHECK_EQ(tp_hmac_sha256(pattern, 4, pattern, huge, d), -1);
        CHECK(all_zero(d, sizeof d));
    }
}

static void test_ct_equal(void)
{
    uint8_t a[TP_SHA256_LEN], b[TP_SHA256_LEN];
    size_t i;
    int bit, wrong = 0;
    CHECK_EQ(tp_sha256((const uint8_t *)"abc", 3, a), 0);
    memcpy(b, a, sizeof b);
    CHECK_EQ(tp_ct_equal(a, b, sizeof a), 1);
    CHECK_EQ(tp_ct_equal(a, a, sizeof a), 1);
    CHECK_EQ(tp_ct_equal(a, b, 0), 1);
    CHECK_EQ(tp_ct_equal(NULL, NULL, 0), 1);
    for (i = 0; i < sizeof a; i++) /* every bit of every byte counts */
        for (bit = 0; bit < 8; bit++) {
            b[i] ^= (uint8_t)(1u << bit);
            wrong += tp_ct_equal(a, b, sizeof a) != 0;
            wrong += tp_ct_equal(b, a, sizeof a) != 0;
            b[i] ^= (uint8_t)(1u << bit);
        }
    CHECK_EQ(wrong, 0);
    memset(b, 0xFF, sizeof b);
    memset(a, 0x00, sizeof a);
    CHECK_EQ(tp_ct_equal(a, b, sizeof a), 0);
    CHECK_EQ(tp_ct_equal(a, b, 1), 0);
    CHECK_EQ(tp_ct_equal(a, a + 1, sizeof a - 1), 1);
    /* a MAC checked this way: the right one passes, a one-bit change fails */
    CHECK_EQ(tp_hmac_sha256(pattern, 32, pattern + 40, 300, a), 0);
    CHECK_EQ(tp_hmac_sha256(pattern, 32, pattern + 40, 300, b), 0);
    CHECK_EQ(tp_ct_equal(a, b, TP_SHA256_LEN), 1);
    b[31] ^= 0x80u;
    CHECK_EQ(tp_ct_equal(a, b, TP_SHA256_LEN), 0);
}

int main(void)
{
    fill_pattern();
    RUN(test_fips_examples);
    RUN(test_empty_message);
    RUN(test_rfc4231_cases);
    RUN(test_every_split_gives_the_one_shot_digest);
    RUN(test_every_split_gives_the_one_shot_hmac);
    RUN(test_how_keys_become_a_block);
    RUN(test_a_finished_context);
    RUN(test_the_length_limit);
    RUN(test_ct_equal);
    return check_report("test_sha256");
}
