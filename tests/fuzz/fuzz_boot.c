/* fuzz_boot.c - libFuzzer target: the boot loader's serial port
 * (firmware/boot: tp_bootserial, both protocols, the staging slot, the
 * boot decision and install) over a simulated flash (host/bootsim) that
 * holds a valid OLD image, installed as after a real transfer.
 *
 * Input: a script of steps, each a control byte and its arguments:
 *
 *   0x00..0x7F  the next ctl + 1 bytes, fed as they are
 *   0x80..0x9F  (ctl & 0x1F) * 60 ms pass, then a poll
 *   0xA0..0xAF  an XMODEM block of the target's NEW image: block number
 *               (next byte), 1024 bytes when bit 0 is set, else 128; bit 1:
 *               one byte of it flipped (the byte after)
 *   0xB0        a Stellaris packet: length (next byte, % 90), its data
 *   0xB1 DOWNLOAD of NEW at the run slot   0xB2 SEND_DATA: NEW's next 76 bytes
 *   0xB3 GET_STATUS (and its ACK)          0xB4 RUN at the run slot
 *   0xC0 EOT   0xC1 CAN
 *   0xC2        a power cut at the n-th flash operation from now (next byte),
 *               bit 0 of the byte after: which half is left
 *   else        the board resets: power back, fresh engines, decide/install
 *
 * An action of the port (RUN, RESET) makes the board decide and install at
 * once, as it does.  Checked after every step:
 *
 *   - the engines' states stay in range (states, errors, phases, counts,
 *     the stage's offsets within the slot) and a reply never overflows a
 *     buffer of TP_BOOTIO_MIN bytes;
 *   - the flash is never asked to set a bit or to touch an address outside
 *     the two slots;
 *   - whenever the board decides (an action, a reset, the end): what runs
 *     is the complete OLD or the complete NEW image, byte for byte, or
 *     another image that verifies by this target's own reading of the
 *     trailer (bitwise CRC-32); never nothing (OLD was there), never
 *     anything else.
 *
 * Every script runs twice: as above, then with a public key in the map and
 * OLD and NEW signed by it (NEW the newer): there nothing but the complete
 * OLD or NEW may ever run, as no other bytes carry a signature by the key
 * (the verifier's verdicts are remembered, bootrig.h: the same answers).
 *
 *   build/fuzz/fuzz_boot -runs=1000000 -max_len=512 build/fuzz/work-boot tests/fuzz/corpus/boot
 */
#include <stdlib.h>
#include <string.h>

#include "bootrig.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

#define FZ_CHECK __attribute__((no_sanitize("coverage")))
#define FZ_ASSERT(c) do { if (!(c)) abort(); } while (0)

static rig R;
static uint8_t start[2][2u * TP_MAP_TPBOOT_QEMU_RUN_SIZE];
static uint8_t imgs[2][2][1024]; /* [keyed][old, new] */
static uint32_t lens[2][2];
static const uint8_t *old_img, *new_img;
static uint32_t old_n, new_n;
static int keyed;
static uint8_t lab_pub[TP_SIG_PUB_LEN];
static tp_bootserial bs;
static uint32_t now, sent; /* NEW bytes sent by 0xB2 */

FZ_CHECK static uint32_t fz_crc(const uint8_t *p, uint32_t n)
{
    uint32_t c = 0xFFFFFFFFu, i;
    int b;
    for (i = 0; i < n; i++) {
        c ^= p[i];
        for (b = 0; b < 8; b++)
            c = (c >> 1) ^ (0xEDB88320u & (0u - (c & 1u)));
    }
    return ~c;
}

/* the run slot holds a sealed image for this map, read independently */
FZ_CHECK static int fz_verifies(const uint8_t *s)
{
    const uint32_t len = get32(s + 28), sp = get32(s), reset = get32(s + 4);
    const uint8_t *t = s + len;
    if (len < 32 || len % 4 || len + TP_TRAILER_SIZE > R.map.slot_size - R.map.page)
        return 0;
    return get32(t) == TP_TRAILER_MAGIC && t[4] == 1 && t[5] == 0 && t[6] == 72 && t[7] == 0
           && get32(t + 8) == len && get32(t + 12) == R.map.run_base && get32(t + 16) == R.map.code
           && get32(t + 68) == fz_crc(t, 68) && get32(t + 28) == fz_crc(s, len)
           && sp % 4 == 0 && sp >= R.map.ram_base && sp <= R.map.ram_base + R.map.ram_size
           && (reset & 1) && (reset & ~1u) >= R.map.run_base && (reset & ~1u) < R.map.run_base + len;
}

FZ_CHECK static void fz_check_state(const tp_bootio *out)
{
    const tp_stage *st = &bs.stage;
    const tp_xmodem_rx *x = &bs.xm;
    const tp_sflash_rx *s = &bs.sf;
    FZ_ASSERT(out->dropped == 0 && out->len <= out->cap);
    FZ_ASSERT(bs.mode <= TP_BSM_SFLASH && bs.action <= TP_BSA_RESET);
    FZ_ASSERT(x->state <= TP_XMS_FAILED && x->error <= TP_XME_CANCELLED);
    FZ_ASSERT(x->tries <= TP_XM_MAX_TRIES && x->cans <= 2);
    FZ_ASSERT(x->got < sizeof x->block && x->got <= x->need && x->need <= sizeof x->block);
    FZ_ASSERT(x->need == 0 || x->need == TP_XM_BLOCK_SMALL + 4 || x->need == TP_XM_BLOCK_LARGE + 4);
    FZ_ASSERT(s->phase <= 3 && s->action <= TP_SFA_RESET);
    FZ_ASSERT(s->status >= TP_SF_STATUS_SUCCESS && s->status <= TP_SF_STATUS_FLASH_FAIL);
    FZ_ASSERT(s->data_limit == TP_SF_DATA_DEFAULT && s->got <= TP_SF_MAX_PACKET - 2u);
    FZ_ASSERT(st->word_fill < 4 && st->next <= tp_bootmap_image_max(&R.map));
    FZ_ASSERT(st->erased_to <= tp_bootmap_image_max(&R.map) && st->erased_to % R.map.page == 0);
    FZ_ASSERT(st->announced == 0 || st->next <= st->announced);
    FZ_ASSERT(R.f.bad_addr == 0 && R.f.set_bits == 0);
}

/* the board: power back, decide, install; what runs must be whole */
FZ_CHECK static void fz_board(void)
{
    int r;
    tp_simflash_power_on(&R.f);
    rig_boot(&R);
    r = rig_running(&R, old_img, old_n, new_img, new_n);
    FZ_ASSERT(r == 1 || r == 2 || (r == -1 && !keyed && fz_verifies(rig_run(&R))));
    FZ_ASSERT(R.f.bad_addr == 0 && R.f.set_bits == 0);
}

static void reset_board(void)
{
    fz_board();
    tp_bootserial_init(&bs, &R.map, &R.f.ops, 0, now);
}

static void feed(const uint8_t *d, uint32_t n)
{
    uint8_t buf[TP_BOOTIO_MIN];
    tp_bootio out;
    uint32_t i;
    for (i = 0; i < n; i++) {
        out.buf = buf;
        out.cap = sizeof buf;
        out.len = 0;
        out.dropped = 0;
        tp_bootserial_byte(&bs, d[i], now, &out);
        fz_check_state(&out);
        if (tp_bootserial_action(&bs, 0) != TP_BSA_NONE)
            fz_board();
    }
}

static void sf_pkt(const uint8_t *d, uint32_t n)
{
    uint8_t pkt[TP_SF_MAX_PACKET + 2];
    feed(pkt, sf_packet(pkt, d, n));
}

static void setup(int with_key)
{
    static int done;
    int k;
    if (!done) {
        img_pub(lab_pub, img_seed_a);
        for (k = 0; k < 2; k++) {
            rig_init(&R, 0);
            lens[k][0] = img_make(imgs[k][0], &R.map, 600, 1);
            lens[k][1] = img_make(imgs[k][1], &R.map, 400, 2);
            if (k) {
                lens[k][0] = img_sign(imgs[k][0], 600, img_seed_a);
                lens[k][1] = img_sign(imgs[k][1], 400, img_seed_a);
            }
            rig_install(&R, imgs[k][0], lens[k][0], 1);
            memcpy(start[k], R.mem, sizeof start[k]);
        }
        done = 1;
    }
    keyed = with_key;
    rig_keys(&R, (const uint8_t(*)[TP_SIG_PUB_LEN])lab_pub, with_key ? 1u : 0u);
    old_img = imgs[with_key][0];
    old_n = lens[with_key][0];
    new_img = imgs[with_key][1];
    new_n = lens[with_key][1];
    memcpy(R.mem, start[with_key], sizeof start[with_key]);
    rig_power_up(&R);
    now = 0x7FFFFF00u;
    sent = 0;
    tp_bootserial_init(&bs, &R.map, &R.f.ops, 0, now);
}

static void run_script(const uint8_t *data, size_t size, int with_key)
{
    size_t i = 0;
    setup(with_key);
    while (i < size) {
        const uint8_t ctl = data[i++];
        uint8_t d[TP_XM_BLOCK_LARGE + 4];
        if (ctl < 0x80) {
            size_t n = (size_t)ctl + 1u;
            if (n > size - i)
                n = size - i;
            feed(data + i, (uint32_t)n);
            i += n;
        } else if (ctl < 0xA0) {
            uint8_t buf[TP_BOOTIO_MIN];
            tp_bootio out = {buf, sizeof buf, 0, 0};
            now += (uint32_t)(ctl & 0x1Fu) * 60u;
            tp_bootserial_poll(&bs, now, &out);
            fz_check_state(&out);
        } else if (ctl < 0xB0) {
            const uint32_t bsize = (ctl & 1u) ? TP_XM_BLOCK_LARGE : TP_XM_BLOCK_SMALL;
            const uint8_t num = i < size ? data[i++] : 1;
            const uint32_t off = (uint32_t)((uint8_t)(num - 1u)) * bsize;
            const uint32_t len = xm_block(d, num, new_img + (off < new_n ? off : new_n),
                                          off < new_n ? (new_n - off < bsize ? new_n - off : bsize) : 0,
                                          bsize);
            if ((ctl & 2u) && i < size)
                d[data[i++] % len] ^= 0x5A;
            feed(d, len);
        } else if (ctl == 0xB0) {
            uint32_t n = i < size ? data[i++] % 90u : 0;
            if (n > size - i)
                n = (uint32_t)(size - i);
            sf_pkt(data + i, n);
            i += n;
        } else if (ctl == 0xB1) {
            d[0] = TP_SF_CMD_DOWNLOAD;
            put_be32(d + 1, R.map.run_base);
            put_be32(d + 5, new_n);
            sf_pkt(d, 9);
            sent = 0;
        } else if (ctl == 0xB2) {
            const uint32_t k = new_n - sent < 76u ? new_n - sent : 76u;
            d[0] = TP_SF_CMD_SEND_DATA;
            memcpy(d + 1, new_img + sent, k);
            sf_pkt(d, k + 1);
            sent = sent + k >= new_n ? 0 : sent + k;
        } else if (ctl == 0xB3) {
            d[0] = TP_SF_CMD_GET_STATUS;
            sf_pkt(d, 1);
            feed(sf_ack, 2);
        } else if (ctl == 0xB4) {
            d[0] = TP_SF_CMD_RUN;
            put_be32(d + 1, R.map.run_base);
            sf_pkt(d, 5);
        } else if (ctl == 0xC0 || ctl == 0xC1) {
            d[0] = ctl == 0xC0 ? TP_XM_EOT : TP_XM_CAN;
            feed(d, 1);
        } else if (ctl == 0xC2) {
            const uint32_t n = i < size ? data[i++] : 1;
            const int mode = i < size ? data[i++] & 1 : 0;
            tp_simflash_cut(&R.f, n + 1u, mode);
        } else {
            reset_board();
        }
    }
    fz_board();
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    run_script(data, size, 0);
    run_script(data, size, 1);
    return 0;
}
