/* reflash.c - the swarm re-flash path of the r-one image for tripatrol's
 * boot loader (board.h: BOARD_REFLASH): the robot's engine with a radio's
 * timing (tripatrol/reflash_node.h) over the LM3S flash driver, which may
 * erase and program the staging slot of the tpboot-lm3s8962 map and
 * nothing else (the running image can never damage itself or the loader).
 * The key is the loader's: its key block at the map's key_block address
 * (protocol/boot.json), read in place, so that the image a re-flash
 * broadcasts never holds it.  A loader without a key (or none there)
 * leaves this path shut. */
#include "board.h"

#if BOARD_REFLASH
#include "lm3s.h"
#include "tripatrol/bootslot.h"

/* the map with the loader's key (tp_stage_finish checks the signature with
 * it): 0, or -1 when the loader holds none */
static int rf_map(tp_bootmap *m)
{
    tp_bootmap_lm3s8962(m);
    return tp_bootmap_key_from_block(m, (const uint8_t *)TP_MAP_TPBOOT_LM3S8962_KEY_BLOCK);
}

int board_reflash_keyed(void)
{
    tp_bootmap m;
    return rf_map(&m) == 0;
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
    if (rf_map(&m) != 0)
        return 0;
    if (rf_flash(&ctl, &ops, &m, sysclk_hz) != 0 ||
        tp_image_check(&m, &ops, m.run_base, &info) != TP_IMAGE_OK)
        return 0; /* not run by the loader (a debugger put it there): any newer image is */
    return info.version;
}

int board_reflash_worth(uint32_t running, const uint8_t *msg, size_t len)
{
    tp_bootmap m;
    /* and one the engine would take: else the patrol ends for nothing */
    return rf_map(&m) == 0 && tp_reflash_node_worth(m.key, m.key_len, running, msg, len) &&
           tp_reflash_announce_fits(&m, msg, len);
}

int board_reflash_start(board_rf *rf, uint32_t sysclk_hz, tp_robot_id id, uint32_t running,
                        const uint8_t *announce, size_t len, uint32_t now_ms)
{
    tp_reflash_rx_cfg c;
    if (rf_map(&rf->map) != 0 || rf_flash(&rf->ctl, &rf->ops, &rf->map, sysclk_hz) != 0)
        return -1;
    c.map = &rf->map;
    c.flash = &rf->ops;
    c.key = rf->map.key;
    c.key_len = rf->map.key_len;
    c.running = running;
    c.robot = id;
    if (tp_reflash_node_init(&rf->node, &c, BOARD_RF_SLOT_MS, BOARD_RF_QUIET_MS, now_ms) != 0)
        return -1;
    tp_reflash_node_hear(&rf->node, announce, len, now_ms);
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
