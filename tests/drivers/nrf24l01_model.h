/*
 * nrf24l01_model.h - a register-level model of the Nordic nRF24L01 and
 * nRF24L01+, to test the driver against (host only).
 *
 * Written from the two product specifications: the register map with reset
 * values and writable bits, the SPI command set (STATUS clocked out first),
 * 3-deep TX and RX FIFOs, STATUS with write-1-to-clear interrupt bits and
 * RX_P_NO / TX_FULL, FIFO_STATUS, the IRQ pin (active low, per CONFIG's
 * masks), and the mode state machine driven by PWR_UP, PRIM_RX and CE:
 *
 *   power down --PWR_UP=1--> start-up (1.5 ms) --> standby-I
 *   standby-I  --CE=1, PRIM_RX=1--> RX settling (130 us) --> RX
 *   standby-I  --CE=1, PRIM_RX=0, TX FIFO not empty--> TX settling (130 us) --> TX
 *   standby-I  --CE=1, PRIM_RX=0, TX FIFO empty--> standby-II
 *   standby-II --TX FIFO not empty--> TX settling --> TX
 *   TX, packet sent: TX_DS; CE=1 and more in the FIFO: TX settling again;
 *                    CE=1 and FIFO empty: standby-II; CE=0: standby-I
 *   CE=0 in RX (or settling) --> standby-I;  PWR_UP=0 anywhere --> power down
 *
 * The two chips (nrfm_init_variant; nrfm_init makes a +):
 *   - RF_SETUP: the plain chip resets to 0x0F (bit 3 RF_DR 2 Mbps, bits
 *     2:1 0 dBm, bit 0 LNA_HCURR; bits 7:5 reserved), the + to 0x0E (bit 5
 *     RF_DR_LOW, bit 3 RF_DR_HIGH, bit 7 CONT_WAVE; bit 0 obsolete, kept as
 *     written); the data rate is bit 3 on the plain chip, bits 5 and 3 on
 *     the + (250 kbps, 1 or 2 Mbps), and chips hear each other at equal
 *     rates;
 *   - FEATURE and DYNPD: on the + always there; on the plain chip they
 *     read 0 and ignore writes (counted in feature_writes_ignored) until
 *     ACTIVATE (0x50 followed by 0x73), which a second ACTIVATE undoes
 *     (R_RX_PL_WID and W_TX_PAYLOAD_NOACK go with them); ACTIVATE outside
 *     power down and standby, or with another length, is misuse, and with
 *     another data byte it does nothing.  The + ignores ACTIVATE (its
 *     specification has no such command);
 *   - W_TX_PAYLOAD_NOACK (0xB0): a payload like W_TX_PAYLOAD when FEATURE
 *     has EN_DYN_ACK (bit 0), else ignored (counted in noack_ignored).
 * Register values survive everything but nrfm_init (the power-on reset):
 * a warm restart of the MCU finds them as the last firmware left them.
 *
 * Byte by byte: nrfm_miso(m, cmd, i) is the byte the chip clocks out as
 * byte i of a transaction that began with cmd, from the state at its
 * start (what nrfm_xfer returns too), for a bus model that moves one byte
 * at a time and hands the whole transaction to nrfm_xfer at CSN's rise.
 *
 * Shared "air": a packet sent by one model reaches every other model on the
 * same air that is in RX mode from the start to the end of the packet, on
 * the same RF channel and data rate, with the same address width, a pipe
 * whose address matches the sender's TX_ADDR, the same CRC setting, and
 * that pipe's RX_PW equal to the payload length.  A receiver whose RX FIFO
 * is full loses the packet (counted), and two packets overlapping on one
 * channel are both lost at a receiver hearing both.
 *
 * Not modelled: auto-acknowledge and retransmission (a transmission with
 * EN_AA set on pipe 0 and SETUP_RETR's ARC > 0 is flagged as unsupported),
 * dynamic payloads (flagged when enabled), carrier detect, the PLL lock
 * bit, the 4 ms TX limit of the first chip revision.
 *
 * Misuse: what the specification forbids or leaves undefined is counted in
 * `misuse`, with the first and the latest messages kept, so a test asserts
 * the driver never does it: W_REGISTER (other than clearing STATUS bits)
 * outside power down, start-up and standby; reading a payload from an empty
 * RX FIFO or of the wrong width; writing a payload into a full TX FIFO or
 * of 0 or more than 32 bytes; FLUSH_TX or REUSE_TX_PL while a packet is on
 * the air; reserved registers, read-only registers written, reserved bits
 * set, illegal values (SETUP_AW 0, RX_PW > 32), address writes of a length
 * other than the address width, unknown commands, empty transactions, and a
 * CE pulse shorter than 10 us that should start a transmission.  After a
 * flag the model goes on plausibly: a register write outside standby still
 * takes effect, a payload into a full TX FIFO is discarded, a read from an
 * empty RX FIFO returns zeros, a short CE pulse sends nothing.
 */
#ifndef TRIPATROL_NRF24L01_MODEL_H
#define TRIPATROL_NRF24L01_MODEL_H

#include <stddef.h>
#include <stdint.h>

#define NRFM_FIFO 3
#define NRFM_PAYLOAD_MAX 32
#define NRFM_AIR_MAX 8

#define NRFM_T_STARTUP_US 1500u /* power down -> standby-I */
#define NRFM_T_SETTLE_US 130u   /* standby -> RX or TX */
#define NRFM_T_CE_PULSE_US 10u  /* shortest CE pulse that starts a TX */

typedef enum nrfm_variant {
    NRFM_PLUS = 0, /* nRF24L01+ */
    NRFM_PLAIN = 1 /* nRF24L01 */
} nrfm_variant;

typedef enum nrfm_state {
    NRFM_POWER_DOWN,
    NRFM_STARTUP,
    NRFM_STANDBY_I,
    NRFM_STANDBY_II,
    NRFM_RX_SETTLING,
    NRFM_RX,
    NRFM_TX_SETTLING,
    NRFM_TX
} nrfm_state;

struct nrfm_air;

typedef struct nrfm_packet {
    uint8_t len;
    uint8_t pipe; /* RX FIFO: the pipe it came in on */
    uint8_t data[NRFM_PAYLOAD_MAX];
} nrfm_packet;

typedef struct nrfm {
    struct nrfm_air *air;
    nrfm_variant variant;
    uint8_t features_on;     /* plain chip: ACTIVATE'd (the + always) */
    uint8_t reg[32];         /* one-byte registers (STATUS's RX_P_NO and
                              * TX_FULL, FIFO_STATUS computed on read) */
    uint8_t addr_p0[5], addr_p1[5], tx_addr[5]; /* LSByte first */
    nrfm_packet txf[NRFM_FIFO];
    nrfm_packet rxf[NRFM_FIFO];
    uint8_t n_tx, n_rx;
    uint8_t tx_reuse;
    uint8_t ce;
    nrfm_state state;
    uint32_t timer_us;       /* time left in start-up / settling / on air */
    uint32_t ce_rise_us;     /* air time when CE went high */
    uint32_t rx_epoch;       /* incremented each time RX mode is entered */
    /* receiving: transmissions heard right now on our channel */
    uint8_t hearing;
    uint8_t garbled;
    /* sending: the packet on the air and who could hear it when it began */
    struct {
        uint32_t epoch[NRFM_AIR_MAX];
        uint8_t in_rx[NRFM_AIR_MAX];
        uint8_t heard[NRFM_AIR_MAX];
        nrfm_packet pkt;
    } flight;
    /* statistics */
    uint32_t tx_packets;     /* packets put on the air */
    uint32_t rx_packets;     /* packets stored into the RX FIFO */
    uint32_t rx_lost_full;   /* matching packets lost: RX FIFO full */
    uint32_t rx_lost_collision;
    uint32_t spi_xfers;      /* SPI transactions */
    uint32_t wreg_count[32]; /* W_REGISTER per register */
    uint32_t rreg_count[32]; /* R_REGISTER per register */
    uint32_t cmd_payload_reads, cmd_payload_writes, cmd_flush_tx, cmd_flush_rx;
    uint32_t cmd_activate;   /* ACTIVATE commands (either chip) */
    uint32_t cmd_noack_writes; /* W_TX_PAYLOAD_NOACK taken into the TX FIFO */
    uint32_t noack_ignored;  /* W_TX_PAYLOAD_NOACK without EN_DYN_ACK */
    uint32_t feature_writes_ignored; /* FEATURE/DYNPD written while off */
    /* misuse (see above) */
    uint32_t misuse, unsupported;
    char first_misuse[128];
    char last_misuse[128];
    const char *name;
} nrfm;

typedef struct nrfm_air {
    nrfm *node[NRFM_AIR_MAX];
    int n;
    uint32_t now_us;
} nrfm_air;

/* A model in its power-on reset state; on `air` (may be NULL). */
void nrfm_init(nrfm *m, nrfm_air *air, const char *name);
void nrfm_init_variant(nrfm *m, nrfm_air *air, const char *name, nrfm_variant v);
void nrfm_air_init(nrfm_air *air);

/* The pins: one SPI transaction (CSN low throughout) and CE. */
void nrfm_xfer(nrfm *m, const uint8_t *tx, uint8_t *rx, size_t n);
/* Byte i >= 1 clocked out in a transaction begun with cmd (byte 0 is
 * nrfm_status). */
uint8_t nrfm_miso(const nrfm *m, uint8_t cmd, size_t i);
/* A register as the chip shows it on R_REGISTER (one-byte registers). */
uint8_t nrfm_reg(const nrfm *m, uint8_t reg);
void nrfm_ce(nrfm *m, int high);
/* The IRQ pin: 1 while it is pulled low. */
int nrfm_irq_asserted(const nrfm *m);

/* Let time pass on the air: every model advances `us` microseconds (in
 * steps of one). */
void nrfm_air_run(nrfm_air *air, uint32_t us);

/* Helpers for tests. */
/* A packet arrives now on `pipe` as if from the air (lost when the RX FIFO
 * is full); returns 1 when stored. */
int nrfm_inject_rx(nrfm *m, const uint8_t *data, uint8_t len, uint8_t pipe);
uint8_t nrfm_status(const nrfm *m);
uint8_t nrfm_fifo_status(const nrfm *m);
const char *nrfm_state_name(nrfm_state s);
/* The reset value of a one-byte register on this chip. */
uint8_t nrfm_reset_value(nrfm_variant v, uint8_t reg);

#endif /* TRIPATROL_NRF24L01_MODEL_H */
