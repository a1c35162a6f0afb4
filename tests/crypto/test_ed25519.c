/* test_ed25519.c - Ed25519 verification (tripatrol/ed25519.h) on RFC 8032's
 * test vectors (section 7.1: TEST 1, 2, 3, 1024 and SHA(abc)), one-shot and
 * incremental (every way of cutting TEST 1024's message), every one-bit
 * change of TEST 1's key and signature and of SHA(abc)'s message refused,
 * non-canonical S refused (S + L, S = L, S = 2^256 - 1), the public keys
 * refused by rule (non-canonical y, x = 0 with the sign bit, off the curve,
 * small order) with the identity key's universal forgery among them, and
 * the context's contract (copies, a second final, an overlong message).
 *
 * The vectors were checked against the `cryptography` package (which also
 * re-derives each signature from its RFC secret); tests/test_ed25519.py
 * adds random keys and forgeries compared with it. */
#include <stdint.h>
#include <string.h>

#include "check.h"
#include "tripatrol/ed25519.h"
#include "tripatrol/sha512.h"

typedef struct rfc_vector {
    const char *name, *pub, *sig;
    const char *msg; /* hex; NULL: SHA-512("abc") */
} rfc_vector;

static const char msg1024[] =
    "08b8b2b733424243760fe426a4b54908632110a66c2f6591eabd3345e3e4eb98"
    "fa6e264bf09efe12ee50f8f54e9f77b1e355f6c50544e23fb1433ddf73be84d8"
    "79de7c0046dc4996d9e773f4bc9efe5738829adb26c81b37c93a1b270b20329d"
    "658675fc6ea534e0810a4432826bf58c941efb65d57a338bbd2e26640f89ffbc"
    "1a858efcb8550ee3a5e1998bd177e93a7363c344fe6b199ee5d02e82d522c4fe"
    "ba15452f80288a821a579116ec6dad2b3b310da903401aa62100ab5d1a36553e"
    "06203b33890cc9b832f79ef80560ccb9a39ce767967ed628c6ad573cb116dbef"
    "efd75499da96bd68a8a97b928a8bbc103b6621fcde2beca1231d206be6cd9ec7"
    "aff6f6c94fcd7204ed3455c68c83f4a41da4af2b74ef5c53f1d8ac70bdcb7ed1"
    "85ce81bd84359d44254d95629e9855a94a7c1958d1f8ada5d0532ed8a5aa3fb2"
    "d17ba70eb6248e594e1a2297acbbb39d502f1a8c6eb6f1ce22b3de1a1f40cc24"
    "554119a831a9aad6079cad88425de6bde1a9187ebb6092cf67bf2b13fd65f270"
    "88d78b7e883c8759d2c4f5c65adb7553878ad575f9fad878e80a0c9ba63bcbcc"
    "2732e69485bbc9c90bfbd62481d9089beccf80cfe2df16a2cf65bd92dd597b07"
    "07e0917af48bbb75fed413d238f5555a7a569d80c3414a8d0859dc65a46128ba"
    "b27af87a71314f318c782b23ebfe808b82b0ce26401d2e22f04d83d1255dc51a"
    "ddd3b75a2b1ae0784504df543af8969be3ea7082ff7fc9888c144da2af58429e"
    "c96031dbcad3dad9af0dcbaaaf268cb8fcffead94f3c7ca495e056a9b47acdb7"
    "51fb73e666c6c655ade8297297d07ad1ba5e43f1bca32301651339e22904cc8c"
    "42f58c30c04aafdb038dda0847dd988dcda6f3bfd15c4b4c4525004aa06eeff8"
    "ca61783aacec57fb3d1f92b0fe2fd1a85f6724517b65e614ad6808d6f6ee34df"
    "f7310fdc82aebfd904b01e1dc54b2927094b2db68d6f903b68401adebf5a7e08"
    "d78ff4ef5d63653a65040cf9bfd4aca7984a74d37145986780fc0b16ac451649"
    "de6188a7dbdf191f64b5fc5e2ab47b57f7f7276cd419c17a3ca8e1b939ae49e4"
    "88acba6b965610b5480109c8b17b80e1b7b750dfc7598d5d5011fd2dcc5600a3"
    "2ef5b52a1ecc820e308aa342721aac0943bf6686b64b2579376504ccc493d97e"
    "6aed3fb0f9cd71a43dd497f01f17c0e2cb3797aa2a2f256656168e6c496afc5f"
    "b93246f6b1116398a346f1a641f3b041e989f7914f90cc2c7fff357876e506b5"
    "0d334ba77c225bc307ba537152f3f1610e4eafe595f6d9d90d11faa933a15ef1"
    "369546868a7f3a45a96768d40fd9d03412c091c6315cf4fde7cb68606937380d"
    "b2eaaa707b4c4185c32eddcdd306705e4dc1ffc872eeee475a64dfac86aba41c"
    "0618983f8741c5ef68d3a101e8a3b8cac60c905c15fc910840b94c00a0b9d0";

static const rfc_vector rfc[5] = {
    {"TEST 1", "d75a980182b10ab7d54bfed3c964073a0ee172f3daa62325af021a68f707511a",
     "e5564300c360ac729086e2cc806e828a84877f1eb8e5d974d873e06522490155"
     "5fb8821590a33bacc61e39701cf9b46bd25bf5f0595bbe24655141438e7a100b", ""},
    {"TEST 2", "3d4017c3e843895a92b70aa74d1b7ebc9c982ccf2ec4968cc0cd55f12af4660c",
     "92a009a9f0d4cab8720e820b5f642540a2b27b5416503f8fb3762223ebdb69da"
     "085ac1e43e15996e458f3613d0f11d8c387b2eaeb4302aeeb00d291612bb0c00", "72"},
    {"TEST 3", "fc51cd8e6218a1a38da47ed00230f0580816ed13ba3303ac5deb911548908025",
     "6291d657deec24024827e69c3abe01a30ce548a284743a445e3680d7db5ac3ac"
     "18ff9b538d16f290ae67f760984dc6594a7c15e9716ed28dc027beceea1ec40a", "af82"},
    {"TEST 1024", "278117fc144c72340f67d0f2316e8386ceffbf2b2428c9c51fef7c597f1d426e",
     "0aab4c900501b3e24d7cdf4663326a3a87df5e4843b2cbdb67cbf6e460fec350"
     "aa5371b1508f9f4528ecea23c436d94b5e8fcd4f681e30a6ac00a9704a188a03", msg1024},
    {"TEST SHA(abc)", "ec172b93ad5e563bf4932c70e1245034c35467ef2efd4d64ebf819683467e2bf",
     "dc2a4459e7369633a52b1bf277839a00201009a3efbf3ecb69bea2186c26b589"
     "09351fc9ac90b3ecfdfbc7c66431e0303dca179c138ac17ad9bef1177331a704", NULL},
};

typedef struct vec {
    uint8_t pub[32], sig[64], msg[1024];
    size_t len;
} vec;

static void load(const rfc_vector *r, vec *v)
{
    check_unhex(r->pub, v->pub, 32);
    check_unhex(r->sig, v->sig, 64);
    if (r->msg) {
        v->len = strlen(r->msg) / 2;
        check_unhex(r->msg, v->msg, v->len);
    } else {
        v->len = TP_SHA512_LEN;
        CHECK_EQ(tp_sha512((const uint8_t *)"abc", 3, v->msg), 0);
    }
}

/* the group order L, little-endian */
static const char l_hex[] = "edd3f55c1a631258d69cf7a2def9de1400000000000000000000000000000010";

/* s += the 32-byte little-endian a (mod 2^256) */
static void add_le(uint8_t s[32], const uint8_t a[32])
{
    unsigned i, c = 0;
    for (i = 0; i < 32; i++) {
        c += (unsigned)s[i] + a[i];
        s[i] = (uint8_t)c;
        c >>= 8;
    }
}

static int incremental(const vec *v, size_t cut1, size_t cut2)
{
    tp_ed25519_ctx c;
    tp_ed25519_verify_init(&c, v->sig, v->pub);
    tp_ed25519_verify_update(&c, v->msg, cut1);
    tp_ed25519_verify_update(&c, v->msg + cut1, cut2 - cut1);
    tp_ed25519_verify_update(&c, v->msg + cut2, v->len - cut2);
    return tp_ed25519_verify_final(&c);
}

static void test_rfc8032_vectors(void)
{
    static vec v;
    int k;
    for (k = 0; k < 5; k++) {
        tp_ed25519_ctx c;
        size_t i;
        int ok;
        load(&rfc[k], &v);
        ok = tp_ed25519_verify(v.sig, v.len ? v.msg : NULL, v.len, v.pub);
        if (!ok)
            fprintf(stderr, "RFC 8032 %s refused\n", rfc[k].name);
        CHECK_EQ(ok, 1);
        CHECK_EQ(tp_ed25519_pubkey_ok(v.pub), 1);
        CHECK_EQ(incremental(&v, v.len / 3, v.len / 2), 1);
        tp_ed25519_verify_init(&c, v.sig, v.pub); /* a byte at a time */
        for (i = 0; i < v.len; i++)
            tp_ed25519_verify_update(&c, v.msg + i, 1);
        CHECK_EQ(tp_ed25519_verify_final(&c), 1);
        /* another vector's message, key or signature */
        {
            static vec w;
            load(&rfc[(k + 1) % 5], &w);
            CHECK_EQ(tp_ed25519_verify(v.sig, w.msg, w.len, v.pub), 0);
            CHECK_EQ(tp_ed25519_verify(v.sig, v.msg, v.len, w.pub), 0);
            CHECK_EQ(tp_ed25519_verify(w.sig, v.msg, v.len, v.pub), 0);
        }
    }
}

/* TEST 1024's message in three pieces, cut everywhere (the second cut a
 * few bytes on, and far on); the same verdict as the one-shot call. */
static void test_every_cut_of_a_long_message(void)
{
    static vec v;
    size_t i;
    long tried = 0, wrong = 0;
    load(&rfc[3], &v);
    for (i = 0; i <= v.len; i += 7) {
        wrong += incremental(&v, i, i + (v.len - i) / 2) != 1;
        tried++;
    }
    v.msg[500] ^= 0x10u;
    for (i = 0; i <= v.len; i += 61) {
        wrong += incremental(&v, i, v.len) != 0;
        tried++;
    }
    printf("  %ld cuts of TEST 1024, %ld verdicts different from the one-shot call\n", tried, wrong);
    CHECK_EQ(wrong, 0);
}

/* Every single-bit change of TEST 1's key and signature, and of the
 * message of TEST SHA(abc) (64 bytes), is refused. */
static void test_every_bit_flip_is_refused(void)
{
    static vec v;
    unsigned i;
    long tried = 0, accepted = 0;
    load(&rfc[0], &v);
    for (i = 0; i < 8 * 32; i++) {
        v.pub[i / 8] ^= (uint8_t)(1u << (i % 8));
        accepted += tp_ed25519_verify(v.sig, NULL, 0, v.pub);
        v.pub[i / 8] ^= (uint8_t)(1u << (i % 8));
        tried++;
    }
    for (i = 0; i < 8 * 64; i++) {
        v.sig[i / 8] ^= (uint8_t)(1u << (i % 8));
        accepted += tp_ed25519_verify(v.sig, NULL, 0, v.pub);
        v.sig[i / 8] ^= (uint8_t)(1u << (i % 8));
        tried++;
    }
    CHECK_EQ(tp_ed25519_verify(v.sig, NULL, 0, v.pub), 1); /* all put back */
    load(&rfc[4], &v);
    for (i = 0; i < 8 * v.len; i++) {
        v.msg[i / 8] ^= (uint8_t)(1u << (i % 8));
        accepted += tp_ed25519_verify(v.sig, v.msg, v.len, v.pub);
        v.msg[i / 8] ^= (uint8_t)(1u << (i % 8));
        tried++;
    }
    /* a byte more or less */
    accepted += tp_ed25519_verify(v.sig, v.msg, v.len - 1, v.pub);
    v.msg[v.len] = 0;
    accepted += tp_ed25519_verify(v.sig, v.msg, v.len + 1, v.pub);
    tried += 2;
    printf("  %ld one-bit changes of key, signature and message, %ld accepted\n", tried, accepted);
    CHECK_EQ(accepted, 0);
}

/* S must be below L: S + L (the same residue), S + 2L, S = L, S = 2^256 - 1
 * are refused; S = L - 1 is canonical and the equation decides. */
static void test_non_canonical_s_is_refused(void)
{
    static vec v;
    uint8_t l[32], sig[64];
    int k;
    check_unhex(l_hex, l, 32);
    for (k = 0; k < 5; k++) {
        load(&rfc[k], &v);
        memcpy(sig, v.sig, 64);
        add_le(sig + 32, l);
        CHECK_EQ(tp_ed25519_verify(sig, v.msg, v.len, v.pub), 0);
        add_le(sig + 32, l);
        CHECK_EQ(tp_ed25519_verify(sig, v.msg, v.len, v.pub), 0);
    }
    load(&rfc[0], &v);
    memcpy(sig, v.sig, 32);
    memcpy(sig + 32, l, 32);
    CHECK_EQ(tp_ed25519_verify(sig, NULL, 0, v.pub), 0);
    memset(sig + 32, 0xFF, 32);
    CHECK_EQ(tp_ed25519_verify(sig, NULL, 0, v.pub), 0);
}

/* The identity as public key: [S]B - [k]A = [S]B whatever k is, so R = B
 * and S = 1 "sign" every message.  The equation holds (as the encodings
 * show: R is B's encoding); only the small-order rule refuses it. */
static void test_the_identity_key_forges_nothing(void)
{
    uint8_t pub[32] = {1}, sig[64] = {0};
    static const char b_hex[] = "5866666666666666666666666666666666666666666666666666666666666666";
    check_unhex(b_hex, sig, 32);
    sig[32] = 1;
    CHECK_EQ(tp_ed25519_pubkey_ok(pub), 0);
    CHECK_EQ(tp_ed25519_verify(sig, (const uint8_t *)"any message", 11, pub), 0);
    CHECK_EQ(tp_ed25519_verify(sig, NULL, 0, pub), 0);
}

/* Public keys refused by rule, and some accepted. */
static void test_which_public_keys_are_accepted(void)
{
    /* the eight points of order dividing 8, canonically encoded */
    static const char *small[8] = {
        "0100000000000000000000000000000000000000000000000000000000000000", /* identity */
        "ecffffffffffffffffffffffffffffffffffffffffffffffffffffffffffff7f", /* order 2 */
        "0000000000000000000000000000000000000000000000000000000000000000", /* order 4 */
        "0000000000000000000000000000000000000000000000000000000000000080",
        "26e8958fc2b227b045c3f489f2ef98f0d5dfac05d3c63339b13802886d53fc05", /* order 8 */
        "26e8958fc2b227b045c3f489f2ef98f0d5dfac05d3c63339b13802886d53fc85",
        "c7176a703d4dd84fba3c0b760d10670f2a2053fa2c39ccc64ec7fd7792ac037a",
        "c7176a703d4dd84fba3c0b760d10670f2a2053fa2c39ccc64ec7fd7792ac03fa",
    };
    /* a key of mixed order, [a]B plus a point of order 8 (a: SHA-512 of
     * "tripatrol: a key of mixed order" mod L; tests/ed25519_ref.py):
     * accepted, as RFC 8032 and OpenSSL accept it */
    static const char mixed[] = "c9a24cd6e93f509166490878a07e1aee396ed6a03cbda7826a6cec037a775432";
    uint8_t pub[32];
    unsigned i, y;
    for (i = 0; i < 8; i++) {
        check_unhex(small[i], pub, 32);
        CHECK_EQ(tp_ed25519_pubkey_ok(pub), 0);
    }
    /* y = p + y' for y' = 0..18 (2^255 - 19 + y'), either sign: y >= p */
    for (y = 0; y <= 18; y++) {
        memset(pub, 0xFF, 32);
        pub[0] = (uint8_t)(0xED + y);
        pub[31] = 0x7F;
        CHECK_EQ(tp_ed25519_pubkey_ok(pub), 0);
        pub[31] = 0xFF;
        CHECK_EQ(tp_ed25519_pubkey_ok(pub), 0);
    }
    memset(pub, 0xFF, 32); /* erased flash */
    CHECK_EQ(tp_ed25519_pubkey_ok(pub), 0);
    /* x = 0 with the sign bit set: y = 1 and y = p - 1 */
    memset(pub, 0, 32);
    pub[0] = 1;
    pub[31] = 0x80;
    CHECK_EQ(tp_ed25519_pubkey_ok(pub), 0);
    check_unhex(small[1], pub, 32);
    pub[31] |= 0x80;
    CHECK_EQ(tp_ed25519_pubkey_ok(pub), 0);
    /* y = 2 and y = 7: no x (not on the curve); y = 3 is */
    memset(pub, 0, 32);
    pub[0] = 2;
    CHECK_EQ(tp_ed25519_pubkey_ok(pub), 0);
    pub[0] = 7;
    CHECK_EQ(tp_ed25519_pubkey_ok(pub), 0);
    pub[0] = 3;
    CHECK_EQ(tp_ed25519_pubkey_ok(pub), 1);
    pub[31] = 0x80; /* and so is its negative */
    CHECK_EQ(tp_ed25519_pubkey_ok(pub), 1);
    check_unhex(mixed, pub, 32);
    CHECK_EQ(tp_ed25519_pubkey_ok(pub), 1);
    /* TEST 1's key with its sign bit flipped is -A, a key like any other
     * (TEST 1's signature fails under it: test_every_bit_flip_is_refused) */
    check_unhex(rfc[0].pub, pub, 32);
    pub[31] ^= 0x80;
    CHECK_EQ(tp_ed25519_pubkey_ok(pub), 1);
}

/* The context keeps its own copies; a second final, an overlong message
 * and a finished context give 0. */
static void test_the_context(void)
{
    static vec v;
    tp_ed25519_ctx c;
    uint8_t sig[64], pub[32];
    load(&rfc[1], &v);
    memcpy(sig, v.sig, 64);
    memcpy(pub, v.pub, 32);
    tp_ed25519_verify_init(&c, sig, pub);
    memset(sig, 0, sizeof sig); /* the caller's buffers may change meanwhile */
    memset(pub, 0, sizeof pub);
    tp_ed25519_verify_update(&c, v.msg, v.len);
    tp_ed25519_verify_update(&c, NULL, 0);
    CHECK_EQ(tp_ed25519_verify_final(&c), 1);
    CHECK_EQ(tp_ed25519_verify_final(&c), 0);
    tp_ed25519_verify_update(&c, v.msg, v.len);
    CHECK_EQ(tp_ed25519_verify_final(&c), 0);

    tp_ed25519_verify_init(&c, v.sig, v.pub);
    c.h.bytes = TP_SHA512_MAX_BYTES - 1; /* as if that much had been hashed */
    tp_ed25519_verify_update(&c, v.msg, 2);
    CHECK_EQ(tp_ed25519_verify_final(&c), 0);
}

int main(void)
{
    RUN(test_rfc8032_vectors);
    RUN(test_every_cut_of_a_long_message);
    RUN(test_every_bit_flip_is_refused);
    RUN(test_non_canonical_s_is_refused);
    RUN(test_the_identity_key_forges_nothing);
    RUN(test_which_public_keys_are_accepted);
    RUN(test_the_context);
    return check_report("test_ed25519");
}
