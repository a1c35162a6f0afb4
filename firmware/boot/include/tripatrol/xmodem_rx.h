/*
 * tripatrol/xmodem_rx.h - the receiving end of XMODEM-1K (8-bit checksum),
 * writing into the staging slot.
 *
 * Idle, it asks for a transfer with NAK every TP_XM_START_NAK_MS.  A good
 * block (SOH 128 or STX 1024 bytes) is written, then ACKed; a damaged one
 * (bad complement, bad checksum, cut short for TP_XM_BLOCK_TIMEOUT_MS) is
 * NAKed; a repeat of the last block is ACKed and not written again; any
 * other block number, a write the slot refuses, or TP_XM_MAX_TRIES NAKs in
 * a row end the transfer with CAN CAN.  EOT finishes: the image is checked
 * (tp_stage_finish) and EOT is ACKed only when it verifies, else CAN CAN
 * (and an EOT repeated after that ACK is ACKed again).  The staging slot
 * is given up (tp_stage_begin) only when block 1 arrives whole and good.
 * Pure state over caller-owned memory; time comes in as milliseconds.
 */
#ifndef TRIPATROL_XMODEM_RX_H
#define TRIPATROL_XMODEM_RX_H

#include <stdint.h>

#include "tripatrol/bootio.h"
#include "tripatrol/bootproto.h"
#include "tripatrol/bootslot.h"

typedef enum tp_xm_state {
    TP_XMS_IDLE = 0,  /* no transfer yet: NAKs to start one */
    TP_XMS_RECEIVING, /* blocks are coming */
    TP_XMS_DONE,      /* EOT came and the image verified and is STAGED */
    TP_XMS_FAILED     /* cancelled (tp_xmodem_rx.error says why) */
} tp_xm_state;

typedef enum tp_xm_error {
    TP_XME_NONE = 0,
    TP_XME_SEQUENCE, /* a block out of order */
    TP_XME_TRIES,    /* too many NAKs in a row */
    TP_XME_STAGE,    /* the staging slot refused a write (range, flash) */
    TP_XME_VERIFY,   /* the complete image does not verify */
    TP_XME_CANCELLED /* the sender sent CAN CAN */
} tp_xm_error;

typedef struct tp_xmodem_rx {
    tp_stage *stage;
    const tp_bootmap *map;
    const tp_flash_ops *flash;
    uint8_t state;    /* tp_xm_state */
    uint8_t error;    /* tp_xm_error */
    uint8_t expect;   /* number of the next block */
    uint8_t tries;    /* NAKs in a row */
    uint8_t cans;     /* CAN bytes in a row from the sender */
    uint16_t got;     /* bytes of the current block so far (header included) */
    uint16_t need;    /* bytes of the current block in all */
    uint32_t last_ms; /* when the last byte came, or the last NAK went */
    uint32_t blocks;  /* blocks written */
    uint32_t naks;    /* NAKs sent */
    uint8_t block[3 + TP_XM_BLOCK_LARGE + 1];
} tp_xmodem_rx;

void tp_xmodem_rx_init(tp_xmodem_rx *x, tp_stage *stage, const tp_bootmap *map,
                       const tp_flash_ops *flash, uint32_t now_ms);
/* one byte from the sender */
void tp_xmodem_rx_byte(tp_xmodem_rx *x, uint8_t b, uint32_t now_ms, tp_bootio *out);
/* time passing: start NAKs while idle, timeouts while receiving */
void tp_xmodem_rx_poll(tp_xmodem_rx *x, uint32_t now_ms, tp_bootio *out);

#endif /* TRIPATROL_XMODEM_RX_H */
