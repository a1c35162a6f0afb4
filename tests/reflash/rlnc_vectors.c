/* rlnc_vectors.c - the C codec on lines of text, for the comparison with
 * the Python reference (tests/test_reflash_codec.py).  One command a line
 * on stdin, one answer a line on stdout (bytes in hex):
 *
 *   limits                       -> "TP_RLNC_K_MAX TP_RLNC_PAYLOAD_MAX"
 *   mul A B                      -> the product, hex
 *   coef SEED K                  -> the K coefficients of SEED
 *   enc K PAYLOAD SEED PAGEHEX   -> the coded packet (page_len = bytes of PAGEHEX)
 *   dec K PAYLOAD                -> starts a decoder: "ok"
 *   pkt SEED DATAHEX             -> "innovative R", "redundant R" or "bad R"
 *   page                         -> the decoded page, or "incomplete"
 *
 * A call the codec refuses answers "bad"; a line that cannot be parsed
 * answers "error" and the program exits with status 2.
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "tripatrol/rlnc.h"

#define LINE_MAX_ 4096

static int hexval(int c)
{
    if (c >= '0' && c <= '9')
        return c - '0';
    if (c >= 'a' && c <= 'f')
        return c - 'a' + 10;
    if (c >= 'A' && c <= 'F')
        return c - 'A' + 10;
    return -1;
}

/* hex text -> bytes; -1 when malformed or longer than cap */
static long unhex(const char *s, uint8_t *out, size_t cap)
{
    size_t n = strlen(s), i;
    if (n % 2 != 0 || n / 2 > cap)
        return -1;
    for (i = 0; i < n / 2; i++) {
        int hi = hexval(s[2 * i]), lo = hexval(s[2 * i + 1]);
        if (hi < 0 || lo < 0)
            return -1;
        out[i] = (uint8_t)(hi * 16 + lo);
    }
    return (long)(n / 2);
}

static void puthex(const uint8_t *b, size_t n)
{
    size_t i;
    for (i = 0; i < n; i++)
        printf("%02x", b[i]);
    printf("\n");
}

static tp_rlnc_dec dec;

int main(void)
{
    static char line[LINE_MAX_];
    static uint8_t buf[LINE_MAX_], out[TP_RLNC_K_MAX * TP_RLNC_PAYLOAD_MAX];
    static char hex[LINE_MAX_];
    while (fgets(line, sizeof line, stdin)) {
        unsigned a, b, c;
        long n;
        if (strcmp(line, "limits\n") == 0) {
            printf("%d %d\n", TP_RLNC_K_MAX, TP_RLNC_PAYLOAD_MAX);
        } else if (sscanf(line, "mul %u %u", &a, &b) == 2 && a < 256 && b < 256) {
            printf("%02x\n", tp_gf_mul((uint8_t)a, (uint8_t)b));
        } else if (sscanf(line, "coef %u %u", &a, &b) == 2 && a < 65536) {
            size_t k = tp_rlnc_coeffs((uint16_t)a, b, out, sizeof out);
            if (k == 0)
                printf("bad\n");
            else
                puthex(out, k);
        } else if (sscanf(line, "enc %u %u %u %4095s", &a, &b, &c, hex) == 4 && c < 65536 &&
                   (n = unhex(hex, buf, sizeof buf)) >= 0) {
            size_t m = tp_rlnc_encode(buf, (size_t)n, a, b, (uint16_t)c, out, sizeof out);
            if (m == 0)
                printf("bad\n");
            else
                puthex(out, m);
        } else if (sscanf(line, "dec %u %u", &a, &b) == 2) {
            printf(tp_rlnc_dec_init(&dec, a, b) ? "ok\n" : "bad\n");
        } else if (sscanf(line, "pkt %u %4095s", &a, hex) == 2 && a < 65536 &&
                   (n = unhex(hex, buf, sizeof buf)) >= 0) {
            tp_rlnc_result r = tp_rlnc_dec_add(&dec, (uint16_t)a, buf, (size_t)n);
            printf("%s %u\n", r == TP_RLNC_INNOVATIVE ? "innovative" : r == TP_RLNC_REDUNDANT ? "redundant" : "bad",
                   tp_rlnc_dec_rank(&dec));
        } else if (strcmp(line, "page\n") == 0) {
            unsigned i;
            if (!tp_rlnc_dec_complete(&dec)) {
                printf("incomplete\n");
            } else {
                for (i = 0; i < dec.k; i++)
                    memcpy(out + (size_t)i * dec.payload, tp_rlnc_dec_packet(&dec, i), dec.payload);
                puthex(out, (size_t)dec.k * dec.payload);
            }
        } else {
            printf("error\n");
            return 2;
        }
        fflush(stdout);
    }
    return 0;
}
