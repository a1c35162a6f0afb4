/*
 * tripatrol/bootserial.h - one serial port, both boot protocols.
 *
 * The loader does not know which protocol the host speaks until it
 * speaks: while idle it sends XMODEM's start NAKs, and the first byte
 * decides: SOH or STX starts XMODEM, anything else goes to the Stellaris
 * engine (which skips 0x00 and answers auto-baud).  After a transfer ends
 * either way the port is idle again: XMODEM when it is DONE or FAILED, the
 * Stellaris engine after RUN or RESET, or when the host has been silent
 * for TP_SF_DOWNLOAD_TIMEOUT_MS between packets.  The same code runs on a
 * board (over UART0) and in the host build of the loader (over a pty or a
 * socket).
 */
#ifndef TRIPATROL_BOOTSERIAL_H
#define TRIPATROL_BOOTSERIAL_H

#include <stdint.h>

#include "tripatrol/sflash_rx.h"
#include "tripatrol/xmodem_rx.h"

typedef enum tp_bs_mode { TP_BSM_IDLE = 0, TP_BSM_XMODEM, TP_BSM_SFLASH } tp_bs_mode;

typedef enum tp_bs_action {
    TP_BSA_NONE = 0,
    TP_BSA_RUN,  /* an image was staged (XMODEM EOT) or RUN came: decide, install, run */
    TP_BSA_RESET /* RESET came */
} tp_bs_action;

typedef struct tp_bootserial {
    tp_stage stage;
    tp_xmodem_rx xm;
    tp_sflash_rx sf;
    const tp_bootmap *map;
    const tp_flash_ops *flash;
    uint8_t mode;     /* tp_bs_mode */
    uint8_t heard;    /* a host has sent something: the wait window is over */
    uint32_t idle_ms; /* when the port last became idle */
    uint8_t action;   /* tp_bs_action not yet taken by tp_bootserial_action */
    uint32_t action_addr;
} tp_bootserial;

void tp_bootserial_init(tp_bootserial *b, const tp_bootmap *map, const tp_flash_ops *flash,
                        uint16_t sflash_data_limit, uint32_t now_ms);
void tp_bootserial_byte(tp_bootserial *b, uint8_t byte, uint32_t now_ms, tp_bootio *out);
void tp_bootserial_poll(tp_bootserial *b, uint32_t now_ms, tp_bootio *out);
/* what the board must do now (then cleared); *addr gets RUN's address */
tp_bs_action tp_bootserial_action(tp_bootserial *b, uint32_t *addr);

#endif /* TRIPATROL_BOOTSERIAL_H */
