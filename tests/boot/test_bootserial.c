/* test_bootserial.c - one port, both protocols (tripatrol/bootserial.h): the
 * first byte picks the engine, the port is idle again after a transfer. */
#include <string.h>

#include "bootrig.h"
#include "check.h"

static rig R;
static tp_bootserial b;
static rig_port p;
static uint8_t img[RIG_IMG_MAX];
static const uint16_t mix[] = {1024, 128};

static void setup(void)
{
    rig_init(&R, 0);
    tp_bootserial_init(&b, &R.map, &R.f.ops, 0, 0);
    port_init(&p, feed_bs, &b);
}

static int poll_at(uint32_t now)
{
    p.now = now;
    p.out.len = 0;
    tp_bootserial_poll(&b, now, &p.out);
    return port_got1(&p, TP_XM_NAK);
}

static void test_idle_asks_for_xmodem(void)
{
    uint32_t addr = 1;
    setup();
    CHECK(!poll_at(100));
    CHECK(poll_at(TP_XM_START_NAK_MS));
    CHECK(poll_at(2 * TP_XM_START_NAK_MS));
    CHECK_EQ(b.heard, 0);
    CHECK_EQ(b.mode, TP_BSM_IDLE);
    CHECK_EQ(tp_bootserial_action(&b, &addr), TP_BSA_NONE);
}

static void test_soh_or_stx_starts_xmodem(void)
{
    uint32_t n, addr = 0;
    setup();
    n = img_make(img, &R.map, 2000, 40);
    CHECK(poll_at(TP_XM_START_NAK_MS));
    CHECK_EQ(xm_send(&p, img, n, mix, 2), 1);
    CHECK_EQ(b.heard, 1);
    CHECK_EQ(b.mode, TP_BSM_IDLE); /* the transfer is over */
    CHECK_EQ(tp_bootserial_action(&b, &addr), TP_BSA_RUN);
    CHECK_EQ(addr, R.map.run_base);
    CHECK_EQ(tp_bootserial_action(&b, &addr), TP_BSA_NONE); /* taken */
    CHECK_EQ(rig_boot(&R), TP_BOOT_RUN);
    CHECK_EQ(rig_running(&R, 0, 0, img, n), 2);
    CHECK(poll_at(p.now + TP_XM_START_NAK_MS)); /* asking again */
    /* a failed transfer leaves the port idle too, and then the other protocol works */
    n = img_make(img, &R.map, 2000, 41);
    img[10] ^= 1;
    CHECK_EQ(xm_send(&p, img, n, mix + 1, 1), 0);
    CHECK_EQ(b.mode, TP_BSM_IDLE);
    CHECK_EQ(tp_bootserial_action(&b, &addr), TP_BSA_NONE);
    img[10] ^= 1;
    CHECK_EQ(sf_send(&p, &R.map, img, n, 76), 1);
    CHECK_EQ(b.mode, TP_BSM_SFLASH);
    CHECK(sf_run(&p, R.map.run_base));
    CHECK_EQ(b.mode, TP_BSM_IDLE);
    CHECK_EQ(tp_bootserial_action(&b, &addr), TP_BSA_RUN);
    CHECK_EQ(rig_boot(&R), TP_BOOT_RUN);
    CHECK_EQ(rig_running(&R, 0, 0, img, n), 2);
}

static void test_anything_else_is_stellaris(void)
{
    uint32_t n, addr = 0;
    int i;
    setup();
    n = img_make(img, &R.map, 1000, 42);
    port_send(&p, (const uint8_t *)"\x00\x00", 2);
    CHECK_EQ(b.mode, TP_BSM_SFLASH);
    CHECK_EQ(p.out.len, 0);
    for (i = 1; i < 20; i++) /* no XMODEM NAKs over a Stellaris conversation */
        CHECK(!poll_at((uint32_t)i * TP_XM_START_NAK_MS));
    CHECK_EQ(sf_send(&p, &R.map, img, n, 76), 1);
    CHECK(sf_cmd(&p, (const uint8_t *)"\x25", 1)); /* RESET */
    CHECK_EQ(tp_bootserial_action(&b, &addr), TP_BSA_RESET);
    CHECK_EQ(b.mode, TP_BSM_IDLE);
    /* a host that goes quiet between packets gives the port back */
    port_send(&p, (const uint8_t *)"\x55\x55", 2);
    CHECK(port_got(&p, sf_ack, 2));
    CHECK_EQ(b.mode, TP_BSM_SFLASH);
    CHECK(!poll_at(p.now + TP_SF_DOWNLOAD_TIMEOUT_MS - 1));
    CHECK_EQ(b.mode, TP_BSM_SFLASH);
    poll_at(p.now + 1);
    CHECK_EQ(b.mode, TP_BSM_IDLE);
    CHECK(poll_at(p.now + TP_XM_START_NAK_MS));
    /* the staged image of before is still there */
    CHECK_EQ(rig_boot(&R), TP_BOOT_RUN);
    CHECK_EQ(rig_running(&R, 0, 0, img, n), 2);
}

int main(void)
{
    RUN(test_idle_asks_for_xmodem);
    RUN(test_soh_or_stx_starts_xmodem);
    RUN(test_anything_else_is_stellaris);
    return check_report("test_bootserial");
}
