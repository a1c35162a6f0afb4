/* bootslot.c - receiving into the staging slot, the boot decision and the
 * install (tripatrol/bootslot.h).
 *
 * Order is the whole safety argument: the seal page is erased before the
 * first byte of a transfer lands, STAGED is programmed only after the
 * complete image verified in place, and INSTALLED only after its copy in
 * the run slot verified.  A cut anywhere leaves a state tp_boot_decide
 * reads as "run the old image", "install the staged one (again)" or "wait". */
#include "tripatrol/bootslot.h"
#include "tripatrol/bootle.h"

#define CHUNK 32u
#define ERASED 0xFFFFFFFFu

#if defined(__GNUC__)
#define BS_NOINLINE __attribute__((noinline)) /* a buffer kept out of its caller's frame */
#else
#define BS_NOINLINE
#endif

/* TP_BOOT_VERIFY=0 (bootimage.c): tp_image_check refuses every image of a
 * map with keys, so an image that checked came through a map without one
 * and the key paths after a check are dead: such a build (an
 * application's staging) leaves them out. */
#ifndef TP_BOOT_VERIFY
#define TP_BOOT_VERIFY 1
#endif
#define MAP_KEYS(m) (TP_BOOT_VERIFY ? (m)->keys : 0)

/* the word STAGED goes to; INSTALLED is the next one */
static uint32_t seal_addr(const tp_bootmap *m)
{
    return m->stage_base + m->slot_size - 8u;
}

static void read_seal(const tp_bootmap *m, const tp_flash_ops *f, uint32_t *staged,
                      uint32_t *installed)
{
    uint8_t b[8];
    f->read(f->ctx, seal_addr(m), b, 8u);
    *staged = tp_le32(b);
    *installed = tp_le32(b + 4);
}

const char *tp_stage_strerror(int rc)
{
    switch (rc) {
    case 0:
        return "ok";
    case TP_STAGE_EFLASH:
        return "the flash refused an erase or a write";
    case TP_STAGE_ERANGE:
        return "past the staging slot's room";
    case TP_STAGE_EORDER:
        return "out of order (before begin, after finish, or not at the next offset)";
    case TP_STAGE_EVERIFY:
        return "the staged image does not verify";
    default:
        return 0;
    }
}

int tp_stage_begin(tp_stage *s, const tp_bootmap *map, const tp_flash_ops *flash, uint32_t size)
{
    s->map = map;
    s->flash = flash;
    s->next = 0;
    s->erased_to = 0;
    s->announced = size;
    s->word_fill = 0;
    s->active = 0;
    s->verdict = TP_IMAGE_NO_LENGTH;
    if (size > tp_bootmap_image_max(map) || map->page == 0 || map->slot_size % map->page != 0)
        return TP_STAGE_ERANGE;
    /* from here on the slot is not STAGED, whatever it held */
    if (flash->erase(flash->ctx, map->stage_base + map->slot_size - map->page) < 0)
        return TP_STAGE_EFLASH;
    s->active = 1;
    return 0;
}

/* program one word of the slot, erasing its page first if this is the page's first write */
static int put_word(tp_stage *s, uint32_t off, uint32_t w)
{
    while (off >= s->erased_to) {
        if (s->flash->erase(s->flash->ctx, s->map->stage_base + s->erased_to) < 0)
            return TP_STAGE_EFLASH;
        s->erased_to += s->map->page;
    }
    if (w == ERASED) /* already what the erase left */
        return 0;
    return s->flash->program(s->flash->ctx, s->map->stage_base + off, w) < 0 ? TP_STAGE_EFLASH : 0;
}

int tp_stage_write(tp_stage *s, const uint8_t *data, uint32_t n)
{
    uint32_t room, i;
    if (!s->active)
        return TP_STAGE_EORDER;
    room = tp_bootmap_image_max(s->map);
    for (i = 0; i < n; i++) {
        const uint8_t b = data[i];
        if ((s->announced != 0 && s->next >= s->announced) || s->next >= room) {
            /* XMODEM pads its last block: padding past the room is dropped,
             * anything else there is an image too large for the slot */
            if (s->announced == 0 && (b == TP_XM_PAD || b == 0xFFu))
                continue;
            s->active = 0;
            return TP_STAGE_ERANGE;
        }
        s->word[s->word_fill++] = b;
        s->next++;
        if (s->word_fill == 4u) {
            const int r = put_word(s, s->next - 4u, tp_le32(s->word));
            s->word_fill = 0;
            if (r < 0) {
                s->active = 0;
                return r;
            }
        }
    }
    return 0;
}

/* With keys: does the run slot hold a verified image newer than
 * `version`?  Its trailer's version is read first (as tp_image_check finds
 * it): only a claim above `version` needs the whole check. */
static int run_slot_newer(const tp_bootmap *m, const tp_flash_ops *f, uint32_t version)
{
    uint8_t b[4];
    tp_image_info run;
    uint32_t len;
    const uint32_t max = tp_bootmap_image_max(m);
    f->read(f->ctx, m->run_base + TP_TRAILER_LENGTH_VECTOR_OFFSET, b, 4u);
    len = tp_le32(b);
    if ((len & 3u) != 0 || max < TP_TRAILER_SIZE || len > max - TP_TRAILER_SIZE)
        return 0; /* no image there tp_image_check would pass */
    f->read(f->ctx, m->run_base + len + TP_TRAILER_OFF_VERSION, b, 4u);
    if (tp_le32(b) <= version)
        return 0;
    return tp_image_check(m, f, m->run_base, &run) == TP_IMAGE_OK && run.version > version;
}

/* The map holds keys to check (not an application's unchecked map). */
static int keyed(const tp_bootmap *m)
{
    return MAP_KEYS(m) != 0 && tp_keyblock_count(m->keys->current) != 0;
}

/* A key update verified in place (info) is one to install: newer than the
 * list in force, with key pages to take it. */
static int keys_newer(const tp_bootmap *m, const tp_image_info *info)
{
    return MAP_KEYS(m) != 0 && m->keys->page_addr[0] != 0 && m->keys->page_addr[1] != 0 &&
           tp_keyblock_count(m->keys->current) >= 1 &&
           info->version > tp_keyblock_seq(m->keys->current);
}

int tp_stage_finish(tp_stage *s)
{
    tp_image_info info;
    if (!s->active)
        return TP_STAGE_EORDER;
    s->active = 0;
    if (s->announced != 0 && s->next != s->announced)
        return TP_STAGE_EORDER;
    if (s->word_fill != 0) {
        while (s->word_fill < 4u)
            s->word[s->word_fill++] = 0xFFu;
        s->word_fill = 0;
        if (put_word(s, (s->next - 1u) & ~3u, tp_le32(s->word)) < 0)
            return TP_STAGE_EFLASH;
    }
    s->verdict = tp_image_check(s->map, s->flash, s->map->stage_base, &info);
    /* the trailer (with keys, the signature block too) must have come in
     * this transfer, not be left from an older one */
    if (s->verdict == TP_IMAGE_OK && s->next < info.image_len + TP_TRAILER_SIZE)
        s->verdict = TP_IMAGE_NO_TRAILER;
    else if (s->verdict == TP_IMAGE_OK && keyed(s->map) && s->next < info.total)
        s->verdict = TP_IMAGE_BAD_SIGNATURE;
    if (s->verdict == TP_IMAGE_OK && (info.flags & TP_SIG_FLAG_KEYS)) {
        /* a new key list: newer than the one in force, and a place to go
         * (an application's unchecked map leaves that to the loader) */
        if (MAP_KEYS(s->map) != 0 && tp_keyblock_count(s->map->keys->current) >= 1 &&
            info.version <= tp_keyblock_seq(s->map->keys->current))
            s->verdict = TP_IMAGE_OLD_VERSION;
        else if (MAP_KEYS(s->map) != 0 && !keys_newer(s->map, &info))
            s->verdict = TP_IMAGE_BAD_KEYS;
    } else if (s->verdict == TP_IMAGE_OK && keyed(s->map) &&
               run_slot_newer(s->map, s->flash, info.version)) {
        /* with keys, no going back to an older signed image (the same
         * version may be flashed again) */
        s->verdict = TP_IMAGE_OLD_VERSION;
    }
    if (s->verdict != TP_IMAGE_OK)
        return TP_STAGE_EVERIFY;
    if (s->flash->program(s->flash->ctx, seal_addr(s->map), TP_SEAL_STAGED) < 0)
        return TP_STAGE_EFLASH;
    return 0;
}

/* What the STAGED image in the staging slot claims to be, read from its
 * trailer before any check: its flags and version; 0, or -1 when no
 * trailer is where word 7 says (tp_image_check decides the rest). */
static int staged_claim(const tp_bootmap *map, const tp_flash_ops *flash, uint32_t *flags,
                        uint32_t *version)
{
    uint8_t b[4];
    uint32_t len;
    const uint32_t max = tp_bootmap_image_max(map);
    flash->read(flash->ctx, map->stage_base + TP_TRAILER_LENGTH_VECTOR_OFFSET, b, 4u);
    len = tp_le32(b);
    if ((len & 3u) != 0 || max < TP_TRAILER_SIZE || len > max - TP_TRAILER_SIZE)
        return -1;
    flash->read(flash->ctx, map->stage_base + len + TP_TRAILER_OFF_FLAGS, b, 4u);
    *flags = tp_le32(b);
    flash->read(flash->ctx, map->stage_base + len + TP_TRAILER_OFF_VERSION, b, 4u);
    *version = tp_le32(b);
    return 0;
}

/* The staging slot holds a STAGED image that verifies (so that a decision
 * costs one verification at most, the run slot's, when nothing is new):
 *   want 1: a program not INSTALLED yet, or (repair) any program;
 *   2: a key update newer than the list in force.
 * The trailer's claims are looked at first; the check decides. */
static int staged_kind(const tp_bootmap *map, const tp_flash_ops *flash, uint32_t staged,
                       uint32_t installed, int repair)
{
    tp_image_info info;
    uint32_t flags, version;
    if (staged != TP_SEAL_STAGED || staged_claim(map, flash, &flags, &version) < 0)
        return 0;
    if (flags & TP_SIG_FLAG_KEYS) {
        info.version = version;
        if (repair || !keys_newer(map, &info))
            return 0;
    } else if (installed == TP_SEAL_INSTALLED && !repair) {
        return 0;
    }
    if (tp_image_check(map, flash, map->stage_base, &info) != TP_IMAGE_OK ||
        ((info.flags ^ flags) & TP_SIG_FLAG_KEYS) != 0)
        return 0;
    if (info.flags & TP_SIG_FLAG_KEYS)
        return keys_newer(map, &info) ? 2 : 0;
    return 1;
}

tp_boot_action tp_boot_decide(const tp_bootmap *map, const tp_flash_ops *flash)
{
    uint32_t staged, installed;
    read_seal(map, flash, &staged, &installed);
    /* a key update is installed while it is newer than the list in force,
     * whatever INSTALLED says (it is written after the list) */
    if (staged_kind(map, flash, staged, installed, 0) != 0)
        return TP_BOOT_INSTALL;
    if (tp_image_check(map, flash, map->run_base, 0) == TP_IMAGE_OK)
        return TP_BOOT_RUN;
    /* The run slot no longer verifies although its image was installed
     * (flash that wore or was written from outside): the staged copy, while
     * it still verifies, repairs it (not a key update: it runs nowhere). */
    if (staged_kind(map, flash, staged, installed, 1) == 1)
        return TP_BOOT_INSTALL;
    return TP_BOOT_WAIT;
}

/* the run slot holds exactly the staging slot's first n bytes */
static int same_bytes(const tp_bootmap *map, const tp_flash_ops *flash, uint32_t n)
{
    uint8_t a[CHUNK], b[CHUNK];
    uint32_t off, i;
    for (off = 0; off < n; off += CHUNK) {
        const uint32_t k = n - off < CHUNK ? n - off : CHUNK;
        flash->read(flash->ctx, map->stage_base + off, a, k);
        flash->read(flash->ctx, map->run_base + off, b, k);
        for (i = 0; i < k; i++)
            if (a[i] != b[i])
                return 0;
    }
    return 1;
}

/* Install a key update from the staging slot: its list into a key page. */
static BS_NOINLINE int install_keys(const tp_bootmap *map, const tp_flash_ops *flash,
                                    uint32_t installed)
{
    uint8_t block[TP_KEYBLOCK_SIZE];
    flash->read(flash->ctx, map->stage_base + TP_KEYUPD_OFF_KEYS, block, TP_KEYBLOCK_SIZE);
    if (tp_keystore_put(map->keys, flash, block) != 0)
        return TP_STAGE_EFLASH;
    if (installed != TP_SEAL_INSTALLED &&
        flash->program(flash->ctx, seal_addr(map) + 4u, TP_SEAL_INSTALLED) < 0)
        return TP_STAGE_EFLASH;
    return 0;
}

int tp_boot_install(const tp_bootmap *map, const tp_flash_ops *flash)
{
    uint8_t chunk[CHUNK];
    tp_image_info info, copy;
    tp_bootmap plain;
    uint32_t staged, installed, total, off, at, i;

    read_seal(map, flash, &staged, &installed);
    if (staged != TP_SEAL_STAGED ||
        tp_image_check(map, flash, map->stage_base, &info) != TP_IMAGE_OK)
        return TP_STAGE_EVERIFY;
    if (info.flags & TP_SIG_FLAG_KEYS)
        return keys_newer(map, &info) ? install_keys(map, flash, installed) : TP_STAGE_EVERIFY;
    total = info.total; /* image, trailer, the signature block if signed: a multiple of 4 */
    for (off = 0; off < total; off += map->page) {
        if (flash->erase(flash->ctx, map->run_base + off) < 0)
            return TP_STAGE_EFLASH;
        for (at = off; at < off + map->page && at < total; at += CHUNK) {
            const uint32_t k = total - at < CHUNK ? total - at : CHUNK;
            flash->read(flash->ctx, map->stage_base + at, chunk, k);
            for (i = 0; i < k; i += 4u) {
                const uint32_t w = tp_le32(chunk + i);
                if (w != ERASED && flash->program(flash->ctx, map->run_base + at + i, w) < 0)
                    return TP_STAGE_EFLASH;
            }
        }
    }
    /* the copy is the verified image byte for byte: its check need not
     * verify the signature again */
    plain = *map;
    plain.keys = 0;
    if (tp_image_check(&plain, flash, map->run_base, &copy) != TP_IMAGE_OK ||
        copy.image_len != info.image_len || copy.image_crc != info.image_crc ||
        !same_bytes(map, flash, total))
        return TP_STAGE_EVERIFY;
    if (installed != TP_SEAL_INSTALLED &&
        flash->program(flash->ctx, seal_addr(map) + 4u, TP_SEAL_INSTALLED) < 0)
        return TP_STAGE_EFLASH;
    return 0;
}
