/* ed25519_vectors.c - the C Ed25519 verifier and SHA-512 for a cross-check
 * by the host (tests/test_ed25519.py, against the `cryptography` package
 * and hashlib).
 *
 * stdin:  one line per case, "PUBLIC SIGNATURE MESSAGE" in hex (32 and 64
 *         bytes, then the message; "-" for an empty one)
 * stdout: one line per case, "V K DIGEST": V = tp_ed25519_verify, K =
 *         tp_ed25519_pubkey_ok (1 or 0), DIGEST = SHA-512(MESSAGE) in hex
 *
 * Each case is verified a second time through the incremental calls, the
 * message cut in three at points the line's length picks; a verdict that
 * differs from the one-shot call ends the run with exit 1.  A line that is
 * not that (bad hex, wrong sizes, a message over 8192 bytes) ends it with
 * one line on stderr and exit 2. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "tripatrol/ed25519.h"
#include "tripatrol/sha512.h"

#define EV_MAX 8192 /* bytes of a message */

static int ev_nibble(char c)
{
    if (c >= '0' && c <= '9')
        return c - '0';
    if (c >= 'a' && c <= 'f')
        return c - 'a' + 10;
    if (c >= 'A' && c <= 'F')
        return c - 'A' + 10;
    return -1;
}

/* hex (or "-") into out, at most max bytes; the byte count, or -1 */
static long ev_unhex(const char *s, uint8_t *out, size_t max)
{
    size_t n = strlen(s), i;
    if (strcmp(s, "-") == 0)
        return 0;
    if (n % 2 || n / 2 > max)
        return -1;
    for (i = 0; i < n / 2; i++) {
        int hi = ev_nibble(s[2 * i]), lo = ev_nibble(s[2 * i + 1]);
        if (hi < 0 || lo < 0)
            return -1;
        out[i] = (uint8_t)(hi << 4 | lo);
    }
    return (long)(n / 2);
}

int main(void)
{
    static char line[2 * EV_MAX + 256];
    static uint8_t msg[EV_MAX];
    long lineno = 0;
    while (fgets(line, sizeof line, stdin)) {
        char *a, *s, *m, *extra;
        uint8_t pub[TP_ED25519_PUB_LEN], sig[TP_ED25519_SIG_LEN], dig[TP_SHA512_LEN];
        long mn;
        size_t n, cut1, cut2, i;
        tp_ed25519_ctx v;
        int one, inc;
        lineno++;
        if (!strchr(line, '\n') && !feof(stdin)) {
            fprintf(stderr, "ed25519_vectors: line %ld: longer than %d characters\n", lineno,
                    (int)sizeof line - 2);
            return 2;
        }
        a = strtok(line, " \t\r\n");
        s = strtok(NULL, " \t\r\n");
        m = strtok(NULL, " \t\r\n");
        extra = strtok(NULL, " \t\r\n");
        if (!a || !s || !m || extra || ev_unhex(a, pub, sizeof pub) != (long)sizeof pub ||
            ev_unhex(s, sig, sizeof sig) != (long)sizeof sig || (mn = ev_unhex(m, msg, EV_MAX)) < 0) {
            fprintf(stderr, "ed25519_vectors: line %ld: expected \"PUBLIC SIGNATURE MESSAGE\" in hex "
                            "(32 and 64 bytes; \"-\" for an empty message of at most %d)\n",
                    lineno, EV_MAX);
            return 2;
        }
        n = (size_t)mn;
        one = tp_ed25519_verify(sig, n ? msg : NULL, n, pub);
        cut1 = n ? (size_t)lineno % (n + 1) : 0;
        cut2 = cut1 + (n - cut1) / 2;
        tp_ed25519_verify_init(&v, sig, pub);
        tp_ed25519_verify_update(&v, msg, cut1);
        tp_ed25519_verify_update(&v, msg + cut1, cut2 - cut1);
        tp_ed25519_verify_update(&v, msg + cut2, n - cut2);
        inc = tp_ed25519_verify_final(&v);
        if (inc != one) {
            fprintf(stderr, "ed25519_vectors: line %ld: one-shot %d, incremental (cut at %zu, %zu) %d\n",
                    lineno, one, cut1, cut2, inc);
            return 1;
        }
        if (tp_sha512(msg, n, dig) != 0) {
            fprintf(stderr, "ed25519_vectors: line %ld: SHA-512 refused\n", lineno);
            return 1;
        }
        printf("%d %d ", one, tp_ed25519_pubkey_ok(pub));
        for (i = 0; i < sizeof dig; i++)
            printf("%02x", dig[i]);
        putchar('\n');
    }
    return 0;
}
