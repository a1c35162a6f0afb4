/*
 * lm3s_can.h - a CAN log sink on the Stellaris LM3S8962's CAN controller
 * (CAN0 at 0x40040000, a Bosch C_CAN: 32 message objects reached through
 * two interface register sets, IF1 and IF2).
 *
 * It is a tp_port_can (tripatrol/port.h): `room` says how many frames can
 * be queued now, `send` queues one.  Frames wait in a ring in the caller's
 * tp_lm3s_can (TP_LM3S_CAN_RING frames, so a whole record of
 * TP_CAN_MAX_FRAMES fits) and are moved from there into the transmit
 * message objects 1..TP_LM3S_CAN_TX_OBJS.
 *
 * Order.  The controller sends the pending object with the LOWEST NUMBER
 * first, not the oldest.  So frames go into increasing object numbers
 * (1, 2, 3, ...) and the driver only starts again at object 1 once no
 * transmit object is pending (CANTXRQ1 reads 0): a new frame always sits
 * above every frame still waiting, and frames leave in the order they were
 * sent.  When the window is used up the rest waits in the ring until the
 * interrupt of the last transmission.
 *
 * Contexts.  tp_lm3s_can_isr is the body of the CAN0 interrupt handler
 * (vector 16 + 39); it may also be polled from the main loop.  room/send
 * run in the main loop (not in an interrupt).  Each piece of register work
 * (one frame into one object, one interrupt source served) runs with
 * interrupts masked (TP_LM3S_CAN_LOCK/UNLOCK, PRIMASK on the Cortex-M3),
 * a few microseconds each; nothing else waits.  The only wait is on an
 * interface's BUSY bit, at most TP_LM3S_CAN_BUSY_SPINS reads, counted in
 * stats.if_timeouts when it runs out (the frame then stays queued).
 *
 * Errors.  The controller counts errors itself and, at bus-off, sets INIT
 * and stops.  The driver (from the status interrupt, or whenever
 * tp_lm3s_can_isr runs) counts the entry into bus-off and into error
 * passive and clears INIT again, which starts the bus-off recovery (128
 * sequences of 11 recessive bits); the frames waiting in the objects and
 * the ring go out afterwards, still in order.
 *
 * Receiving (optional, tp_lm3s_can_listen): two receive objects take host
 * commands (type codes 32..63: identifier bit 28 set) addressed to this
 * robot or to all robots (65535).  Commands fit in one SINGLE frame; the
 * record (type, robot, then the data) is handed to a callback.
 *
 * Register access goes through TP_LM3S_CAN_RD(base, off) and
 * TP_LM3S_CAN_WR(base, off, value), and the masking through
 * TP_LM3S_CAN_LOCK() / TP_LM3S_CAN_UNLOCK(state); a build may define them
 * (the host test points them at a register model).  The defaults are
 * volatile 32-bit accesses with the access delays TI's peripheral library
 * uses on this class of part (a dummy read before each read, a short pause
 * after each write).
 */
#ifndef TRIPATROL_LM3S_CAN_H
#define TRIPATROL_LM3S_CAN_H

#include <stddef.h>
#include <stdint.h>

#include "tripatrol/logcan.h"
#include "tripatrol/types.h"

#ifdef __cplusplus
extern "C" {
#endif

/* ---- the controller (LM3S8962 data sheet, CAN chapter) ------------------- */
#define TP_LM3S_CAN0_BASE 0x40040000u

#define TP_LM3S_CAN_CTL 0x000u
#define TP_LM3S_CAN_STS 0x004u
#define TP_LM3S_CAN_ERR 0x008u
#define TP_LM3S_CAN_BIT 0x00Cu
#define TP_LM3S_CAN_INT 0x010u
#define TP_LM3S_CAN_TST 0x014u
#define TP_LM3S_CAN_BRPE 0x018u
#define TP_LM3S_CAN_IF1 0x020u /* IF1CRQ; IF2 is the same layout at 0x080 */
#define TP_LM3S_CAN_IF2 0x080u
#define TP_LM3S_CAN_IF_CRQ 0x00u /* offsets inside an interface set */
#define TP_LM3S_CAN_IF_CMSK 0x04u
#define TP_LM3S_CAN_IF_MSK1 0x08u
#define TP_LM3S_CAN_IF_MSK2 0x0Cu
#define TP_LM3S_CAN_IF_ARB1 0x10u
#define TP_LM3S_CAN_IF_ARB2 0x14u
#define TP_LM3S_CAN_IF_MCTL 0x18u
#define TP_LM3S_CAN_IF_DA1 0x1Cu
#define TP_LM3S_CAN_IF_DA2 0x20u
#define TP_LM3S_CAN_IF_DB1 0x24u
#define TP_LM3S_CAN_IF_DB2 0x28u
#define TP_LM3S_CAN_TXRQ1 0x100u
#define TP_LM3S_CAN_TXRQ2 0x104u
#define TP_LM3S_CAN_NWDA1 0x120u
#define TP_LM3S_CAN_NWDA2 0x124u
#define TP_LM3S_CAN_MSG1INT 0x140u
#define TP_LM3S_CAN_MSG2INT 0x144u
#define TP_LM3S_CAN_MSG1VAL 0x160u
#define TP_LM3S_CAN_MSG2VAL 0x164u

/* CANCTL */
#define TP_LM3S_CAN_CTL_INIT 0x01u
#define TP_LM3S_CAN_CTL_IE 0x02u
#define TP_LM3S_CAN_CTL_SIE 0x04u
#define TP_LM3S_CAN_CTL_EIE 0x08u
#define TP_LM3S_CAN_CTL_DAR 0x20u
#define TP_LM3S_CAN_CTL_CCE 0x40u
#define TP_LM3S_CAN_CTL_TEST 0x80u
/* CANSTS */
#define TP_LM3S_CAN_STS_LEC_M 0x07u
#define TP_LM3S_CAN_STS_TXOK 0x08u
#define TP_LM3S_CAN_STS_RXOK 0x10u
#define TP_LM3S_CAN_STS_EPASS 0x20u
#define TP_LM3S_CAN_STS_EWARN 0x40u
#define TP_LM3S_CAN_STS_BOFF 0x80u
/* CANINT */
#define TP_LM3S_CAN_INT_STATUS 0x8000u
/* CANIFnCRQ */
#define TP_LM3S_CAN_CRQ_BUSY 0x8000u
/* CANIFnCMSK */
#define TP_LM3S_CAN_CMSK_DATAB 0x01u
#define TP_LM3S_CAN_CMSK_DATAA 0x02u
#define TP_LM3S_CAN_CMSK_TXRQST 0x04u /* write direction: set TXRQST */
#define TP_LM3S_CAN_CMSK_NEWDAT 0x04u /* read direction: clear NEWDAT */
#define TP_LM3S_CAN_CMSK_CLRINTPND 0x08u
#define TP_LM3S_CAN_CMSK_CONTROL 0x10u
#define TP_LM3S_CAN_CMSK_ARB 0x20u
#define TP_LM3S_CAN_CMSK_MASK 0x40u
#define TP_LM3S_CAN_CMSK_WRNRD 0x80u
/* CANIFnMSK2 */
#define TP_LM3S_CAN_MSK2_MDIR 0x4000u
#define TP_LM3S_CAN_MSK2_MXTD 0x8000u
/* CANIFnARB2 */
#define TP_LM3S_CAN_ARB2_DIR 0x2000u
#define TP_LM3S_CAN_ARB2_XTD 0x4000u
#define TP_LM3S_CAN_ARB2_MSGVAL 0x8000u
/* CANIFnMCTL */
#define TP_LM3S_CAN_MCTL_DLC_M 0x000Fu
#define TP_LM3S_CAN_MCTL_EOB 0x0080u
#define TP_LM3S_CAN_MCTL_TXRQST 0x0100u
#define TP_LM3S_CAN_MCTL_RMTEN 0x0200u
#define TP_LM3S_CAN_MCTL_RXIE 0x0400u
#define TP_LM3S_CAN_MCTL_TXIE 0x0800u
#define TP_LM3S_CAN_MCTL_UMASK 0x1000u
#define TP_LM3S_CAN_MCTL_INTPND 0x2000u
#define TP_LM3S_CAN_MCTL_MSGLST 0x4000u
#define TP_LM3S_CAN_MCTL_NEWDAT 0x8000u

/* ---- the driver ---------------------------------------------------------- */
#ifndef TP_LM3S_CAN_RING
#define TP_LM3S_CAN_RING 32u /* frames; a power of two >= TP_CAN_MAX_FRAMES */
#endif
#ifndef TP_LM3S_CAN_TX_OBJS
#define TP_LM3S_CAN_TX_OBJS 8u /* transmit objects 1..8 (at most 16) */
#endif
#ifndef TP_LM3S_CAN_BUSY_SPINS
#define TP_LM3S_CAN_BUSY_SPINS 64u /* reads of IFnCRQ before giving up */
#endif
#define TP_LM3S_CAN_RX_OBJ_OWN 31u /* commands for this robot */
#define TP_LM3S_CAN_RX_OBJ_ALL 32u /* commands for robot 65535 (all) */

/* A host command (type, robot, payload: TP_CAN_IN_ID + dlc bytes). */
typedef void (*tp_lm3s_can_rx_fn)(void *ctx, const uint8_t *rec, size_t len);

typedef struct tp_lm3s_can_stats {
    uint32_t queued;        /* frames taken by send */
    uint32_t loaded;        /* frames put into a transmit object */
    uint32_t tx_done;       /* transmit interrupts served (an object reloaded
                               before its interrupt was served is not counted) */
    uint32_t dropped;       /* send with no room (room() said 0) */
    uint32_t rejected;      /* send of a frame with dlc > 8 or id > 29 bits */
    uint32_t bus_off;       /* entries into bus-off */
    uint32_t recoveries;    /* bus-off recoveries started (INIT cleared) */
    uint32_t error_passive; /* entries into error passive */
    uint32_t if_timeouts;   /* BUSY still set after TP_LM3S_CAN_BUSY_SPINS reads */
    uint32_t rx_records;    /* commands handed to the callback */
    uint32_t rx_dropped;    /* received frames that are not SINGLE frames */
    uint32_t rx_lost;       /* frames overwritten before they were read */
} tp_lm3s_can_stats;

typedef struct tp_lm3s_can {
    uintptr_t base;
    uint32_t head, tail; /* ring: frames [tail, head), free-running */
    tp_can_frame ring[TP_LM3S_CAN_RING];
    uint8_t next_obj;  /* next transmit object to fill, 1..TX_OBJS + 1 */
    uint8_t state;     /* TP_LM3S_CAN_S_* seen at the last status read */
    tp_robot_id robot; /* receive filter (tp_lm3s_can_listen) */
    tp_lm3s_can_rx_fn on_rx;
    void *rx_ctx;
    uint32_t canbit; /* the CANBIT and CANBRPE values programmed */
    uint32_t canbrpe;
    tp_lm3s_can_stats stats;
} tp_lm3s_can;

#define TP_LM3S_CAN_S_BOFF 0x01u
#define TP_LM3S_CAN_S_EPASS 0x02u

/* Bit timing for `bitrate` from a CAN module clock of `clk_hz`: the CANBIT
 * value (TSEG2, TSEG1, SJW, BRP[5:0]) in *canbit and BRP[9:6] in *brpe.
 * The rate must come out exactly, with 8..25 time quanta per bit; the
 * sample point is put as near 87.5 % as the segments allow (Phase_Seg2 at
 * least 2 quanta), SJW = min(4, Phase_Seg2).  Returns 0, or -1 when no
 * setting gives the rate (including bitrate 0 or above 1 Mbit/s). */
int tp_lm3s_can_timing(uint32_t clk_hz, uint32_t bitrate, uint32_t *canbit, uint32_t *brpe);

/* Reset the controller to a known state: init mode, every message object
 * invalid, the bit timing for `bitrate`, interrupts IE and EIE (object
 * and error interrupts), then leave init mode.  Call it before the CAN0
 * line is enabled in the NVIC.
 *
 * `sysclk_hz` is the clock of the CAN module, which need not be the
 * system clock: TI's examples for this class of Stellaris part (PD0/PD1
 * CAN pins, 8 MHz crystal) pass 8000000 with the core at 25..50 MHz,
 * calling the CAN clock "fixed at 8 MHz", and the data sheet's bit-timing
 * examples use 8 MHz (1 Mbit/s: CANBIT 0x1440).  Both work here (50 MHz,
 * 1 Mbit/s: CANBIT 0x1644); which one the silicon uses is to be confirmed
 * on a robot (a 1 Mbit/s bit is 1 us on a scope).
 *
 * The clock gate (RCGC0 bit 24) and the pins (PD0 CAN0Rx, PD1 CAN0Tx:
 * GPIOAFSEL, digital enable) are the board's.  Returns 0, or -1 (nothing
 * touched) for an impossible rate, -2 when an interface stayed busy. */
int tp_lm3s_can_init(tp_lm3s_can *c, uintptr_t base, uint32_t sysclk_hz, uint32_t bitrate);

/* The tp_port_can pieces; ctx is the tp_lm3s_can. */
unsigned tp_lm3s_can_room(void *ctx);
void tp_lm3s_can_send(void *ctx, const tp_can_frame *f);

/* The CAN0 interrupt body (or a poll): reads the status (counting bus-off
 * and error passive, recovering from bus-off), serves every pending
 * object interrupt, then moves queued frames into free transmit objects. */
void tp_lm3s_can_isr(tp_lm3s_can *c);

/* Receive host commands (types 32..63) for `robot` and for 65535. */
int tp_lm3s_can_listen(tp_lm3s_can *c, tp_robot_id robot, tp_lm3s_can_rx_fn fn, void *ctx);

/* Frames waiting in the ring (not yet in a message object). */
unsigned tp_lm3s_can_queued(const tp_lm3s_can *c);

#ifdef __cplusplus
}
#endif

#endif /* TRIPATROL_LM3S_CAN_H */
