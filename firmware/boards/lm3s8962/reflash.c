/* reflash.c - the swarm re-flash path of the r-one image for tripatrol's
 * boot loader (board.h: BOARD_REFLASH): the robot's engine with a radio's
 * timing (tripatrol/reflash_node.h) over the LM3S flash driver, which may
 * erase and program the staging slot of the tpboot-lm3s8962 map and
 * nothing else (the running image can never damage itself or the loader).
 *
 * No key and no verifier here: the loader's table (protocol/boot.json
 * "bootapi", at the map's bootapi address) gives its SHA-256, its Ed25519
 * verifier and the public keys it trusts now.  An announcement is
 * verified through it, once, before the patrol ends; after that each page
 * is checked against a hash the chain gave, and the loader verifies the
 * image's own signature before it installs it.  A loader without a table
 * this image can use, or without keys, leaves this path shut. */
#include "board.h"

#if BOARD_REFLASH
#include "lm3s.h"
#include "tripatrol/bootapi.h"
#include "tripatrol/bootkeys.h"
#include "tripatrol/bootle.h"
#include "tripatrol/bootslot.h"

/* The announcement gathered while patrolling: apart from the patrol's
 * memory, since the engine goes on with it once the patrol has ended. */
static tp_reflash_offer offer;

/* the loader's table and the keys it trusts: the table, or NULL */
/* the map, without keys: one copy of the inline fill for the three users */
__attribute__((noinline)) static void rf_plain_map(tp_bootmap *m)
{
    (void)tp_bootmap_of(TP_MAP_TPBOOT_LM3S8962_CODE, m);
}

static const tp_bootapi *rf_api(const uint8_t **keys)
{
    const tp_bootapi *api = tp_bootapi_at(TP_MAP_TPBOOT_LM3S8962_BOOTAPI);
    *keys = api != 0 ? api->keys() : 0;
    return api != 0 && tp_keyblock_count(*keys) >= 1 ? api : 0;
}

int board_reflash_keyed(void)
{
    const uint8_t *keys;
    return rf_api(&keys) != 0;
}

static int rf_flash(tp_lm3s_flash *ctl, tp_flash_ops *ops, const tp_bootmap *m, uint32_t sysclk_hz)
{
    if (tp_lm3s_flash_init(ctl, sysclk_hz, m->stage_base, m->stage_base + m->slot_size) != 0)
        return -1;
    tp_lm3s_flash_ops(ctl, ops);
    return 0;
}

/* noinline: its frame and the image check's stay off the patrol's path */
__attribute__((noinline)) uint32_t board_reflash_running(uint32_t sysclk_hz)
{
    tp_lm3s_flash ctl;
    tp_flash_ops ops;
    tp_bootmap m;
    tp_image_info info;
    const uint8_t *keys;
    tp_reflash_offer_init(&offer);
    if (rf_api(&keys) == 0)
        return 0;
    /* the structure and the version: the loader verified its signature
     * before it ran it */
    rf_plain_map(&m);
    if (rf_flash(&ctl, &ops, &m, sysclk_hz) != 0 ||
        tp_image_check(&m, &ops, m.run_base, &info) != TP_IMAGE_OK)
        return 0; /* not run by the loader (a debugger put it there): any newer image is */
    return info.version;
}

int board_reflash_worth(uint32_t running, const uint8_t *msg, size_t len, uint32_t now_ms)
{
    const uint8_t *keys;
    const tp_bootapi *api = rf_api(&keys);
    tp_bootmap m;
    if (api == 0)
        return 0;
    rf_plain_map(&m);
    return tp_reflash_offer_hear(&offer, &m, api, keys, running, msg, len, now_ms,
                                 BOARD_RF_CHECK_MS);
}

uint32_t board_reflash_offered(void)
{
    return tp_le32(offer.ann.head + TP_RF_ANNOUNCE_OFF_VERSION);
}

int board_reflash_start(board_rf *rf, uint32_t sysclk_hz, tp_robot_id id, uint32_t running,
                        uint32_t now_ms)
{
    tp_reflash_rx_cfg c;
    const uint8_t *keys;
    c.api = rf_api(&keys);
    rf_plain_map(&rf->map); /* no keys: the page chain checks the bytes */
    if (c.api == 0 || rf_flash(&rf->ctl, &rf->ops, &rf->map, sysclk_hz) != 0)
        return -1;
    c.map = &rf->map;
    c.flash = &rf->ops;
    c.keys = keys;
    c.ann = &offer.ann;
    c.running = running;
    c.robot = id;
    if (tp_reflash_node_init(&rf->node, &c, BOARD_RF_SLOT_MS, BOARD_RF_QUIET_MS, now_ms) != 0)
        return -1;
    tp_reflash_node_begin(&rf->node, offer.checked_at);
    return 0;
}

int board_reflash_step(board_rf *rf, tp_rxq *q, const tp_port_send *radio)
{
    const tp_rxq_msg *m;
    int r = TP_RFN_BUSY;
    /* one message at a time, its slot freed at once: a page written to
     * flash takes milliseconds, the interrupt keeps filling the queue */
    while (r == TP_RFN_BUSY && (m = tp_rxq_peek(q, 0)) != NULL) {
        const uint32_t now = tp_lm3s_millis();
        /* when it came: the bearing byte holds that millisecond's low bits */
        const uint32_t at = now - (uint8_t)((uint8_t)now - m->bearing);
        tp_reflash_node_hear(&rf->node, m->data, m->len, at);
        tp_rxq_release(q, 1);
        r = tp_reflash_node_poll(&rf->node, tp_lm3s_millis(), radio->send, radio->ctx);
    }
    if (r == TP_RFN_BUSY)
        r = tp_reflash_node_poll(&rf->node, tp_lm3s_millis(), radio->send, radio->ctx);
    return r;
}
#endif
