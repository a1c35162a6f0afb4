/*
 * rb_world.h - a swarm of r-ones programmed by ronebl's radio, simulated
 * (host only): one host robot running the ronebl stand-in in HOST mode,
 * and robots each with its own 256 KB flash, first in their application,
 * then, once they hear PROGRAM_TIME, in the stand-in's RECEIVE mode.
 *
 * The radio loses each packet independently for each receiver with
 * probability cfg.loss (both ways: the host's broadcasts and the robots'
 * replies).  Time is the host's: milliseconds, advanced by its waits and
 * by packet_air_us for every packet it sends (a robot answers at once).
 *
 * The robots' application is the tripatrol image, as far as ronebl is
 * concerned: its own code decides (tripatrol/ronebl.h,
 * tp_ronebl_program_time): a PROGRAM_TIME with subnet 0 or its own and its
 * id within the packet's range sends it to RECEIVE, any other to LIMBO.
 * A robot that misses every PROGRAM_TIME stays in its application and is
 * not programmed.
 *
 * Two ways to drive it: rb_world_run, whose host is a stand-in of its own
 * (its flash: the robots' old image with the new one written over it, as
 * an XMODEM leaves it; its dialogue typed from cfg.dialogue), or
 * rb_world_air, for a host that lives elsewhere (rone_host.c's, behind a
 * serial port).  The caller owns everything: rb_world and one buffer of
 * rb_world_mem_size() bytes for the robots and their flash.
 */
#ifndef RB_WORLD_H
#define RB_WORLD_H

#include <stddef.h>
#include <stdint.h>

#include "ronebl.h"

#define RB_FLASH_SIZE 0x40000u /* an LM3S8962's: the program area, ronebl, the state page */

typedef struct rb_world_cfg {
    int32_t robots;             /* robots besides the host */
    int32_t first_id;           /* robot k has id first_id + k (1..255 all) */
    int32_t host_id;
    int32_t app_subnet;         /* the robots' application's radio subnet */
    double loss;                /* per packet and receiver, in [0, 1) */
    uint64_t seed;
    const uint8_t *image;       /* what the host flashed (rb_world_run), from 0 */
    uint32_t image_len;
    const uint8_t *old_image;   /* what every robot's flash holds, from 0 */
    uint32_t old_len;
    uint32_t query_wait_ms;     /* 0: TP_RONEBL_RADIO_QUERY_WAIT_MS */
    uint32_t packet_air_us;     /* 0: TP_RONEBL_RADIO_PACKET_AIR_US */
    const char *dialogue;       /* typed into the host's dialogue; NULL: "\r\r\r" */
} rb_world_cfg;

enum rb_where {
    RB_W_APP = 0,       /* in its application: never heard PROGRAM_TIME */
    RB_W_LOADER,        /* in ronebl (rb_loader.mode says which mode) */
    RB_W_REBOOTED       /* ronebl power-cycled it: its application runs again */
};

typedef struct rb_robot {
    rb_loader l;
    tp_flash_ops ops;
    uint8_t *mem;           /* RB_FLASH_SIZE bytes */
    uint8_t id, where;      /* rb_where */
    uint8_t finished;       /* its remote finished (all 58 segments matched) */
    uint32_t joined_ms;     /* when it entered ronebl */
    uint32_t heard, lost;   /* host packets that reached it, that it missed */
} rb_robot;

typedef struct rb_world_info {
    int32_t id, where, mode;    /* rb_where, rb_mode */
    int32_t finished;           /* its remote finished */
    int32_t matches;            /* its program area equals the host's, byte for byte */
    int32_t needed;             /* segments its remote still lacks (58 if it never had the table) */
    int32_t table;              /* it had the CRC table */
    uint32_t joined_ms, heard, lost, replies;
} rb_world_info;

typedef struct rb_world_totals {
    rb_airtime sent;            /* packets by type; replies: sent by the robots */
    uint64_t delivered, lost;   /* packet receptions (host -> robot, robot -> host) */
    uint32_t replies_heard;     /* replies the host heard */
    uint32_t now_ms;
    uint32_t image_packets;     /* 147 per segment in which the host's program
                                   area and the old image differ */
    uint32_t segments_differ;
    int32_t done;               /* the host has finished (REBOOT sent, reset) */
    uint32_t text_dropped;      /* host console bytes that did not fit rb_world_run's text */
    uint32_t pkt_dropped;       /* host packets that did not fit (none expected) */
} rb_world_totals;

typedef struct rb_world {
    rb_world_cfg cfg;
    int32_t n;
    rb_robot *robot;
    uint8_t *host_mem;
    tp_flash_ops host_ops;
    rb_loader host;
    uint64_t rng;
    uint64_t now_us;
    uint32_t loss_q32;          /* loss as a fraction of 2^32 */
    rb_world_totals t;
    uint8_t pkts[RB_OUT_PKTS_MIN * 2u * RB_PACKET];
    uint8_t replies[4u * RB_PACKET];
} rb_world;

/* tp_flash_ops over RB_FLASH_SIZE bytes of RAM at mem, with flash's rules
 * (erase: a 1 KB page to 0xFF; program: a word ANDed in); outside, or
 * unaligned: refused */
void rb_memflash(tp_flash_ops *ops, uint8_t *mem);

size_t rb_world_sizeof(void);
size_t rb_world_mem_size(const rb_world_cfg *cfg);
/* 0, or -1 when cfg is out of range or mem too small (8-aligned) */
int rb_world_init(rb_world *w, const rb_world_cfg *cfg, void *mem, size_t len);
/* Run the world's own host until it is done or its clock reaches
 * until_ms; the host's console text of this call goes to text (cap
 * bytes, *len set; what does not fit is counted in the totals).  Returns
 * 1 when the host is done, 0 when not yet, -1 when cfg.dialogue does not
 * end the dialogue. */
int rb_world_run(rb_world *w, uint32_t until_ms, uint8_t *text, uint32_t cap, uint32_t *len);
/* An outside host's packets (n of RB_PACKET bytes) put on the air at
 * now_ms: each robot hears each or not; the replies the host hears come
 * back in replies (rb_out's packets). */
void rb_world_air(rb_world *w, const uint8_t *pkts, uint32_t n, uint32_t now_ms, rb_out *replies);
int rb_world_robot(const rb_world *w, int32_t i, rb_world_info *out);
void rb_world_totals_of(const rb_world *w, rb_world_totals *out);

#endif /* RB_WORLD_H */
