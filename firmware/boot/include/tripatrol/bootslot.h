/*
 * tripatrol/bootslot.h - receiving into the staging slot, the boot
 * decision and the install (overwrite-only, two slots).
 *
 * A transfer goes into the staging slot: tp_stage_begin erases the page of
 * the seal marks first (so a slot being rewritten is never STAGED), then
 * each page is erased just before its first write.  tp_stage_finish checks
 * the complete image (tp_image_check, as it will run) and only then
 * programs the STAGED mark.  At every reset tp_boot_decide looks at both
 * slots:
 *
 *   staging STAGED, verifies, not INSTALLED  -> install: copy it into the
 *       run slot (page by page), check the copy, program INSTALLED, run it
 *   staging STAGED holds a key update that verifies and is newer than the
 *       list in force                         -> install: write its list
 *       into a key page (tripatrol/bootkeys.h), program INSTALLED
 *   else the run slot verifies                -> run it
 *   else staging STAGED and verifies          -> install it again (the run
 *       slot was damaged after its install; not a key update)
 *   else                                       -> stay in the loader
 *
 * So a cut at any flash operation leaves either the previous image
 * (nothing was STAGED), or a STAGED image that the next reset installs
 * again, or nothing runnable: the loader waits.  An image that does not
 * verify is never run.  A key update cut anywhere leaves the old list in
 * force (the next reset installs it again) or the new one; once the new
 * one is in force, only images its keys signed run.
 */
#ifndef TRIPATROL_BOOTSLOT_H
#define TRIPATROL_BOOTSLOT_H

#include <stdint.h>

#include "tripatrol/bootflash.h"
#include "tripatrol/bootimage.h"

/* Errors of the staging calls (negative); 0 is success. */
enum {
    TP_STAGE_EFLASH = -1, /* the flash refused an erase or a write */
    TP_STAGE_ERANGE = -2, /* past the slot's room (tp_bootmap_image_max) */
    TP_STAGE_EORDER = -3, /* a write before begin, or not at the next offset */
    TP_STAGE_EVERIFY = -4 /* finish: the image does not verify (tp_stage.verdict) */
};
/* A staging call's code in words ("ok" for 0; NULL for a code it does not know). */
const char *tp_stage_strerror(int rc);

/* The state of one transfer into the staging slot (caller-owned). */
typedef struct tp_stage {
    const tp_bootmap *map;
    const tp_flash_ops *flash;
    uint32_t next;      /* offset of the next byte expected */
    uint32_t erased_to; /* offset up to which pages are erased */
    uint32_t announced; /* size announced at begin (0: unknown, XMODEM) */
    uint8_t word[4];    /* bytes of a word not yet programmed */
    uint8_t word_fill;
    uint8_t active;
    tp_image_verdict verdict; /* of the last finish */
} tp_stage;

/* Start a transfer of `size` bytes (0 when the protocol does not say). */
int tp_stage_begin(tp_stage *s, const tp_bootmap *map, const tp_flash_ops *flash, uint32_t size);
/* The next n bytes of the image, at offset s->next, in chunks of any size
 * (a partial word waits in s->word).  Past the room (tp_bootmap_image_max,
 * or the size announced): TP_STAGE_ERANGE, except that with no size
 * announced pad bytes (SUB, 0xFF: XMODEM's last block) are dropped. */
int tp_stage_write(tp_stage *s, const uint8_t *data, uint32_t n);
/* The transfer is complete: check it and, if it verifies, mark it STAGED.
 * The image and its trailer must have come in this transfer (an older
 * trailer left in the slot does not count).  With keys in the map its
 * signature block must have come too (else TP_IMAGE_BAD_SIGNATURE), and
 * an image older than the run slot's verified one is refused
 * (TP_IMAGE_OLD_VERSION; the same version may be flashed again).  The run
 * slot is checked only when its trailer claims a higher version.  A key
 * update must be newer than the list in force (else TP_IMAGE_OLD_VERSION)
 * and the map must have key pages (else TP_IMAGE_BAD_KEYS). */
int tp_stage_finish(tp_stage *s);

typedef enum tp_boot_action {
    TP_BOOT_WAIT = 0, /* nothing runnable: stay in the loader */
    TP_BOOT_RUN,      /* run the run slot's image */
    TP_BOOT_INSTALL   /* copy the staged image into the run slot first */
} tp_boot_action;

/* What a reset should do (reads only). */
tp_boot_action tp_boot_decide(const tp_bootmap *map, const tp_flash_ops *flash);

/* Install the staged image: 0 when the run slot now holds it verified (a
 * key update: its list is in force) and INSTALLED is written, else < 0
 * (TP_STAGE_EFLASH, TP_STAGE_EVERIFY). */
int tp_boot_install(const tp_bootmap *map, const tp_flash_ops *flash);

#endif /* TRIPATROL_BOOTSLOT_H */
