/* imageid.c - the image identity block (protocol/boot.json "image_id"):
 * 32 constant bytes that tell a host, from the image file alone, which
 * protocol the firmware speaks and which board it is for.  Written byte by
 * byte, little-endian, so its layout does not depend on the compiler;
 * lm3s_sections.ld keeps it right after the vector table.  The board's
 * name comes from BOARD_NAME (a string, at most 20 characters). */
#include <stdint.h>

#include "tripatrol/protohash.h"

#ifndef BOARD_NAME
#error "imageid.c: define BOARD_NAME (the board's name, a string)"
#endif

#define TP_ID_LE32(v)                                                                    \
    (uint8_t)((v)&0xFFu), (uint8_t)(((v) >> 8) & 0xFFu), (uint8_t)(((v) >> 16) & 0xFFu), \
        (uint8_t)(((v) >> 24) & 0xFFu)

typedef struct tp_image_id_block {
    uint8_t head[12]; /* magic, format, proto_version, reserved, proto_hash */
    char board[20];   /* NUL-padded */
} tp_image_id_block;

typedef char tp_image_id_size_is_32[sizeof(tp_image_id_block) == 32 ? 1 : -1];

__attribute__((section(".tp_image_id"), used, aligned(4))) const tp_image_id_block tp_image_id = {
    {TP_ID_LE32(0x44495054u) /* 'TPID' */, 1u /* format */, (uint8_t)TP_PROTO_VERSION, 0u, 0u,
     TP_ID_LE32(TP_PROTO_HASH)},
    BOARD_NAME,
};
