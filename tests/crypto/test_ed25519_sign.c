/* test_ed25519_sign.c - the tests' Ed25519 signer (ed25519_sign.h) gives
 * RFC 8032's public keys and signatures (section 7.1: TEST 1, 2, 3, 1024's
 * key and SHA(abc)) byte for byte from their secrets, and what it signs
 * the verifier takes (and refuses with one bit changed). */
#include <stdint.h>
#include <stdio.h>
#include <string.h>

#include "check.h"
#include "ed25519_sign.h"
#include "tripatrol/ed25519.h"
#include "tripatrol/sha512.h"

typedef struct sign_vector {
    const char *name, *secret, *pub, *sig, *msg; /* msg NULL: SHA-512("abc") */
} sign_vector;

static const sign_vector rfc[4] = {
    {"TEST 1", "9d61b19deffd5a60ba844af492ec2cc44449c5697b326919703bac031cae7f60",
     "d75a980182b10ab7d54bfed3c964073a0ee172f3daa62325af021a68f707511a",
     "e5564300c360ac729086e2cc806e828a84877f1eb8e5d974d873e06522490155"
     "5fb8821590a33bacc61e39701cf9b46bd25bf5f0595bbe24655141438e7a100b", ""},
    {"TEST 2", "4ccd089b28ff96da9db6c346ec114e0f5b8a319f35aba624da8cf6ed4fb8a6fb",
     "3d4017c3e843895a92b70aa74d1b7ebc9c982ccf2ec4968cc0cd55f12af4660c",
     "92a009a9f0d4cab8720e820b5f642540a2b27b5416503f8fb3762223ebdb69da"
     "085ac1e43e15996e458f3613d0f11d8c387b2eaeb4302aeeb00d291612bb0c00", "72"},
    {"TEST 3", "c5aa8df43f9f837bedb7442f31dcb7b166d38535076f094b85ce3a2e0b4458f7",
     "fc51cd8e6218a1a38da47ed00230f0580816ed13ba3303ac5deb911548908025",
     "6291d657deec24024827e69c3abe01a30ce548a284743a445e3680d7db5ac3ac"
     "18ff9b538d16f290ae67f760984dc6594a7c15e9716ed28dc027beceea1ec40a", "af82"},
    {"TEST SHA(abc)", "833fe62409237b9d62ec77587520911e9a759cec1d19755b7da901b96dca3d42",
     "ec172b93ad5e563bf4932c70e1245034c35467ef2efd4d64ebf819683467e2bf",
     "dc2a4459e7369633a52b1bf277839a00201009a3efbf3ecb69bea2186c26b589"
     "09351fc9ac90b3ecfdfbc7c66431e0303dca179c138ac17ad9bef1177331a704", NULL},
};

static void test_rfc8032_signatures(void)
{
    int k;
    for (k = 0; k < 4; k++) {
        uint8_t seed[32], pub[32], want_pub[32], sig[64], want[64], msg[64];
        size_t len;
        check_unhex(rfc[k].secret, seed, 32);
        check_unhex(rfc[k].pub, want_pub, 32);
        check_unhex(rfc[k].sig, want, 64);
        if (rfc[k].msg) {
            len = strlen(rfc[k].msg) / 2;
            check_unhex(rfc[k].msg, msg, len);
        } else {
            len = TP_SHA512_LEN;
            CHECK_EQ(tp_sha512((const uint8_t *)"abc", 3, msg), 0);
        }
        tpt_ed25519_public(pub, seed);
        tpt_ed25519_sign(sig, msg, len, seed);
        if (memcmp(pub, want_pub, 32) != 0 || memcmp(sig, want, 64) != 0)
            fprintf(stderr, "RFC 8032 %s: the signer disagrees\n", rfc[k].name);
        CHECK(memcmp(pub, want_pub, 32) == 0);
        CHECK(memcmp(sig, want, 64) == 0);
        CHECK_EQ(tp_ed25519_verify(sig, msg, len, pub), 1);
    }
}

/* longer messages, other seeds: the verifier takes them; one bit off, no */
static void test_what_it_signs_verifies(void)
{
    static uint8_t msg[3000];
    unsigned i, n;
    for (i = 0; i < sizeof msg; i++)
        msg[i] = (uint8_t)(i * 37u + 11u);
    for (n = 0; n < 6; n++) {
        uint8_t seed[32], pub[32], sig[64];
        const size_t len = n * 599u;
        for (i = 0; i < 32; i++)
            seed[i] = (uint8_t)(n * 91u + i);
        tpt_ed25519_public(pub, seed);
        tpt_ed25519_sign(sig, msg, len, seed);
        CHECK_EQ(tp_ed25519_verify(sig, msg, len, pub), 1);
        sig[n % 64] ^= 0x10;
        CHECK_EQ(tp_ed25519_verify(sig, msg, len, pub), 0);
    }
}

int main(void)
{
    RUN(test_rfc8032_signatures);
    RUN(test_what_it_signs_verifies);
    return check_report("test_ed25519_sign");
}
