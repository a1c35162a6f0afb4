/*
 * tripatrol/ronebl.h - handing a robot over to the r-one's own boot loader
 * (ronebl, protocol/boot.json "ronebl", protocol/boot.md), from the robot's
 * side.
 *
 * ronebl is entered only from a running application: the application
 * writes the state ronebl is to run in (and its radio subnet) into the
 * state page, then jumps to ronebl's vector table.  This is the portable
 * half: which state a mode or a radio request means, and the write of the
 * state page over tp_flash_ops (the LM3S flash controller on a robot, RAM
 * under QEMU).  The jump itself is the board's (firmware/boards/lm3s).
 */
#ifndef TRIPATROL_RONEBL_H
#define TRIPATROL_RONEBL_H

#include <stddef.h>
#include <stdint.h>

#include "tripatrol/bootflash.h"
#include "tripatrol/bootproto.h"

#ifdef __cplusplus
extern "C" {
#endif

/* The state word of a loader mode (enum tp_log_loader_mode,
 * tripatrol/logrec.h: xmodem, host, receive, limbo); 0 for another. */
uint32_t tp_ronebl_state_of(uint8_t mode);

/* Erase the state page at `page` (TP_RONEBL_STATE_PAGE on a robot), then
 * program the state word and the subnet word at their offsets in it, as
 * ronebl itself does, and read both back.  0, or -1 when an operation
 * failed or the words did not read back (ronebl would then find an
 * erased or wrong state: do not jump). */
int tp_ronebl_write_state(const tp_flash_ops *f, uint32_t page, uint32_t state, uint32_t subnet);

/* A radio packet as the nRF24L01 delivered it (32 bytes): is it ronebl's
 * PROGRAM_TIME, and what must this robot (id, radio subnet) do?  Returns
 * 1 + TP_LOG_LOADER_RECEIVE when the packet is this build's PROGRAM_TIME,
 * its subnet is 0 or ours and our id lies in [byte 1, byte 2] (a robot to
 * re-flash); 1 + TP_LOG_LOADER_LIMBO for any other PROGRAM_TIME type
 * (another robot version's, types 0x3C..0x3F) or one for another subnet
 * or id range (keep out of the way until the host's REBOOT, as the r-one's
 * firmware intends); 0 for anything else, which the caller drops.  The
 * r-one's (disabled) firmware code would hang on ronebl's other packet
 * types; this ignores them. */
int tp_ronebl_program_time(const uint8_t *pkt, size_t len, uint16_t id, uint8_t subnet);

#ifdef __cplusplus
}
#endif

#endif /* TRIPATROL_RONEBL_H */
