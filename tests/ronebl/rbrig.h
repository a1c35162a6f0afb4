/* rbrig.h - a rig for the ronebl stand-in's tests: an r-one's 256 KB flash
 * (the simulated flash of host/bootsim, flash's rules), the answer
 * buffers, and helpers to feed and read them.  Header-only, one test
 * file at a time. */
#ifndef RBRIG_H
#define RBRIG_H

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "check.h"
#include "ronebl.h"
#include "simflash.h"

#define RIG_FLASH 0x40000u
#define RIG_TEXT 65536u
#define RIG_PKTS 4096u

typedef struct rig {
    uint8_t mem[RIG_FLASH];
    tp_simflash sf;
    rb_loader l;
    uint8_t text[RIG_TEXT];
    uint8_t pkts[RIG_PKTS * RB_PACKET];
    rb_out out;
    uint32_t now;
} rig;

static inline rig *rig_new(void)
{
    rig *r = (rig *)calloc(1, sizeof *r);
    tp_simflash_init(&r->sf, r->mem, 0, RIG_FLASH);
    tp_simflash_blank(&r->sf);
    r->out.text = r->text;
    r->out.text_cap = RIG_TEXT;
    r->out.pkts = r->pkts;
    r->out.pkt_cap = RIG_PKTS;
    return r;
}

/* what came out so far, as a C string; then forgotten */
static inline const char *rig_text(rig *r)
{
    static char s[RIG_TEXT + 1];
    memcpy(s, r->text, r->out.text_len);
    s[r->out.text_len] = '\0';
    r->out.text_len = 0;
    return s;
}

static inline void rig_clear(rig *r)
{
    r->out.text_len = 0;
    r->out.pkt_len = 0;
}

/* the state page as an application leaves it, then ronebl started */
static inline void rig_start(rig *r, uint32_t state, uint32_t subnet, uint8_t id)
{
    CHECK_EQ(rb_write_state(&r->sf.ops, state, subnet), 0);
    rb_start(&r->l, &r->sf.ops, id, r->now, &r->out);
}

static inline void rig_bytes(rig *r, const void *p, size_t n)
{
    const uint8_t *b = (const uint8_t *)p;
    size_t i;
    for (i = 0; i < n; i++)
        rb_byte(&r->l, b[i], r->now, &r->out);
}

static inline void rig_type(rig *r, const char *s)
{
    rig_bytes(r, s, strlen(s));
}

/* let time pass in 1 ms steps, polling */
static inline void rig_wait(rig *r, uint32_t ms)
{
    uint32_t i;
    for (i = 0; i < ms; i++) {
        r->now++;
        rb_poll(&r->l, r->now, &r->out);
    }
}

static inline uint32_t rig_word(rig *r, uint32_t addr)
{
    return rb_read_word(&r->sf.ops, addr);
}

/* an XMODEM block: header, n, 255 - n, data, checksum */
static inline size_t rig_block(uint8_t *out, uint8_t head, uint8_t n, const uint8_t *data, uint32_t size)
{
    uint8_t sum = 0;
    uint32_t i;
    out[0] = head;
    out[1] = n;
    out[2] = (uint8_t)(0xFFu - n);
    for (i = 0; i < size; i++) {
        out[3 + i] = data[i];
        sum = (uint8_t)(sum + data[i]);
    }
    out[3 + size] = sum;
    return size + 4u;
}

/* how many times c occurs in s */
static inline int count_of(const char *s, const char *c)
{
    int n = 0;
    const size_t k = strlen(c);
    while ((s = strstr(s, c)) != NULL) {
        n++;
        s += k;
    }
    return n;
}

/* CHECK that s is exactly want */
#define CHECK_STR(s, want)                                                          \
    do {                                                                            \
        const char *s_ = (s), *w_ = (want);                                         \
        if (strcmp(s_, w_) != 0) {                                                  \
            fprintf(stderr, "%s:%d: got   \"%s\"\n    want \"%s\"\n", __FILE__,       \
                    __LINE__, s_, w_);                                              \
            check_failures_++;                                                      \
        }                                                                           \
    } while (0)

#endif /* RBRIG_H */
