/*
 * nrf24l01.h - the r-one's radio: a Nordic nRF24L01 (or nRF24L01+) on an
 * SPI port, used as a broadcast link (static 32-byte payloads, no
 * auto-acknowledge, no retransmission) on the r-one's own settings, so a
 * tripatrol robot and a robot running the r-one's firmware hear each
 * other (tp_nrf_cfg_rone).  The on-air packet layout and how the three
 * firmwares share the channel are in protocol/radio-link.md.
 *
 * The driver owns no memory: all its state is the caller's tp_nrf, and it
 * reaches the chip only through a tp_nrf_bus (one SPI transaction per call
 * of `xfer`, plus the CE pin).  Nothing waits on the chip: every function
 * does a bounded number of SPI transactions and returns.
 *
 * Modes.  After tp_nrf_init the chip listens (PRIM_RX = 1, CE high).
 * tp_nrf_send puts one packet in the chip's 3-deep TX FIFO; when the chip
 * was listening it turns it into a transmitter first (CE low, PRIM_RX = 0,
 * CE high: with CE held high the chip sends everything in its TX FIFO and
 * then idles in standby-II, so no timed CE pulse is needed).  tp_nrf_irq,
 * on TX_DS with the TX FIFO empty, turns it back into a listener.  While it
 * transmits the radio hears nothing (the chip is half-duplex).
 *
 * Timing left to the chip: after tp_nrf_init the chip needs its power-up
 * time (about 1.5 ms) and 130 us of RX settling before it hears anything;
 * each switch between listening and sending costs another 130 us.
 *
 * Contexts.  tp_nrf_irq may run in the interrupt of the IRQ pin (falling
 * edge, the pin is active low) or be polled.  tp_nrf_send and tp_nrf_irq
 * must not interrupt each other's SPI traffic: when tp_nrf_irq runs in an
 * interrupt, give the bus a `lock` that masks that interrupt (tp_nrf_send
 * takes it around its work); when both run in one context, leave it NULL.
 * Polling tp_nrf_irq once per round as well as from the interrupt is
 * harmless and covers a missed edge.
 *
 * The two chips.  FEATURE (and DYNPD) answer on an nRF24L01+ at once; on
 * a plain nRF24L01 they read 0 and ignore writes until the ACTIVATE
 * command (0x50, 0x73), and a second ACTIVATE turns them off again.  A
 * previous firmware may have left them on (no power cycle in between), so
 * init writes FEATURE first and sends ACTIVATE only when the write did not
 * stick.  FEATURE.EN_DYN_ACK is set because the r-one's boot loader sends
 * with W_TX_PAYLOAD_NOACK, which the chip honours only with it set, and
 * tripatrol may hand the robot to that loader without a power cycle.
 */
#ifndef TRIPATROL_NRF24L01_H
#define TRIPATROL_NRF24L01_H

#include <stddef.h>
#include <stdint.h>

#include "tripatrol/rxq.h"

#ifdef __cplusplus
extern "C" {
#endif

/* ---- the link format (protocol/radio-link.md) ---------------------------- */
#define TP_NRF_PAYLOAD 32u    /* static payload width on the air */
#define TP_NRF_MSG_MAX 30u    /* message bytes in one packet */
#define TP_NRF_LINK_HDR 0x51u /* byte 1: high nibble 0x5 = tripatrol, low = version 1 */
#define TP_NRF_ADDR_LEN 5u    /* address width used (SETUP_AW = 3) */

/* ---- the chip (Nordic nRF24L01 product specification) -------------------- */
#define TP_NRF_CMD_R_REGISTER 0x00u /* | register (5 bits) */
#define TP_NRF_CMD_W_REGISTER 0x20u /* | register (5 bits) */
#define TP_NRF_CMD_R_RX_PAYLOAD 0x61u
#define TP_NRF_CMD_W_TX_PAYLOAD 0xA0u
#define TP_NRF_CMD_W_TX_PAYLOAD_NOACK 0xB0u /* only with FEATURE.EN_DYN_ACK */
#define TP_NRF_CMD_ACTIVATE 0x50u           /* plain nRF24L01: + TP_NRF_ACTIVATE_KEY */
#define TP_NRF_ACTIVATE_KEY 0x73u
#define TP_NRF_CMD_FLUSH_TX 0xE1u
#define TP_NRF_CMD_FLUSH_RX 0xE2u
#define TP_NRF_CMD_REUSE_TX_PL 0xE3u
#define TP_NRF_CMD_NOP 0xFFu

#define TP_NRF_REG_CONFIG 0x00u
#define TP_NRF_REG_EN_AA 0x01u
#define TP_NRF_REG_EN_RXADDR 0x02u
#define TP_NRF_REG_SETUP_AW 0x03u
#define TP_NRF_REG_SETUP_RETR 0x04u
#define TP_NRF_REG_RF_CH 0x05u
#define TP_NRF_REG_RF_SETUP 0x06u
#define TP_NRF_REG_STATUS 0x07u
#define TP_NRF_REG_OBSERVE_TX 0x08u
#define TP_NRF_REG_CD 0x09u
#define TP_NRF_REG_RX_ADDR_P0 0x0Au
#define TP_NRF_REG_RX_ADDR_P1 0x0Bu
#define TP_NRF_REG_TX_ADDR 0x10u
#define TP_NRF_REG_RX_PW_P0 0x11u
#define TP_NRF_REG_FIFO_STATUS 0x17u
#define TP_NRF_REG_DYNPD 0x1Cu
#define TP_NRF_REG_FEATURE 0x1Du

/* CONFIG */
#define TP_NRF_PRIM_RX 0x01u
#define TP_NRF_PWR_UP 0x02u
#define TP_NRF_CRCO 0x04u /* 1: 2-byte CRC */
#define TP_NRF_EN_CRC 0x08u
#define TP_NRF_MASK_MAX_RT 0x10u
#define TP_NRF_MASK_TX_DS 0x20u
#define TP_NRF_MASK_RX_DR 0x40u
/* STATUS */
#define TP_NRF_RX_DR 0x40u
#define TP_NRF_TX_DS 0x20u
#define TP_NRF_MAX_RT 0x10u
#define TP_NRF_RX_P_NO(status) (((status) >> 1) & 7u) /* 7: RX FIFO empty */
#define TP_NRF_STATUS_TX_FULL 0x01u
/* FIFO_STATUS */
#define TP_NRF_FIFO_TX_REUSE 0x40u
#define TP_NRF_FIFO_TX_FULL 0x20u
#define TP_NRF_FIFO_TX_EMPTY 0x10u
#define TP_NRF_FIFO_RX_FULL 0x02u
#define TP_NRF_FIFO_RX_EMPTY 0x01u
/* FEATURE */
#define TP_NRF_EN_DYN_ACK 0x01u
/* RF_SETUP: bits 2:1 RF_PWR (3: 0 dBm); bit 3 RF_DR (nRF24L01) or
 * RF_DR_HIGH (+), 1: 2 Mbps; bit 5 RF_DR_LOW (+ only, 1: 250 kbps);
 * bit 0 LNA_HCURR (nRF24L01) or unused (+).  What sets the link: bits 5,
 * 3, 2:1. */
#define TP_NRF_RF_SETUP_LINK_BITS 0x2Eu
#define TP_NRF_RF_CH_MAX 125u

/* The r-one's settings: its firmware (the OS and the boot loader) never
 * writes the channel, the data rate, the address width or the addresses,
 * so they are the chip's reset values, written here explicitly (another
 * firmware may have changed them, and a power cycle is not guaranteed):
 * RF_CH 2 (2402 MHz), RF_SETUP 0x0F (the plain chip's reset value: 2 Mbps,
 * 0 dBm, LNA gain; the + part resets to 0x0E, the same link, its bit 0
 * unused), 5-byte address 0xE7E7E7E7E7 on pipe 0 and as TX address. */
#define TP_NRF_RONE_CHANNEL 2u
#define TP_NRF_RONE_RF_SETUP 0x0Fu
#define TP_NRF_RONE_ADDR_BYTE 0xE7u

/* ---- the bus a board supplies --------------------------------------------- */
typedef struct tp_nrf_bus {
    void *ctx;
    /* One SPI transaction, CSN low throughout: n bytes out of tx, the n
     * bytes clocked in stored in rx (rx[0] is the chip's STATUS). */
    void (*xfer)(void *ctx, const uint8_t *tx, uint8_t *rx, size_t n);
    /* Drive the CE pin (high != 0). */
    void (*ce)(void *ctx, int high);
    /* Optional (may be NULL): lock(ctx, 1) keeps tp_nrf_irq from running
     * until lock(ctx, 0), e.g. by masking the IRQ pin's interrupt. */
    void (*lock)(void *ctx, int on);
} tp_nrf_bus;

typedef struct tp_nrf_cfg {
    uint8_t channel;               /* RF_CH, 0..125 (2400 + channel MHz) */
    uint8_t addr[TP_NRF_ADDR_LEN]; /* broadcast address, first byte = LSByte */
    uint8_t rf_setup;              /* RF_SETUP as written, e.g. TP_NRF_RONE_RF_SETUP */
} tp_nrf_cfg;

/* A packet that is not tripatrol's (header byte not TP_NRF_LINK_HDR, or
 * a length byte outside 1..TP_NRF_MSG_MAX): its raw 32 bytes, in the
 * context of tp_nrf_irq, before it is counted and dropped. */
typedef void (*tp_nrf_foreign_fn)(void *ctx, const uint8_t pkt[TP_NRF_PAYLOAD]);

/* Where a tripatrol message heard goes instead of the rx queue (its 1..
 * TP_NRF_MSG_MAX bytes), in the context of tp_nrf_irq: 1 when it was
 * kept, 0 when dropped (counted in drop_queue). */
typedef int (*tp_nrf_message_fn)(void *ctx, const uint8_t *msg, uint8_t len);

typedef struct tp_nrf {
    tp_nrf_bus bus;            /* a copy of the caller's */
    tp_rxq *rx;                /* where packets heard go (TP_CHAN_RADIO, bearing 0) */
    tp_nrf_message_fn message; /* optional (tp_nrf_on_message): instead of rx */
    void *message_ctx;
    volatile uint8_t txing;    /* 1: set up as transmitter (PRIM_RX = 0, CE high) */
    uint8_t ready;             /* tp_nrf_init succeeded */
    uint8_t dyn_ack;           /* FEATURE.EN_DYN_ACK read back set (W_TX_PAYLOAD_NOACK honoured) */
    uint8_t activated;         /* init needed the ACTIVATE command (a plain nRF24L01) */
    tp_nrf_foreign_fn foreign; /* optional (tp_nrf_on_foreign) */
    void *foreign_ctx;
    /* sending (tp_nrf_send) */
    volatile uint32_t sent;       /* packets taken into the TX FIFO */
    volatile uint32_t tx_full;    /* refused: TX FIFO full */
    volatile uint32_t tx_bad_len; /* refused: len 0 or > TP_NRF_MSG_MAX */
    volatile uint32_t tx_done;    /* TX_DS interrupts handled */
    volatile uint32_t max_rt;     /* MAX_RT seen (never with EN_AA = 0; cleared) */
    /* receiving (tp_nrf_irq) */
    volatile uint32_t received;     /* packets queued into rx (or kept by the message hook) */
    volatile uint32_t drop_len;     /* dropped: header right, length byte 0 or > TP_NRF_MSG_MAX */
    volatile uint32_t drop_header;  /* dropped: header byte not TP_NRF_LINK_HDR */
    volatile uint32_t drop_queue;   /* dropped: rx queue full */
    volatile uint32_t rx_fifo_full; /* the chip's RX FIFO was found full
                                     * (packets may have been lost there) */
} tp_nrf;

/* Error codes of tp_nrf_init. */
#define TP_NRF_EINVAL (-1) /* NULL argument, bus without xfer/ce, channel > 125 */
#define TP_NRF_ENODEV (-2) /* the chip did not read back what was written */

/* The r-one's settings (TP_NRF_RONE_*). */
void tp_nrf_cfg_rone(tp_nrf_cfg *cfg);

/* Configure the chip for the broadcast link (5-byte address cfg->addr on
 * pipe 0 and as TX address, 2-byte CRC, EN_AA = 0, SETUP_RETR = 0, static
 * 32-byte payload on pipe 0 only, DYNPD = 0, FEATURE = EN_DYN_ACK with
 * ACTIVATE when the chip needs it, MAX_RT masked), flush both FIFOs, clear
 * the interrupt flags, check the configuration by reading it back, then
 * power up and listen.  Returns 0, or TP_NRF_EINVAL / TP_NRF_ENODEV (then
 * the chip is left powered down, CE low, and tp_nrf_send refuses).  A
 * FEATURE that would not take EN_DYN_ACK is not an error (dyn_ack = 0):
 * tripatrol's own link does not need it. */
int tp_nrf_init(tp_nrf *r, const tp_nrf_bus *bus, const tp_nrf_cfg *cfg, tp_rxq *rx);

/* Hand every foreign packet to fn(ctx, pkt) from now on (fn NULL: none).
 * Call it after tp_nrf_init (which clears it) and before tp_nrf_irq can
 * run in an interrupt (or with that interrupt masked). */
void tp_nrf_on_foreign(tp_nrf *r, tp_nrf_foreign_fn fn, void *ctx);

/* Hand every tripatrol message to fn(ctx, msg, len) from now on instead of
 * queueing it into rx (fn NULL: into rx again), so that a caller sorting
 * messages to queues of its own needs no queue in between.  Call it as
 * tp_nrf_on_foreign. */
void tp_nrf_on_message(tp_nrf *r, tp_nrf_message_fn fn, void *ctx);

/* The port's radio send (tripatrol/port.h), ctx = the tp_nrf: put one
 * message of 1..TP_NRF_MSG_MAX bytes in the TX FIFO and have it sent.
 * Returns 1 when taken, 0 when the TX FIFO is full, len is out of range or
 * the driver is not initialised (each counted).  Never waits. */
int tp_nrf_send(void *ctx, const uint8_t *data, uint8_t len);

/* Serve the chip: read STATUS, move every packet of the RX FIFO into the rx
 * queue (or count why not), handle TX_DS (back to listening once the TX
 * FIFO is empty), and clear the interrupt bits handled. */
void tp_nrf_irq(tp_nrf *r);

#ifdef __cplusplus
}
#endif

#endif /* TRIPATROL_NRF24L01_H */
