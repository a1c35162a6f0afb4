/*
 * ronebl.h - a stand-in for the r-one's own boot loader, ronebl.
 *
 * ronebl is not tripatrol's: it is the loader the r-one ships with, at
 * 0x3A000 (protocol/boot.json "ronebl", protocol/boot.md).  tripatrol's
 * host tools must work with it as it is, quirks included, so this is a
 * copy of its behaviour written from those facts, to test them against:
 * a simulated r-one behind a port (rone_host.c), a Cortex-M3 build under
 * QEMU (qemu/), and a swarm programmed over the radio (rb_world.c).
 *
 * Like firmware/boot, it is fed bytes (UART0), packets (the radio, 32
 * bytes) and time (milliseconds), and answers with bytes and packets in a
 * caller-owned rb_out; all state is in caller-owned structs; flash is
 * reached through tp_flash_ops (tripatrol/bootflash.h: erase a 1 KB page,
 * program a word, read).  Nothing blocks: where ronebl busy-waits (its
 * NAK every 0.5 s, the 50 ms gaps between broadcasts, the host's wait for
 * a reply), the stand-in says when it wants to be polled (rb_wake_in).
 *
 * What it keeps of ronebl on purpose (each shown by tests/ronebl):
 *   - XMODEM: NAK every start_nak_ms while no byte comes, at any point
 *     between blocks; the 8-bit checksum only; SOH and STX; n checked
 *     against 255 - n but never against the sequence, so a block sent
 *     again is written again at the next address; each good block erases
 *     the 1 KB page under its address first (128-byte blocks erase each
 *     other); no time-out inside a block; no bound on the address; 30 bad
 *     blocks, CAN or an unknown header end it in failure; EOT: ACK, a
 *     300 ms pause, NORMAL written, power cycle.
 *   - the HOST mode's dialogue and every line it prints, each LF sent as
 *     LF CR; the host's broadcasts, repeats and gaps; its queries, up to 7
 *     per robot with a bounded wait, a reply resetting the count; a robot
 *     asking for the same segment more than 10 times in a row is given up
 *     ("timed out"); the last segment asked for is remembered across
 *     robots, as ronebl does; REBOOT x 50.
 *   - the remote: the CRC table complete by bytes counted (repeats
 *     included) or by 59 non-zero words, then checked; the segments that
 *     differ erased once; packets programmed without erasing again; the
 *     check at sub-segment 146; a query answered with the table request
 *     (255), the lowest segment still needed, or nothing once finished;
 *     REBOOT ignored until finished; LIMBO waits for REBOOT.
 *
 * Where it differs from ronebl, because ronebl would read or write out of
 * bounds or hang: a SEGMENTS packet for a segment >= 58 or a sub-segment
 * > 146 is dropped and counted (ronebl indexes its tables with them); a
 * host reply asking for a segment >= 58 other than 255 is ignored and
 * counted (ronebl would read past its flash); the dialogue's numbers are
 * kept in 32 bits (ronebl's int overflows); a whole 32-bit subnet word is
 * printed in full (ronebl's 8-digit buffer overflows).  Not modelled at
 * all: the time ronebl spends on flash and CRCs (it hears nothing then),
 * the radio's 3-packet FIFO, the LED.
 */
#ifndef RONEBL_H
#define RONEBL_H

#include <stdint.h>

#include "tripatrol/bootflash.h"
#include "tripatrol/bootproto.h"

/* ---- sizes, from bootproto.h ----------------------------------------------- */
#define RB_PACKET 32u                                   /* radio payload */
#define RB_HEAD 4u                                      /* type|subnet, 3 header bytes */
#define RB_DATA TP_RONEBL_RADIO_PACKET_DATA             /* 28 */
#define RB_SEGMENTS TP_RONEBL_RADIO_SEGMENTS            /* 58 */
#define RB_SEG_SIZE TP_RONEBL_RADIO_SEGMENT_SIZE        /* 4096 */
#define RB_PROGRAM_SIZE (RB_SEGMENTS * RB_SEG_SIZE)     /* 0x3A000: the program area */
#define RB_SUBS (RB_SEG_SIZE / RB_DATA + 1u)            /* 147 packets a segment */
#define RB_LAST_SUB (RB_SUBS - 1u)                      /* 146, which carries */
#define RB_LAST_BYTES (RB_SEG_SIZE % RB_DATA)           /* 8 bytes */
#define RB_TABLE_WORDS (RB_SEGMENTS + 1u)               /* 58 CRCs + 1 over them */
#define RB_TABLE_BYTES (4u * RB_TABLE_WORDS)            /* 236 */
#define RB_CHUNKS TP_RONEBL_RADIO_CRC_TABLE_CHUNKS      /* 9 */
#define RB_PAGE TP_RONEBL_XM_PAGE                       /* 1 KB erase page */
#define RB_XM_BLOCK_MAX TP_XM_BLOCK_LARGE               /* 1024 */

/* The most one call writes into an rb_out (a smaller one cuts, counted). */
#define RB_OUT_TEXT_MIN 512u
#define RB_OUT_PKTS_MIN RB_SUBS

/* ---- what a call answers with ------------------------------------------------ */
typedef struct rb_out {
    uint8_t *text;          /* console bytes for UART0 */
    uint32_t text_cap, text_len, text_dropped;
    uint8_t *pkts;          /* pkt_cap packets of RB_PACKET bytes to broadcast */
    uint32_t pkt_cap, pkt_len, pkt_dropped;
} rb_out;

/* ---- the CRC-32 of its radio programming (boot.json "crc32") ------------------
 * Polynomial 0x04C11DB7, most significant bit first (not reflected), init
 * 0, no final xor: not zlib's.  rb_crc32(0, p, n) for a whole buffer; feed
 * the result back in to go on. */
uint32_t rb_crc32(uint32_t crc, const uint8_t *p, uint32_t n);
/* the CRC of segment seg (< RB_SEGMENTS) of the flash */
uint32_t rb_segment_crc(const tp_flash_ops *f, uint32_t seg);
/* the table of the flash's program area: a CRC per segment, then the CRC
 * of those 58 words' little-endian bytes */
void rb_crc_table(const tp_flash_ops *f, uint32_t table[RB_TABLE_WORDS]);
/* word i of a table's little-endian bytes */
uint32_t rb_table_word(const uint8_t *bytes, uint32_t i);

/* ---- the XMODEM receiver ------------------------------------------------------ */
enum rb_xm_phase {
    RB_XM_WAIT = 0,     /* for a header byte: NAK every start_nak_ms */
    RB_XM_BODY,         /* n, 255 - n, data, sum: no time-out */
    RB_XM_EOT_PAUSE,    /* EOT ACKed: post_eot_ms, then done */
    RB_XM_FAIL_PAUSE,   /* ended in failure: post_eot_ms, then failed */
    RB_XM_DONE,
    RB_XM_FAILED
};

typedef struct rb_xmodem {
    uint8_t phase;          /* rb_xm_phase */
    uint16_t size;          /* data bytes of the block being read */
    uint16_t got;           /* bytes of it so far (n, 255 - n, data, sum) */
    uint32_t addr;          /* where the next good block goes (from 0) */
    uint32_t since_ms;      /* the last ACK, NAK or header, or the pause's start */
    uint32_t errors;        /* bad blocks, and the header that aborted */
    uint32_t blocks;        /* good blocks written */
    uint32_t naks;          /* NAKs sent, for silence or a bad block */
    uint32_t flash_failed;  /* erases and programs that failed (ronebl does not look) */
    uint8_t buf[RB_XM_BLOCK_MAX + 3u];
} rb_xmodem;

void rb_xmodem_init(rb_xmodem *x, uint32_t now_ms);
void rb_xmodem_byte(rb_xmodem *x, const tp_flash_ops *f, uint8_t b, uint32_t now_ms, rb_out *o);
void rb_xmodem_poll(rb_xmodem *x, uint32_t now_ms, rb_out *o);

/* ---- the HOST mode's dialogue ----------------------------------------------- */
enum rb_dialog_field { RB_DLG_SUBNET = 0, RB_DLG_START, RB_DLG_END, RB_DLG_DONE };

typedef struct rb_dialog {
    uint8_t field;          /* rb_dialog_field */
    uint8_t has;            /* a digit was typed for this field */
    uint32_t value;         /* the digits so far */
    uint32_t subnet_word;   /* the state page's subnet word: the default */
    uint32_t subnet;        /* chosen (ronebl keeps the whole word) */
    uint8_t id_min, id_max; /* chosen, as bytes */
} rb_dialog;

void rb_dialog_init(rb_dialog *d, uint32_t subnet_word, rb_out *o);
/* a byte typed; returns 1 when the dialogue is over */
int rb_dialog_byte(rb_dialog *d, uint8_t b, rb_out *o);

/* ---- the radio host ------------------------------------------------------------ */
enum rb_host_phase {
    RB_H_PROGRAM_TIME = 0, RB_H_CRC_TABLE, RB_H_QUERY, RB_H_REBOOT, RB_H_LAST_GAP, RB_H_DONE
};

/* what went on the air, by type (the host's and the remotes' packets) */
typedef struct rb_airtime {
    uint32_t program_time, crc_table, query, segments, reboot, replies;
} rb_airtime;

typedef struct rb_host {
    uint8_t phase;          /* rb_host_phase */
    uint8_t id, subnet;     /* own id; the subnet bits of byte 0 */
    uint8_t id_min, id_max;
    uint8_t attempts;       /* queries of this robot since its last reply */
    uint8_t same;           /* replies in a row asking for prev_segment */
    uint8_t prev_segment;   /* kept across robots, as ronebl does */
    uint8_t closed;         /* this robot is given up: no more replies taken */
    uint8_t started;        /* this robot's "Querying" line is out */
    uint32_t robot;         /* being queried (32 bits: id_max + 1 ends) */
    uint32_t count;         /* broadcasts of this phase so far */
    uint32_t wake_ms;       /* the next thing to do, at */
    uint32_t window_ms;     /* how long a query waits for its reply */
    uint32_t timed_out;     /* robots given up for asking too often */
    uint32_t bad_replies;   /* replies asking for a segment that does not exist */
    rb_airtime sent;
    uint32_t table[RB_TABLE_WORDS];
} rb_host;

/* for rb_loader.c: start once the dialogue is over (computes the table
 * of its own flash); the time has come to act (1: done); a packet heard */
void rb_host_start(rb_host *h, const tp_flash_ops *f, uint8_t id, uint32_t subnet, uint8_t id_min,
                   uint8_t id_max, uint32_t now_ms, rb_out *o);
int rb_host_poll(rb_host *h, uint32_t now_ms, rb_out *o);
void rb_host_packet(rb_host *h, const tp_flash_ops *f, const uint8_t *pkt, rb_out *o);

/* ---- the radio remote ------------------------------------------------------------ */
typedef struct rb_remote {
    uint8_t table_done;     /* the CRC table came whole and checked */
    uint8_t finished;       /* every segment matches: waits for REBOOT */
    uint8_t last_segment;   /* the segment last written to */
    uint32_t table_bytes;   /* CRC-table bytes taken, repeats counted */
    uint32_t written;       /* sub-segments programmed */
    uint32_t received, corrupted; /* segments that checked, and that did not, at 146 */
    uint32_t dropped;       /* packets naming a segment or sub-segment out of range */
    uint32_t replies;
    uint8_t needed[RB_SEGMENTS];
    uint32_t local[RB_TABLE_WORDS];
    uint8_t recv[RB_TABLE_BYTES];
} rb_remote;

/* for rb_loader.c: start (computes the table of its own flash); a packet
 * heard (1: it has just finished) */
void rb_remote_start(rb_remote *r, const tp_flash_ops *f, rb_out *o);
int rb_remote_packet(rb_remote *r, const tp_flash_ops *f, const uint8_t *pkt, uint8_t id, rb_out *o);

/* ---- the loader: the state word, the banners, the modes ---------------------------- */
enum rb_mode {
    RB_M_XMODEM = 0,
    RB_M_DIALOG,            /* HOST: the serial dialogue */
    RB_M_HOST,              /* HOST: on the radio */
    RB_M_REMOTE,            /* RECEIVE */
    RB_M_FINISHED,          /* RECEIVE, all segments in: waits for REBOOT */
    RB_M_LIMBO,             /* waits for REBOOT */
    RB_M_INVALID,           /* an unknown state word: blinks for ever */
    RB_M_FAILED,            /* XMODEM failed: blinks for ever (the state stays XMODEM) */
    RB_M_RESET              /* NORMAL written: the bottom board power-cycles the robot */
};

typedef struct rb_loader {
    const tp_flash_ops *flash;
    uint8_t id;             /* own robot id */
    uint8_t mode;           /* rb_mode */
    uint32_t state;         /* the state word it started with */
    uint32_t subnet;        /* ronebl's subnet (0, or the dialogue's): written with NORMAL */
    uint32_t flash_failed;  /* state page writes that failed */
    rb_xmodem xm;
    rb_dialog dlg;
    rb_host host;
    rb_remote remote;
} rb_loader;

/* Start as ronebl does when an application jumps to it: read the state
 * and subnet words, print the state's banner, enter its mode.  id: the
 * robot's id (ronebl reads it from the user register; TP_RONEBL_RADIO_ID_DEFAULT
 * when that holds none).  The host's reply wait is TP_RONEBL_RADIO_QUERY_WAIT_MS
 * (set l->host.window_ms after the dialogue to change it). */
void rb_start(rb_loader *l, const tp_flash_ops *flash, uint8_t id, uint32_t now_ms, rb_out *o);
/* a byte on UART0 */
void rb_byte(rb_loader *l, uint8_t b, uint32_t now_ms, rb_out *o);
/* a radio packet heard (RB_PACKET bytes) */
void rb_packet(rb_loader *l, const uint8_t *pkt, uint32_t now_ms, rb_out *o);
/* time passing */
void rb_poll(rb_loader *l, uint32_t now_ms, rb_out *o);
/* milliseconds from now until it wants rb_poll again (0: now), or
 * UINT32_MAX when only a byte or a packet can move it */
uint32_t rb_wake_in(const rb_loader *l, uint32_t now_ms);

/* Write a state as ronebl and the applications do: erase the state page,
 * program the state word, then the subnet word.  0, or -1 if the flash
 * refused. */
int rb_write_state(const tp_flash_ops *f, uint32_t state, uint32_t subnet);
/* the state page's words, read */
uint32_t rb_read_word(const tp_flash_ops *f, uint32_t addr);

/* Packets as ronebl lays them out (boot.json "radio"): into pkt[RB_PACKET],
 * the data bytes zeroed where the layout leaves them unset. */
void rb_pack(uint8_t *pkt, uint8_t type, uint8_t subnet, uint8_t b1, uint8_t b2, uint8_t b3);

/* ---- printing and sending, for the stand-in's own files (rb_out.c) ---------------- */
/* one byte as it is (XMODEM's answers) */
void rb_put(rb_out *o, uint8_t b);
/* text as ronebl prints it: each LF followed by CR */
void rb_text(rb_out *o, const char *s);
/* a number in decimal */
void rb_dec(rb_out *o, uint32_t v);
/* room for one more packet (RB_PACKET bytes), or NULL (counted) */
uint8_t *rb_emit(rb_out *o);

#endif /* RONEBL_H */
