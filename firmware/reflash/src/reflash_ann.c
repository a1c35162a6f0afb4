/* reflash_ann.c - a re-flash announcement (tripatrol/reflash.h): gathered
 * from its messages, its statement, and what it is worth to a robot (its
 * fields, its key, its version, and last its signature). */
#include <string.h>

#include "tripatrol/bootkeys.h"
#include "tripatrol/bootle.h"
#include "tripatrol/reflash.h"

void tp_rf_ann_clear(tp_rf_ann *a)
{
    a->have = 0;
}

int tp_rf_ann_whole(const tp_rf_ann *a)
{
    return a->have == (uint8_t)((1u << (TP_RF_SIG_PARTS + 1u)) - 1u);
}

int tp_rf_ann_add(tp_rf_ann *a, const uint8_t *m, size_t len)
{
    unsigned bit;
    if (m == NULL || len < 2)
        return -1;
    if (m[0] == TP_RF_MSG_ANNOUNCE) {
        if (len != TP_RF_ANNOUNCE_LEN)
            return -1;
        bit = 0;
    } else if (m[0] == TP_RF_MSG_ANNOUNCE_SIG) {
        if (len != TP_RF_ANNOUNCE_SIG_LEN || m[TP_RF_ANNOUNCE_SIG_OFF_PART] >= TP_RF_SIG_PARTS)
            return -1;
        bit = 1u + m[TP_RF_ANNOUNCE_SIG_OFF_PART];
    } else {
        return 0;
    }
    /* one announcement at a time: another session's starts it again */
    if (a->have != 0 && m[1] != a->session)
        a->have = 0;
    a->session = m[1];
    if (bit == 0)
        memcpy(a->head, m, TP_RF_ANNOUNCE_LEN);
    else
        memcpy(a->sig + (bit - 1u) * TP_RF_SIG_PART, m + TP_RF_ANNOUNCE_SIG_OFF_BYTES,
               TP_RF_SIG_PART);
    a->have |= (uint8_t)(1u << bit);
    return tp_rf_ann_whole(a);
}

void tp_reflash_statement(uint8_t out[TP_RF_STATEMENT_SIZE], uint32_t map_code,
                          const uint8_t announce[TP_RF_ANNOUNCE_LEN])
{
    tp_put_le32(out, TP_RF_STATEMENT_MAGIC);
    tp_put_le32(out + 4, map_code);
    memcpy(out + 8, announce + 2, TP_RF_ANNOUNCE_LEN - 2u);
}

int tp_reflash_announce_fits(const tp_bootmap *map, const uint8_t *m, size_t len)
{
    uint32_t size;
    if (map == NULL || m == NULL || len != TP_RF_ANNOUNCE_LEN || m[0] != TP_RF_MSG_ANNOUNCE)
        return 0;
    size = tp_le32(m + TP_RF_ANNOUNCE_OFF_SIZE);
    /* the geometry this build codes (the statement signs it), an image
     * that fits the slot, a kind it knows */
    return m[TP_RF_ANNOUNCE_OFF_K] == TP_RF_K && m[TP_RF_ANNOUNCE_OFF_PAYLOAD] == TP_RF_PAYLOAD &&
           m[TP_RF_ANNOUNCE_OFF_KIND] <= TP_RF_KIND_KEYS && m[TP_RF_ANNOUNCE_OFF_RESERVED] == 0 &&
           (size & 3u) == 0 && size >= 32u + TP_TRAILER_SIZE + TP_SIG_SIZE &&
           size <= tp_bootmap_image_max(map) && tp_reflash_pages(size) <= TP_RF_PAGES_MAX;
}

uint32_t tp_reflash_ann_current(const tp_rf_ann *a, uint32_t running, const uint8_t *keys)
{
    if (a->head[TP_RF_ANNOUNCE_OFF_KIND] == TP_RF_KIND_KEYS)
        return tp_keyblock_count(keys) >= 0 ? tp_keyblock_seq(keys) : 0xFFFFFFFFu;
    return running;
}

int tp_reflash_ann_check(const tp_rf_ann *a, const tp_bootmap *map, const tp_bootapi *api,
                         const uint8_t *keys, uint32_t running)
{
    uint8_t statement[TP_RF_STATEMENT_SIZE];
    const uint8_t *key;
    if (!tp_rf_ann_whole(a) || !tp_reflash_announce_fits(map, a->head, TP_RF_ANNOUNCE_LEN))
        return TP_RF_ANN_MALFORMED;
    key = tp_keyblock_find(keys, a->sig, api);
    if (key == NULL)
        return TP_RF_ANN_NO_KEY;
    tp_reflash_statement(statement, map->code, a->head);
    if (!api->ed25519_verify(a->sig + TP_SIG_KEY_ID_LEN, statement, sizeof statement, key))
        return TP_RF_ANN_FORGED;
    return tp_le32(a->head + TP_RF_ANNOUNCE_OFF_VERSION) > tp_reflash_ann_current(a, running, keys)
               ? TP_RF_ANN_NEWER
               : TP_RF_ANN_OLD;
}
