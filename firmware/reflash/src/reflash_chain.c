/* reflash_chain.c - the page chain of a swarm re-flash (tripatrol/reflash.h):
 * how an image is cut into pages, each page's hash, and the chain computed
 * from the last page back (page p carries the hash of page p + 1). */
#include <string.h>

#include "tripatrol/reflash.h"

unsigned tp_reflash_pages(uint32_t size)
{
    return (unsigned)((size + TP_RF_PAGE_IMAGE - 1u) / TP_RF_PAGE_IMAGE);
}

unsigned tp_reflash_page_k(uint32_t size, unsigned page)
{
    const unsigned pages = tp_reflash_pages(size);
    uint32_t rest;
    if (page + 1u < pages)
        return TP_RF_K;
    if (page >= pages)
        return 0;
    /* the last page: its bytes in whole packets, no hash after them */
    rest = size - (uint32_t)page * TP_RF_PAGE_IMAGE;
    return (unsigned)((rest + TP_RF_PAYLOAD - 1u) / TP_RF_PAYLOAD);
}

int tp_reflash_page_hash(const tp_bootapi *api, const uint8_t *page, size_t n,
                         uint8_t out[TP_RF_HASH_LEN])
{
    uint8_t d[TP_SHA256_LEN];
    tp_sha256_ctx c;
    if (api == NULL || (page == NULL && n != 0))
        return -1;
    api->sha256_init(&c);
    if (api->sha256_update(&c, page, n) != 0 || api->sha256_final(&c, d) != 0)
        return -1;
    memcpy(out, d, TP_RF_HASH_LEN);
    return 0;
}

uint32_t tp_reflash_page(tp_reflash_read_fn read, void *ctx, uint32_t size, unsigned page,
                         const uint8_t *next_hash, uint8_t buf[TP_RF_PAGE_BYTES])
{
    const uint32_t off = (uint32_t)page * TP_RF_PAGE_IMAGE;
    const unsigned k = tp_reflash_page_k(size, page);
    const uint32_t len = (uint32_t)k * TP_RF_PAYLOAD;
    const uint32_t have = size - off < TP_RF_PAGE_IMAGE ? size - off : TP_RF_PAGE_IMAGE;
    if (k == 0 || read(ctx, off, buf, have) < 0)
        return 0;
    memset(buf + have, 0xFF, len - have);
    if (k == TP_RF_K && next_hash != NULL && page + 1u < tp_reflash_pages(size))
        memcpy(buf + TP_RF_PAGE_IMAGE, next_hash, TP_RF_HASH_LEN);
    return len;
}

int tp_reflash_chain(const tp_bootapi *api, tp_reflash_read_fn read, void *ctx, uint32_t size,
                     uint8_t (*hash)[TP_RF_HASH_LEN], uint8_t buf[TP_RF_PAGE_BYTES])
{
    const unsigned pages = tp_reflash_pages(size);
    unsigned p;
    if (size == 0 || pages > TP_RF_PAGES_MAX || read == NULL)
        return -1;
    for (p = pages; p-- > 0;) {
        const uint32_t n =
            tp_reflash_page(read, ctx, size, p, p + 1u < pages ? hash[p + 1u] : NULL, buf);
        if (n == 0 || tp_reflash_page_hash(api, buf, n, hash[p]) < 0)
            return -1;
    }
    return 0;
}
