/*
 * board.h - the r-one-class LM3S8962 board (main.c): build options and the
 * deployment hook.
 *
 * Build options (-D...):
 *   BOARD_QEMU=1          the QEMU lm3s6965evb variant: no radio, no CAN
 *                         (QEMU models neither), profile records on
 *   BOARD_RADIO=0/1       the nRF24L01 on the shared SPI bus (default 1, 0
 *                         under QEMU)
 *   BOARD_MSP430=0/1      the bottom board's MSP430 on the shared SPI bus
 *                         (default 1, 0 under QEMU)
 *   BOARD_IR=0/1          the r-one's IR (ir.c; default 1, 0 under QEMU,
 *                         which models no PWM); its receivers are PD0..PD7
 *   BOARD_CAN=0/1         the CAN log sink on CAN0 beside UART0 (default 1
 *                         only without IR and QEMU): every record goes to
 *                         both.  CAN0's pins are PD0/PD1, the r-one's IR
 *                         receivers 0 and 1 (CAN0Tx would drive against a
 *                         receiver's output), so IR and CAN exclude each
 *                         other: CAN is for a board without the r-one's IR
 *                         (an EK-LM3S8962: BOARD_IR=0)
 *   BOARD_MOTORS=0/1      the motor driver (motion.c, firmware/drivers/
 *                         rone_motor; default 1, 0 under QEMU, which models
 *                         neither the PWM nor the QEI)
 *   BOARD_ROLE            TP_ROLE_MAPPING (default) or TP_ROLE_PATROLLER
 *   BOARD_IR_SLOTS, BOARD_RADIO_SLOTS  the receive queues (16, 32)
 *   BOARD_DEFAULT_ID      the id when the MAC registers are unprogrammed (1)
 *   BOARD_ROUND_MS        the round (500, the r-one's)
 *   BOARD_BAUD            UART0 (230400)
 *   BOARD_PROFILE_PERIOD  every this many rounds, a TEXT record at level
 *                         INFO with the cycles of the last and the longest
 *                         round and the stack never used (0: never; 10
 *                         under QEMU)
 *   BOARD_FAULT_ROUND     a test: execute an undefined instruction after
 *                         this many rounds (UsageFault, fault record, reset)
 *   BOARD_HANG_ROUND      a test: stop feeding the watchdog after this many
 *                         rounds (a hung main loop: reset within 2 s)
 *   BOARD_REFLASH=0/1     the swarm re-flash path (reflash.c; default 0, set
 *                         by mk/boards.mk for the image of the tpboot-lm3s8962
 *                         map only; needs the radio): a genuine, newer
 *                         ANNOUNCE ends the patrol, the image is received into
 *                         the loader's staging slot, and the robot resets into
 *                         the loader; the verifier and the public keys are the
 *                         loader's (its table at TP_MAP_TPBOOT_LM3S8962_BOOTAPI):
 *                         without it or without a key the path is linked but
 *                         never entered
 *   BOARD_RF_PATROL_SLOTS, BOARD_RF_SLOTS  the re-flash queue while patrolling
 *                         (only an announcement matters: 4) and while re-flashing
 *                         (a page's batch comes back to back: 16)
 *   BOARD_RONEBL=0/1      the hand-over to the r-one's own boot loader (loader.c;
 *                         default 1, but 0 with BOARD_REFLASH: the image for
 *                         tripatrol's loader, whose staging slot lies where
 *                         ronebl would be; the gateway image, on the r-one's
 *                         own map, sets it)
 *   BOARD_RONE_SUBNET     the radio subnet written beside the loader's state and
 *                         matched against its PROGRAM_TIME (1, the r-one's default)
 *   BOARD_RF_SLOT_MS, BOARD_RF_QUIET_MS  a report slot (TP_REFLASH_NODE_SLOT_MS,
 *                         5: the one value the robots and the gateway read) and the silence
 *                         after which a re-flash is given up (10000):
 *                         tripatrol/reflash_node.h
 *   BOARD_RF_CHECK_MS     at most one announcement's signature verified in this
 *                         time (TP_REFLASH_NODE_CHECK_MS, 1000), patrolling or not
 */
#ifndef TP_BOARD_LM3S8962_H
#define TP_BOARD_LM3S8962_H

#include "tripatrol/bootproto.h"
#include "tripatrol/robot.h"

#ifndef BOARD_QEMU
#define BOARD_QEMU 0
#endif
#ifndef BOARD_RADIO
#define BOARD_RADIO (!BOARD_QEMU)
#endif
#ifndef BOARD_IR
#define BOARD_IR (!BOARD_QEMU)
#endif
#ifndef BOARD_CAN
#define BOARD_CAN (!BOARD_QEMU && !BOARD_IR)
#endif
#if BOARD_CAN && BOARD_IR
#error "BOARD_CAN and BOARD_IR both want PD0/PD1 (CAN0 / IR receivers 0 and 1)"
#endif
#if BOARD_CAN && defined(TP_ROBOT_CAN) && !TP_ROBOT_CAN
#error "BOARD_CAN needs the robot's CAN sink (TP_ROBOT_CAN)"
#endif
#ifndef BOARD_MOTORS
#define BOARD_MOTORS (!BOARD_QEMU)
#endif
#ifndef BOARD_MSP430
#define BOARD_MSP430 (!BOARD_QEMU)
#endif
#ifndef BOARD_ROLE
#define BOARD_ROLE TP_ROLE_MAPPING
#endif
/* The receive queues' slots (powers of two): a round hears one beacon from
 * each of at most TP_NBR_MAX neighbours and a few patrollers, and fewer
 * radio packets than the TP_RADIO_TX_MAX each neighbour may send (owners
 * announce every few rounds); what does not fit is dropped and counted. */
#ifndef BOARD_IR_SLOTS
#define BOARD_IR_SLOTS 16
#endif
#ifndef BOARD_RADIO_SLOTS
#define BOARD_RADIO_SLOTS 32
#endif
#ifndef BOARD_DEFAULT_ID
#define BOARD_DEFAULT_ID 1
#endif
#ifndef BOARD_ROUND_MS
#define BOARD_ROUND_MS 500
#endif
#ifndef BOARD_BAUD
#define BOARD_BAUD 230400u
#endif
#ifndef BOARD_PROFILE_PERIOD
#define BOARD_PROFILE_PERIOD (BOARD_QEMU ? 10 : 0)
#endif
#ifndef BOARD_FAULT_ROUND
#define BOARD_FAULT_ROUND 0
#endif
#ifndef BOARD_HANG_ROUND
#define BOARD_HANG_ROUND 0
#endif
#ifndef BOARD_REFLASH
#define BOARD_REFLASH 0
#endif
#if BOARD_REFLASH && !BOARD_RADIO
#error "BOARD_REFLASH needs the radio (BOARD_RADIO)"
#endif
#ifndef BOARD_RONEBL
#define BOARD_RONEBL (!BOARD_REFLASH)
#endif
#ifndef BOARD_RONE_SUBNET
#define BOARD_RONE_SUBNET TP_RONEBL_APP_SUBNET_DEFAULT
#endif
#ifndef BOARD_RF_PATROL_SLOTS
#define BOARD_RF_PATROL_SLOTS 4
#endif
#ifndef BOARD_RF_SLOTS
#define BOARD_RF_SLOTS 16
#endif
#ifndef BOARD_RF_SLOT_MS
#define BOARD_RF_SLOT_MS TP_REFLASH_NODE_SLOT_MS /* reflash_node.h: the robots' and the gateway's */
#endif
#ifndef BOARD_RF_QUIET_MS
#define BOARD_RF_QUIET_MS 10000u
#endif
#ifndef BOARD_RF_CHECK_MS
#define BOARD_RF_CHECK_MS TP_REFLASH_NODE_CHECK_MS /* one signature verified a second at most */
#endif

/* The deployment: called once after tp_robot_init, before the first
 * round.  A real deployment adds what it learnt from the triangulation:
 *     tp_node_add_neighbour(&r->node, id);
 *     tp_node_add_owned_triangle(&r->node, tri, a, b, c);
 * (tripatrol/node.h).  The weak default adds nothing: a robot that knows
 * no neighbours and owns no triangle, and still beacons, logs and answers
 * the host. */
void board_deploy(tp_robot *r);

/* This robot's id: the last byte of the factory MAC address (USER1 bits
 * 23:16), or BOARD_DEFAULT_ID when it is unprogrammed or 0.  Weak: a
 * deployment that keeps ids elsewhere (the state page) replaces it. */
tp_robot_id board_robot_id(void);

#endif /* TP_BOARD_LM3S8962_H */

/* ---- inside the board (main.c, radio.c, msp430.c, spi.c, can.c) ------------ */
#include "tripatrol/port.h"
#include "tripatrol/rxq.h"

/* The shared SPI bus (spi.c): SSI0 and the device decoder, set up at the
 * first call (NULL if it could not be); its lock masks the board's
 * interrupt level (BASEPRI), its quiet hook the radio's interrupt. */
struct tp_rone_spi;
struct tp_rone_spi *board_spi(uint32_t sysclk_hz);

/* The radio (radio.c): the nRF24L01 at decoder code 2, CE PB2, IRQ PC5
 * (GPIO port C's interrupt, falling edge), the r-one's radio settings;
 * fill port->radio.  Returns 0, or the driver's error (then no radio).  With
 * BOARD_REFLASH the interrupt sorts what the driver heard: messages of
 * type >= 0xE0 (re-flash) go to rf_rx, stamped with the millisecond they
 * came (the low 8 bits, in the slot's bearing byte: a POLL's window starts
 * then, however late the main loop takes it), the others to rx; without it
 * rf_rx is unused and everything goes to rx. */
int board_radio_init(tp_port *port, tp_rxq *rx, tp_rxq *rf_rx, uint32_t sysclk_hz);
/* The patrol has stopped: messages below 0xE0 are dropped from now on (rx's
 * storage is re-used).  Call with interrupts off. */
void board_radio_patrol_off(void);
/* Serve the radio as its interrupt does, from the main loop (it masks the
 * board level itself): once a round, for an edge the IRQ line never gave. */
void board_radio_poll(void);
/* Mask (1) or unmask (0) the radio's interrupt (the bus's quiet hook). */
void board_radio_quiet(int on);
/* Packets that are not tripatrol's (nrf24l01.h tp_nrf_on_foreign): their
 * raw 32 bytes to fn(ctx, pkt) in the radio's interrupt (fn NULL: none).
 * Call it after board_radio_init (which clears it). */
void board_radio_on_foreign(void (*fn)(void *ctx, const uint8_t *pkt), void *ctx);

/* The bottom board (msp430.c): the MSP430 at decoder code 1.  init once
 * at boot (0, or -1: no bottom board link); tick from SysTick every
 * millisecond (one byte each way).  board_msp430 gives the driver
 * (rone_msp430.h: LEDs, requests, counters), NULL when it did not start;
 * board_msp430_read copies the last sensor frame with the tick held off:
 * 1, or 0 before the link is valid. */
struct tp_rone_msp430;
struct tp_rone_msp430_sensors;
int board_msp430_init(uint32_t sysclk_hz);
void board_msp430_tick(void);
struct tp_rone_msp430 *board_msp430(void);
int board_msp430_read(struct tp_rone_msp430_sensors *s);
/* The MSP430 power-cycles the robot (reset frames until the power goes). */
void board_msp430_power_cycle(void);
/* The bump sensors in the last sensor frame (bit k: sensor k in contact;
 * 0 before the link is valid or without it). */
uint8_t board_bumps(void);

#if BOARD_REFLASH
#include "lm3s_flash.h"
#include "tripatrol/reflash_node.h"
/* The re-flash path (reflash.c).  Its state takes the place of the
 * robot's (main.c: a union): a robot does not patrol while it re-flashes.
 * The announcement it gathers while patrolling lives in reflash.c. */
typedef struct board_rf {
    tp_reflash_node node;
    tp_lm3s_flash ctl; /* the flash driver, over the staging slot only */
    tp_flash_ops ops;
    tp_bootmap map; /* tpboot-lm3s8962 (no keys: the page chain checks the bytes) */
    uint8_t q_buf[TP_RXQ_BYTES(BOARD_RF_SLOTS, TP_RF_MSG_MAX)]; /* the re-flash queue's */
} board_rf;

/* The loader exports a table this image can use and trusts a key: 1, else
 * 0 and the path is never entered. */
int board_reflash_keyed(void);
/* The version of the image in the run slot (as the loader ran it), else
 * 0: once at boot. */
uint32_t board_reflash_running(uint32_t sysclk_hz);
/* A re-flash message heard while patrolling: 1 when it completed a genuine
 * announcement of a newer image (its signature verified through the
 * loader's table, at most one verification a BOARD_RF_CHECK_MS): leave the
 * patrol.  The patrol's state is never touched. */
int board_reflash_worth(uint32_t running, const uint8_t *msg, size_t len, uint32_t now_ms);
/* The version of the announcement worth it. */
uint32_t board_reflash_offered(void);
/* Set up the flash driver and the engine in rf, and start the transfer of
 * that announcement: 0, or -1 (then reset). */
int board_reflash_start(board_rf *rf, uint32_t sysclk_hz, tp_robot_id id, uint32_t running,
                        uint32_t now_ms);
/* One pass of the main loop: hand the queued messages to the engine, send
 * a report when its slot has come.  TP_RFN_BUSY, or TP_RFN_DONE /
 * TP_RFN_QUIET: reset (into the loader, which installs a staged image). */
int board_reflash_step(board_rf *rf, tp_rxq *q, const tp_port_send *radio);
#endif
/* The hand-over to the r-one's own boot loader (loader.c): fill
 * port->loader (0), or leave it NULL (-1: not built with BOARD_RONEBL, or
 * the flash driver refused).  uart: the log UART, flushed before the jump. */
struct tp_lm3s_uart;
int board_loader_init(tp_port *port, struct tp_lm3s_uart *uart, uint32_t sysclk_hz);
/* Stop what the board drives (motors, the IR carrier) before the hand-over;
 * interrupts are off (main.c). */
void board_quiet(void);
/* The CAN log sink (can.c): CAN0 on PD0/PD1; fill port->can. */
int board_can_init(tp_port *port, uint32_t sysclk_hz);
