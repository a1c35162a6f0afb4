/* test_xmodem_rx.c - the XMODEM-1K receiver (tripatrol/xmodem_rx.h) against
 * a scripted sender, over a simulated flash. */
#include <string.h>

#include "bootrig.h"
#include "check.h"

static rig R;
static tp_stage st;
static tp_xmodem_rx x;
static rig_port p;
static uint8_t img[RIG_IMG_MAX], blk[TP_XM_BLOCK_LARGE + 4];

static const uint8_t CANCAN[2] = {TP_XM_CAN, TP_XM_CAN};

static void setup(int lm3s)
{
    rig_init(&R, lm3s);
    tp_xmodem_rx_init(&x, &st, &R.map, &R.f.ops, 0);
    port_init(&p, feed_xm, &x);
}

/* block num of img from off, size bytes: its reply */
static void send_block(uint8_t num, uint32_t off, uint32_t n, uint32_t size)
{
    port_send(&p, blk, xm_block(blk, num, img + off, n - off < size ? n - off : size, size));
}

static void eot(void)
{
    const uint8_t e = TP_XM_EOT;
    port_send(&p, &e, 1);
}

static void poll_at(uint32_t now)
{
    p.now = now;
    p.out.len = 0;
    tp_xmodem_rx_poll(&x, now, &p.out);
}

static void test_start_naks_while_idle(void)
{
    int i, naks = 0;
    setup(0);
    tp_xmodem_rx_init(&x, &st, &R.map, &R.f.ops, 0xFFFFFF00u); /* time wraps in the middle */
    for (i = 1; i <= 100; i++) {
        poll_at(0xFFFFFF00u + (uint32_t)i * 10u);
        if (i % 20 == 0) {
            CHECK(port_got1(&p, TP_XM_NAK));
            naks++;
        } else {
            CHECK_EQ(p.out.len, 0);
        }
    }
    CHECK_EQ(naks, 5);
    CHECK_EQ(x.naks, 5);
    CHECK_EQ(x.state, TP_XMS_IDLE);
    CHECK_EQ(R.f.ops_done, 0); /* nothing erased until a good block */
}

static void test_mixed_blocks_and_a_padded_last(void)
{
    static const uint16_t mix[] = {1024, 128, 128, 1024};
    static const uint16_t small[] = {128};
    uint32_t n;
    setup(0);
    n = img_make(img, &R.map, 2600, 1); /* 2672 bytes: 1024+128+128+1024, then 368 in a 1024 */
    CHECK_EQ(xm_send(&p, img, n, mix, 4), 1);
    CHECK_EQ(x.state, TP_XMS_DONE);
    CHECK_EQ(x.blocks, 5);
    CHECK_EQ(x.naks, 0);
    CHECK(memcmp(rig_stage(&R), img, n) == 0);
    CHECK_EQ(get32(rig_seal(&R)), TP_SEAL_STAGED);
    CHECK_EQ(rig_boot(&R), TP_BOOT_RUN);
    CHECK_EQ(rig_running(&R, 0, 0, img, n), 2);
    /* the EOT's ACK lost: the sender says EOT again */
    eot();
    CHECK(port_got1(&p, TP_XM_ACK));
    /* 128-byte blocks only, the last one padded */
    setup(0);
    n = img_make(img, &R.map, 1000, 2);
    CHECK_EQ(xm_send(&p, img, n, small, 1), 1);
    CHECK_EQ(x.blocks, (n + 127) / 128);
    CHECK_EQ(rig_boot(&R), TP_BOOT_RUN);
    CHECK_EQ(rig_running(&R, 0, 0, img, n), 2);
    CHECK_EQ(R.f.bad_addr + R.f.set_bits + R.f.failed, 0);
}

static void test_block_numbers_wrap(void)
{
    static const uint16_t small[] = {128};
    uint32_t n;
    setup(1);
    n = img_make(img, &R.map, 300u * 128u, 3); /* 300 blocks and a bit: numbers past 255 */
    CHECK_EQ(xm_send(&p, img, n, small, 1), 1);
    CHECK_EQ(x.blocks, 301);
    CHECK_EQ(x.expect, (uint8_t)302);
    CHECK_EQ(rig_boot(&R), TP_BOOT_RUN);
    CHECK_EQ(rig_running(&R, 0, 0, img, n), 2);
}

static void test_damaged_blocks_are_naked_then_taken(void)
{
    uint32_t n;
    setup(0);
    n = img_make(img, &R.map, 1200, 4);
    send_block(1, 0, n, 1024);
    CHECK(port_got1(&p, TP_XM_ACK));
    xm_block(blk, 2, img + 1024, n - 1024, 128);
    blk[3 + 128] ^= 1; /* checksum */
    port_send(&p, blk, 132);
    CHECK(port_got1(&p, TP_XM_NAK));
    xm_block(blk, 2, img + 1024, n - 1024, 128);
    blk[40] ^= 0x20; /* a data byte */
    port_send(&p, blk, 132);
    CHECK(port_got1(&p, TP_XM_NAK));
    xm_block(blk, 2, img + 1024, n - 1024, 128);
    blk[2] ^= 1; /* complement */
    port_send(&p, blk, 132);
    CHECK(port_got1(&p, TP_XM_NAK));
    CHECK_EQ(x.tries, 3);
    send_block(2, 1024, n, 128);
    CHECK(port_got1(&p, TP_XM_ACK));
    CHECK_EQ(x.tries, 0);
    send_block(3, 1152, n, 128);
    CHECK(port_got1(&p, TP_XM_ACK));
    eot();
    CHECK(port_got1(&p, TP_XM_ACK));
    CHECK_EQ(x.naks, 3);
    CHECK(memcmp(rig_stage(&R), img, n) == 0);
}

static void test_a_repeated_block_is_acked_not_written(void)
{
    uint32_t n, programs;
    uint8_t other[128];
    setup(0);
    n = img_make(img, &R.map, 600, 5);
    send_block(1, 0, n, 128);
    send_block(2, 128, n, 128);
    CHECK(port_got1(&p, TP_XM_ACK));
    programs = R.f.programs;
    memset(other, 0x77, sizeof other); /* same number, other bytes: it is not written */
    port_send(&p, blk, xm_block(blk, 2, other, 128, 128));
    CHECK(port_got1(&p, TP_XM_ACK));
    CHECK_EQ(R.f.programs, programs);
    CHECK_EQ(x.blocks, 2);
    send_block(3, 256, n, 1024);
    CHECK(port_got1(&p, TP_XM_ACK));
    eot();
    CHECK(port_got1(&p, TP_XM_ACK));
    CHECK(memcmp(rig_stage(&R), img, n) == 0);
}

static void test_out_of_sequence_cancels(void)
{
    uint32_t n;
    setup(0);
    n = img_make(img, &R.map, 600, 6);
    send_block(1, 0, n, 128);
    send_block(3, 256, n, 128);
    CHECK(port_got(&p, CANCAN, 2));
    CHECK_EQ(x.state, TP_XMS_FAILED);
    CHECK_EQ(x.error, TP_XME_SEQUENCE);
    send_block(2, 128, n, 128); /* nothing more is taken */
    CHECK_EQ(p.out.len, 0);
    /* a first block other than 1 (a YMODEM header, block 0) */
    setup(0);
    send_block(0, 0, n, 128);
    CHECK(port_got(&p, CANCAN, 2));
    CHECK_EQ(x.error, TP_XME_SEQUENCE);
    CHECK_EQ(R.f.ops_done, 0);
}

static void test_too_many_naks_cancel(void)
{
    uint32_t n;
    int i;
    setup(0);
    n = img_make(img, &R.map, 600, 7);
    send_block(1, 0, n, 128);
    for (i = 0; i < (int)TP_XM_MAX_TRIES; i++) {
        xm_block(blk, 2, img + 128, 128, 128);
        blk[2] = 0;
        port_send(&p, blk, 132);
        CHECK(port_got1(&p, TP_XM_NAK));
    }
    port_send(&p, blk, 132);
    CHECK(port_got(&p, CANCAN, 2));
    CHECK_EQ(x.error, TP_XME_TRIES);
    CHECK_EQ(x.naks, TP_XM_MAX_TRIES);
}

static void test_a_block_cut_short_times_out(void)
{
    uint32_t n;
    int i;
    setup(0);
    n = img_make(img, &R.map, 600, 8);
    p.now = 5000;
    send_block(1, 0, n, 128);
    xm_block(blk, 2, img + 128, 128, 128);
    port_send(&p, blk, 50);
    CHECK_EQ(p.out.len, 0);
    poll_at(5000 + TP_XM_BLOCK_TIMEOUT_MS - 1);
    CHECK_EQ(p.out.len, 0);
    poll_at(5000 + TP_XM_BLOCK_TIMEOUT_MS);
    CHECK(port_got1(&p, TP_XM_NAK));
    CHECK_EQ(x.got, 0);
    send_block(2, 128, n, 128);
    CHECK(port_got1(&p, TP_XM_ACK));
    /* a sender gone quiet: NAKs, then the transfer is given up */
    for (i = 0; i < (int)TP_XM_MAX_TRIES; i++) {
        poll_at(p.now + TP_XM_BLOCK_TIMEOUT_MS);
        CHECK(port_got1(&p, TP_XM_NAK));
    }
    poll_at(p.now + TP_XM_BLOCK_TIMEOUT_MS);
    CHECK(port_got(&p, CANCAN, 2));
    CHECK_EQ(x.error, TP_XME_TRIES);
}

static void test_eot_of_an_image_that_does_not_verify(void)
{
    static const uint16_t large[] = {1024};
    uint32_t n;
    setup(0);
    n = img_make(img, &R.map, 1500, 9);
    img[700] ^= 1;
    CHECK_EQ(xm_send(&p, img, n, large, 1), 0);
    CHECK(port_got(&p, CANCAN, 2));
    CHECK_EQ(x.state, TP_XMS_FAILED);
    CHECK_EQ(x.error, TP_XME_VERIFY);
    CHECK_EQ(st.verdict, TP_IMAGE_BAD_CRC);
    CHECK_EQ(get32(rig_seal(&R)), 0xFFFFFFFFu);
    CHECK_EQ(tp_boot_decide(&R.map, &R.f.ops), TP_BOOT_WAIT);
}

static void test_the_sender_cancels(void)
{
    uint32_t n;
    const uint8_t one = TP_XM_CAN;
    setup(0);
    n = img_make(img, &R.map, 600, 10);
    send_block(1, 0, n, 128);
    port_send(&p, &one, 1); /* a lone CAN is line noise */
    CHECK_EQ(x.state, TP_XMS_RECEIVING);
    send_block(2, 128, n, 128);
    CHECK(port_got1(&p, TP_XM_ACK));
    port_send(&p, CANCAN, 2);
    CHECK_EQ(p.out.len, 0);
    CHECK_EQ(x.state, TP_XMS_FAILED);
    CHECK_EQ(x.error, TP_XME_CANCELLED);
}

static void test_refused_images(void)
{
    static const uint16_t large[] = {1024};
    tp_bootmap other;
    uint32_t n;
    uint8_t blk2[TP_XM_BLOCK_LARGE + 4];
    uint32_t i, blocks;
    /* linked for another address */
    setup(0);
    n = img_make(img, &R.map, 1500, 11);
    img_seal(img, 1500, R.map.run_base + 0x400, R.map.code, 11);
    CHECK_EQ(xm_send(&p, img, n, large, 1), 0);
    CHECK_EQ(x.error, TP_XME_VERIFY);
    CHECK_EQ(st.verdict, TP_IMAGE_WRONG_ADDRESS);
    /* sealed for another target */
    setup(0);
    (void)tp_bootmap_of(TP_MAP_TPBOOT_LM3S8962_CODE, &other);
    other.run_base = R.map.run_base;
    other.ram_base = R.map.ram_base;
    other.ram_size = R.map.ram_size;
    n = img_make(img, &other, 1500, 12);
    CHECK_EQ(xm_send(&p, img, n, large, 1), 0);
    CHECK_EQ(x.error, TP_XME_VERIFY);
    CHECK_EQ(st.verdict, TP_IMAGE_WRONG_TARGET);
    /* too big for the slot: the block past the room is refused */
    setup(0);
    memset(img, 0x42, sizeof img);
    blocks = tp_bootmap_image_max(&R.map) / 1024u;
    for (i = 0; i < blocks; i++) {
        port_send(&p, blk2, xm_block(blk2, (uint8_t)(i + 1), img, 1024, 1024));
        CHECK(port_got1(&p, TP_XM_ACK));
    }
    port_send(&p, blk2, xm_block(blk2, (uint8_t)(blocks + 1), img, 1, 128));
    CHECK(port_got(&p, CANCAN, 2));
    CHECK_EQ(x.error, TP_XME_STAGE);
    CHECK_EQ(R.f.bad_addr, 0);
    CHECK_EQ(get32(rig_seal(&R)), 0xFFFFFFFFu);
}

int main(void)
{
    RUN(test_start_naks_while_idle);
    RUN(test_mixed_blocks_and_a_padded_last);
    RUN(test_block_numbers_wrap);
    RUN(test_damaged_blocks_are_naked_then_taken);
    RUN(test_a_repeated_block_is_acked_not_written);
    RUN(test_out_of_sequence_cancels);
    RUN(test_too_many_naks_cancel);
    RUN(test_a_block_cut_short_times_out);
    RUN(test_eot_of_an_image_that_does_not_verify);
    RUN(test_the_sender_cancels);
    RUN(test_refused_images);
    return check_report("test_xmodem_rx");
}
