/*
 * rbq.h - where the ronebl stand-in keeps things under QEMU's lm3s6965evb
 * (QEMU models no flash writes, and keeps SRAM across a system reset).
 *
 *   flash 0x3A000 .. 0x3FBFF     the stand-in (ronebl.elf, its own vectors)
 *   0x20000000 .. 0x20003FFF     the application's RAM (the test app's, or an image's)
 *   0x20004000 .. 0x2000BFFF     XMODEM's "flash": what ronebl writes from 0x0
 *                                lands here (32 KB; beyond it a write fails,
 *                                which ronebl does not look at)
 *   0x2000C000 .. 0x2000FBFF     the stand-in's own RAM (.data, .bss, stack)
 *   0x2000FC00 .. 0x2000FFFF     the state page (boot.json qemu_state_page):
 *                                the state word and the subnet word at the
 *                                offsets of 0x3FFFC and 0x3FFF8 in the real
 *                                page, and at offset 0 a word the real ronebl
 *                                does not write: the bytes its last XMODEM
 *                                wrote, for a test app to find the image
 *                                (a real image knows its length from its link)
 */
#ifndef RBQ_H
#define RBQ_H

#include "tripatrol/bootproto.h"

#define RBQ_WINDOW 0x20004000u
#define RBQ_WINDOW_SIZE 0x8000u
#define RBQ_PAGE TP_RONEBL_QEMU_STATE_PAGE
#define RBQ_STATE_WORD (RBQ_PAGE + (TP_RONEBL_STATE_WORD - TP_RONEBL_STATE_PAGE))
#define RBQ_SUBNET_WORD (RBQ_PAGE + (TP_RONEBL_SUBNET_WORD - TP_RONEBL_STATE_PAGE))
#define RBQ_XMODEM_END RBQ_PAGE

#endif /* RBQ_H */
