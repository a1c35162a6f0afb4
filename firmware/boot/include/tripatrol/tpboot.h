/*
 * tpboot.h - tripatrol's boot loader as a program: what it does at reset
 * and while it serves its serial port, over any platform.
 *
 * The same logic runs on the LM3S8962 (firmware/boards/tpboot/main.c with
 * the flash driver), under QEMU (that main.c with ramflash.c) and on the host (host/bootsim/main.c over a
 * simulated flash); the platform only moves bytes, tells the time and
 * carries out "run" and "reset".
 *
 *   tpboot_start (a reset): tp_boot_decide; INSTALL -> tp_boot_install,
 *       decide again; RUN -> a wait window of wait_ms during which the
 *       port is served and any byte from a host keeps the loader (no run);
 *       WAIT -> serve forever.
 *   tpboot_byte / tpboot_poll: the port (tp_bootserial: start NAKs while
 *       idle, XMODEM or the Stellaris protocol as the host speaks).  When
 *       it asks for RUN (an image staged by XMODEM, or a Stellaris RUN):
 *       decide again (install if needed) and run only if the run slot
 *       verifies; RESET: reset.
 *   tpboot_next: what the platform must do now (run the image at
 *       map->run_base, reset), after sending t->out.  Before a run t->out
 *       ends with one 0x00: the image's log frames are 0x00-delimited, and
 *       it ends the start NAKs a host's frame decoder may hold.  Apart from
 *       it the loader sends only protocol bytes.
 *
 * Bytes to send collect in t->out (the caller sends them after each call,
 * then sets t->out.len = 0).  No globals: the caller owns the tpboot.
 */
#ifndef TRIPATROL_TPBOOT_H
#define TRIPATROL_TPBOOT_H

#include <stdint.h>

#include "tripatrol/bootimage.h"
#include "tripatrol/bootserial.h"
#include "tripatrol/bootslot.h"

#ifndef TPBOOT_WAIT_MS
#define TPBOOT_WAIT_MS 500u
#endif
#define TPBOOT_OUT_CAP 32u

typedef enum tpboot_do {
    TPBOOT_DO_NOTHING = 0, /* keep serving */
    TPBOOT_DO_RUN,         /* run the run slot's image (tpboot.info) */
    TPBOOT_DO_RESET        /* reset the processor */
} tpboot_do;

/* What happened, for a platform that reports it (the host build prints
 * one line each; the boards say nothing on the wire). */
typedef enum tpboot_event {
    TPBOOT_EV_INSTALL = 0,    /* a staged image is being installed */
    TPBOOT_EV_INSTALL_FAILED, /* ... and that failed (flash or verify) */
    TPBOOT_EV_WAIT,           /* nothing runnable: serving */
    TPBOOT_EV_WINDOW,         /* a runnable image: the wait window opened */
    TPBOOT_EV_HEARD,          /* a host spoke in the window: no run, serving */
    TPBOOT_EV_STAGED,         /* a transfer completed, verified and STAGED */
    TPBOOT_EV_RUN,            /* about to run (tpboot.info) */
    TPBOOT_EV_RESET           /* about to reset */
} tpboot_event;

typedef void (*tpboot_note_fn)(void *ctx, tpboot_event ev, const tp_image_info *info);

typedef struct tpboot {
    tp_bootserial bs;
    const tp_bootmap *map;
    const tp_flash_ops *flash;
    uint32_t wait_ms;
    uint16_t sf_limit;
    uint8_t window;      /* the wait window is open */
    uint8_t todo;        /* tpboot_do */
    uint8_t sf_staged;   /* the Stellaris engine's staged flag, last seen */
    uint8_t staged_said; /* TPBOOT_EV_STAGED noted for the image waiting */
    uint32_t window_at;
    tp_image_info info;  /* of the image to run */
    tpboot_note_fn note; /* may be NULL */
    void *note_ctx;
    uint8_t out_buf[TPBOOT_OUT_CAP];
    tp_bootio out;
} tpboot;

/* A reset: set up t (maps, flash, the wait window, the Stellaris engine's
 * data limit), decide, install when needed.  Then tpboot_next. */
void tpboot_start(tpboot *t, const tp_bootmap *map, const tp_flash_ops *flash, uint32_t wait_ms,
                  uint16_t sf_limit, tpboot_note_fn note, void *note_ctx, uint32_t now_ms);
void tpboot_byte(tpboot *t, uint8_t b, uint32_t now_ms);
void tpboot_poll(tpboot *t, uint32_t now_ms);
/* What to do now (then cleared): TPBOOT_DO_RUN only for an image that
 * verified just now (t->info). */
tpboot_do tpboot_next(tpboot *t);

#endif /* TRIPATROL_TPBOOT_H */
