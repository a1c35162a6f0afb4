/* test_sflash_rx.c - the Stellaris serial boot loader protocol's device end
 * (tripatrol/sflash_rx.h) against a scripted host, over a simulated flash. */
#include <string.h>

#include "bootrig.h"
#include "check.h"

static rig R;
static tp_stage st;
static tp_sflash_rx s;
static rig_port p;
static uint8_t img[RIG_IMG_MAX];

static void setup(uint16_t limit)
{
    rig_init(&R, 0);
    tp_sflash_rx_init(&s, &st, &R.map, &R.f.ops, limit);
    port_init(&p, feed_sf, &s);
}

static int cmd1(uint8_t c) { return sf_cmd(&p, &c, 1); }

static int send_data(const uint8_t *d, uint32_t n)
{
    uint8_t b[1 + TP_SF_DATA_MAX + 4];
    b[0] = TP_SF_CMD_SEND_DATA;
    memcpy(b + 1, d, n);
    return sf_cmd(&p, b, n + 1);
}

static void test_ping_autobaud_and_status(void)
{
    const uint8_t baud[2] = {TP_SF_AUTOBAUD, TP_SF_AUTOBAUD}, zeros[5] = {0};
    setup(0);
    CHECK_EQ(s.data_limit, TP_SF_DATA_DEFAULT);
    port_send(&p, baud, 2);
    CHECK(port_got(&p, sf_ack, 2));
    port_send(&p, zeros, 5); /* skipped before a packet */
    CHECK_EQ(p.out.len, 0);
    CHECK(cmd1(TP_SF_CMD_PING));
    CHECK_EQ(sf_status(&p), TP_SF_STATUS_SUCCESS);
    /* the reply packet itself: ACK, then [03, status, status] */
    port_send(&p, (const uint8_t *)"\x03\x23\x23", 3);
    CHECK(p.out.len == 5 && memcmp(p.out.buf, "\x00\xCC\x03\x40\x40", 5) == 0);
    port_send(&p, sf_ack, 2); /* the host's ACK of it is consumed */
    CHECK_EQ(p.out.len, 0);
    CHECK(cmd1(0x7E)); /* unknown, but well formed: ACKed */
    CHECK_EQ(sf_status(&p), TP_SF_STATUS_UNKNOWN_CMD);
    CHECK(sf_cmd(&p, (const uint8_t *)"\x20\x01", 2)); /* PING with a byte too many */
    CHECK_EQ(sf_status(&p), TP_SF_STATUS_INVALID_CMD);
    CHECK_EQ(s.bad, 0);
}

static void test_checksum_errors_are_naked(void)
{
    uint8_t pkt[8];
    setup(0);
    sf_packet(pkt, (const uint8_t *)"\x20", 1);
    pkt[1] ^= 1;
    port_send(&p, pkt, 3);
    CHECK(port_got(&p, sf_nak, 2));
    CHECK_EQ(s.bad, 1);
    port_send(&p, (const uint8_t *)"\x01", 1); /* a size with no room for a command */
    CHECK(port_got(&p, sf_nak, 2));
    CHECK(cmd1(TP_SF_CMD_PING)); /* and the next packet is fine */
    CHECK_EQ(s.packets, 1);
}

static void test_a_packet_too_long_is_drained_unanswered(void)
{
    uint8_t d[100];
    setup(40);
    memset(d, 0x11, sizeof d);
    d[0] = TP_SF_CMD_SEND_DATA;
    CHECK_EQ(sf_cmd(&p, d, 42), 0); /* 41 bytes of payload: one over */
    CHECK_EQ(p.out.len, 0);
    CHECK_EQ(s.bad, 1);
    CHECK(sf_cmd(&p, d, 41)); /* 40 is taken (as a packet; no DOWNLOAD yet) */
    CHECK_EQ(sf_status(&p), TP_SF_STATUS_INVALID_CMD);
    CHECK_EQ(s.bad, 1);
    CHECK(cmd1(TP_SF_CMD_PING));
}

static void test_a_packet_cut_short_is_forgotten(void)
{
    setup(0);
    p.now = 100;
    port_send(&p, (const uint8_t *)"\x0B\x99\x21\x00", 4);
    p.out.len = 0;
    tp_sflash_rx_poll(&s, 100 + TP_SF_REPLY_TIMEOUT_MS - 1, &p.out);
    CHECK(s.phase != 0);
    tp_sflash_rx_poll(&s, 100 + TP_SF_REPLY_TIMEOUT_MS, &p.out);
    CHECK_EQ(s.phase, 0);
    CHECK_EQ(p.out.len, 0);
    CHECK(cmd1(TP_SF_CMD_PING));
}

static void test_download_send_data_and_run(void)
{
    uint32_t n;
    uint8_t run[5];
    setup(0);
    n = img_make(img, &R.map, 2000, 30);
    CHECK_EQ(sf_send(&p, &R.map, img, n, 76), 1);
    CHECK_EQ(s.staged, 1);
    CHECK_EQ(s.downloading, 0);
    CHECK_EQ(get32(rig_seal(&R)), TP_SEAL_STAGED);
    CHECK(memcmp(rig_stage(&R), img, n) == 0);
    /* RUN elsewhere is refused; at the run slot it is the board's to do */
    CHECK(sf_run(&p, R.map.stage_base));
    CHECK_EQ(s.action, TP_SFA_NONE);
    CHECK_EQ(sf_status(&p), TP_SF_STATUS_INVALID_ADR);
    CHECK(sf_run(&p, R.map.run_base));
    CHECK_EQ(s.action, TP_SFA_RUN);
    CHECK_EQ(s.action_addr, R.map.run_base);
    CHECK_EQ(rig_boot(&R), TP_BOOT_RUN);
    CHECK_EQ(rig_running(&R, 0, 0, img, n), 2);
    s.action = TP_SFA_NONE;
    CHECK(cmd1(TP_SF_CMD_RESET));
    CHECK_EQ(s.action, TP_SFA_RESET);
    run[0] = TP_SF_CMD_RUN; /* RUN without its address */
    CHECK(sf_cmd(&p, run, 3));
    CHECK_EQ(sf_status(&p), TP_SF_STATUS_INVALID_CMD);
    /* the largest chunk: 252 bytes */
    setup(TP_SF_DATA_MAX);
    CHECK_EQ(sf_send(&p, &R.map, img, n, TP_SF_DATA_MAX), 1);
    CHECK_EQ(get32(rig_seal(&R)), TP_SEAL_STAGED);
}

static void test_download_only_at_the_run_slot(void)
{
    uint32_t n;
    setup(0);
    n = img_make(img, &R.map, 2000, 31);
    CHECK(sf_download(&p, R.map.stage_base, n));
    CHECK_EQ(sf_status(&p), TP_SF_STATUS_INVALID_ADR);
    CHECK(sf_download(&p, 0, n));
    CHECK_EQ(sf_status(&p), TP_SF_STATUS_INVALID_ADR);
    CHECK(sf_download(&p, R.map.run_base, tp_bootmap_image_max(&R.map) + 4)); /* too big */
    CHECK_EQ(sf_status(&p), TP_SF_STATUS_INVALID_ADR);
    CHECK(sf_download(&p, R.map.run_base, 0));
    CHECK_EQ(sf_status(&p), TP_SF_STATUS_INVALID_ADR);
    CHECK_EQ(R.f.ops_done, 0); /* nothing erased */
    CHECK(sf_cmd(&p, (const uint8_t *)"\x21\x20\x00\x20\x00", 5)); /* short */
    CHECK_EQ(sf_status(&p), TP_SF_STATUS_INVALID_CMD);
    /* SEND_DATA before any DOWNLOAD */
    CHECK(send_data(img, 8));
    CHECK_EQ(sf_status(&p), TP_SF_STATUS_INVALID_CMD);
    /* DOWNLOAD erases one page only: its ACK is fast */
    CHECK(sf_download(&p, R.map.run_base, n));
    CHECK_EQ(sf_status(&p), TP_SF_STATUS_SUCCESS);
    CHECK_EQ(R.f.erases, 1);
}

static void test_more_data_than_announced(void)
{
    uint32_t n;
    setup(0);
    n = img_make(img, &R.map, 200, 32);
    CHECK(sf_download(&p, R.map.run_base, n));
    CHECK(send_data(img, 76));
    CHECK(send_data(img + 76, 76));
    CHECK(send_data(img + 152, 76));
    CHECK_EQ(sf_status(&p), TP_SF_STATUS_SUCCESS);
    CHECK(send_data(img + 228, 76)); /* 44 bytes are left */
    CHECK_EQ(sf_status(&p), TP_SF_STATUS_INVALID_CMD);
    CHECK_EQ(s.downloading, 0);
    CHECK(send_data(img + 228, 44));
    CHECK_EQ(sf_status(&p), TP_SF_STATUS_INVALID_CMD);
    CHECK_EQ(get32(rig_seal(&R)), 0xFFFFFFFFu);
}

static void test_an_image_that_does_not_verify(void)
{
    uint32_t n;
    setup(0);
    n = img_make(img, &R.map, 2000, 33);
    img[1999] ^= 0x40;
    CHECK_EQ(sf_send(&p, &R.map, img, n, 76), 0);
    CHECK_EQ(sf_status(&p), TP_SF_STATUS_FLASH_FAIL);
    CHECK_EQ(s.staged, 0);
    CHECK_EQ(st.verdict, TP_IMAGE_BAD_CRC);
    CHECK_EQ(get32(rig_seal(&R)), 0xFFFFFFFFu);
    /* linked for another address, sealed for another target */
    setup(0);
    n = img_make(img, &R.map, 2000, 34);
    img_seal(img, 2000, R.map.run_base + 0x1000, R.map.code, 34);
    CHECK_EQ(sf_send(&p, &R.map, img, n, 76), 0);
    CHECK_EQ(st.verdict, TP_IMAGE_WRONG_ADDRESS);
    img_seal(img, 2000, R.map.run_base, TP_MAP_TPBOOT_LM3S8962_CODE, 34);
    CHECK_EQ(sf_send(&p, &R.map, img, n, 76), 0);
    CHECK_EQ(st.verdict, TP_IMAGE_WRONG_TARGET);
    CHECK_EQ(sf_status(&p), TP_SF_STATUS_FLASH_FAIL);
    /* a flash that fails mid-way */
    setup(0);
    img_seal(img, 2000, R.map.run_base, R.map.code, 34);
    tp_simflash_cut(&R.f, 30, TP_SIMFLASH_CUT_LOW);
    CHECK_EQ(sf_send(&p, &R.map, img, n, 76), 0);
    CHECK_EQ(sf_status(&p), TP_SF_STATUS_FLASH_FAIL);
    CHECK_EQ(s.downloading, 0);
}

int main(void)
{
    RUN(test_ping_autobaud_and_status);
    RUN(test_checksum_errors_are_naked);
    RUN(test_a_packet_too_long_is_drained_unanswered);
    RUN(test_a_packet_cut_short_is_forgotten);
    RUN(test_download_send_data_and_run);
    RUN(test_download_only_at_the_run_slot);
    RUN(test_more_data_than_announced);
    RUN(test_an_image_that_does_not_verify);
    return check_report("test_sflash_rx");
}
