/* test_rb_xmodem.c - the ronebl stand-in's XMODEM receiver: each of
 * ronebl's quirks, by a test that fails if the quirk were "fixed". */
#include "rbrig.h"

static uint8_t data[4096], blk[1100];

static rig *xm_rig(void)
{
    rig *r = rig_new();
    uint32_t i;
    for (i = 0; i < sizeof data; i++)
        data[i] = (uint8_t)(i * 7u + 3u);
    rig_start(r, TP_RONEBL_STATE_XMODEM, 1, 5);
    return r;
}

static void send(rig *r, uint8_t head, uint8_t n, const uint8_t *d, uint32_t size)
{
    rig_bytes(r, blk, rig_block(blk, head, n, d, size));
}

static void test_banner_then_nak_every_half_second_forever(void)
{
    rig *r = xm_rig();
    CHECK_STR(rig_text(r), "Bootloader XMODEM mode\n\r\n\r");
    rig_wait(r, 499);
    CHECK_EQ(r->out.text_len, 0);
    rig_wait(r, 1);
    CHECK_STR(rig_text(r), "\x15");
    rig_wait(r, 500 * 20); /* silence is never an error: NAKs for ever, nothing fails */
    CHECK_EQ(r->out.text_len, 20);
    CHECK_EQ(r->l.mode, RB_M_XMODEM);
    CHECK_EQ(r->l.xm.errors, 0);
    free(r);
}

static void test_checksum_only_stx_and_soh(void)
{
    rig *r = xm_rig();
    rig_clear(r);
    send(r, TP_XM_STX, 1, data, 1024);
    CHECK_STR(rig_text(r), "\x06");
    send(r, TP_XM_SOH, 2, data + 1024, 128);
    CHECK_STR(rig_text(r), "\x06");
    CHECK(memcmp(r->mem, data, 1024 + 128) == 0);
    /* a bad checksum or a bad complement: NAK, nothing written, counted */
    rig_block(blk, TP_XM_STX, 3, data, 1024);
    blk[1027] ^= 0xFF;
    rig_bytes(r, blk, 1028);
    CHECK_STR(rig_text(r), "\x15");
    rig_block(blk, TP_XM_STX, 3, data, 1024);
    blk[2] ^= 1;
    rig_bytes(r, blk, 1028);
    CHECK_STR(rig_text(r), "\x15");
    CHECK_EQ(r->l.xm.errors, 2);
    CHECK_EQ(r->l.xm.addr, 1024 + 128);
    free(r);
}

static void test_a_block_sent_again_is_written_again_at_the_next_address(void)
{
    rig *r = xm_rig();
    send(r, TP_XM_STX, 1, data, 1024);
    send(r, TP_XM_STX, 1, data, 1024); /* the sender thought the ACK lost */
    send(r, TP_XM_STX, 2, data + 1024, 1024);
    CHECK(memcmp(r->mem, data, 1024) == 0);
    CHECK(memcmp(r->mem + 1024, data, 1024) == 0);        /* block 1 twice */
    CHECK(memcmp(r->mem + 2048, data + 1024, 1024) == 0); /* block 2 one further on */
    CHECK_EQ(r->l.xm.blocks, 3);
    /* any number is taken, in any order */
    send(r, TP_XM_STX, 200, data + 2048, 1024);
    CHECK(memcmp(r->mem + 3072, data + 2048, 1024) == 0);
    free(r);
}

static void test_each_block_erases_its_page_so_small_blocks_erase_each_other(void)
{
    rig *r = xm_rig();
    memset(r->mem + 4096, 0x00, 1024); /* old content in page 4 */
    send(r, TP_XM_SOH, 1, data, 128);
    send(r, TP_XM_SOH, 2, data + 128, 128);
    /* the second block erased the page under it: the first is gone */
    CHECK_EQ(r->mem[0], 0xFF);
    CHECK_EQ(r->mem[127], 0xFF);
    CHECK(memcmp(r->mem + 128, data + 128, 128) == 0);
    /* 1 KB blocks over old content: the erase makes the write good */
    r->l.xm.addr = 4096;
    send(r, TP_XM_STX, 3, data, 1024);
    CHECK(memcmp(r->mem + 4096, data, 1024) == 0);
    free(r);
}

static void test_no_time_out_inside_a_block(void)
{
    rig *r = xm_rig();
    rig_clear(r);
    rig_bytes(r, blk, rig_block(blk, TP_XM_STX, 1, data, 1024) - 10);
    rig_wait(r, 60000); /* a minute: no NAK, it waits for the rest */
    CHECK_EQ(r->out.text_len, 0);
    rig_bytes(r, blk + 1018, 10);
    CHECK_STR(rig_text(r), "\x06");
    free(r);
}

static void test_no_bound_on_the_address(void)
{
    rig *r = xm_rig();
    uint32_t k;
    /* 233 blocks: the last one lands on ronebl's own first KB */
    for (k = 0; k < 233; k++)
        send(r, TP_XM_STX, (uint8_t)(k + 1), data + (k % 4) * 1024, 1024);
    CHECK_EQ(r->l.xm.addr, 233u * 1024);
    CHECK(memcmp(r->mem + TP_RONEBL_BASE, data + (232 % 4) * 1024, 1024) == 0);
    CHECK_EQ(r->l.xm.flash_failed, 0);
    free(r);
}

static void test_thirty_bad_blocks_fail(void)
{
    rig *r = xm_rig();
    int k;
    rig_block(blk, TP_XM_STX, 1, data, 1024);
    blk[1027] ^= 0xFF;
    for (k = 0; k < 29; k++)
        rig_bytes(r, blk, 1028);
    CHECK_EQ(r->l.mode, RB_M_XMODEM);
    send(r, TP_XM_STX, 1, data, 1024); /* a good block does not reset the count */
    blk[1027] ^= 0xFF;
    rig_bytes(r, blk, 1028);
    CHECK_EQ(r->l.xm.errors, 30);
    rig_text(r);
    rig_wait(r, 300);
    CHECK_STR(rig_text(r), "Error: XMODEM programming failed\n\r");
    CHECK_EQ(r->l.mode, RB_M_FAILED);
    /* the state stays XMODEM; ronebl blinks for ever, hearing nothing */
    CHECK_EQ(rig_word(r, TP_RONEBL_STATE_WORD), TP_RONEBL_STATE_XMODEM);
    rig_wait(r, 5000);
    CHECK_EQ(r->out.text_len, 0);
    free(r);
}

static void test_can_or_an_unknown_header_aborts(void)
{
    const uint8_t heads[2] = {TP_XM_CAN, 'x'};
    int k;
    for (k = 0; k < 2; k++) {
        rig *r = xm_rig();
        send(r, TP_XM_STX, 1, data, 1024);
        rig_clear(r);
        rig_bytes(r, &heads[k], 1);
        CHECK_STR(rig_text(r), "\x15"); /* one NAK, then nothing */
        rig_wait(r, 300);
        CHECK_EQ(r->l.mode, RB_M_FAILED);
        CHECK_EQ(rig_word(r, TP_RONEBL_STATE_WORD), TP_RONEBL_STATE_XMODEM);
        free(r);
    }
}

static void test_eot_ack_then_300_ms_then_normal_and_power_cycle(void)
{
    rig *r = xm_rig();
    send(r, TP_XM_STX, 1, data, 1024);
    rig_clear(r);
    rig_type(r, "\x04");
    CHECK_STR(rig_text(r), "\x06");
    rig_wait(r, 299);
    CHECK_EQ(r->l.mode, RB_M_XMODEM);
    CHECK_EQ(rig_word(r, TP_RONEBL_STATE_WORD), TP_RONEBL_STATE_XMODEM);
    rig_wait(r, 1);
    CHECK_EQ(r->l.mode, RB_M_RESET);
    CHECK_EQ(rig_word(r, TP_RONEBL_STATE_WORD), TP_RONEBL_STATE_NORMAL);
    CHECK_EQ(rig_word(r, TP_RONEBL_SUBNET_WORD), TP_RONEBL_RADIO_SUBNET_DEFAULT); /* ronebl's, not the app's */
    CHECK(memcmp(r->mem, data, 1024) == 0);
    free(r);
}

static void test_wake_in_says_when_the_next_nak_is_due(void)
{
    rig *r = xm_rig();
    CHECK_EQ(rb_wake_in(&r->l, r->now), 500);
    rig_wait(r, 120);
    CHECK_EQ(rb_wake_in(&r->l, r->now), 380);
    rig_block(blk, TP_XM_STX, 1, data, 1024);
    rig_bytes(r, blk, 5); /* inside a block: only a byte moves it */
    CHECK_EQ(rb_wake_in(&r->l, r->now), UINT32_MAX);
    free(r);
}

int main(void)
{
    RUN(test_banner_then_nak_every_half_second_forever);
    RUN(test_checksum_only_stx_and_soh);
    RUN(test_a_block_sent_again_is_written_again_at_the_next_address);
    RUN(test_each_block_erases_its_page_so_small_blocks_erase_each_other);
    RUN(test_no_time_out_inside_a_block);
    RUN(test_no_bound_on_the_address);
    RUN(test_thirty_bad_blocks_fail);
    RUN(test_can_or_an_unknown_header_aborts);
    RUN(test_eot_ack_then_300_ms_then_normal_and_power_cycle);
    RUN(test_wake_in_says_when_the_next_nak_is_due);
    return check_report("ronebl xmodem");
}
