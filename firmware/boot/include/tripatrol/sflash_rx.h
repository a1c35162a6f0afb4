/*
 * tripatrol/sflash_rx.h - the device end of the Stellaris serial boot
 * loader protocol (what TI's sflash speaks), writing into the staging slot.
 *
 * Packets [size, checksum, data] (0x00 before a packet skipped) are ACKed
 * when their checksum holds, else NAKed; a packet longer than the buffer
 * (data_limit bytes of payload after the command byte) is read to its end
 * and answered with nothing, as TI's loader does.  Commands: PING; DOWNLOAD
 * (address, size), which must name the run slot (images are linked for
 * it; they are received into the staging slot) and fit it; SEND_DATA, the
 * next bytes; GET_STATUS, answered with a 1-byte packet; RUN (address) and
 * RESET, which the board carries out (tp_sflash_rx.action).  When the
 * bytes DOWNLOAD announced are all in, the image is checked and the status
 * is SUCCESS only if it verified and is STAGED, else FLASH_FAIL.  More
 * data than announced ends the download (INVALID_CMD); RUN names the run
 * slot or is refused (INVALID_ADR).  Between packets 0x00 and 0xCC (the
 * host's ACK of a status reply) are skipped, and 0x55 0x55 in a packet's
 * size and checksum is auto-baud (no command packet a host sends has that
 * size, 85: SEND_DATA's payloads are multiples of 4).
 */
#ifndef TRIPATROL_SFLASH_RX_H
#define TRIPATROL_SFLASH_RX_H

#include <stdint.h>

#include "tripatrol/bootio.h"
#include "tripatrol/bootproto.h"
#include "tripatrol/bootslot.h"

typedef enum tp_sf_action {
    TP_SFA_NONE = 0,
    TP_SFA_RUN,  /* RUN came (action_addr): the board decides and runs */
    TP_SFA_RESET /* RESET came */
} tp_sf_action;

typedef struct tp_sflash_rx {
    tp_stage *stage;
    const tp_bootmap *map;
    const tp_flash_ops *flash;
    uint16_t data_limit; /* the largest payload of a packet it takes */
    uint8_t phase;       /* where in a packet (internal; 0: between packets) */
    uint8_t size;        /* the packet's size byte */
    uint8_t sum;         /* its checksum byte */
    uint8_t got;         /* data bytes so far */
    uint8_t status;      /* TP_SF_STATUS_* of the last command */
    uint8_t action;      /* tp_sf_action, cleared by the board */
    uint8_t downloading; /* a DOWNLOAD is under way */
    uint8_t staged;      /* the last DOWNLOAD's image verified */
    uint32_t action_addr;
    uint32_t last_ms;
    uint32_t packets; /* packets ACKed */
    uint32_t bad;     /* packets NAKed or drained */
    uint8_t data[TP_SF_MAX_PACKET];
} tp_sflash_rx;

void tp_sflash_rx_init(tp_sflash_rx *s, tp_stage *stage, const tp_bootmap *map,
                       const tp_flash_ops *flash, uint16_t data_limit);
void tp_sflash_rx_byte(tp_sflash_rx *s, uint8_t b, uint32_t now_ms, tp_bootio *out);
/* time passing: a packet cut short is forgotten after TP_SF_REPLY_TIMEOUT_MS */
void tp_sflash_rx_poll(tp_sflash_rx *s, uint32_t now_ms, tp_bootio *out);

#endif /* TRIPATROL_SFLASH_RX_H */
