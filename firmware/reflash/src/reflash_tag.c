/* reflash_tag.c - the two MACs of the re-flash messages (tripatrol/reflash.h):
 * an ANNOUNCE's tag8 and a page's tag, both HMAC-SHA256 cut to 8 bytes. */
#include <string.h>

#include "tripatrol/bootle.h"
#include "tripatrol/hmac.h"
#include "tripatrol/reflash.h"

static int rf_key_ok(const uint8_t *key, uint32_t key_len)
{
    return key != NULL && key_len >= TP_SIG_KEY_MIN && key_len <= TP_SIG_KEY_MAX;
}

static int rf_cut(tp_hmac_sha256_ctx *m, uint8_t tag[TP_RF_TAG_LEN])
{
    uint8_t mac[TP_SHA256_LEN];
    const int r = tp_hmac_sha256_final(m, mac);
    memcpy(tag, mac, TP_RF_TAG_LEN);
    memset(mac, 0, sizeof mac);
    return r;
}

int tp_reflash_announce_tag(const uint8_t *key, uint32_t key_len, const uint8_t *msg22,
                            uint8_t tag[TP_RF_TAG_LEN])
{
    tp_hmac_sha256_ctx m;
    if (!rf_key_ok(key, key_len) || msg22 == NULL)
        return -1;
    if (tp_hmac_sha256_init(&m, key, key_len) < 0 ||
        tp_hmac_sha256_update(&m, (const uint8_t *)"ANNC", 4) < 0 ||
        tp_hmac_sha256_update(&m, msg22, 22) < 0)
        return -1;
    return rf_cut(&m, tag);
}

int tp_reflash_page_tag(const uint8_t *key, uint32_t key_len, uint32_t version, uint8_t page,
                        const uint8_t *data, size_t n, uint8_t tag[TP_RF_TAG_LEN])
{
    tp_hmac_sha256_ctx m;
    uint8_t head[9];
    if (!rf_key_ok(key, key_len) || (data == NULL && n != 0))
        return -1;
    memcpy(head, "PAGE", 4);
    tp_put_le32(head + 4, version);
    head[8] = page;
    if (tp_hmac_sha256_init(&m, key, key_len) < 0 || tp_hmac_sha256_update(&m, head, sizeof head) < 0 ||
        tp_hmac_sha256_update(&m, data, n) < 0)
        return -1;
    return rf_cut(&m, tag);
}
