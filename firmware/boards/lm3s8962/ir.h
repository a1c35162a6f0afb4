/*
 * ir.h - the r-one's IR on the lm3s8962 board (ir.c): beacons out, beacons
 * heard in, with the bearing they came from.
 *
 * ir.c runs the driver of firmware/drivers/rone_ir (frame-compatible with
 * the r-one's own firmware: a 40-bit payload, TP_WIRE_BEACON_LEN bytes,
 * with its CRC-16 check) on Timer1A, every 100 us, at the board's fast
 * interrupt level (TP_LM3S_IRQ_PRIO_FAST, above every other handler: a bit
 * is sampled in its middle and must not wait behind the radio's SPI
 * traffic).  With BOARD_IR=0 (the QEMU build: QEMU models no PWM) both
 * functions do nothing and hear nothing.
 *
 * Receiving.  board_ir_init(rx) is called once at boot, before interrupts
 * are enabled.  From then on, for every frame heard whole with a good
 * check, the tick interrupt calls
 *
 *     tp_rxq_push(rx, TP_CHAN_IR, bearing, data, len);
 *
 * once, however many receivers heard it (the r-one's own firmware queues
 * one copy per receiver), with data/len the payload (the beacon, tp_wire
 * format) and `bearing` the direction it came from as a binary angle: 256
 * units per turn, counter-clockwise from the robot's forward
 * (tripatrol/types.h).  Receiver i faces 22.5 + 45 i degrees, so a frame
 * heard by receiver i alone gives 16 + 32 i, one heard by the adjacent
 * receivers i and i + 1 gives 32 (i + 1) (modulo 256), and in general the
 * centre of the longest run of adjacent receivers that heard it: 16
 * directions.  Heard by all 8 (a sender very close, or strong
 * reflections) it has no bearing: pushed with bearing 0 all the same, so
 * the neighbour stays known (counted in the driver's rx_no_bearing).  The
 * robot's own frames, which its receivers hear back, are counted
 * (rx_echoes) and not pushed.  tp_rxq_push never blocks; this interrupt
 * is the queue's only producer (rxq.h).
 *
 * Sending.  The round hands the beacon to the board, which keeps it and
 * calls, from the SysTick interrupt at a random millisecond of the round
 * (uniform over the rest of the round, ending a tenth of a round before
 * the next one starts, as the r-one staggers its beacons),
 *
 *     board_ir_transmit(data, len)
 *
 * which hands it to the driver and returns at once: 1 when taken, 0 when
 * a frame is still waiting or going out, or len is not the beacon's
 * (counted; the core sends a new beacon next round).  The tick interrupt
 * pre-empts it; the driver's mailbox makes that safe.  The driver listens
 * before it sends: while a frame is being heard, and a random 0.1..12.8
 * ms after, it waits (at most 250 ms), so robots in one another's range
 * do not talk over each other (a 40-bit frame lasts 54.9 ms).  The bytes
 * are copied.
 */
#ifndef TP_BOARD_LM3S8962_IR_H
#define TP_BOARD_LM3S8962_IR_H

#include <stdint.h>

#include "rone_ir.h"
#include "tripatrol/rxq.h"

void board_ir_init(tp_rxq *rx);
int board_ir_transmit(const uint8_t *data, uint8_t len);
/* The driver's counters (frames sent and heard, bad checks, echoes, ...),
 * for a log record; NULL without IR. */
const tp_rone_ir_stats *board_ir_stats(void);

#endif /* TP_BOARD_LM3S8962_IR_H */
