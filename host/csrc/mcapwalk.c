/* mcapwalk.c - the messages of a log file's MCAP chunk, found fast (mcapwalk.h). */
#include "mcapwalk.h"

/* The MCAP specification's opcodes, and a Message's head in its body. */
#define MCAPW_MESSAGE 0x05u
#define MCAPW_CHANNEL 0x04u
#define MCAPW_SCHEMA 0x03u
#define MCAPW_MSG_HEAD 22u

static uint64_t mcapw_le(const uint8_t *p, unsigned bytes)
{
    uint64_t v = 0;
    unsigned i;
    for (i = 0; i < bytes; i++)
        v |= (uint64_t)p[i] << (8u * i);
    return v;
}

long long tp_mcap_walk(const uint8_t *buf, size_t len, size_t at, const uint8_t *kind,
                       uint64_t *off, uint32_t *rlen, int64_t *t, size_t cap, size_t *n)
{
    while (at < len) {
        const uint8_t *r = buf + at;
        uint64_t body;
        /* (11 bytes: a Message's opcode, length and channel id) */
        if (len - at < 11u)
            return TP_MCAP_ECUT;
        body = mcapw_le(r + 1, 8);
        if (body > len - at - 9u)
            return TP_MCAP_ECUT;
        if (r[0] == MCAPW_MESSAGE) {
            unsigned k;
            if (body < MCAPW_MSG_HEAD)
                return TP_MCAP_ECUT;
            k = kind[mcapw_le(r + 9, 2)];
            if (k == TP_MCAP_TAKE) {
                if (*n >= cap)
                    return (long long)at;
                off[*n] = at + 9u + MCAPW_MSG_HEAD;
                rlen[*n] = (uint32_t)(body - MCAPW_MSG_HEAD);
                t[*n] = (int64_t)mcapw_le(r + 15, 8);
                (*n)++;
            } else if (k != TP_MCAP_SKIP) {
                return (long long)at;
            }
        } else if (r[0] == MCAPW_CHANNEL || r[0] == MCAPW_SCHEMA) {
            return (long long)at;
        }
        at += 9u + (size_t)body;
    }
    return (long long)at;
}
