/* crypto_vectors.c - the C SHA-256 and HMAC-SHA256 for a cross-check by the
 * host (tests/test_crypto_vectors.py).
 *
 * stdin:  one line per vector, "KEY MESSAGE" in hex ("-" for an empty one)
 * stdout: one line per vector, "HMAC(KEY, MESSAGE) SHA256(MESSAGE)" in hex
 * A line that is not that (odd or non-hex digits, a field over 4096 bytes,
 * a missing field) ends the run with one line on stderr and exit 2. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "tripatrol/hmac.h"
#include "tripatrol/sha256.h"

#define CV_MAX 4096 /* bytes of a field */

static int cv_nibble(char c)
{
    if (c >= '0' && c <= '9')
        return c - '0';
    if (c >= 'a' && c <= 'f')
        return c - 'a' + 10;
    if (c >= 'A' && c <= 'F')
        return c - 'A' + 10;
    return -1;
}

/* hex (or "-") into out; the byte count, or -1 */
static long cv_unhex(const char *s, uint8_t *out)
{
    size_t n = strlen(s), i;
    if (strcmp(s, "-") == 0)
        return 0;
    if (n % 2 || n / 2 > CV_MAX)
        return -1;
    for (i = 0; i < n / 2; i++) {
        int hi = cv_nibble(s[2 * i]), lo = cv_nibble(s[2 * i + 1]);
        if (hi < 0 || lo < 0)
            return -1;
        out[i] = (uint8_t)(hi << 4 | lo);
    }
    return (long)(n / 2);
}

static void cv_print(const uint8_t *d)
{
    unsigned i;
    for (i = 0; i < TP_SHA256_LEN; i++)
        printf("%02x", d[i]);
}

int main(void)
{
    static char line[4 * CV_MAX + 16];
    static uint8_t key[CV_MAX], msg[CV_MAX];
    long lineno = 0;
    while (fgets(line, sizeof line, stdin)) {
        char *k, *m, *extra;
        long kn, mn;
        uint8_t mac[TP_SHA256_LEN], dig[TP_SHA256_LEN];
        lineno++;
        if (!strchr(line, '\n') && !feof(stdin)) {
            fprintf(stderr, "crypto_vectors: line %ld: longer than %d characters\n", lineno,
                    (int)sizeof line - 2);
            return 2;
        }
        k = strtok(line, " \t\r\n");
        m = strtok(NULL, " \t\r\n");
        extra = strtok(NULL, " \t\r\n");
        if (!k || !m || extra || (kn = cv_unhex(k, key)) < 0 || (mn = cv_unhex(m, msg)) < 0) {
            fprintf(stderr, "crypto_vectors: line %ld: expected \"KEYHEX MESSAGEHEX\" "
                            "(\"-\" when empty, at most %d bytes each)\n", lineno, CV_MAX);
            return 2;
        }
        if (tp_hmac_sha256(key, (size_t)kn, msg, (size_t)mn, mac) != 0 ||
            tp_sha256(msg, (size_t)mn, dig) != 0) {
            fprintf(stderr, "crypto_vectors: line %ld: refused\n", lineno);
            return 1;
        }
        cv_print(mac);
        putchar(' ');
        cv_print(dig);
        putchar('\n');
    }
    return 0;
}
