/* frame.c - COBS + CRC-16 framing of log records (see tripatrol/frame.h). */
#include "tripatrol/frame.h"

uint16_t tp_crc16(const uint8_t *data, size_t len, uint16_t crc)
{
    size_t i;
    int b;
    for (i = 0; i < len; i++) {
        crc ^= (uint16_t)((uint16_t)data[i] << 8);
        for (b = 0; b < 8; b++)
            crc =
                (crc & 0x8000u) ? (uint16_t)((crc << 1) ^ TP_FRAME_CRC_POLY) : (uint16_t)(crc << 1);
    }
    return crc;
}

uint16_t tp_frame_crc(const uint8_t *data, size_t len)
{
    return (uint16_t)(tp_crc16(data, len, TP_FRAME_CRC_INIT) ^ TP_FRAME_CRC_XOROUT);
}

const char *tp_frame_drop_name(int reason)
{
    static const char *const names[TP_FRAME_DROP_COUNT] = {"too_long", "cobs", "short", "crc"};
    return reason >= 0 && reason < TP_FRAME_DROP_COUNT ? names[reason] : 0;
}

size_t tp_frame_encode(const uint8_t *record, size_t len, uint8_t *out, size_t cap)
{
    uint8_t crc_bytes[2];
    uint16_t crc;
    size_t total, code_at = 0, w = 1, i;
    uint8_t code = 1;

    if (len > TP_FRAME_MAX_RECORD)
        return 0;
    total = len + 2u;
    /* worst case: one code byte per 254 body bytes, plus the first, plus 0x00 */
    if (cap < total + total / 254u + 2u)
        return 0;
    crc = tp_frame_crc(record, len);
    crc_bytes[0] = (uint8_t)(crc >> 8);
    crc_bytes[1] = (uint8_t)(crc & 0xFFu);

    for (i = 0; i < total; i++) {
        const uint8_t c = i < len ? record[i] : crc_bytes[i - len];
        if (c == 0) {
            out[code_at] = code;
            code_at = w++;
            code = 1;
        } else {
            out[w++] = c;
            if (++code == 0xFF) {
                out[code_at] = code;
                code_at = w++;
                code = 1;
            }
        }
    }
    out[code_at] = code;
    out[w++] = 0x00;
    return w;
}

void tp_frame_decoder_init(tp_frame_decoder *d)
{
    int i;
    d->len = 0;
    d->overflow = 0;
    d->frames = 0;
    for (i = 0; i < TP_FRAME_DROP_COUNT; i++)
        d->dropped[i] = 0;
}

/* Undo COBS on in[0..len) into out; returns the decoded length or
 * -1 when a code byte points past the end. */
static int frame_uncobs(const uint8_t *in, size_t len, uint8_t *out, size_t cap)
{
    size_t r = 0, w = 0;
    while (r < len) {
        const uint8_t code = in[r++];
        size_t k;
        if (code == 0 || r + code - 1u > len)
            return -1;
        for (k = 1; k < code; k++) {
            if (w >= cap)
                return -1;
            out[w++] = in[r++];
        }
        /* a code below 0xFF marks a zero, except after the last group */
        if (code != 0xFF && r < len) {
            if (w >= cap)
                return -1;
            out[w++] = 0;
        }
    }
    return (int)w;
}

int tp_frame_decoder_feed(tp_frame_decoder *d, uint8_t byte, uint8_t *record)
{
    uint8_t body[TP_FRAME_MAX_BODY];
    int n, i;
    uint16_t want, got;

    if (byte != 0x00) {
        if (d->overflow)
            return -1;
        if (d->len >= sizeof d->buf) {
            d->overflow = 1;
            d->dropped[TP_FRAME_DROP_TOO_LONG]++;
            return -1;
        }
        d->buf[d->len++] = byte;
        return -1;
    }

    /* 0x00: the end of a frame */
    if (d->overflow || d->len == 0) {
        d->overflow = 0;
        d->len = 0;
        return -1;
    }
    n = frame_uncobs(d->buf, d->len, body, sizeof body);
    d->len = 0;
    if (n < 0) {
        d->dropped[TP_FRAME_DROP_COBS]++;
        return -1;
    }
    if (n < 2) {
        d->dropped[TP_FRAME_DROP_SHORT]++;
        return -1;
    }
    want = (uint16_t)(((uint16_t)body[n - 2] << 8) | body[n - 1]);
    got = tp_frame_crc(body, (size_t)(n - 2));
    if (want != got) {
        d->dropped[TP_FRAME_DROP_CRC]++;
        return -1;
    }
    for (i = 0; i < n - 2; i++)
        record[i] = body[i];
    d->frames++;
    return n - 2;
}

int tp_frame_decoder_push(tp_frame_decoder *d, const uint8_t *data, size_t len, size_t *consumed,
                          uint8_t *record)
{
    size_t i;
    for (i = 0; i < len; i++) {
        const int n = tp_frame_decoder_feed(d, data[i], record);
        if (n >= 0) {
            *consumed = i + 1;
            return n;
        }
    }
    *consumed = len;
    return -1;
}
