/*
 * tripatrol/frame.h - byte-stream framing of log records (UART, USB serial).
 *
 * A frame on the wire is COBS(record || crc16) followed by one 0x00 byte.
 * COBS removes every 0x00 from the body, so 0x00 only ever ends a frame and
 * a reader that lost, gained or flipped bytes resynchronises at the next
 * 0x00.  The CRC is CRC-16/GENIBUS (polynomial 0x1021, initial value
 * 0xFFFF, no reflection, final xor 0xFFFF; check value 0xD64E), sent
 * big-endian: Python's binascii.crc_hqx(data, 0xFFFF) ^ 0xFFFF.  The final
 * xor matters: without it, a frame whose CRC ends in 0x00 that loses its
 * last COBS byte decodes as a valid shorter record (seen in testing).
 *
 * Records are at most TP_FRAME_MAX_RECORD bytes, so a frame is at most
 * TP_FRAME_MAX_WIRE bytes.  protocol/framing.md describes the same bytes.
 */
#ifndef TRIPATROL_FRAME_H
#define TRIPATROL_FRAME_H

#include <stddef.h>
#include <stdint.h>

/* TP_FRAME_MAX_RECORD, TP_FRAME_DELIMITER, TP_FRAME_CRC_*: records.json framing */
#include "tripatrol/proto_records.h"

#ifdef __cplusplus
extern "C" {
#endif

/* record + 2 CRC bytes, + 1 COBS code byte per 254 bytes, + delimiter */
#define TP_FRAME_MAX_BODY (TP_FRAME_MAX_RECORD + 2u)
#define TP_FRAME_MAX_WIRE (TP_FRAME_MAX_BODY + 1u + TP_FRAME_MAX_BODY / 254u + 1u)

/* The CRC-16 register update (polynomial TP_FRAME_CRC_POLY, MSB first), from `crc`. */
uint16_t tp_crc16(const uint8_t *data, size_t len, uint16_t crc);
/* The frame check: tp_crc16(data, len, TP_FRAME_CRC_INIT) ^ TP_FRAME_CRC_XOROUT. */
uint16_t tp_frame_crc(const uint8_t *data, size_t len);

/* Encode one record into `out`.  Returns the number of bytes written,
 * delimiter included, or 0 when len > TP_FRAME_MAX_RECORD or cap is too
 * small (nothing useful is written then). */
size_t tp_frame_encode(const uint8_t *record, size_t len, uint8_t *out, size_t cap);

/* Why a frame was dropped. */
typedef enum tp_frame_drop {
    TP_FRAME_DROP_TOO_LONG = 0, /* more bytes than any valid frame before 0x00 */
    TP_FRAME_DROP_COBS = 1,     /* a COBS code pointing past the frame's end */
    TP_FRAME_DROP_SHORT = 2,    /* fewer than the 2 CRC bytes (and not empty) */
    TP_FRAME_DROP_CRC = 3,      /* CRC mismatch */
    TP_FRAME_DROP_COUNT = 4
} tp_frame_drop;
/* The name of a tp_frame_drop ("too_long", ...; NULL when out of range). */
const char *tp_frame_drop_name(int reason);

/* A streaming decoder: feed it bytes as they arrive. */
typedef struct tp_frame_decoder {
    uint8_t buf[TP_FRAME_MAX_WIRE];
    uint16_t len;
    uint8_t overflow; /* the current frame is too long: skip to the next 0x00 */
    uint32_t frames;  /* good frames */
    uint32_t dropped[TP_FRAME_DROP_COUNT];
} tp_frame_decoder;

void tp_frame_decoder_init(tp_frame_decoder *d);

/* Feed one byte.  Returns the record length (>= 0) when this byte completed
 * a good frame, with the record copied into `record` (capacity
 * TP_FRAME_MAX_RECORD); returns -1 otherwise.  Empty frames (two 0x00 in a
 * row) are ignored silently: senders may use a leading 0x00 to flush a
 * half-received frame at the reader. */
int tp_frame_decoder_feed(tp_frame_decoder *d, uint8_t byte, uint8_t *record);

/* Feed bytes until one completes a good frame: returns its record length
 * and sets *consumed to the bytes used so far; or returns -1 with
 * *consumed = len when the buffer ran out first.  Call again with the rest. */
int tp_frame_decoder_push(tp_frame_decoder *d, const uint8_t *data, size_t len, size_t *consumed,
                          uint8_t *record);

#ifdef __cplusplus
}
#endif

#endif /* TRIPATROL_FRAME_H */
